//! Node weights of FoliatedRepMap and their update from sample records (paper Eq. 1, and the
//! Atlas variant's two-part weight, Sec. V-B.1(c)).

use serde::{Deserialize, Serialize};

use super::graph::{NodeId, TaskGraph};
use crate::foliation::{ManifoldId, Problem};
use crate::gmm::{ComponentId, Gmm};
use crate::motion::{MotionResult, SampleStatus, Stage};

/// Tunables of the FoliatedRepMap planners. `impl Default` is the one place the numbers are
/// written; each default's source is given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RepMapParams {
    /// Small penalty p⁻ of Eq. (1), per valid sample. Default 0.01 (reference code).
    pub p_small: f64,
    /// Large penalty p⁺ of Eq. (1), per invalid sample. Default 1.0 (reference code).
    pub p_large: f64,
    /// Base cost of an edge inside a manifold. Default 0.01 (reference code).
    pub within_cost: f64,
    /// Base cost of an intersection edge. Default 0.1 (reference code).
    pub intersection_cost: f64,
    /// Probability of sampling from the guidance. Default 0.95 (Fetch; the reference code used 0.7
    /// for UR5, see [`RepMapParams::for_robot`]).
    pub sample_ratio: f64,
    /// Smallest similarity whose atlas is used by Alg. 1. Default 0.3 (reference code).
    pub atlas_similarity: f64,
    /// Valid projected samples kept per node and update. Default 100 (reference code).
    pub atlas_per_update: usize,
    /// Chart origins given to one motion task at most. Default 200.
    pub max_charts: usize,
    /// Lead cost above which the dynamic sub-roadmap grows. Default 25 (reference code).
    pub dynamic_threshold: f64,
    /// Growth factor of the dynamic radius. Default 1.25 (reference code).
    pub dynamic_growth: f64,
    /// Initial radius as a multiple of the shortest start-goal distance. Default 2 (paper).
    pub dynamic_initial: f64,
    /// Extension beyond the paper (0 = paper-exact, Eq. 1 alone): the penalty a **failed** motion
    /// task adds to the node of each of its goals, spread over the foliation by similarity
    /// ([`apply_failure`]). Eq. 1 counts samples, so in a thin manifold a failed task and a
    /// successful one raise the weights alike per sample; this charges the failure to the
    /// transitions the task aimed at, as MTG does. Default 10 (MTG's failure penalty).
    pub failure_penalty: f64,
    /// Extension beyond the paper (`false` = paper-exact): use the IK branches of the intersections
    /// (`Problem::joined_in`). A motion task in a manifold aims only at exits joined to its entry,
    /// with the roadmap distances of that manifold computed through those exits alone (the GMM's
    /// components do not know that a thin manifold falls into pieces at joint limits); no
    /// intersection into a dead end (`Problem::dead_ends`); no exit back into a manifold the
    /// attempt passed through (the distances elsewhere still assume connected manifolds, and
    /// following them can cycle); and a dead end found is charged as a failed task aimed at its
    /// entry. Default `true`.
    pub branch_aware: bool,
    /// Extension beyond the paper (`false` = paper-exact), with `branch_aware`: the roadmap is
    /// split by IK branch, a constrained manifold whose intersections all carry a branch being one
    /// piece of the roadmap per branch ([`TaskGraph::new`]), so that every distance — not only the
    /// current manifold's — joins a grasp's intersections only where the arm can follow. Without
    /// it a grasp manifold looks connected across its branches everywhere but where a task is
    /// planned, and leads through a thin manifold that rotates or slides the object by a little
    /// per grasp wander (Fetch open_bottle: 0 → 3 → 0 → 1 → 2 → 1 → 10 in lid placements).
    /// Default `true`.
    pub branch_pieces: bool,
    /// Cost of moving between two branch pieces of one manifold on the roadmap
    /// ([`branch_pieces`](RepMapParams::branch_pieces)): the generator's branches are where it
    /// found no continuation of the arm, not proof that the pieces are apart (Fetch pour_water has
    /// queries whose only roadmap route crosses branches in a place manifold), so a crossing is
    /// allowed, but priced so that a route takes one only where none without exists: the rule a
    /// motion task's own candidates follow ([`branch_aware`](RepMapParams::branch_aware): an exit
    /// not joined to the entry is refused while a joined one is reachable). A cheaper crossing
    /// makes a lead plan through a manifold's other branch, a route its next motion task refuses,
    /// and the lead changes after every motion task: on UR5 navigate_maze, 10 (the earlier
    /// default, a failed motion task's price) sent trial 11 through 32 motion tasks in 16
    /// placements, each lead from the placement reached planned into the goal cell through a
    /// branch crossing that the slide then refused. Measured on UR5 navigate_maze (failed trials
    /// of 100 per variant, two 50-trial runs each): 6 / 1 / 0 / 1 with 1e6 against 7 / 5 / 8 / 6
    /// with 10 (repmap, dynamic, atlas, atlas-dynamic); the other problems in
    /// `docs/results/README.md`. A preference, not a
    /// rule: weights and [`failure_route`](RepMapParams::failure_route) charges can grow past it
    /// (a failed task whose route crossed branches charges its goal that route's cost), and a route
    /// that must cross costs more than [`dynamic_threshold`](RepMapParams::dynamic_threshold), so
    /// the dynamic sub-roadmap grows on every such lead. Paper-exact (no pieces) it is unused.
    /// Default 1e6.
    pub branch_cost: f64,
    /// Goals of one multi-goal motion task at most: the candidates of the authors' rule (every
    /// downhill intersection edge) ranked by their route's cost on the roadmap, the cheapest kept.
    /// Extension beyond the paper: default 1, so that the roadmap — which holds what the failed
    /// tasks taught — chooses the exit, not the motion planner, which reaches whichever goal is
    /// nearest in the current manifold whatever lies behind it (the authors' rule keeps every
    /// candidate the downhill test admits, so a learnt cost only decides once it turns an edge
    /// uphill). Measured on Fetch pour_water (20 trials, 1 s motion limit): repmap 3.93 s with
    /// every candidate, 2.96 s with 3, 2.69 s with 1; open_bottle 95 → 100 % (repmap and
    /// repmap-atlas); navigate_maze and rearrange_shelf equal within the noise of 20 trials.
    /// Again on the problems since `ebca517` (both robots' seven tasks, 50 trials per cell): 3 or
    /// every candidate halve Fetch navigate_maze's repmap-atlas mean (0.63 → 0.30–0.44 s) but the
    /// goal search must settle the roadmap until that many candidates are known (UR5 pour_water
    /// repmap lead 0.008 → 0.032 s per query, mean 0.027 → 0.051–0.056 s), Fetch rearrange_shelf
    /// takes 8.4–9.0 motion tasks instead of 6.7 (0.40 → 0.52–0.61 s with repmap and
    /// repmap-atlas) and UR5 navigate_maze repmap-dynamic drops from 98 to 96 %
    /// (`docs/results/README.md`, "Tried and not landed").
    /// Paper-exact (the authors' framework): 100, which keeps every candidate there is here and
    /// bounds the chart anchoring and endpoint checks of one motion task.
    pub max_goals: usize,
    /// Extension beyond the paper, off by default (1 = paper-exact: every motion task gets the
    /// whole motion-time limit): the share of the limit a motion task gets in a manifold where no
    /// task has timed out in this query. Each timeout in the manifold doubles its share, and
    /// every [`budget_foliation_step`](RepMapParams::budget_foliation_step)-th timeout in its
    /// foliation doubles the share of all the foliation's manifolds, up to the whole limit; a share
    /// is never below [`MIN_TASK_SHARE`](crate::planners::MIN_TASK_SHARE) (50 ms). Short first
    /// tries paid where most motion tasks had no path: on the problems before `ebca517`, whose
    /// IK branch labels could not tell Fetch pour_water's transports apart, 0.25 made pour_water
    /// 2–3.5× faster than 1. On the problems since, where the roadmap leads to transports that
    /// have a path, they cost more than they save: measured on both robots' seven tasks (50
    /// trials per cell, the four FoliatedRepMap planners), 1 against 0.25 lifts UR5
    /// navigate_maze repmap from 94 to 100 % (its three failing trials each used up the 50 motion
    /// tasks on short slides and re-grasps that time out) and lowers most means (Fetch
    /// navigate_maze repmap-atlas 0.93 → 0.63 s, repmap-atlas-dynamic 1.01 → 0.47 s, open_door
    /// 0.72–0.79 → 0.55–0.64 s), with UR5 navigate_maze repmap-atlas at 98 % (100) and the UR5
    /// maze means higher (0.19–0.29 → 0.30–0.73 s). `docs/results/README.md` has both grids.
    /// Default 1.
    pub budget_start: f64,
    /// Timeouts in a foliation per doubling of the share of all its manifolds
    /// ([`RepMapParams::budget_start`]); 0: only a manifold's own timeouts double its share.
    /// Default 2.
    pub budget_foliation_step: usize,
    /// Extension beyond the paper (0 = paper-exact): a failed motion task adds this share of the
    /// cost its route had on the roadmap when it was chosen (from the task's start to the goal
    /// node through its goal intersection) to the cost of crossing that intersection; with 1 the
    /// route costs twice as much after each failure. Eq. 1 and the failure penalty add amounts
    /// that do not scale with the weights: on Fetch navigate_maze, where the samples of one
    /// motion task raise the weights by thousands, a route through a motion that timed out 12
    /// times in a row stayed the cheapest, and the query used up its 50 motion tasks on it.
    /// Default 1.
    pub failure_route: f64,
}

