//! FoliatedRepMap and its Atlas and Dynamic-roadmap variants (paper Sec. V-A to V-C), composed
//! from the plain data and free functions of [`crate::repmap`].

use std::cell::RefCell;
use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use super::{MotionTask, PlannerKind, TaskGoal, TaskPlanner};
use crate::foliation::{Endpoint, FoliationId, ManifoldId, Problem};
use crate::gmm::{ComponentId, Gmm};
use crate::motion::{MotionResult, Outcome, SampleStatus, SpaceKind, Stage};
use crate::repmap::dynamic::SubRoadmap;
use crate::repmap::guidance::{build_guidance, Atlases};
use crate::repmap::leads::{shortest_lead, NodeHeuristic, ShortestPaths};
use crate::repmap::weights::{
    apply_failure, apply_update, beta_of, count_samples, sample_components,
};
use crate::repmap::{NodeId, NodeWeights, RepMapParams, TaskGraph};
use crate::search::{Item, Stop};

/// Widest dead band (m or rad) of a manifold that the Atlas variant still plans on an atlas.
pub const ATLAS_MAX_BAND: f64 = 0.05;

/// Whether manifold `m` is thin: constrained, and every constrained axis an equality or a narrow
/// band. Charts span the un-banded tangent space, so on a wide band (pour: roll within pi/3) an
/// atlas cannot move across the band; those manifolds are planned with projection.
fn thin(problem: &Problem, m: crate::foliation::ManifoldId) -> bool {
    use crate::motion::AxisKind;
    // Declared by the application (C ABI: foliated_problem_set_thin), whose constraints the
    // problem does not describe.
    if let Some(declared) = problem.foliation(m.foliation).thin {
        return declared;
    }
    problem.constraint(m).is_some_and(|c| {
        let axes = c.axes();
        axes.iter().any(|a| *a != AxisKind::Free)
            && axes
                .iter()
                .all(|a| !matches!(a, AxisKind::Band(t) if *t > ATLAS_MAX_BAND))
    })
}

/// How two pieces of the roadmap are joined ([`RepMap::heuristic_toward`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Link {
    /// By an intersection (to another manifold).
    Intersection,
    /// By a branch edge (another IK branch of the same manifold).
    Branch,
}

/// Which exits of a motion task's manifold count towards ending its goal search ([`ExitWatch`]).
struct ExitRule<'a> {
    /// Candidates the task keeps at most ([`RepMapParams::max_goals`]).
    need: usize,
    /// Whether the exit through intersection `x` may be a candidate (not the entry; joined to it;
    /// not back into a manifold of this attempt).
    counts: Box<dyn Fn(usize) -> bool + 'a>,
}

/// Ends a motion task's goal search once its cheapest candidates are known. An exit u → v of the
/// task's manifold (u reachable from the task's node s inside it) costs within(u) + edge(u, v) +
/// d(v); the search from the goal settles nodes in the order of their key, d plus the heuristic
/// toward the task's manifold ([`RepMap::heuristic_toward`] with the exits in it,
/// [`ExitWatch::heuristic`]: at v at most every exit's within(u) + edge(u, v)), so an exit whose v
/// is settled later costs at least the key settled then. Once [`ExitRule::need`] exits
/// that count and cost less than that key are downhill (d(u) > d(v): exact for a settled u, and an
/// unsettled u is at least that far), they are the task's candidates, with exact costs, as a full
/// search would give them: the search need not settle the rest of the roadmap.
struct ExitWatch<'a> {
    /// Per far node v: (near node u, intersection, within(u) + edge(u, v)).
    exits: HashMap<NodeId, Vec<(NodeId, usize, f64)>>,
    /// Exits whose v is settled, by cost: (cost, index into `found`).
    pending: BinaryHeap<Item>,
    /// (u, v, intersection) of the exits found.
    found: Vec<(NodeId, NodeId, usize)>,
    rule: &'a ExitRule<'a>,
    /// Exits known to be downhill candidates.
    known: usize,
    /// The cheapest exit found: d(s) once the search has stopped.
    best: f64,
    /// The least cost of an exit from s, within(u) + edge(u, v), lowered by 1e-9 relative
    /// ([`ExitWatch::heuristic`]).
    floor: f64,
    /// Per node of the manifold (in order): min(within(u), `floor`), within lowered alike.
    near: Vec<f64>,
}

