//! FoliatedRepMap and its Atlas and Dynamic-roadmap variants (paper Sec. V-A to V-C), composed
//! from the plain data and free functions of [`crate::repmap`].

use std::collections::HashMap;
use std::time::Instant;

use super::{MotionTask, TaskGoal, TaskPlanner};
use crate::foliation::{Endpoint, FoliationId, ManifoldId, Problem};
use crate::gmm::Gmm;
use crate::motion::{MotionResult, Outcome, SampleStatus, SpaceKind, Stage};
use crate::repmap::dynamic::SubRoadmap;
use crate::repmap::guidance::{build_guidance, Atlases};
use crate::repmap::leads::{shortest_lead, ShortestPaths, Stop};
use crate::repmap::weights::{apply_failure, apply_update, beta_of, count_samples};
use crate::repmap::{NodeWeights, RepMapParams, TaskGraph};

/// Widest dead band (m or rad) of a manifold that the Atlas variant still plans on an atlas.
pub const ATLAS_MAX_BAND: f64 = 0.05;

/// Whether manifold `m` is thin: constrained, and every constrained axis an equality or a narrow
/// band. Charts span the un-banded tangent space, so on a wide band (pour: roll within pi/3) an
/// atlas cannot move across the band; those manifolds are planned with projection.
fn thin(problem: &Problem, m: crate::foliation::ManifoldId) -> bool {
    use crate::motion::AxisKind;
    problem.constraint(m).is_some_and(|c| {
        let axes = c.axes();
        axes.iter().any(|a| *a != AxisKind::Free)
            && axes
                .iter()
                .all(|a| !matches!(a, AxisKind::Band(t) if *t > ATLAS_MAX_BAND))
    })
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
    counts: HashMap<usize, [u32; 5]>,
    sub: Option<(usize, usize, SubRoadmap)>,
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
}