impl Default for RepMapParams {
    fn default() -> Self {
        RepMapParams {
            p_small: 0.01,
            p_large: 1.0,
            within_cost: 0.01,
            intersection_cost: 0.1,
            sample_ratio: 0.95,
            atlas_similarity: 0.3,
            atlas_per_update: 100,
            max_charts: 200,
            dynamic_threshold: 25.0,
            dynamic_growth: 1.25,
            dynamic_initial: 2.0,
            max_goals: 1,
            failure_penalty: 10.0,
            branch_aware: true,
            branch_pieces: true,
            branch_cost: 1e6,
            budget_start: 1.0,
            budget_foliation_step: 2,
            failure_route: 1.0,
        }
    }
}

impl RepMapParams {
    /// These parameters without the extensions beyond the paper: no failure penalties, no use of
    /// IK branches, every candidate a goal (Eq. 1 alone, the authors' candidate rule), every motion
    /// task the whole motion-time limit.
    pub fn paper_exact(self) -> RepMapParams {
        RepMapParams {
            failure_penalty: 0.0,
            branch_aware: false,
            branch_pieces: false,
            max_goals: 100,
            budget_start: 1.0,
            failure_route: 0.0,
            ..self
        }
    }

    /// The defaults for a robot: the sample ratio of the reference code (Fetch 0.95, UR5 0.7).
    pub fn for_robot(robot: &str) -> RepMapParams {
        RepMapParams {
            sample_ratio: if robot == "ur5" { 0.7 } else { 0.95 },
            ..Default::default()
        }
    }
}

