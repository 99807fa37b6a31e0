//! Task planners (paper Sec. V and VI): they choose which manifolds to plan in and learn from
//! every motion. One trait, [`TaskPlanner`], and one attempt loop, [`solve`], shared by all six:
//! `mtg`, `alef`, `repmap`, `repmap-dynamic`, `repmap-atlas`, `repmap-atlas-dynamic`.
//! [`by_name`] is the one table of names.

mod alef;
mod mtg;
mod repmap;
mod solve;

pub use alef::{Alef, AlefParams};
pub use mtg::{Mtg, MtgParams};
pub use solve::close;

pub use solve::{
    motion_failure, motion_seed, path_length, solve, solve_with, LoopKind, MotionBackend, Segment,
    SolveOptions, TimeSplit, TrialResult, WorldMotion, MIN_TASK_SHARE,
};

use serde::{Deserialize, Serialize};

use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::gmm::Gmm;
use crate::motion::{Guidance, MotionResult, SpaceKind};
use crate::repmap::RepMapParams;

/// The six planners, in the order of the paper's Table I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PlannerKind {
    /// Multi-modal task graph (baseline, paper Sec. VI).
    Mtg,
    /// ALEF (baseline).
    Alef,
    /// FoliatedRepMap.
    RepMap,
    /// FoliatedRepMap with the dynamic roadmap (sub-roadmap around start and goal).
    RepMapDynamic,
    /// FoliatedRepMap planning on AtlasStateSpace.
    RepMapAtlas,
    /// FoliatedRepMap with both.
    RepMapAtlasDynamic,
}

impl PlannerKind {
    /// All six, in Table I's order.
    pub const ALL: [PlannerKind; 6] = [
        PlannerKind::Mtg,
        PlannerKind::Alef,
        PlannerKind::RepMap,
        PlannerKind::RepMapDynamic,
        PlannerKind::RepMapAtlas,
        PlannerKind::RepMapAtlasDynamic,
    ];

    /// The name used by the CLI and in benchmark logs.
    pub fn as_str(self) -> &'static str {
        match self {
            PlannerKind::Mtg => "mtg",
            PlannerKind::Alef => "alef",
            PlannerKind::RepMap => "repmap",
            PlannerKind::RepMapDynamic => "repmap-dynamic",
            PlannerKind::RepMapAtlas => "repmap-atlas",
            PlannerKind::RepMapAtlasDynamic => "repmap-atlas-dynamic",
        }
    }

    /// The planner of a name.
    ///
    /// # Errors
    /// [`PlannerError::Unknown`] for a name that is none of [`PLANNERS`].
    pub fn parse(name: &str) -> Result<PlannerKind, PlannerError> {
        PlannerKind::ALL
            .into_iter()
            .find(|k| k.as_str() == name)
            .ok_or_else(|| PlannerError::Unknown(name.to_owned()))
    }

    /// Whether it is a FoliatedRepMap variant (and needs the robot's GMM).
    pub fn needs_gmm(self) -> bool {
        !matches!(self, PlannerKind::Mtg | PlannerKind::Alef)
    }

    /// Whether it plans on AtlasStateSpace.
    pub fn atlas(self) -> bool {
        matches!(
            self,
            PlannerKind::RepMapAtlas | PlannerKind::RepMapAtlasDynamic
        )
    }

    /// Whether it uses the dynamic roadmap.
    pub fn dynamic(self) -> bool {
        matches!(
            self,
            PlannerKind::RepMapDynamic | PlannerKind::RepMapAtlasDynamic
        )
    }
}

impl std::fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The six planner names, in the order of the paper's Table I.
pub const PLANNERS: [&str; 6] = [
    "mtg",
    "alef",
    "repmap",
    "repmap-dynamic",
    "repmap-atlas",
    "repmap-atlas-dynamic",
];

/// One goal of a motion task: a configuration and the intersection it lies on.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskGoal {
    /// Goal configuration (an intersection or the problem's goal).
    pub q: Vec<f64>,
    /// Intersection the goal lies on (`None` = the problem's goal).
    pub exit: Option<usize>,
}

/// One motion task: plan in `manifold` from `start` to any of `goals` with `guidance`. The goal
/// reached decides the next manifold (`reference/implementation-facts.md`, "A motion task has
/// many goals").
#[derive(Debug, Clone, PartialEq)]
pub struct MotionTask {
    /// The manifold.
    pub manifold: ManifoldId,
    /// Start configuration (the problem's start or an intersection).
    pub start: Vec<f64>,
    /// Intersection the task starts from (`None` = the problem's start).
    pub entry: Option<usize>,
    /// Goals, at least one; the first reached ends the task.
    pub goals: Vec<TaskGoal>,
    /// Where samples come from.
    pub guidance: Guidance,
    /// The constrained space to plan in.
    pub space: SpaceKind,
    /// FoliatedRepMap: the node ids of the task's node sequence (empty for the baselines).
    pub nodes: Vec<crate::repmap::NodeId>,
    /// The share of the motion-time limit this task may use, in (0, 1]: 1 = the whole limit (the
    /// paper, and the baselines); FoliatedRepMap gives less to a manifold's first tries
    /// ([`RepMapParams::budget_start`](crate::repmap::RepMapParams::budget_start)).
    pub budget: f64,
}

