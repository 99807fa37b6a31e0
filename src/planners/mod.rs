//! Task planners (paper Sec. V and VI): they choose which manifolds to plan in and learn from
//! every motion. One trait, [`TaskPlanner`], and one attempt loop, [`solve`], shared by all six:
//! `mtg`, `alef`, `repmap`, `repmap-dynamic`, `repmap-atlas`, `repmap-atlas-dynamic`.
//! [`by_name`] is the one table of names.

mod alef;
mod mtg;
mod repmap;
mod solve;

pub use solve::close;

pub use solve::{
    motion_failure, motion_seed, path_length, solve, solve_with, verification_error,
    verify_solution, LoopKind, MotionBackend, Segment, SolveOptions, TimeSplit, TrialResult,
    WorldMotion, MIN_TASK_SHARE, VERIFY_STEP, VERIFY_TOLERANCE,
};

use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::gmm::Gmm;
use crate::motion::{Guidance, MotionResult, SpaceKind};
use crate::repmap::RepMapParams;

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
    pub nodes: Vec<usize>,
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

/// Builds a planner by name for `problem`. FoliatedRepMap variants need `gmm`.
pub fn by_name(
    name: &str,
    problem: &Problem,
    gmm: Option<&Gmm>,
    params: &RepMapParams,
) -> Result<Box<dyn TaskPlanner>, PlannerError> {
    let need_gmm = || -> Result<&Gmm, PlannerError> {
        let g = gmm.ok_or_else(|| PlannerError::Gmm {
            planner: name.into(),
            robot: problem.robot.clone(),
            message: "none given".into(),
        })?;
        if g.joints != problem.joints {
            return Err(PlannerError::Gmm {
                planner: name.into(),
                robot: problem.robot.clone(),
                message: format!("the GMM is for `{}` with joints {:?}", g.robot, g.joints),
            });
        }
        Ok(g)
    };
    Ok(match name {
        "mtg" => Box::new(mtg::Mtg::new(problem)),
        "alef" => Box::new(alef::Alef::new(problem)),
        "repmap" => Box::new(repmap::RepMap::new(
            "repmap",
            problem,
            need_gmm()?,
            params,
            false,
            false,
        )),
        "repmap-dynamic" => Box::new(repmap::RepMap::new(
            "repmap-dynamic",
            problem,
            need_gmm()?,
            params,
            false,
            true,
        )),
        "repmap-atlas" => Box::new(repmap::RepMap::new(
            "repmap-atlas",
            problem,
            need_gmm()?,
            params,
            true,
            false,
        )),
        "repmap-atlas-dynamic" => Box::new(repmap::RepMap::new(
            "repmap-atlas-dynamic",
            problem,
            need_gmm()?,
            params,
            true,
            true,
        )),
        other => return Err(PlannerError::Unknown(other.into())),
    })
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