impl<'a> ExitWatch<'a> {
    fn new(
        p: &RepMap,
        s: NodeId,
        here: usize,
        crossable: &dyn Fn(usize) -> bool,
        rule: &'a ExitRule<'a>,
    ) -> ExitWatch<'a> {
        let nodes = p.graph.manifold_nodes(here);
        let in_m = |n: NodeId| nodes.contains(n);
        let spare = p.spare();
        let within =
            ShortestPaths::new_reusing(&p.graph, &p.weights, &p.params, s, &in_m, None, spare);
        let mut exits: HashMap<NodeId, Vec<(NodeId, usize, f64)>> = HashMap::new();
        let mut floor = f64::INFINITY;
        for u in nodes.iter() {
            let list = p.graph.crossings_of(u);
            if list.is_empty() || !within.dist[u.0].is_finite() {
                continue;
            }
            for &(v, x) in list.iter().filter(|(_, x)| crossable(*x)) {
                let edge = p.weights.get(u)
                    + p.weights.get(v)
                    + p.params.intersection_cost
                    + p.weights.crossing(x);
                let cost = within.dist[u.0] + edge;
                floor = floor.min(cost);
                exits.entry(v).or_default().push((u, x, cost));
            }
        }
        // Below the rounding of the sums the bounds come from (relative 1e-16 per addition).
        let floor = floor * (1.0 - 1e-9);
        let near = nodes
            .iter()
            .map(|u| (within.dist[u.0] * (1.0 - 1e-9)).min(floor))
            .collect();
        p.recycle(within);
        ExitWatch {
            exits,
            pending: BinaryHeap::new(),
            found: Vec::new(),
            rule,
            known: 0,
            best: f64::INFINITY,
            floor,
            near,
        }
    }

    /// The goal search's heuristic with this task's exits in it: a path from a node outside the
    /// task's manifold to s enters the manifold a last time, through an exit, and goes on inside
    /// it, so it costs at least the cheapest exit's within(u) + edge(u, v) (`floor`); one from a
    /// node u of the manifold costs at least the least of within(u) and `floor`. Both are
    /// consistent (|h(a) − h(b)| ≤ the cost of every edge a–b) and so is their maximum with the
    /// piece heuristic `h` outside the manifold; every exit still costs at least the heuristic at
    /// its far node, which is what [`ExitWatch::visit`] needs. Returns the per-piece and the
    /// per-node parts ([`ShortestPaths::toward_reusing`]).
    fn heuristic(&self, h: &[f64], here_nodes: usize) -> (Vec<f64>, NodeHeuristic) {
        if h.is_empty() || !self.floor.is_finite() {
            return (h.to_vec(), NodeHeuristic::none());
        }
        let pieces = h.iter().map(|&x| x.max(self.floor)).collect();
        (pieces, NodeHeuristic::new(here_nodes, self.near.clone()))
    }

    /// Told that the goal search settled node `v` at `key` (its distance plus the heuristic,
    /// which at v is at most the cost within(u) + edge(u, v) of each exit there); whether it may
    /// stop.
    fn visit(&mut self, key: f64, dist: &[f64], settled: &[bool], v: NodeId) -> bool {
        let d = dist[v.0];
        while let Some(&Item(cost, i)) = self.pending.peek() {
            if cost >= key {
                break;
            }
            self.pending.pop();
            let (u, w, x) = self.found[i];
            if (self.rule.counts)(x) && (!settled[u.0] || dist[u.0] > dist[w.0]) {
                self.known += 1;
            }
        }
        if self.known >= self.rule.need {
            return true;
        }
        for &(u, x, c) in self.exits.get(&v).into_iter().flatten() {
            self.best = self.best.min(c + d);
            self.pending.push(Item(c + d, self.found.len()));
            self.found.push((u, v, x));
        }
        false
    }
}

/// A FoliatedRepMap planner (`atlas`: Sec. V-B; `dynamic`: Sec. V-C).
pub struct RepMap {
    name: &'static str,
    problem: Problem,
    gmm: Gmm,
    graph: TaskGraph,
    weights: NodeWeights,
    params: RepMapParams,
    atlas: bool,
    dynamic: bool,
    atlases: Atlases,
    /// Cumulative before-projection counts per node (for β).
    counts: HashMap<NodeId, [u32; 5]>,
    sub: Option<(NodeId, NodeId, SubRoadmap)>,
    /// [`Problem::dead_ends`] of the problem.
    dead: Vec<bool>,
    /// Manifolds the current attempt of the authors' loop has planned in (from its start).
    visited: Vec<ManifoldId>,
    /// The query's deadline ([`TaskPlanner::set_deadline`]).
    deadline: Option<Instant>,
    /// The goal intersections of the last motion task given, with the cost of their routes then
    /// ([`RepMapParams::failure_route`]).
    routes: Vec<(usize, f64)>,
    /// Timed-out motion tasks per manifold in this query ([`RepMapParams::budget_start`]).
    timeouts_in: HashMap<ManifoldId, u32>,
    /// Timed-out motion tasks per foliation in this query.
    timeouts_of: HashMap<FoliationId, u32>,
    /// Settle every node in a motion task's goal search instead of stopping at its candidates
    /// ([`ExitWatch`]), without a heuristic; only the tests set it, to compare the two.
    full_search: bool,
    /// Per piece ([`TaskGraph`]): the pieces an intersection or a branch edge joins it to.
    neighbours: Vec<Vec<(u32, Link)>>,
    /// The storage of searches done with, for the next ones ([`RepMap::spare`]).
    spares: RefCell<Vec<ShortestPaths>>,
}