impl MotionTask {
    /// The goal configurations, in order.
    pub fn goal_configurations(&self) -> impl Iterator<Item = &[f64]> {
        self.goals.iter().map(|g| g.q.as_slice())
    }

    /// The intersection of the goal `result` reached (`None`: the problem's goal, or not solved).
    pub fn reached_exit(&self, result: &MotionResult) -> Option<usize> {
        result
            .goal_index
            .and_then(|i| self.goals.get(i))
            .and_then(|g| g.exit)
    }
}

/// Chooses which manifolds to plan in, and learns from every attempt. Implementors own only their
/// experience (graph, weights, atlases); time limits and attempts belong to [`solve`].
pub trait TaskPlanner {
    /// Name used by the CLI and in benchmark logs, e.g. `"repmap-atlas-dynamic"`.
    fn name(&self) -> &'static str;
    /// Forgets all experience; called before each new start/goal query (unless experience is
    /// kept across queries).
    fn reset(&mut self, problem: &Problem);
    /// The motion tasks from `start` to `goal`, in order, each with one goal; empty when no lead
    /// exists. Used by the whole-lead loop ([`LoopKind::Lead`]).
    fn lead(&mut self, start: &Endpoint, goal: &Endpoint) -> Vec<MotionTask>;
    /// The next motion task from `current` (reached through intersection `entry`, `None` at the
    /// query's start) toward `goal`, with every candidate intersection as a goal; `None` when no
    /// lead exists. Used by the authors' loop ([`LoopKind::Authors`]).
    fn next_task(
        &mut self,
        current: &Endpoint,
        entry: Option<usize>,
        goal: &Endpoint,
    ) -> Option<MotionTask>;
    /// Learns from one planned motion task, whether it succeeded or not.
    fn update(&mut self, task: &MotionTask, result: &MotionResult);
    /// Nodes (or manifolds) of the roadmap in use and in all, for the benchmark's "roadmap size".
    fn roadmap_size(&self) -> (usize, usize);
    /// The query's deadline ([`solve`] sets it before each query, `None` = none): a planner whose
    /// [`TaskPlanner::lead`] or [`TaskPlanner::next_task`] can search for long gives up at it
    /// (returns no task). The default ignores it, for planners whose search is short.
    fn set_deadline(&mut self, _deadline: Option<std::time::Instant>) {}
}

/// Errors of planner construction.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// The name is none of [`PLANNERS`].
    #[error("unknown planner `{0}` (expected one of mtg, alef, repmap, repmap-dynamic, repmap-atlas, repmap-atlas-dynamic)")]
    Unknown(String),
    /// A FoliatedRepMap planner needs a GMM of the same robot and joints.
    #[error("planner `{planner}` needs a GMM for robot `{robot}`: {message}")]
    Gmm {
        /// The planner.
        planner: String,
        /// The problem's robot.
        robot: String,
        /// What is wrong.
        message: String,
    },
}

/// Builds a planner by name for `problem` ([`PlannerKind::parse`], then [`build`]).
pub fn by_name(
    name: &str,
    problem: &Problem,
    gmm: Option<&Gmm>,
    params: &RepMapParams,
) -> Result<Box<dyn TaskPlanner>, PlannerError> {
    build(PlannerKind::parse(name)?, problem, gmm, params)
}

/// Builds a planner for `problem`. FoliatedRepMap variants need `gmm`, of the problem's joints;
/// MTG and ALEF take their default parameters ([`Mtg::new`] and [`Alef::new`] take others).
pub fn build(
    kind: PlannerKind,
    problem: &Problem,
    gmm: Option<&Gmm>,
    params: &RepMapParams,
) -> Result<Box<dyn TaskPlanner>, PlannerError> {
    if !kind.needs_gmm() {
        return Ok(match kind {
            PlannerKind::Alef => Box::new(Alef::new(problem, AlefParams::default())),
            _ => Box::new(Mtg::new(problem, MtgParams::default())),
        });
    }
    let gmm_error = |message: String| PlannerError::Gmm {
        planner: kind.as_str().into(),
        robot: problem.robot.clone(),
        message,
    };
    let g = gmm.ok_or_else(|| gmm_error("none given".into()))?;
    if g.joints != problem.joints {
        return Err(gmm_error(format!(
            "the GMM is for `{}` with joints {:?}",
            g.robot, g.joints
        )));
    }
    Ok(Box::new(repmap::RepMap::new(kind, problem, g, params)))
}

/// Cuts a sequence of manifolds joined by intersections into motion tasks.
pub(crate) fn tasks_from_route(
    problem: &Problem,
    start: &Endpoint,
    goal: &Endpoint,
    route: &[(ManifoldId, Option<usize>)],
) -> Vec<MotionTask> {
    // route[i] = (manifold, intersection crossed to enter it); route[0] has None.
    let mut out = Vec::new();
    for (i, (m, entry)) in route.iter().enumerate() {
        let exit = route.get(i + 1).and_then(|r| r.1);
        let s = entry.map_or(start.q.clone(), |x| problem.intersections[x].q.clone());
        let g = exit.map_or(goal.q.clone(), |x| problem.intersections[x].q.clone());
        out.push(MotionTask {
            manifold: *m,
            start: s,
            entry: *entry,
            goals: vec![TaskGoal { q: g, exit }],
            guidance: Guidance::default(),
            space: SpaceKind::Projected,
            nodes: Vec::new(),
            budget: 1.0,
        });
    }
    out
}
