//! The mode transition graph baseline (paper Sec. II-E, VI; Kingston et al.): a graph over
//! manifolds joined by intersections, Dijkstra leads, and edge penalties spread by similarity to
//! every edge between the same two foliations (`reference/implementation-facts.md`, "MTG").

use std::collections::{HashMap, HashSet};

use petgraph::visit::{
    Data, EdgeRef, GraphBase, IntoEdgeReferences, IntoEdges, IntoNeighbors, NodeIndexable,
    Visitable,
};
use serde::{Deserialize, Serialize};

use super::{tasks_from_route, MotionTask, TaskGoal, TaskPlanner};
use crate::foliation::{Endpoint, FoliationId, ManifoldId, Problem};
use crate::motion::{Guidance, MotionResult, SpaceKind};
use crate::search::{shortest_paths, Stop};

/// MTG's tunables (the reference code's values by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MtgParams {
    /// Penalty added to every edge of a lead. Default 0.1.
    pub lead_penalty: f64,
    /// Penalty of the transition a failed motion task was heading for. Default 10.
    pub failure_penalty: f64,
    /// Penalty after a successful motion task. Default 0.1.
    pub success_penalty: f64,
    /// Base cost of an edge. Default 0.01.
    pub base_cost: f64,
}

impl Default for MtgParams {
    fn default() -> Self {
        MtgParams {
            lead_penalty: 0.1,
            failure_penalty: 10.0,
            success_penalty: 0.1,
            base_cost: 0.01,
        }
    }
}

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

/// An edge of the [`ManifoldGraph`]: intersection `x` from manifold number `source` to `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Crossing {
    source: usize,
    target: usize,
    x: usize,
}

impl EdgeRef for Crossing {
    type NodeId = usize;
    type EdgeId = (usize, usize);
    type Weight = usize;
    fn source(&self) -> usize {
        self.source
    }
    fn target(&self) -> usize {
        self.target
    }
    fn weight(&self) -> &usize {
        &self.x
    }
    fn id(&self) -> (usize, usize) {
        (self.source, self.x)
    }
}

/// The crossings of one manifold, in the order of its adjacency.
pub(crate) struct Crossings<'a> {
    source: usize,
    list: std::slice::Iter<'a, (usize, usize)>,
}

impl Iterator for Crossings<'_> {
    type Item = Crossing;
    fn next(&mut self) -> Option<Crossing> {
        let &(target, x) = self.list.next()?;
        Some(Crossing {
            source: self.source,
            target,
            x,
        })
    }
}

// petgraph's visit traits: manifolds by number, an edge per intersection in each direction, the
// intersection its weight.
impl GraphBase for ManifoldGraph {
    type NodeId = usize;
    type EdgeId = (usize, usize);
}

impl Data for ManifoldGraph {
    type NodeWeight = ();
    type EdgeWeight = usize;
}

impl NodeIndexable for ManifoldGraph {
    fn node_bound(&self) -> usize {
        self.len()
    }
    fn to_index(&self, a: usize) -> usize {
        a
    }
    fn from_index(&self, i: usize) -> usize {
        i
    }
}

impl Visitable for ManifoldGraph {
    type Map = HashSet<usize>;
    fn visit_map(&self) -> HashSet<usize> {
        HashSet::new()
    }
    fn reset_map(&self, map: &mut HashSet<usize>) {
        map.clear();
    }
}

impl<'a> IntoNeighbors for &'a ManifoldGraph {
    type Neighbors = std::iter::Map<Crossings<'a>, fn(Crossing) -> usize>;
    fn neighbors(self, a: usize) -> Self::Neighbors {
        self.edges(a).map(|e| e.target)
    }
}

impl<'a> IntoEdgeReferences for &'a ManifoldGraph {
    type EdgeRef = Crossing;
    type EdgeReferences = std::iter::FlatMap<
        std::ops::Range<usize>,
        Crossings<'a>,
        Box<dyn FnMut(usize) -> Crossings<'a> + 'a>,
    >;
    fn edge_references(self) -> Self::EdgeReferences {
        (0..self.len()).flat_map(Box::new(move |u| self.edges(u)))
    }
}