impl RepMap {
    /// Builds the graph (no per-manifold copy of the roadmap) with all weights 0.
    pub fn new(kind: PlannerKind, problem: &Problem, gmm: &Gmm, params: &RepMapParams) -> RepMap {
        let (name, atlas, dynamic) = (kind.as_str(), kind.atlas(), kind.dynamic());
        let graph = TaskGraph::new(problem, gmm, params.branch_aware && params.branch_pieces);
        let mut neighbours = vec![Vec::new(); graph.pieces()];
        for &(a, b) in &graph.intersection_pieces {
            neighbours[a].push((b as u32, Link::Intersection));
            neighbours[b].push((a as u32, Link::Intersection));
        }
        // The pieces of one manifold are joined by branch edges.
        for mi in 0..graph.manifolds {
            let pieces = graph.first_piece[mi]..graph.first_piece[mi + 1];
            for a in pieces.clone() {
                let others = pieces.clone().filter(|&b| b != a);
                neighbours[a].extend(others.map(|b| (b as u32, Link::Branch)));
            }
        }
        for list in &mut neighbours {
            list.sort_unstable();
            list.dedup();
        }
        RepMap {
            name,
            weights: NodeWeights::new(graph.len(), atlas),
            graph,
            problem: problem.clone(),
            gmm: gmm.clone(),
            params: params.clone(),
            atlas,
            dynamic,
            atlases: Atlases::new(),
            counts: HashMap::new(),
            sub: None,
            dead: problem.dead_ends(),
            visited: Vec::new(),
            deadline: None,
            timeouts_in: HashMap::new(),
            timeouts_of: HashMap::new(),
            routes: Vec::new(),
            full_search: false,
            neighbours,
            spares: RefCell::new(Vec::new()),
        }
    }

    /// The storage of an earlier search, or none: every search of a motion task fills arrays
    /// over the whole roadmap, which, allocated anew each time, the kernel zeroes page by page.
    fn spare(&self) -> ShortestPaths {
        self.spares
            .borrow_mut()
            .pop()
            .unwrap_or_else(ShortestPaths::empty)
    }

    /// Keeps the storage of a search done with for [`RepMap::spare`] (a few are kept).
    fn recycle(&self, paths: ShortestPaths) {
        let mut spares = self.spares.borrow_mut();
        if spares.len() < 4 {
            spares.push(paths);
        }
    }

    /// The goal search's heuristic toward manifold number `here` (A*, [`ShortestPaths::toward`]):
    /// per piece, the cheapest chain of intersections and branch crossings between it and a piece
    /// of `here`, each step at its base cost (`intersection_cost`, `branch_cost`; ∞ where none
    /// leads). Every such step costs at least that on the roadmap and a move inside a piece
    /// changes nothing, so it is consistent: the distances stay exact. Pricing a branch crossing
    /// at its own cost, not the cheaper intersection's, keeps a search whose route must cross
    /// branches from settling every node nearer than the crossing's price.
    fn heuristic_toward(&self, here: usize) -> Vec<f64> {
        let cost = |l: Link| match l {
            Link::Intersection => self.params.intersection_cost.max(0.0),
            Link::Branch => self.params.branch_cost.max(0.0),
        };
        let mut h = vec![f64::INFINITY; self.neighbours.len()];
        let mut heap = std::collections::BinaryHeap::new();
        let pieces = self.graph.first_piece[here]..self.graph.first_piece[here + 1];
        h[pieces.clone()].fill(0.0);
        heap.extend(pieces.map(|p| crate::search::Item(0.0, p)));
        while let Some(crate::search::Item(d, a)) = heap.pop() {
            if d > h[a] {
                continue;
            }
            for &(b, link) in &self.neighbours[a] {
                let (b, nd) = (b as usize, d + cost(link));
                if nd < h[b] {
                    h[b] = nd;
                    heap.push(crate::search::Item(nd, b));
                }
            }
        }
        h
    }

    /// Whether the query's deadline has passed (checked between roadmap searches).
    fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn endpoint_node(&self, e: &Endpoint) -> NodeId {
        self.graph.node(
            e.manifold,
            self.gmm.try_predict(&e.q).unwrap_or(ComponentId(0)),
        )
    }

    /// The node of `current`, reached through intersection `entry` (its piece of the manifold),
    /// or the query's start.
    fn current_node(&self, current: &Endpoint, entry: Option<usize>) -> NodeId {
        entry.map_or_else(
            || self.endpoint_node(current),
            |x| self.graph.intersection_node(x, current.manifold),
        )
    }

    /// The dynamic sub-roadmap of the query from node `s` to node `t` (kept while they stay).
    fn ensure_sub(&mut self, s: NodeId, t: NodeId) {
        if self.dynamic && !matches!(&self.sub, Some((a, b, _)) if *a == s && *b == t) {
            self.sub = Some((
                s,
                t,
                SubRoadmap::new(&self.graph, s, t, self.params.dynamic_initial),
            ));
        }
    }

    /// Grows the dynamic sub-roadmap when `cost` (∞ = no path) calls for it (Sec. V-C); whether it
    /// grew.
    fn grow_for(&mut self, cost: f64) -> bool {
        let whole = self.graph.len();
        match self.sub.as_mut() {
            Some((_, _, r)) if r.size() < whole && cost > self.params.dynamic_threshold => {
                r.grow(self.params.dynamic_growth, &mut self.weights);
                true
            }
            _ => false,
        }
    }

