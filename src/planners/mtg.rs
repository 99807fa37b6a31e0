//! The mode transition graph baseline (paper Sec. II-E, VI; Kingston et al.): a graph over
//! manifolds joined by intersections, Dijkstra leads, and edge penalties spread by similarity to
//! every edge between the same two foliations (`reference/implementation-facts.md`, "MTG").

use std::collections::{BinaryHeap, HashMap};

use super::{tasks_from_route, MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, FoliationId, ManifoldId, Problem};
use crate::motion::MotionResult;
use crate::repmap::leads::Item;

/// Penalty added to every edge of a lead (reference code).
pub const LEAD_PENALTY: f64 = 0.1;
/// Penalty of the transition a failed motion task was heading for (reference code).
pub const FAILURE_PENALTY: f64 = 10.0;
/// Penalty after a successful motion task (reference code).
pub const SUCCESS_PENALTY: f64 = 0.1;
/// Base cost of an edge.
pub const BASE_COST: f64 = 0.01;

/// Manifold graph shared by MTG and ALEF: adjacency by manifold and similarity-spread penalties.
#[derive(Debug, Clone)]
pub(crate) struct ManifoldGraph {
    offsets: Vec<usize>,
    /// Per manifold: (neighbour manifold number, intersection).
    pub adjacency: Vec<Vec<(usize, usize)>>,
    /// Intersections grouped by their (ordered) foliation pair.
    groups: HashMap<(FoliationId, FoliationId), Vec<usize>>,
    /// Edge weights per intersection.
    pub weights: Vec<f64>,
}

fn ordered(problem: &Problem, x: usize) -> (ManifoldId, ManifoldId) {
    let i = &problem.intersections[x];
    if i.a.foliation <= i.b.foliation {
        (i.a, i.b)
    } else {
        (i.b, i.a)
    }
}

impl ManifoldGraph {
    pub fn new(problem: &Problem) -> ManifoldGraph {
        let mut offsets = Vec::new();
        let mut n = 0;
        for f in &problem.foliations {
            offsets.push(n);
            n += f.len();
        }
        let mut g = ManifoldGraph {
            offsets,
            adjacency: vec![Vec::new(); n],
            groups: HashMap::new(),
            weights: vec![0.0; problem.intersections.len()],
        };
        for (x, i) in problem.intersections.iter().enumerate() {
            let (a, b) = (g.index(i.a), g.index(i.b));
            g.adjacency[a].push((b, x));
            g.adjacency[b].push((a, x));
            let (oa, ob) = ordered(problem, x);
            g.groups
                .entry((oa.foliation, ob.foliation))
                .or_default()
                .push(x);
        }
        g
    }

    pub fn index(&self, m: ManifoldId) -> usize {
        self.offsets[m.foliation.0] + m.co_parameter
    }

    pub fn manifold(&self, n: usize) -> ManifoldId {
        let f = self.offsets.partition_point(|&o| o <= n) - 1;
        ManifoldId {
            foliation: FoliationId(f),
            co_parameter: n - self.offsets[f],
        }
    }

    pub fn len(&self) -> usize {
        self.adjacency.len()
    }

    /// Adds `penalty` × s(θa, θ'a) s(θb, θ'b) to every edge between the foliations of `x`.
    pub fn spread(&mut self, problem: &Problem, x: usize, penalty: f64) {
        let (a, b) = ordered(problem, x);
        let (fa, fb) = (
            problem.foliation(a.foliation),
            problem.foliation(b.foliation),
        );
        for &y in &self.groups[&(a.foliation, b.foliation)] {
            let (ya, yb) = ordered(problem, y);
            let s = fa.similarity.get(a.co_parameter, ya.co_parameter)
                * fb.similarity.get(b.co_parameter, yb.co_parameter);
            if s > 0.0 {
                self.weights[y] += penalty * s;
            }
        }
    }

    pub fn reset(&mut self) {
        self.weights.iter_mut().for_each(|w| *w = 0.0);
    }
}

/// The MTG planner.
pub struct Mtg {
    problem: Problem,
    graph: ManifoldGraph,
}

impl Mtg {
    /// A planner for `problem` with zero edge weights.
    pub fn new(problem: &Problem) -> Mtg {
        Mtg {
            graph: ManifoldGraph::new(problem),
            problem: problem.clone(),
        }
    }
}

impl TaskPlanner for Mtg {
    fn name(&self) -> &'static str {
        "mtg"
    }

    fn reset(&mut self, _problem: &Problem) {
        self.graph.reset();
    }

    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<MotionTask> {
        let g = &self.graph;
        let (s, t) = (g.index(start.manifold), g.index(goal.manifold));
        let mut dist = vec![f64::INFINITY; g.len()];
        let mut prev = vec![(usize::MAX, usize::MAX); g.len()];
        let mut heap = BinaryHeap::from([Item(0.0, s)]);
        dist[s] = 0.0;
        while let Some(Item(d, u)) = heap.pop() {
            if u == t {
                break;
            }
            if d > dist[u] {
                continue;
            }
            for &(v, x) in &g.adjacency[u] {
                let nd = d + BASE_COST + g.weights[x];
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = (u, x);
                    heap.push(Item(nd, v));
                }
            }
        }
        if !dist[t].is_finite() {
            return Vec::new();
        }
        let mut route = Vec::new();
        let mut v = t;
        while v != s {
            let (u, x) = prev[v];
            route.push((g.manifold(v), Some(x)));
            v = u;
        }
        route.push((start.manifold, None));
        route.reverse();
        for (_, x) in route.iter().skip(1) {
            if let Some(x) = x {
                self.graph.spread(&self.problem, *x, LEAD_PENALTY);
            }
        }
        tasks_from_route(&self.problem, start, goal, &route)
    }

    fn update(&mut self, task: &MotionTask, result: &MotionResult) {
        let Some(x) = task.exit.or(task.entry) else {
            return;
        };
        let p = if result.solved() {
            SUCCESS_PENALTY
        } else {
            FAILURE_PENALTY
        };
        self.graph.spread(&self.problem, x, p);
    }

    fn roadmap_size(&self) -> (usize, usize) {
        (self.graph.len(), self.graph.len())
    }
}