impl<'a> IntoEdges for &'a ManifoldGraph {
    type Edges = Crossings<'a>;
    fn edges(self, a: usize) -> Crossings<'a> {
        Crossings {
            source: a,
            list: self.adjacency[a].iter(),
        }
    }
}

/// The MTG planner.
pub struct Mtg {
    problem: Problem,
    graph: ManifoldGraph,
    params: MtgParams,
}

impl Mtg {
    /// A planner for `problem` with zero edge weights.
    pub fn new(problem: &Problem, params: MtgParams) -> Mtg {
        Mtg {
            graph: ManifoldGraph::new(problem),
            problem: problem.clone(),
            params,
        }
    }
}

impl Mtg {
    /// The cheapest route of manifolds from `from` to `to` (Dijkstra over edge weights), each
    /// with the intersection crossed to enter it; adds the lead penalty to every edge used.
    fn route(
        &mut self,
        from: ManifoldId,
        to: ManifoldId,
    ) -> Option<Vec<(ManifoldId, Option<usize>)>> {
        let g = &self.graph;
        let (s, t) = (g.index(from), g.index(to));
        let base = self.params.base_cost;
        let paths = shortest_paths(
            g,
            s,
            |d, e: Crossing| Some(d + base + g.weights[e.x]),
            &|_| 0.0,
            Stop::At(t),
        );
        let route: Vec<(ManifoldId, Option<usize>)> = paths
            .path_to(t)?
            .into_iter()
            .map(|(v, x)| (g.manifold(v), x))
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

/// The transition a motion task's result is charged to: the intersection of the goal reached, or
/// on failure the first goal's (every goal of a task leads to the same next manifold, so their
/// transitions are one); the entry for the last task of a lead.
pub(crate) fn transition(task: &MotionTask, result: &MotionResult) -> Option<usize> {
    let exit = if result.solved() {
        task.reached_exit(result)
    } else {
        task.goals.first().and_then(|g| g.exit)
    };
    exit.or(task.entry)
}

/// The first motion task of `route` (from `current`, entered through `entry`) with every
/// intersection between its manifold and the route's next manifold as a goal, the route's own
/// first (the authors' MTG: all intersections to the lead's next manifold).
pub(crate) fn first_task(
    problem: &Problem,
    current: &Endpoint,
    entry: Option<usize>,
    goal: &Endpoint,
    route: &[(ManifoldId, Option<usize>)],
) -> MotionTask {
    let goals = match route.get(1) {
        None => vec![TaskGoal {
            q: goal.q.clone(),
            exit: None,
        }],
        Some(&(next, via)) => {
            let mut xs: Vec<usize> = via.into_iter().collect();
            xs.extend(
                problem
                    .intersections_of(current.manifold)
                    .filter(|&(x, other)| other == next && Some(x) != via && Some(x) != entry)
                    .map(|(x, _)| x),
            );
            xs.into_iter()
                .map(|x| TaskGoal {
                    q: problem.intersections[x].q.clone(),
                    exit: Some(x),
                })
                .collect()
        }
    };
    MotionTask {
        manifold: current.manifold,
        start: current.q.clone(),
        entry,
        goals,
        guidance: Guidance::default(),
        space: SpaceKind::Projected,
        nodes: Vec::new(),
        budget: 1.0,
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
        let Some(route) = self.route(start.manifold, goal.manifold) else {
            return Vec::new();
        };
        tasks_from_route(&self.problem, start, goal, &route)
    }

    fn next_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<MotionTask> {
        let route = self.route(current.manifold, goal.manifold)?;
        Some(first_task(&self.problem, current, entry, goal, &route))
    }

    fn update(&mut self, task: &MotionTask, result: &MotionResult) {
        let Some(x) = transition(task, result) else {
            return;
        };
        let p = if result.solved() {
            self.params.success_penalty
        } else {
            self.params.failure_penalty
        };
        self.graph.spread(&self.problem, x, p);
    }

    fn roadmap_size(&self) -> (usize, usize) {
        (self.graph.len(), self.graph.len())
    }
}