    /// Distances to goal node `t` over the (dynamic) roadmap, every node of manifold number `here` allowed,
    /// crossing only the intersections `crossable` admits; grows the dynamic sub-roadmap while
    /// the current node `s` cannot reach `t`. `None` when it still cannot. With `exits`, the
    /// search ends once they are settled ([`ExitWatch`]): exact for the motion task's cheapest
    /// candidates and every node nearer the goal, which is all the task needs; without, once `s`
    /// is settled.
    fn goal_distances(
        &mut self,
        s: NodeId,
        t: NodeId,
        here: usize,
        crossable: &dyn Fn(usize) -> bool,
        exits: Option<&ExitRule<'_>>,
    ) -> Option<ShortestPaths> {
        for round in 0..64 {
            if self.expired() {
                return None;
            }
            let sub = self.sub.as_ref().map(|x| &x.2);
            let nodes = self.graph.manifold_nodes(here);
            let allowed = |n: NodeId| nodes.contains(n) || sub.is_none_or(|r| r.contains(n));
            let h = if self.full_search {
                Vec::new()
            } else {
                self.heuristic_toward(here)
            };
            // The goal search, and the cost of the cheapest path from `s` it found.
            let search = |allowed: &dyn Fn(NodeId) -> bool| {
                let mut watch = exits
                    .filter(|_| !self.full_search)
                    .map(|rule| ExitWatch::new(self, s, here, crossable, rule));
                let first = self
                    .graph
                    .manifold_nodes(here)
                    .iter()
                    .next()
                    .map_or(0, |n| n.0);
                let (h, h_nodes) = match &watch {
                    Some(w) => w.heuristic(&h, first),
                    None => (h.clone(), NodeHeuristic::none()),
                };
                let watching = watch.is_some();
                let mut visit = |v: usize, key: f64, dist: &[f64], settled: &[bool]| {
                    watch
                        .as_mut()
                        .is_some_and(|w| w.visit(key, dist, settled, NodeId(v)))
                };
                let stop = match (watching, self.full_search) {
                    (true, _) => Stop::When(&mut visit),
                    (false, true) => Stop::Never,
                    (false, false) => Stop::At(s.0),
                };
                let paths = ShortestPaths::toward_reusing(
                    &self.graph,
                    &self.weights,
                    &self.params,
                    t,
                    allowed,
                    crossable,
                    &h,
                    &h_nodes,
                    stop,
                    self.spare(),
                );
                let best = watch.map_or(f64::INFINITY, |w| w.best);
                let d = best.min(paths.dist[s.0]);
                (paths, d)
            };
            let (paths, cost) = search(&allowed);
            // Growing the sub-roadmap cannot join what the whole roadmap does not: asked once, on
            // the first miss, so an unreachable goal costs one more search, not a growth to the
            // whole roadmap.
            if round == 0 && sub.is_some() && !cost.is_finite() {
                let (whole, reachable) = search(&|_| true);
                self.recycle(whole);
                if !reachable.is_finite() {
                    self.recycle(paths);
                    return None;
                }
            }
            // Sec. V-C: a costly (or missing) path grows the sub-roadmap; only a missing one is
            // searched again.
            let grew = self.grow_for(cost);
            if cost.is_finite() {
                return Some(paths);
            }
            self.recycle(paths);
            if !grew {
                return None;
            }
        }
        None
    }

