//! The dynamic sub-roadmap (paper Sec. V-C): only nodes with
//! h(n) = Distance(start, n) + Distance(n, goal) ≤ r take part; r grows by a factor when the
//! chosen lead's cost passes a threshold, and the nodes it adds start at weight 0.

use super::graph::{NodeId, TaskGraph};
use super::leads::distances;
use super::weights::NodeWeights;

/// The heuristic of every node and the current radius.
#[derive(Debug, Clone)]
pub struct SubRoadmap {
    /// h(n) per node.
    pub h: Vec<f32>,
    /// Current radius r.
    pub radius: f64,
    /// Shortest start-goal distance.
    pub shortest: f64,
}

impl SubRoadmap {
    /// h for a start/goal pair, with the initial radius `initial` × the shortest distance.
    pub fn new(g: &TaskGraph, start: NodeId, goal: NodeId, initial: f64) -> SubRoadmap {
        let ds = distances(g, start);
        let dg = distances(g, goal);
        let h: Vec<f32> = ds.iter().zip(&dg).map(|(a, b)| (a + b) as f32).collect();
        let shortest = ds[goal.0];
        // A radius of 0 would keep only the start and goal nodes: give it a floor.
        let radius = (initial * shortest).max(1e-6) * (1.0 + 1e-6);
        SubRoadmap {
            h,
            radius,
            shortest,
        }
    }

    /// Whether node `n` is in the sub-roadmap.
    pub fn contains(&self, n: NodeId) -> bool {
        (self.h[n.0] as f64) <= self.radius
    }

    /// Grows the radius by `factor`; nodes that enter get weight 0. Returns how many entered.
    pub fn grow(&mut self, factor: f64, w: &mut NodeWeights) -> usize {
        let old = self.radius;
        self.radius *= factor;
        let mut added = 0;
        for (n, h) in self.h.iter().enumerate() {
            let h = *h as f64;
            if h > old && h <= self.radius {
                w.clear(NodeId(n));
                added += 1;
            }
        }
        added
    }

    /// Nodes in the sub-roadmap.
    pub fn size(&self) -> usize {
        self.h
            .iter()
            .filter(|h| (**h as f64) <= self.radius)
            .count()
    }
}
