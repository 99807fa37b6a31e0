//! FoliatedRepMap and its Atlas and Dynamic-roadmap variants (paper Sec. V-A to V-C), composed
//! from the plain data and free functions of [`crate::repmap`].

use std::collections::HashMap;

use super::{MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, Problem};
use crate::gmm::Gmm;
use crate::motion::{MotionResult, SampleStatus, SpaceKind, Stage};
use crate::repmap::dynamic::SubRoadmap;
use crate::repmap::guidance::{build_guidance, Atlases};
use crate::repmap::leads::shortest_lead;
use crate::repmap::weights::{apply_update, beta_of, count_samples};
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
        }
    }

    fn endpoint_node(&self, e: &Endpoint) -> usize {
        self.graph
            .node(e.manifold, self.gmm.try_predict(&e.q).map_or(0, |c| c.0))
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
    }

    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<MotionTask> {
        let (s, t) = (self.endpoint_node(start), self.endpoint_node(goal));
        if self.dynamic && !matches!(&self.sub, Some((a, b, _)) if *a == s && *b == t) {
            self.sub = Some((
                s,
                t,
                SubRoadmap::new(&self.graph, s, t, self.params.dynamic_initial),
            ));
        }
        let mut found = None;
        for _ in 0..64 {
            let sub = self.sub.as_ref().map(|x| &x.2);
            let allowed = |n: usize| sub.is_none_or(|r| r.contains(n));
            let lead = shortest_lead(&self.graph, &self.weights, &self.params, s, t, &allowed);
            let grow = match (&lead, sub) {
                (_, None) => false,
                (None, Some(r)) => r.size() < self.graph.len(),
                (Some((cost, _)), Some(r)) => {
                    *cost > self.params.dynamic_threshold && r.size() < self.graph.len()
                }
            };
            if grow {
                if let Some((_, _, r)) = self.sub.as_mut() {
                    r.grow(self.params.dynamic_growth, &mut self.weights);
                }
                if lead.is_none() {
                    continue;
                }
            }
            found = lead;
            break;
        }
        let Some((_, steps)) = found else {
            return Vec::new();
        };

        // Cut at intersection edges into motion tasks.
        let mut tasks: Vec<MotionTask> = Vec::new();
        let mut current: Vec<usize> = Vec::new();
        let mut entry = None;
        let flush = |tasks: &mut Vec<MotionTask>,
                     nodes: Vec<usize>,
                     entry: Option<usize>,
                     exit: Option<usize>| {
            let m = self.graph.key(nodes[0]).manifold;
            let q_start =
                entry.map_or(start.q.clone(), |x| self.problem.intersections[x].q.clone());
            let q_goal = exit.map_or(goal.q.clone(), |x| self.problem.intersections[x].q.clone());
            let components: Vec<usize> = nodes.iter().map(|n| n % self.graph.k).collect();
            let guidance = build_guidance(
                &self.graph,
                &self.problem,
                &self.gmm,
                &self.weights,
                self.atlas.then_some(&self.atlases),
                m,
                &components,
                &q_start,
                &q_goal,
                &self.params,
            );
            tasks.push(MotionTask {
                manifold: m,
                start: q_start,
                goal: q_goal,
                entry,
                exit,
                guidance,
                space: if self.atlas && thin(&self.problem, m) {
                    SpaceKind::Atlas
                } else {
                    SpaceKind::Projected
                },
                nodes,
            });
        };
        for step in steps {
            if let Some(x) = step.via {
                let nodes = std::mem::take(&mut current);
                flush(&mut tasks, nodes, entry, Some(x));
                entry = Some(x);
            }
            current.push(step.node);
        }
        flush(&mut tasks, current, entry, None);
        tasks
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
    }

    fn roadmap_size(&self) -> (usize, usize) {
        let total = self.graph.len();
        (self.sub.as_ref().map_or(total, |x| x.2.size()), total)
    }
}
