//! The adaptive ALEF baseline, as the paper's simplified variant (Sec. VI): leads over the
//! intersections with a distance heuristic (joint-space distance between consecutive
//! intersections) plus MTG's penalties, and experience from successful motions in similar
//! manifolds guiding the sampler toward their waypoints.

use std::collections::HashMap;

use petgraph::visit::{
    Data, EdgeRef, GraphBase, IntoEdgeReferences, IntoEdges, IntoNeighbors, NodeIndexable,
};
use serde::{Deserialize, Serialize};

use super::mtg::{first_task, transition, ManifoldGraph};
use super::{tasks_from_route, MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::joint_space::distance;
use crate::motion::{GaussianComponent, Guidance, MotionResult};
use crate::search::{shortest_paths, Stop};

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
        let states = States {
            graph: &self.graph,
            problem: &self.problem,
            start,
            goal_manifold: self.graph.index(goal.manifold),
        };
        let relax = |d: f64, e: Step| {
            let q = states.state(e.source).1;
            Some(match e.x {
                Some(x) => {
                    d + distance(q, &states.problem.intersections[x].q) + states.graph.weights[x]
                }
                None => d + distance(q, &goal.q),
            })
        };
        let end = states.goal_node();
        let paths = shortest_paths(&states, 0, relax, &|_| 0.0, Stop::At(end));
        let route: Vec<(ManifoldId, Option<usize>)> = paths
            .path_to(end)?
            .into_iter()
            .filter(|&(s, _)| s != end)
            .map(|(s, x)| (states.manifold(s), x.flatten()))
            .collect();
        for (_, x) in route.iter().skip(1) {
            if let Some(x) = x {
                self.graph
                    .spread(&self.problem, *x, self.params.lead_penalty);
            }
        }
        Some(route)
    }
}

/// ALEF's search graph over intersections (implicit): node 0 is the start, node 1 + 2x + side
/// is intersection x reached into its `side` manifold (0: `a`, 1: `b`), and the last node is the
/// goal, joined to the start and to every intersection in the goal's manifold. An edge is weighed
/// by the intersection it crosses (`None` into the goal); its cost, the joint-space distance
/// between the two configurations plus the intersection's penalty, is [`Alef::route`]'s closure.
struct States<'a> {
    graph: &'a ManifoldGraph,
    problem: &'a Problem,
    start: &'a Endpoint,
    goal_manifold: usize,
}

impl States<'_> {
    fn goal_node(&self) -> usize {
        1 + 2 * self.problem.intersections.len()
    }

    /// The manifold number and configuration of a node other than the goal.
    fn state(&self, s: usize) -> (usize, &[f64]) {
        if s == 0 {
            (self.graph.index(self.start.manifold), &self.start.q)
        } else {
            let i = &self.problem.intersections[(s - 1) / 2];
            let m = if (s - 1) % 2 == 0 { i.a } else { i.b };
            (self.graph.index(m), &i.q)
        }
    }

    fn manifold(&self, s: usize) -> ManifoldId {
        self.graph.manifold(self.state(s).0)
    }
}

/// An edge of [`States`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    source: usize,
    target: usize,
    /// The intersection crossed; `None` into the goal.
    x: Option<usize>,
}

impl EdgeRef for Step {
    type NodeId = usize;
    type EdgeId = (usize, usize);
    type Weight = Option<usize>;
    fn source(&self) -> usize {
        self.source
    }
    fn target(&self) -> usize {
        self.target
    }
    fn weight(&self) -> &Option<usize> {
        &self.x
    }
    fn id(&self) -> (usize, usize) {
        (self.source, self.target)
    }
}

/// The edges of one node of [`States`]: into the goal first (from its manifold), then across
/// the intersections of its manifold in the order of the adjacency.
struct Steps<'a> {
    states: &'a States<'a>,
    source: usize,
    to_goal: bool,
    list: std::slice::Iter<'a, (usize, usize)>,
}

impl Iterator for Steps<'_> {
    type Item = Step;
    fn next(&mut self) -> Option<Step> {
        let source = self.source;
        if std::mem::take(&mut self.to_goal) {
            return Some(Step {
                source,
                target: self.states.goal_node(),
                x: None,
            });
        }
        let &(other, x) = self.list.next()?;
        let side = usize::from(
            self.states
                .graph
                .index(self.states.problem.intersections[x].a)
                != other,
        );
        Some(Step {
            source,
            target: 1 + 2 * x + side,
            x: Some(x),
        })
    }
}

impl GraphBase for States<'_> {
    type NodeId = usize;
    type EdgeId = (usize, usize);
}

impl Data for States<'_> {
    type NodeWeight = ();
    type EdgeWeight = Option<usize>;
}

impl NodeIndexable for States<'_> {
    fn node_bound(&self) -> usize {
        self.goal_node() + 1
    }
    fn to_index(&self, a: usize) -> usize {
        a
    }
    fn from_index(&self, i: usize) -> usize {
        i
    }
}

impl<'a> IntoNeighbors for &'a States<'a> {
    type Neighbors = std::iter::Map<Steps<'a>, fn(Step) -> usize>;
    fn neighbors(self, a: usize) -> Self::Neighbors {
        self.edges(a).map(|e| e.target)
    }
}

impl<'a> IntoEdgeReferences for &'a States<'a> {
    type EdgeRef = Step;
    type EdgeReferences = std::iter::FlatMap<
        std::ops::Range<usize>,
        Steps<'a>,
        Box<dyn FnMut(usize) -> Steps<'a> + 'a>,
    >;
    fn edge_references(self) -> Self::EdgeReferences {
        (0..self.node_bound()).flat_map(Box::new(move |u| self.edges(u)))
    }
}

impl<'a> IntoEdges for &'a States<'a> {
    type Edges = Steps<'a>;
    fn edges(self, a: usize) -> Steps<'a> {
        if a == self.goal_node() {
            return Steps {
                states: self,
                source: a,
                to_goal: false,
                list: [].iter(),
            };
        }
        let m = self.state(a).0;
        Steps {
            states: self,
            source: a,
            to_goal: m == self.goal_manifold,
            list: self.graph.adjacency[m].iter(),
        }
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