    /// `generate_task_with_multi_goals` of the authors' framework: every intersection edge u → v
    /// leaving the current manifold whose far side is closer to the goal node (d(u) > d(v), d the
    /// weighted distance to the goal) and whose near side is reachable from the current node
    /// inside the manifold; the guidance is the union of the cheapest paths to those u.
    fn multi_goal_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<MotionTask> {
        let (s, t) = (self.current_node(current, entry), self.endpoint_node(goal));
        let m = current.manifold;
        if entry.is_none() {
            self.ensure_sub(s, t);
            self.visited.clear();
        }
        self.visited.push(m);
        let here = self.graph.manifold_index(m);
        let nodes_of_m = self.graph.manifold_nodes(here);
        let in_m = |n: NodeId| nodes_of_m.contains(n);
        // Crossable: not the entry, not a dead end, and in this manifold joined to the entry
        // (`Problem::joined_in`; the roadmap's components do not know a thin manifold's pieces).
        // When nothing is reachable that way, every intersection, as the paper.
        let aware = self.params.branch_aware;
        let crossable: Vec<bool> = (0..self.problem.intersections.len())
            .map(|x| {
                if !aware {
                    return true;
                }
                let i = &self.problem.intersections[x];
                let touches = |n: ManifoldId| i.a == n || i.b == n;
                Some(x) != entry
                    && (!self.dead[x] || touches(goal.manifold))
                    && (!touches(m) || entry.is_none_or(|e| self.problem.joined_in(m, e, x)))
            })
            .collect();
        let joined = |x: usize| crossable[x];
        // Not back into a manifold this attempt has passed through: the distances assume a thin
        // manifold connected across its pieces, so following them can go round in a cycle of
        // short motions (unless every candidate goes back).
        let back: Vec<bool> = self
            .problem
            .intersections
            .iter()
            .map(|i| {
                (i.a == m || i.b == m) && self.visited.contains(if i.a == m { &i.b } else { &i.a })
            })
            .collect();
        let back = |x: usize| back[x];
        let to_goal = if m == goal.manifold {
            self.goal_distances(s, t, here, &joined, None)
                .map(|p| (p, aware))
        } else {
            let need = self.params.max_goals.max(1);
            let rule = |filtered: bool| ExitRule {
                need,
                counts: Box::new(move |x: usize| {
                    Some(x) != entry && (!filtered || joined(x)) && (!aware || !back(x))
                }),
            };
            let (strict, loose) = (rule(aware), rule(false));
            match self.goal_distances(s, t, here, &joined, Some(&strict)) {
                Some(p) => Some((p, aware)),
                None if aware => self
                    .goal_distances(s, t, here, &|_| true, Some(&loose))
                    .map(|p| (p, false)),
                None => None,
            }
        };
        let (to_goal, filtered) = to_goal?;
        let within = ShortestPaths::new_reusing(
            &self.graph,
            &self.weights,
            &self.params,
            s,
            &in_m,
            (m == goal.manifold).then_some(t),
            self.spare(),
        );
        if m == goal.manifold {
            let nodes = within
                .steps_to(t)
                .map_or(vec![s, t], |st| st.iter().map(|x| x.node).collect());
            let goals = vec![TaskGoal {
                q: goal.q.clone(),
                exit: None,
            }];
            self.recycle(within);
            self.recycle(to_goal);
            return Some(self.make_task(m, nodes, current.q.clone(), entry, goals));
        }
        // (cost through the edge, near node u, intersection)
        let mut candidates: Vec<(f64, NodeId, usize)> = Vec::new();
        for u in nodes_of_m.iter() {
            if !within.dist[u.0].is_finite() {
                continue;
            }
            for &(v, x) in self.graph.crossings_of(u) {
                let (du, dv) = (to_goal.dist[u.0], to_goal.dist[v.0]);
                if Some(x) == entry || !dv.is_finite() || du <= dv || (filtered && !joined(x)) {
                    continue;
                }
                let edge = self.weights.get(u)
                    + self.weights.get(v)
                    + self.params.intersection_cost
                    + self.weights.crossing(x);
                candidates.push((within.dist[u.0] + edge + dv, u, x));
            }
        }
        if aware && candidates.iter().any(|c| !back(c.2)) {
            candidates.retain(|c| !back(c.2));
        }
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
        if std::env::var_os("FOLIATED_TRACE").is_some() {
            let show: Vec<String> = candidates
                .iter()
                .take(12)
                .map(|c| {
                    format!(
                        "x{} in={:.2} dv={:.2} tot={:.2}",
                        c.2,
                        within.dist[c.1 .0],
                        c.0 - within.dist[c.1 .0],
                        c.0
                    )
                })
                .collect();
            eprintln!("  candidates from {m:?}: {}", show.join(" | "));
            // The route the cheapest candidate leads on to the goal, intersection by intersection.
            if let Some(c) = candidates.first() {
                let v = self
                    .graph
                    .crossings
                    .get(&c.1)
                    .and_then(|l| l.iter().find(|e| e.1 == c.2))
                    .map(|e| e.0);
                if let Some(steps) = v.and_then(|v| to_goal.steps_to(v)) {
                    let route: Vec<String> = steps
                        .iter()
                        .rev()
                        .filter_map(|s| s.via)
                        .map(|x| {
                            let i = &self.problem.intersections[x];
                            format!("x{x}({}/{})", i.a.co_parameter, i.b.co_parameter)
                        })
                        .collect();
                    eprintln!("    route: x{} then {}", c.2, route.join(" "));
                }
            }
        }
        candidates.truncate(self.params.max_goals);
        self.recycle(to_goal);
        if candidates.is_empty() {
            self.recycle(within);
            return None;
        }
        self.routes = candidates.iter().map(|c| (c.2, c.0)).collect();
        let mut nodes: Vec<NodeId> = candidates
            .iter()
            .filter_map(|c| within.steps_to(c.1))
            .flatten()
            .map(|st| st.node)
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
        self.recycle(within);
        let goals = candidates
            .iter()
            .map(|c| TaskGoal {
                q: self.problem.intersections[c.2].q.clone(),
                exit: Some(c.2),
            })
            .collect();
        Some(self.make_task(m, nodes, current.q.clone(), entry, goals))
    }

    /// A motion task in manifold `m` guided by the components of `nodes`.
    fn make_task(
        &self,
        m: ManifoldId,
        nodes: Vec<NodeId>,
        start: Vec<f64>,
        entry: Option<usize>,
        goals: Vec<TaskGoal>,
    ) -> MotionTask {
        let components: Vec<ComponentId> =
            nodes.iter().map(|&n| self.graph.component_of(n)).collect();
        let goal_qs: Vec<&[f64]> = goals.iter().map(|g| g.q.as_slice()).collect();
        let guidance = build_guidance(
            &self.graph,
            &self.problem,
            &self.gmm,
            &self.weights,
            self.atlas.then_some(&self.atlases),
            m,
            &components,
            &start,
            &goal_qs,
            &self.params,
        );
        MotionTask {
            manifold: m,
            start,
            entry,
            goals,
            guidance,
            space: if self.atlas && thin(&self.problem, m) {
                SpaceKind::Atlas
            } else {
                SpaceKind::Projected
            },
            nodes,
            budget: self.budget(m),
        }
    }

