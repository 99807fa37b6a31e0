//! The adaptive ALEF baseline, as the paper's simplified variant (Sec. VI): leads over the
//! intersections with a distance heuristic (joint-space distance between consecutive
//! intersections) plus MTG's penalties, and experience from successful motions in similar
//! manifolds guiding the sampler toward their waypoints.

use std::collections::{BinaryHeap, HashMap};

use super::mtg::{
    first_task, transition, ManifoldGraph, FAILURE_PENALTY, LEAD_PENALTY, SUCCESS_PENALTY,
};
use super::{tasks_from_route, MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::motion::{GaussianComponent, Guidance, MotionResult};
use crate::repmap::leads::Item;

/// Similarity from which a manifold's experience guides another (as Alg. 1's threshold).
pub const EXPERIENCE_SIMILARITY: f64 = 0.3;
/// Standard deviation of the Gaussians around experience waypoints (rad).
pub const EXPERIENCE_SIGMA: f64 = 0.1;
/// Probability of sampling near experience when there is some.
pub const EXPERIENCE_RATIO: f64 = 0.5;
/// Waypoints kept per successful path.
pub const WAYPOINTS_PER_PATH: usize = 10;
/// Gaussians given to one motion task at most.
pub const MAX_COMPONENTS: usize = 60;

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The ALEF planner.
pub struct Alef {
    problem: Problem,
    graph: ManifoldGraph,
    /// Waypoints of successful motions, per manifold number.
    experience: HashMap<usize, Vec<Vec<f64>>>,
}

impl Alef {
    /// A planner for `problem` without experience.
    pub fn new(problem: &Problem) -> Alef {
        Alef {
            graph: ManifoldGraph::new(problem),
            problem: problem.clone(),
            experience: HashMap::new(),
        }
    }

    fn guidance(&self, m: ManifoldId) -> Guidance {
        let f = self.problem.foliation(m.foliation);
        let mut comps = Vec::new();
        let mut similar: Vec<(f64, usize)> = f
            .similarity
            .neighbours(m.co_parameter)
            .filter(|(_, s)| *s >= EXPERIENCE_SIMILARITY)
            .map(|(t, s)| {
                (
                    s,
                    self.graph.index(ManifoldId {
                        foliation: m.foliation,
                        co_parameter: t,
                    }),
                )
            })
            .collect();
        similar.sort_by(|a, b| b.0.total_cmp(&a.0));
        'outer: for (_, n) in similar {
            for q in self.experience.get(&n).into_iter().flatten() {
                if comps.len() >= MAX_COMPONENTS {
                    break 'outer;
                }
                comps.push(GaussianComponent::isotropic(q.clone(), EXPERIENCE_SIGMA));
            }
        }
        let ratio = if comps.is_empty() {
            0.0
        } else {
            EXPERIENCE_RATIO
        };
        Guidance::gaussians(comps, ratio)
    }
}

impl Alef {
    /// The cheapest route over intersections from `start` to `goal` (joint-space distance between
    /// consecutive intersections plus the edge penalties); adds the lead penalty to its edges.
    fn route(
        &mut self,
        start: &Endpoint,
        goal: &Endpoint,
    ) -> Option<Vec<(ManifoldId, Option<usize>)>> {
        // States: 0 = start, 1 + 2x + side = at intersection x, now in its `side` manifold.
        let p = &self.problem;
        let xs = &p.intersections;
        let n = 1 + 2 * xs.len();
        let state = |s: usize| -> (usize, &[f64]) {
            if s == 0 {
                (self.graph.index(start.manifold), &start.q)
            } else {
                let x = (s - 1) / 2;
                let m = if (s - 1) % 2 == 0 { xs[x].a } else { xs[x].b };
                (self.graph.index(m), &xs[x].q)
            }
        };
        let goal_m = self.graph.index(goal.manifold);
        let mut best = vec![f64::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let mut heap = BinaryHeap::from([Item(0.0, 0)]);
        best[0] = 0.0;
        let (mut done, mut done_cost) = (usize::MAX, f64::INFINITY);
        while let Some(Item(d, u)) = heap.pop() {
            if d > best[u] || d >= done_cost {
                continue;
            }
            let (m, q) = state(u);
            if m == goal_m {
                let c = d + dist(q, &goal.q);
                if c < done_cost {
                    done_cost = c;
                    done = u;
                }
            }
            for &(other, x) in &self.graph.adjacency[m] {
                let side = if self.graph.index(xs[x].a) == other {
                    0
                } else {
                    1
                };
                let v = 1 + 2 * x + side;
                let nd = d + dist(q, &xs[x].q) + self.graph.weights[x];
                if nd < best[v] {
                    best[v] = nd;
                    prev[v] = u;
                    heap.push(Item(nd, v));
                }
            }
        }
        if done == usize::MAX {
            return None;
        }
        let mut route = Vec::new();
        let mut s = done;
        while s != 0 {
            let x = (s - 1) / 2;
            let m = if (s - 1) % 2 == 0 { xs[x].a } else { xs[x].b };
            route.push((m, Some(x)));
            s = prev[s];
        }
        route.push((start.manifold, None));
        route.reverse();
        for (_, x) in route.iter().skip(1) {
            if let Some(x) = x {
                self.graph.spread(&self.problem, *x, LEAD_PENALTY);
            }
        }
        Some(route)
    }
}

impl TaskPlanner for Alef {
    fn name(&self) -> &'static str {
        "alef"
    }

    fn reset(&mut self, _problem: &Problem) {
        self.graph.reset();
        self.experience.clear();
    }

    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<MotionTask> {
        let Some(route) = self.route(start, goal) else {
            return Vec::new();
        };
        let mut tasks = tasks_from_route(&self.problem, start, goal, &route);
        for t in &mut tasks {
            t.guidance = self.guidance(t.manifold);
        }
        tasks
    }

    fn next_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<MotionTask> {
        let route = self.route(current, goal)?;
        let mut task = first_task(&self.problem, current, entry, goal, &route);
        task.guidance = self.guidance(task.manifold);
        Some(task)
    }

    fn update(&mut self, task: &MotionTask, result: &MotionResult) {
        if let Some(x) = transition(task, result) {
            self.graph.spread(
                &self.problem,
                x,
                if result.solved() {
                    SUCCESS_PENALTY
                } else {
                    FAILURE_PENALTY
                },
            );
        }
        if result.solved() && !result.path.is_empty() {
            let step = (result.path.len() / WAYPOINTS_PER_PATH).max(1);
            let e = self
                .experience
                .entry(self.graph.index(task.manifold))
                .or_default();
            e.extend(result.path.iter().step_by(step).cloned());
        }
    }

    fn roadmap_size(&self) -> (usize, usize) {
        (self.graph.len(), self.graph.len())
    }
}
