//! The adaptive ALEF baseline, as the paper's simplified variant (Sec. VI): leads over the
//! intersections with a distance heuristic (joint-space distance between consecutive
//! intersections) plus MTG's penalties, and experience from successful motions in similar
//! manifolds guiding the sampler toward their waypoints.

use std::collections::{BinaryHeap, HashMap};

use serde::{Deserialize, Serialize};

use super::mtg::{first_task, transition, ManifoldGraph};
use super::{tasks_from_route, MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::joint_space::distance;
use crate::motion::{GaussianComponent, Guidance, MotionResult};
use crate::repmap::leads::Item;

/// ALEF's tunables (the reference code's values by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AlefParams {
    /// Penalty added to every edge of a lead. Default 0.1.
    pub lead_penalty: f64,
    /// Penalty of the transition a failed motion task was heading for. Default 10.
    pub failure_penalty: f64,
    /// Penalty after a successful motion task. Default 0.1.
    pub success_penalty: f64,
    /// Similarity from which a manifold's experience guides another (as Alg. 1's threshold).
    /// Default 0.3.
    pub experience_similarity: f64,
    /// Standard deviation (rad) of the Gaussian around each experience waypoint. Default 0.1.
    pub experience_sigma: f64,
    /// Probability of sampling near experience when there is some. Default 0.5.
    pub experience_ratio: f64,
    /// Waypoints kept per successful path. Default 10.
    pub waypoints_per_path: usize,
    /// Gaussians given to one motion task at most. Default 60.
    pub max_components: usize,
}

impl Default for AlefParams {
    fn default() -> Self {
        AlefParams {
            lead_penalty: 0.1,
            failure_penalty: 10.0,
            success_penalty: 0.1,
            experience_similarity: 0.3,
            experience_sigma: 0.1,
            experience_ratio: 0.5,
            waypoints_per_path: 10,
            max_components: 60,
        }
    }
}

/// The ALEF planner.
pub struct Alef {
    params: AlefParams,
    problem: Problem,
    graph: ManifoldGraph,
    /// Waypoints of successful motions, per manifold number.
    experience: HashMap<usize, Vec<Vec<f64>>>,
}

impl Alef {
    /// A planner for `problem` without experience.
    pub fn new(problem: &Problem, params: AlefParams) -> Alef {
        Alef {
            params,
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
            .filter(|(_, s)| *s >= self.params.experience_similarity)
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
                if comps.len() >= self.params.max_components {
                    break 'outer;
                }
                comps.push(GaussianComponent::isotropic(
                    q.clone(),
                    self.params.experience_sigma,
                ));
            }
        }
        let ratio = if comps.is_empty() {
            0.0
        } else {
            self.params.experience_ratio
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
                let c = d + distance(q, &goal.q);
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
                let nd = d + distance(q, &xs[x].q) + self.graph.weights[x];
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
                self.graph
                    .spread(&self.problem, *x, self.params.lead_penalty);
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
                    self.params.success_penalty
                } else {
                    self.params.failure_penalty
                },
            );
        }
        if result.solved() && !result.path.is_empty() {
            let step = (result.path.len() / self.params.waypoints_per_path.max(1)).max(1);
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