    /// The share of the motion-time limit of the next motion task in `m`: `budget_start`, doubled
    /// by each timeout in `m` and by every `budget_foliation_step`-th timeout in its foliation so
    /// far, at most 1.
    fn budget(&self, m: ManifoldId) -> f64 {
        let here = self.timeouts_in.get(&m).copied().unwrap_or(0);
        let foliation = self.timeouts_of.get(&m.foliation).copied().unwrap_or(0);
        let step = u32::try_from(self.params.budget_foliation_step).unwrap_or(u32::MAX);
        let n = (here + foliation.checked_div(step).unwrap_or(0)).min(64);
        (self.params.budget_start * 2f64.powi(n as i32)).min(1.0)
    }
}

impl TaskPlanner for RepMap {
    fn name(&self) -> &'static str {
        self.name
    }

    fn reset(&mut self, _problem: &Problem) {
        self.weights = NodeWeights::new(self.graph.len(), self.atlas);
        self.atlases.clear();
        self.counts.clear();
        self.sub = None;
        self.visited.clear();
        self.timeouts_in.clear();
        self.timeouts_of.clear();
        self.routes.clear();
    }

    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<MotionTask> {
        let (s, t) = (self.endpoint_node(start), self.endpoint_node(goal));
        self.ensure_sub(s, t);
        let mut found = None;
        for _ in 0..64 {
            if self.expired() {
                return Vec::new();
            }
            let sub = self.sub.as_ref().map(|x| &x.2);
            let allowed = |n: NodeId| sub.is_none_or(|r| r.contains(n));
            let lead = shortest_lead(&self.graph, &self.weights, &self.params, s, t, &allowed);
            let cost = lead.as_ref().map_or(f64::INFINITY, |l| l.0);
            if self.grow_for(cost) && lead.is_none() {
                continue;
            }
            found = lead;
            break;
        }
        let Some((cost, steps)) = found else {
            return Vec::new();
        };
        self.routes = steps
            .iter()
            .filter_map(|s| s.via)
            .map(|x| (x, cost))
            .collect();

        // Cut at intersection edges into motion tasks.
        let mut tasks: Vec<MotionTask> = Vec::new();
        let mut current: Vec<NodeId> = Vec::new();
        let mut entry = None;
        let q_of = |x: Option<usize>, end: &Endpoint| {
            x.map_or(end.q.clone(), |x| self.problem.intersections[x].q.clone())
        };
        for step in steps {
            if let Some(x) = step.via {
                let nodes = std::mem::take(&mut current);
                let m = self.graph.key(nodes[0]).manifold;
                let goals = vec![TaskGoal {
                    q: q_of(Some(x), goal),
                    exit: Some(x),
                }];
                tasks.push(self.make_task(m, nodes, q_of(entry, start), entry, goals));
                entry = Some(x);
            }
            current.push(step.node);
        }
        let m = self.graph.key(current[0]).manifold;
        let goals = vec![TaskGoal {
            q: goal.q.clone(),
            exit: None,
        }];
        tasks.push(self.make_task(m, current, q_of(entry, start), entry, goals));
        tasks
    }

    fn next_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<MotionTask> {
        let task = self.multi_goal_task(current, entry, goal);
        if let (None, Some(e), true) = (&task, entry, self.params.branch_aware) {
            // A dead end behind intersection `e`: charged as a failed motion task aimed at it
            // (without it, the next attempt walks into the same dead end).
            let d = self.graph.intersection_component[e];
            let sub = self.sub.as_ref().map(|x| &x.2);
            let include = |n: NodeId| sub.is_none_or(|r| r.contains(n));
            apply_failure(
                &mut self.weights,
                &self.graph,
                &self.problem,
                current.manifold,
                &[d],
                &self.params,
                &include,
            );
        }
        task
    }

    fn update(&mut self, task: &MotionTask, result: &MotionResult) {
        let components = sample_components(&self.gmm, result);
        let (before, after) = count_samples(result, &components);
        let m = task.manifold;
        if self.atlas {
            // Atlases from valid projected configurations (Sec. V-B), at most N per node and update.
            let mut added: HashMap<NodeId, usize> = HashMap::new();
            for (r, d) in result.samples.iter().zip(&components) {
                if r.stage != Stage::After || r.status != SampleStatus::Valid {
                    continue;
                }
                let Some(d) = *d else {
                    continue;
                };
                let node = self.graph.node(m, d);
                let k = added.entry(node).or_default();
                if *k < self.params.atlas_per_update {
                    *k += 1;
                    self.atlases.entry(node).or_default().push(r.q.to_vec());
                }
            }
            for (d, n) in &before.by_component {
                let c = self.counts.entry(self.graph.node(m, *d)).or_default();
                for i in 0..5 {
                    c[i] += n[i];
                }
            }
            // β of every node of this manifold that has samples or an atlas.
            let mut nodes: Vec<NodeId> = before
                .by_component
                .iter()
                .map(|(d, _)| self.graph.node(m, *d))
                .collect();
            nodes.extend(added.keys().copied());
            nodes.sort_unstable();
            nodes.dedup();
            for node in nodes {
                let has = self.atlases.get(&node).is_some_and(|a| !a.is_empty());
                if let Some(b) = beta_of(self.counts.get(&node), has) {
                    for piece_node in self.graph.nodes(m, self.graph.component_of(node)) {
                        self.weights.set_beta(piece_node, b);
                    }
                }
            }
        }
        let sub = self.sub.as_ref().map(|x| &x.2);
        let include = |n: NodeId| sub.is_none_or(|r| r.contains(n));
        apply_update(
            &mut self.weights,
            &self.graph,
            &self.problem,
            m,
            &before,
            &after,
            &self.params,
            &include,
        );
        if result.outcome == Outcome::Timeout {
            *self.timeouts_in.entry(m).or_default() += 1;
            *self.timeouts_of.entry(m.foliation).or_default() += 1;
        }
        if !result.solved() && self.params.failure_route > 0.0 {
            for &(x, cost) in &self.routes {
                if task.goals.iter().any(|g| g.exit == Some(x)) && cost.is_finite() {
                    self.weights
                        .charge_crossing(x, self.params.failure_route * cost);
                }
            }
        }
        if !result.solved() {
            let goals: Vec<ComponentId> = task
                .goals
                .iter()
                .map(|g| match g.exit {
                    Some(x) => self.graph.intersection_component[x],
                    None => self.gmm.try_predict(&g.q).unwrap_or(ComponentId(0)),
                })
                .collect();
            apply_failure(
                &mut self.weights,
                &self.graph,
                &self.problem,
                m,
                &goals,
                &self.params,
                &include,
            );
        }
    }

    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    fn roadmap_size(&self) -> (usize, usize) {
        let total = self.graph.len();
        (self.sub.as_ref().map_or(total, |x| x.2.size()), total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::repmap::weights::StageCounts;
    use rand::{Rng, SeedableRng};

    /// The goal search stopped by [`ExitWatch`] gives every motion task the goals and route costs
    /// of the full search: on Fetch slide_cup, from the start manifolds and from the grasp
    /// manifolds behind their intersections, under uneven weights (random Eq. 1 updates and
    /// charged crossings), with one, three and every candidate kept, branch-aware or not.
    #[test]
    fn a_goal_search_stopped_at_the_candidates_gives_the_tasks_of_the_full_search() {
        let robot = crate::world::Robot::resolve("fetch", None).unwrap();
        let source = crate::tasks::TaskSource::resolve("fetch", "slide_cup").unwrap();
        let (problem, _) = crate::tasks::load_problem(&robot, &source, 0, true).unwrap();
        let gmm = crate::data::load_gmm("fetch", None).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut compared = 0;
        for (max_goals, aware) in [(1, true), (3, true), (100, false)] {
            let params = RepMapParams {
                max_goals,
                branch_aware: aware,
                ..RepMapParams::for_robot("fetch")
            };
            let mut fast = RepMap::new(PlannerKind::RepMap, &problem, &gmm, &params);
            let mut full = RepMap::new(PlannerKind::RepMap, &problem, &gmm, &params);
            full.full_search = true;
            for _ in 0..200 {
                // Either side of a random intersection: placement and grasp manifolds.
                let x = &problem.intersections[rng.gen_range(0..problem.intersections.len())];
                let m = if rng.gen_bool(0.5) { x.a } else { x.b };
                let counts = StageCounts {
                    by_component: (0..5)
                        .map(|_| {
                            let n = [
                                rng.gen_range(0..50),
                                rng.gen_range(0..5),
                                0,
                                rng.gen_range(0..20),
                                0,
                            ];
                            (ComponentId(rng.gen_range(0..fast.graph.k)), n)
                        })
                        .collect(),
                };
                for p in [&mut fast, &mut full] {
                    apply_update(
                        &mut p.weights,
                        &p.graph,
                        &problem,
                        m,
                        &counts,
                        &StageCounts::default(),
                        &params,
                        &|_| true,
                    );
                }
                let x = rng.gen_range(0..problem.intersections.len());
                let c = rng.gen_range(0.0..3.0);
                fast.weights.charge_crossing(x, c);
                full.weights.charge_crossing(x, c);
            }
            for (start, goal) in problem.start_goal.iter().take(8) {
                let goals = |t: &Option<MotionTask>| {
                    t.as_ref()
                        .map(|t| t.goals.iter().map(|g| g.exit).collect::<Vec<_>>())
                };
                let (a, b) = (
                    fast.next_task(start, None, goal),
                    full.next_task(start, None, goal),
                );
                assert_eq!(goals(&a), goals(&b), "from the start {:?}", start.manifold);
                assert_eq!(fast.routes, full.routes);
                compared += 1;
                // Behind each intersection of the start manifold, in the grasp manifold.
                for (x, m) in problem
                    .intersections_of(start.manifold)
                    .take(6)
                    .collect::<Vec<_>>()
                {
                    let here = Endpoint {
                        manifold: m,
                        q: problem.intersections[x].q.clone(),
                    };
                    let (a, b) = (
                        fast.next_task(&here, Some(x), goal),
                        full.next_task(&here, Some(x), goal),
                    );
                    assert_eq!(goals(&a), goals(&b), "in {m:?} behind x{x}");
                    assert_eq!(fast.routes, full.routes, "in {m:?} behind x{x}");
                    compared += usize::from(a.is_some());
                    fast.visited.pop();
                    full.visited.pop();
                }
            }
        }
        assert!(compared > 60, "only {compared} tasks compared");
    }

    /// The goal search's heuristic with a task's exits in it ([`ExitWatch::heuristic`]) is
    /// consistent on every edge the search may take, h(a) ≤ cost(a, b) + h(b), and at most the
    /// cost of every exit at its far node, on Fetch slide_cup (its slide manifolds split by IK
    /// branch) under random Eq. 1 updates, β and charged crossings, from the nodes behind random
    /// intersections; and it is not the piece heuristic alone (the floor of
    /// the exits is above it somewhere).
    #[test]
    fn the_goal_search_heuristic_with_the_exits_is_consistent() {
        use crate::repmap::graph::Edge;
        let robot = crate::world::Robot::resolve("fetch", None).unwrap();
        let source = crate::tasks::TaskSource::resolve("fetch", "slide_cup").unwrap();
        let (problem, _) = crate::tasks::load_problem(&robot, &source, 0, true).unwrap();
        let gmm = crate::data::load_gmm("fetch", None).unwrap();
        let params = RepMapParams::for_robot("fetch");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut p = RepMap::new(PlannerKind::RepMapAtlas, &problem, &gmm, &params);
        let xs = problem.intersections.len();
        let (mut edges, mut stronger) = (0usize, 0usize);
        for round in 0..12 {
            for _ in 0..10 {
                let x = &problem.intersections[rng.gen_range(0..xs)];
                let m = if rng.gen_bool(0.5) { x.a } else { x.b };
                let counts = StageCounts {
                    by_component: (0..6)
                        .map(|_| {
                            let n = [rng.gen_range(0..50), 0, 0, 4, 1];
                            (ComponentId(rng.gen_range(0..p.graph.k)), n)
                        })
                        .collect(),
                };
                apply_update(
                    &mut p.weights,
                    &p.graph,
                    &problem,
                    m,
                    &counts,
                    &counts,
                    &params,
                    &|_| true,
                );
                p.weights
                    .charge_crossing(rng.gen_range(0..xs), rng.gen_range(0.0..3.0));
                let n = NodeId(rng.gen_range(0..p.graph.len()));
                p.weights.set_beta(n, rng.gen_range(0.0..1.0));
            }
            let xi = rng.gen_range(0..xs);
            let m = if round % 2 == 0 {
                problem.intersections[xi].a
            } else {
                problem.intersections[xi].b
            };
            // Uneven weights in the task's own manifold, light at its exits and heavy between:
            // exits far apart in within(u), each cheap to cross.
            let exits: Vec<usize> = problem
                .intersections_of(m)
                .map(|(x, _)| p.graph.intersection_component[x].0)
                .collect();
            let heavy = StageCounts {
                by_component: (0..p.graph.k)
                    .filter(|c| !exits.contains(c))
                    .map(|c| (ComponentId(c), [0, rng.gen_range(0..40), 0, 0, 0]))
                    .collect(),
            };
            apply_update(
                &mut p.weights,
                &p.graph,
                &problem,
                m,
                &heavy,
                &heavy,
                &params,
                &|_| true,
            );
            let (here, s) = (p.graph.manifold_index(m), p.graph.intersection_node(xi, m));
            let crossable = |x: usize| x != xi;
            let rule = ExitRule {
                need: 1,
                counts: Box::new(|_| true),
            };
            let watch = ExitWatch::new(&p, s, here, &crossable, &rule);
            let pieces = p.heuristic_toward(here);
            let first = p.graph.manifold_nodes(here).iter().next().unwrap().0;
            let (hp, hn) = watch.heuristic(&pieces, first);
            let h = |v: usize| hn.get(v).unwrap_or(hp[v / p.graph.k]);
            stronger += (0..p.graph.len())
                .filter(|&v| h(v) > pieces[v / p.graph.k])
                .count();
            let (w, pr) = (&p.weights, &p.params);
            for a in 0..p.graph.len() {
                for e in p.graph.edges_of(NodeId(a)) {
                    let base = match e.edge {
                        Edge::Component { .. } => pr.within_cost,
                        Edge::Branch => pr.branch_cost,
                        Edge::Intersection { index } if crossable(index) => {
                            pr.intersection_cost + w.crossing(index)
                        }
                        Edge::Intersection { .. } => continue,
                    };
                    let (ha, hb) = (h(a), h(e.target.0));
                    if ha.is_infinite() || hb.is_infinite() {
                        continue; // never entered
                    }
                    let cost = w.get(NodeId(a)) + w.get(e.target) + base;
                    assert!(
                        ha <= cost + hb,
                        "round {round}: {a} -> {:?} ({:?}): h {ha} > {cost} + {hb}",
                        e.target,
                        e.edge
                    );
                    edges += 1;
                }
            }
            // A lower bound of the distance to s (admissible): against a full search from s.
            let to_s = ShortestPaths::crossing(
                &p.graph,
                &p.weights,
                &p.params,
                s,
                &|_| true,
                &crossable,
                Stop::Never,
            );
            for (v, d) in to_s.dist.iter().enumerate() {
                assert!(
                    h(v) <= *d,
                    "round {round}: h({v}) = {} above its distance {d}",
                    h(v)
                );
            }
            for (v, list) in &watch.exits {
                for &(_, _, c) in list {
                    assert!(
                        h(v.0) <= c,
                        "round {round}: exit to {v:?} costs {c} < h {}",
                        h(v.0)
                    );
                }
            }
        }
        assert!(
            edges > 100_000 && stronger > 1000,
            "{edges} edges, {stronger} nodes above the piece heuristic"
        );
    }
}