/// A tunable of [`RepMapParams`] that [`RepMapParams::set`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No tunable has this name.
    #[error("`{name}` is not a FoliatedRepMap parameter (expected one of {expected})")]
    Unknown {
        /// The name given.
        name: String,
        /// The names there are, comma-separated.
        expected: String,
    },
    /// The value is out of the tunable's range.
    #[error("`{name}` = {value}: expected {expected}")]
    Invalid {
        /// The tunable.
        name: String,
        /// The value given.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
}

impl RepMapParams {
    /// The tunables by name (the field names above) with their values; flags read as 0 or 1.
    pub fn table(&self) -> Vec<(String, f64)> {
        self.fields()
            .into_iter()
            .filter_map(|(k, v)| {
                let x = v.as_f64().or_else(|| v.as_bool().map(f64::from))?;
                Some((k, x))
            })
            .collect()
    }

    /// The fields by name, from the serde form (a struct of numbers and flags: always an object).
    fn fields(&self) -> serde_json::Map<String, serde_json::Value> {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        }
    }

    /// The value of tunable `name`, `None` when there is none of that name.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.table()
            .into_iter()
            .find(|(k, _)| k == name)
            .map(|p| p.1)
    }

    /// Sets tunable `name` to `value`: finite and ≥ 0, a whole number for the counts, 0 or 1 for
    /// the flags, at most 1 for `sample_ratio`, in (0, 1] for `budget_start`. Nothing changes on
    /// an error.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let mut m = self.fields();
        let invalid = |expected| ParamError::Invalid {
            name: name.to_owned(),
            value,
            expected,
        };
        let Some(old) = m.get(name) else {
            return Err(ParamError::Unknown {
                name: name.to_owned(),
                expected: m.keys().cloned().collect::<Vec<_>>().join(", "),
            });
        };
        if !(value.is_finite() && value >= 0.0) {
            return Err(invalid("a finite number >= 0"));
        }
        let new = if old.is_boolean() {
            if value != 0.0 && value != 1.0 {
                return Err(invalid("0 or 1 (a switch)"));
            }
            serde_json::Value::from(value == 1.0)
        } else if old.is_u64() {
            if value.fract() != 0.0 || value > 1e9 {
                return Err(invalid("a whole number (at most 1e9)"));
            }
            serde_json::Value::from(value as u64)
        } else {
            serde_json::Value::from(value)
        };
        if name == "sample_ratio" && value > 1.0 {
            return Err(invalid("a probability in [0, 1]"));
        }
        if name == "budget_start" && !(value > 0.0 && value <= 1.0) {
            return Err(invalid("a share of the motion-time limit in (0, 1]"));
        }
        m.insert(name.to_owned(), new);
        *self = serde_json::from_value(serde_json::Value::Object(m))
            .map_err(|_| invalid("a value of the tunable's type"))?;
        Ok(())
    }
}