impl RepMap {
    /// Builds the graph (no per-manifold copy of the roadmap) with all weights 0.
    pub fn new(
        name: &'static str,
        problem: &Problem,
        gmm: &Gmm,
        params: &RepMapParams,
        atlas: bool,
        dynamic: bool,
    ) -> RepMap {
        let graph = TaskGraph::new(problem, gmm);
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
        }
    }

    /// Whether the query's deadline has passed (checked between roadmap searches).
    fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    fn endpoint_node(&self, e: &Endpoint) -> usize {
        self.graph
            .node(e.manifold, self.gmm.try_predict(&e.q).map_or(0, |c| c.0))
    }

    /// The dynamic sub-roadmap of the query from node `s` to node `t` (kept while they stay).
    fn ensure_sub(&mut self, s: usize, t: usize) {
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

    /// Distances to goal node `t` over the (dynamic) roadmap, every node of manifold `here` allowed,
    /// crossing only the intersections `crossable` admits; grows the dynamic sub-roadmap while
    /// the current node `s` cannot reach `t`. `None` when it still cannot. The search ends once
    /// the nodes `settle` (with `s`) are settled ([`Stop::AllOf`]): exact for them and for every
    /// node nearer the goal than one of them, which is all a motion task's candidates need.
    fn goal_distances(
        &mut self,
        s: usize,
        t: usize,
        here: usize,
        crossable: &dyn Fn(usize) -> bool,
        settle: &[usize],
    ) -> Option<ShortestPaths> {
        let k = self.graph.k;
        for round in 0..64 {
            if self.expired() {
                return None;
            }
            let sub = self.sub.as_ref().map(|x| &x.2);
            let allowed = |n: usize| n / k == here || sub.is_none_or(|r| r.contains(n));
            let search = |allowed: &dyn Fn(usize) -> bool| {
                ShortestPaths::crossing(
                    &self.graph,
                    &self.weights,
                    &self.params,
                    t,
                    allowed,
                    crossable,
                    Stop::AllOf(settle),
                )
            };
            let paths = search(&allowed);
            // Growing the sub-roadmap cannot join what the whole roadmap does not: asked once, on
            // the first miss, so an unreachable goal costs one more search, not a growth to the
            // whole roadmap.
            if round == 0
                && sub.is_some()
                && !paths.dist[s].is_finite()
                && !search(&|_| true).dist[s].is_finite()
            {
                return None;
            }
            // Sec. V-C: a costly (or missing) path grows the sub-roadmap; only a missing one is
            // searched again.
            let grew = self.grow_for(paths.dist[s]);
            if paths.dist[s].is_finite() {
                return Some(paths);
            }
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
        let (s, t) = (self.endpoint_node(current), self.endpoint_node(goal));
        let m = current.manifold;
        if entry.is_none() {
            self.ensure_sub(s, t);
            self.visited.clear();
        }
        self.visited.push(m);
        let k = self.graph.k;
        let here = self.graph.manifold_index(m);
        let in_m = move |n: usize| n / k == here;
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
        // The candidates below read the goal distances of the nodes of this manifold that `s`
        // reaches, and of nodes nearer the goal than those: the goal search may stop once those
        // are settled. Which nodes `s` reaches does not depend on the weights (only their
        // distances do), so a first search finds them before `goal_distances` may grow the
        // sub-roadmap (which clears the weights of the nodes it adds).
        let settle: Vec<usize> = if m == goal.manifold {
            vec![s]
        } else {
            let reach =
                ShortestPaths::new(&self.graph, &self.weights, &self.params, s, &in_m, None);
            (here * k..(here + 1) * k)
                .filter(|&u| u == s || reach.dist[u].is_finite())
                .collect()
        };
        let (to_goal, filtered) = match self.goal_distances(s, t, here, &joined, &settle) {
            Some(p) => (p, aware),
            None if aware => (self.goal_distances(s, t, here, &|_| true, &settle)?, false),
            None => return None,
        };
        let within = ShortestPaths::new(
            &self.graph,
            &self.weights,
            &self.params,
            s,
            &in_m,
            (m == goal.manifold).then_some(t),
        );
        if m == goal.manifold {
            let nodes = within
                .steps_to(t)
                .map_or(vec![s, t], |st| st.iter().map(|x| x.node).collect());
            let goals = vec![TaskGoal {
                q: goal.q.clone(),
                exit: None,
            }];
            return Some(self.make_task(m, nodes, current.q.clone(), entry, goals));
        }
        // (cost through the edge, near node u, intersection)
        let mut candidates: Vec<(f64, usize, usize)> = Vec::new();
        for u in here * k..(here + 1) * k {
            if !within.dist[u].is_finite() {
                continue;
            }
            let Some(list) = self.graph.crossings.get(&u) else {
                continue;
            };
            for &(v, x) in list {
                let (du, dv) = (to_goal.dist[u], to_goal.dist[v]);
                if Some(x) == entry || !dv.is_finite() || du <= dv || (filtered && !joined(x)) {
                    continue;
                }
                let edge = self.weights.get(u)
                    + self.weights.get(v)
                    + self.params.intersection_cost
                    + self.weights.crossing(x);
                candidates.push((within.dist[u] + edge + dv, u, x));
            }
        }
        // Not back into a manifold this attempt has passed through: the distances assume a thin
        // manifold connected across its pieces, so following them can go round in a cycle of
        // short motions (unless every candidate goes back).
        let back = |c: &(f64, usize, usize)| {
            let i = &self.problem.intersections[c.2];
            self.visited.contains(&if i.a == m { i.b } else { i.a })
        };
        if aware && candidates.iter().any(|c| !back(c)) {
            candidates.retain(|c| !back(c));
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
                        within.dist[c.1],
                        c.0 - within.dist[c.1],
                        c.0
                    )
                })
                .collect();
            eprintln!("  candidates from {m:?}: {}", show.join(" | "));
        }
        candidates.truncate(self.params.max_goals);
        if candidates.is_empty() {
            return None;
        }
        self.routes = candidates.iter().map(|c| (c.2, c.0)).collect();
        let mut nodes: Vec<usize> = candidates
            .iter()
            .filter_map(|c| within.steps_to(c.1))
            .flatten()
            .map(|st| st.node)
            .collect();
        nodes.sort_unstable();
        nodes.dedup();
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
        nodes: Vec<usize>,
        start: Vec<f64>,
        entry: Option<usize>,
        goals: Vec<TaskGoal>,
    ) -> MotionTask {
        let components: Vec<usize> = nodes.iter().map(|n| n % self.graph.k).collect();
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
    /// by each timeout in `m` and by every second timeout in its foliation so far, at most 1.
    fn budget(&self, m: ManifoldId) -> f64 {
        let here = self.timeouts_in.get(&m).copied().unwrap_or(0);
        let foliation = self.timeouts_of.get(&m.foliation).copied().unwrap_or(0);
        let n = (here + foliation / 2).min(64);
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
            let allowed = |n: usize| sub.is_none_or(|r| r.contains(n));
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
        let mut current: Vec<usize> = Vec::new();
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
            let include = |n: usize| sub.is_none_or(|r| r.contains(n));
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
        let (before, after) = count_samples(&self.gmm, result);
        let m = task.manifold;
        if self.atlas {
            // Atlases from valid projected configurations (Sec. V-B), at most N per node and update.
            let mut added: HashMap<usize, usize> = HashMap::new();
            for r in result.samples.iter() {
                if r.stage != Stage::After || r.status != SampleStatus::Valid {
                    continue;
                }
                let Some(d) = self.gmm.try_predict(r.q) else {
                    continue;
                };
                let node = self.graph.node(m, d.0);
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
            let mut nodes: Vec<usize> = before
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
                    self.weights.set_beta(node, b);
                }
            }
        }
        let sub = self.sub.as_ref().map(|x| &x.2);
        let include = |n: usize| sub.is_none_or(|r| r.contains(n));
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
            let goals: Vec<usize> = task
                .goals
                .iter()
                .map(|g| match g.exit {
                    Some(x) => self.graph.intersection_component[x],
                    None => self.gmm.try_predict(&g.q).map_or(0, |c| c.0),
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
