//! The dynamic sub-roadmap (paper Sec. V-C): only nodes with
//! h(n) = Distance(start, n) + Distance(n, goal) ≤ r take part; r grows by a factor when the
//! chosen lead's cost passes a threshold, and the nodes it adds start at weight 0.

use std::collections::BinaryHeap;

use super::graph::{Edge, TaskGraph};
use super::leads::Item;
use super::weights::NodeWeights;

/// A Dijkstra search with the edge length ‖μ_i − μ_j‖ (0 across intersections), the Distance() of
/// the heuristic, that settles nodes only as far as it is asked to and resumes from there.
#[derive(Debug, Clone)]
struct Frontier {
    dist: Vec<f64>,
    settled: Vec<bool>,
    heap: BinaryHeap<Item>,
    /// The settled nodes, in the order settled.
    order: Vec<u32>,
}

impl Frontier {
    fn new(n: usize, source: usize) -> Frontier {
        let mut dist = vec![f64::INFINITY; n];
        dist[source] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Item(0.0, source));
        Frontier {
            dist,
            settled: vec![false; n],
            heap,
            order: Vec::new(),
        }
    }

    /// Settles nodes in order while `more(distance of the next)` holds.
    fn settle_while(&mut self, g: &TaskGraph, mut more: impl FnMut(&Frontier, f64) -> bool) {
        while let Some(&Item(d, u)) = self.heap.peek() {
            if !more(self, d) {
                break;
            }
            self.heap.pop();
            if self.settled[u] {
                continue;
            }
            self.settled[u] = true;
            self.order.push(u as u32);
            let dist = &mut self.dist;
            let heap = &mut self.heap;
            g.for_each_neighbour(u, |v, e| {
                let len = match e {
                    Edge::Component { distance } => distance,
                    Edge::Intersection { .. } => 0.0,
                };
                if d + len < dist[v] {
                    dist[v] = d + len;
                    heap.push(Item(d + len, v));
                }
            });
        }
    }

    /// Settles every node at a distance of at most `limit`.
    fn extend(&mut self, g: &TaskGraph, limit: f64) {
        self.settle_while(g, |_, d| d <= limit);
    }

    /// The distance of a settled node, `None` for one not settled (farther than the search went).
    fn get(&self, n: usize) -> Option<f64> {
        self.settled[n].then(|| self.dist[n])
    }
}

/// The heuristic and the current radius. The two distance searches settle only the nodes within
/// the radius (a node farther from the start or the goal than the radius has h > r), so a query
/// whose sub-roadmap stays small (on UR5 pour_water, 1,338 of 76,708 nodes) does not pay for two
/// searches of the whole roadmap.
#[derive(Debug, Clone)]
pub struct SubRoadmap {
    from_start: Frontier,
    from_goal: Frontier,
    /// Current radius r.
    pub radius: f64,
    /// Shortest start-goal distance.
    pub shortest: f64,
}

impl SubRoadmap {
    /// h for a start/goal pair, with the initial radius `initial` × the shortest distance.
    pub fn new(g: &TaskGraph, start: usize, goal: usize, initial: f64) -> SubRoadmap {
        let mut from_start = Frontier::new(g.len(), start);
        from_start.settle_while(g, |f, _| !f.settled[goal]);
        let shortest = from_start.dist[goal];
        // A radius of 0 would keep only the start and goal nodes: give it a floor.
        let radius = (initial * shortest).max(1e-6) * (1.0 + 1e-6);
        let mut sub = SubRoadmap {
            from_start,
            from_goal: Frontier::new(g.len(), goal),
            radius,
            shortest,
        };
        sub.reach(g);
        sub
    }

    /// Both searches as far as the radius (and a little beyond: h is kept in f32).
    fn reach(&mut self, g: &TaskGraph) {
        let limit = self.radius * (1.0 + 1e-5);
        self.from_start.extend(g, limit);
        self.from_goal.extend(g, limit);
    }

    /// h(n) = Distance(start, n) + Distance(n, goal), in f32; `None` when beyond the searches.
    fn h(&self, n: usize) -> Option<f64> {
        Some((self.from_start.get(n)? + self.from_goal.get(n)?) as f32 as f64)
    }

    /// Whether node `n` is in the sub-roadmap.
    pub fn contains(&self, n: usize) -> bool {
        self.radius == f64::INFINITY || self.h(n).is_some_and(|h| h <= self.radius)
    }