/// Per-component sample counts of one motion task, for one stage.
#[derive(Debug, Clone, Default)]
pub struct StageCounts {
    /// (component, [valid, env, object, constraint, projection failed]) for touched components.
    pub by_component: Vec<(ComponentId, [u32; 5])>,
}

impl StageCounts {
    fn add(&mut self, d: ComponentId, status: SampleStatus) {
        match self.by_component.iter_mut().find(|(c, _)| *c == d) {
            Some((_, n)) => n[status as usize] += 1,
            None => {
                let mut n = [0; 5];
                n[status as usize] = 1;
                self.by_component.push((d, n));
            }
        }
    }

    /// Total records.
    pub fn total(&self) -> u32 {
        self.by_component
            .iter()
            .map(|(_, n)| n.iter().sum::<u32>())
            .sum()
    }
}

/// The component of every record of a motion result, in record order ([`Gmm::try_predict_rows`]:
/// `None` for a non-finite configuration; all `None` when the records are not of the model's
/// joints).
pub fn sample_components(gmm: &Gmm, result: &MotionResult) -> Vec<Option<ComponentId>> {
    let samples = &result.samples;
    if samples.dof() != gmm.dof() {
        return vec![None; samples.len()];
    }
    gmm.try_predict_rows(samples.configurations())
}

/// Counts of a motion result per component, before and after projection, from its records'
/// components ([`sample_components`]).
pub fn count_samples(
    result: &MotionResult,
    components: &[Option<ComponentId>],
) -> (StageCounts, StageCounts) {
    let (mut before, mut after) = (StageCounts::default(), StageCounts::default());
    for (r, d) in result.samples.iter().zip(components) {
        let Some(d) = *d else {
            continue;
        };
        match r.stage {
            Stage::Before => before.add(d, r.status),
            Stage::After => after.add(d, r.status),
        }
    }
    (before, after)
}

/// Node weights: dense arrays over all nodes, zero until touched. With the Atlas variant there are
/// two parts and a β per node; the weight is (1 − β) w_before + β w_after.
#[derive(Debug, Clone)]
pub struct NodeWeights {
    before: Vec<f64>,
    after: Vec<f64>,
    beta: Vec<f32>,
    atlas: bool,
    /// Extra cost of crossing each intersection ([`RepMapParams::failure_route`]); empty until
    /// one is charged.
    crossing: Vec<f64>,
}

impl NodeWeights {
    /// All-zero weights for `nodes` nodes.
    pub fn new(nodes: usize, atlas: bool) -> NodeWeights {
        NodeWeights {
            before: vec![0.0; nodes],
            after: if atlas { vec![0.0; nodes] } else { Vec::new() },
            beta: if atlas { vec![0.0; nodes] } else { Vec::new() },
            atlas,
            crossing: Vec::new(),
        }
    }

    /// The extra cost of crossing intersection `x` (0 until charged).
    pub fn crossing(&self, x: usize) -> f64 {
        self.crossing.get(x).copied().unwrap_or(0.0)
    }

    /// Adds `cost` to the cost of crossing intersection `x`.
    pub fn charge_crossing(&mut self, x: usize, cost: f64) {
        if x >= self.crossing.len() {
            self.crossing.resize(x + 1, 0.0);
        }
        self.crossing[x] += cost;
    }

    /// w(n).
    pub fn get(&self, n: NodeId) -> f64 {
        let n = n.0;
        if self.atlas {
            let b = self.beta[n] as f64;
            (1.0 - b) * self.before[n] + b * self.after[n] // Sec. V-B.1(c)
        } else {
            self.before[n]
        }
    }

    /// β(n) (0 without the Atlas variant).
    pub fn beta(&self, n: NodeId) -> f64 {
        if self.atlas {
            self.beta[n.0] as f64
        } else {
            0.0
        }
    }

    /// Sets β(n).
    pub fn set_beta(&mut self, n: NodeId, b: f64) {
        if self.atlas {
            self.beta[n.0] = b as f32;
        }
    }

    /// Resets node `n` to weight 0 (a node newly added to a dynamic sub-roadmap).
    pub fn clear(&mut self, n: NodeId) {
        self.before[n.0] = 0.0;
        if self.atlas {
            self.after[n.0] = 0.0;
        }
    }
}

/// Adds the samples of one motion task to the node weights of its foliation.
///
/// Paper Eq. (1), Sec. V-A.3, applied incrementally. With θ' the manifold just planned in, for
/// every co-parameter θ of the same foliation and every component d:
/// ```text
/// w⟨Ξ,θ,d⟩ += p⁺·C_RE⟨θ',d⟩ + s(θ,θ')·(p⁻·C_valid⟨θ',d⟩ + p⁺·(C_MO⟨θ',d⟩ + C_Const⟨θ',d⟩))
/// ```
/// `C_RE` (robot–environment collisions) is not scaled by similarity. Before-projection counts
/// feed w_before, after-projection counts w_after (Atlas variant; a projection failure counts as
/// C_Const). `include(node)` says whether a node is in the (dynamic) roadmap.
#[allow(clippy::too_many_arguments)]
pub fn apply_update(
    w: &mut NodeWeights,
    graph: &TaskGraph,
    problem: &Problem,
    planned: ManifoldId,
    before: &StageCounts,
    after: &StageCounts,
    p: &RepMapParams,
    include: &dyn Fn(NodeId) -> bool,
) {
    let f = problem.foliation(planned.foliation);
    let score = |n: &[u32; 5], s: f64| {
        let c = |x: SampleStatus| n[x as usize] as f64;
        p.p_large * c(SampleStatus::EnvCollision)
            + s * (p.p_small * c(SampleStatus::Valid)
                + p.p_large
                    * (c(SampleStatus::ObjectCollision)
                        + c(SampleStatus::ConstraintViolated)
                        + c(SampleStatus::ProjectionFailed)))
    }; // Eq. (1)
    for theta in 0..f.len() {
        let s = f.similarity.get(theta, planned.co_parameter);
        let m = ManifoldId {
            foliation: planned.foliation,
            co_parameter: theta,
        };
        // Every piece of the manifold learns alike (the samples are not told apart by branch).
        for (d, n) in &before.by_component {
            for node in graph.nodes(m, *d) {
                if include(node) {
                    w.before[node.0] += score(n, s);
                }
            }
        }
        if w.atlas {
            for (d, n) in &after.by_component {
                for node in graph.nodes(m, *d) {
                    if include(node) {
                        w.after[node.0] += score(n, s);
                    }
                }
            }
        }
    }
}