    /// Grows the radius by `factor` and carries the searches to it; nodes that enter get weight
    /// 0. Returns how many entered.
    pub fn grow(&mut self, g: &TaskGraph, factor: f64, w: &mut NodeWeights) -> usize {
        let old = self.radius;
        let was = |h: Option<f64>| h.is_some_and(|h| h <= old) || old == f64::INFINITY;
        let before: Vec<bool> = if old == f64::INFINITY {
            Vec::new()
        } else {
            self.from_start
                .order
                .iter()
                .map(|&n| was(self.h(n as usize)))
                .collect()
        };
        self.radius *= factor;
        if old == f64::INFINITY {
            return 0;
        }
        if self.radius == f64::INFINITY {
            // Every node not in yet enters, reachable or not.
            let mut inside = vec![false; g.len()];
            for (i, &n) in self.from_start.order.iter().enumerate() {
                inside[n as usize] = before[i];
            }
            let mut added = 0;
            for (n, was_in) in inside.into_iter().enumerate() {
                if !was_in {
                    w.clear(n);
                    added += 1;
                }
            }
            return added;
        }
        self.reach(g);
        let mut added = 0;
        for (i, &n) in self.from_start.order.iter().enumerate() {
            let n = n as usize;
            if !before.get(i).copied().unwrap_or(false) && self.contains(n) {
                w.clear(n);
                added += 1;
            }
        }
        added
    }

    /// Nodes in the sub-roadmap.
    pub fn size(&self) -> usize {
        if self.radius == f64::INFINITY {
            return self.from_start.dist.len();
        }
        self.from_start
            .order
            .iter()
            .filter(|&&n| self.contains(n as usize))
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance() from `source` over the whole roadmap: the reference the lazy searches must agree
    /// with.
    fn full_distances(g: &TaskGraph, source: usize) -> Vec<f64> {
        let mut f = Frontier::new(g.len(), source);
        f.extend(g, f64::INFINITY);
        f.dist
    }

    /// The sub-roadmap settled only as far as its radius holds exactly the nodes the heuristic of
    /// two whole-roadmap searches admits, at the first radius and after each growth, and a growth
    /// clears the weights of exactly the nodes that enter.
    #[test]
    fn the_lazy_sub_roadmap_admits_the_nodes_of_the_whole_roadmap_heuristic() {
        let robot = crate::world::Robot::resolve("fetch", None).unwrap();
        let source = crate::tasks::TaskSource::resolve("fetch", "slide_cup").unwrap();
        let (problem, _) = crate::tasks::load_problem(&robot, &source, 0, true).unwrap();
        let gmm = crate::data::load_gmm("fetch", None).unwrap();
        let g = TaskGraph::new(&problem, &gmm);
        let node =
            |e: &crate::foliation::Endpoint| g.node(e.manifold, gmm.try_predict(&e.q).unwrap().0);
        let mut checked = 0;
        for (start, goal) in problem.start_goal.iter().take(3) {
            let (s, t) = (node(start), node(goal));
            let (ds, dg) = (full_distances(&g, s), full_distances(&g, t));
            let h: Vec<f64> = ds
                .iter()
                .zip(&dg)
                .map(|(a, b)| (a + b) as f32 as f64)
                .collect();
            let mut sub = SubRoadmap::new(&g, s, t, 2.0);
            assert_eq!(sub.shortest, ds[t]);
            let mut w = NodeWeights::new(g.len(), false);
            let mut radius = sub.radius;
            for round in 0..12 {
                let inside = (0..g.len()).filter(|&n| h[n] <= radius).count();
                for (n, &hn) in h.iter().enumerate() {
                    assert_eq!(sub.contains(n), hn <= radius, "round {round}, node {n}");
                }
                assert_eq!(sub.size(), inside);
                checked += inside;
                let added = sub.grow(&g, 1.25, &mut w);
                let entered = (0..g.len())
                    .filter(|&n| h[n] > radius && h[n] <= radius * 1.25)
                    .count();
                assert_eq!(added, entered, "round {round}");
                radius *= 1.25;
                assert_eq!(sub.radius, radius);
            }
        }
        assert!(checked > 1000, "only {checked} nodes compared");
    }
}