/// Extension beyond the paper ([`RepMapParams::failure_penalty`]): after a failed motion task in
/// manifold θ' of foliation Ξ, for each goal node ⟨Ξ,θ',d⟩ of the task and every co-parameter θ:
/// ```text
/// w⟨Ξ,θ,d⟩ += p_fail · s(θ,θ')
/// ```
/// (both parts of an Atlas weight). `goal_components` lists d per goal (repeats count once).
pub fn apply_failure(
    w: &mut NodeWeights,
    graph: &TaskGraph,
    problem: &Problem,
    planned: ManifoldId,
    goal_components: &[ComponentId],
    p: &RepMapParams,
    include: &dyn Fn(NodeId) -> bool,
) {
    if p.failure_penalty == 0.0 {
        return;
    }
    let mut ds = goal_components.to_vec();
    ds.sort_unstable();
    ds.dedup();
    let f = problem.foliation(planned.foliation);
    for (theta, s) in f.similarity.neighbours(planned.co_parameter) {
        let m = ManifoldId {
            foliation: planned.foliation,
            co_parameter: theta,
        };
        for &d in &ds {
            for node in graph.nodes(m, d) {
                if include(node) {
                    w.before[node.0] += p.failure_penalty * s;
                    if w.atlas {
                        w.after[node.0] += p.failure_penalty * s;
                    }
                }
            }
        }
    }
}

/// β of a node from its before-projection counts (Sec. V-B.1(b)): with samples and an atlas,
/// invalid / all before projection; samples but no atlas → 0; an atlas but no samples → 1;
/// neither → unchanged (`None`).
pub fn beta_of(before: Option<&[u32; 5]>, has_atlas: bool) -> Option<f64> {
    match before {
        Some(n) if n.iter().sum::<u32>() > 0 => {
            if !has_atlas {
                return Some(0.0);
            }
            let all: u32 = n.iter().sum();
            Some((all - n[SampleStatus::Valid as usize]) as f64 / all as f64)
        }
        _ if has_atlas => Some(1.0),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_edge_cases() {
        assert_eq!(beta_of(None, false), None);
        assert_eq!(beta_of(None, true), Some(1.0));
        assert_eq!(beta_of(Some(&[3, 1, 0, 4, 0]), false), Some(0.0));
        assert_eq!(beta_of(Some(&[2, 1, 1, 4, 0]), true), Some(0.75));
        assert_eq!(beta_of(Some(&[0; 5]), true), Some(1.0));
    }

    #[test]
    fn tunables_are_set_by_name_and_checked() {
        let mut p = RepMapParams::default();
        p.set("max_goals", 7.0).unwrap();
        p.set("failure_penalty", 0.5).unwrap();
        p.set("branch_aware", 0.0).unwrap();
        assert_eq!(
            (p.max_goals, p.failure_penalty, p.branch_aware),
            (7, 0.5, false)
        );
        assert_eq!(p.get("max_goals"), Some(7.0));
        assert_eq!(p.get("branch_aware"), Some(0.0));
        assert_eq!(p.get("nope"), None);
        let before = p.clone();
        for (name, value) in [
            ("max_goals", 2.5),
            ("max_goals", -1.0),
            ("p_small", f64::NAN),
            ("p_large", f64::INFINITY),
            ("sample_ratio", 1.5),
            ("branch_aware", 0.5),
            ("budget_start", 0.0),
            ("budget_start", 1.5),
        ] {
            let e = p.set(name, value).unwrap_err();
            assert!(
                matches!(e, ParamError::Invalid { .. }),
                "{name} = {value}: {e}"
            );
        }
        let e = p.set("max_goalz", 1.0).unwrap_err();
        assert!(e.to_string().contains("max_goals"), "{e}");
        assert_eq!(p, before, "a refused value changed the tunables");
        // Every tunable is reachable by name, and reads back as set.
        for (name, value) in RepMapParams::default().table() {
            p.set(&name, value).unwrap();
            assert_eq!(p.get(&name), Some(value), "{name}");
        }
    }

    #[test]
    fn two_part_weight_mixes_by_beta() {
        let mut w = NodeWeights::new(2, true);
        w.before[0] = 10.0;
        w.after[0] = 2.0;
        w.set_beta(NodeId(0), 0.25);
        assert!((w.get(NodeId(0)) - (0.75 * 10.0 + 0.25 * 2.0)).abs() < 1e-12);
        w.clear(NodeId(0));
        assert_eq!(w.get(NodeId(0)), 0.0);
        assert_eq!(w.get(NodeId(1)), 0.0);
    }
}
