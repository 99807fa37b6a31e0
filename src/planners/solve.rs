//! The attempt loop shared by all task planners (`reference/implementation-facts.md`, "Outer
//! loop"). Two loops, chosen by [`SolveOptions::loop_kind`]:
//!
//! - [`LoopKind::Authors`] (default, the authors' framework): one attempt is one motion task. The
//!   planner's [`TaskPlanner::next_task`] gives a task from the manifold reached so far with every
//!   candidate intersection as a goal; the goal reached decides the next manifold; a failure drops
//!   the partial solution and continues from the query's start. `max_attempts` counts motion tasks.
//! - [`LoopKind::Lead`]: one attempt is one whole lead of single-goal motion tasks, planned in order
//!   until the first failure.
//!
//! Either way the planner learns from every motion result, and the query's time limit bounds
//! every motion task (the remaining time caps its limit), so a query ends within its limit plus
//! one check interval of the motion planner.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::{MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::motion::{
    plan_in_manifold, ConstraintSpec, MotionOptions, MotionRequest, MotionResult, Outcome,
};
use crate::world::World;

/// Which attempt loop [`solve`] runs (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LoopKind {
    /// One multi-goal motion task per attempt, the lead regenerated from the manifold reached
    /// (the authors' framework).
    #[default]
    Authors,
    /// One whole lead of single-goal motion tasks per attempt.
    Lead,
}

impl LoopKind {
    /// `authors` or `lead`, as on the command line and in benchmark logs.
    pub fn as_str(self) -> &'static str {
        match self {
            LoopKind::Authors => "authors",
            LoopKind::Lead => "lead",
        }
    }

    /// Parses `authors` or `lead`.
    pub fn parse(s: &str) -> Option<LoopKind> {
        match s {
            "authors" => Some(LoopKind::Authors),
            "lead" => Some(LoopKind::Lead),
            _ => None,
        }
    }
}

/// Limits and seed of one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolveOptions {
    /// Attempts per query: motion tasks with [`LoopKind::Authors`], leads with
    /// [`LoopKind::Lead`]. Default 50 (reference code).
    pub max_attempts: usize,
    /// Time limit of one motion task (s). Default 1.0 (reference code).
    pub motion_time: f64,
    /// Time limit of the whole query (s); none by default (the paper had none).
    pub query_time: Option<f64>,
    /// Seed of every motion query of the trial.
    pub seed: u64,
    /// Motion planner tunables.
    pub motion: MotionOptions,
    /// The attempt loop. Default [`LoopKind::Authors`].
    #[serde(rename = "loop")]
    pub loop_kind: LoopKind,
    /// Reuse solved motions: after a restart, a motion task from an entry this query has already
    /// left through one of the task's goals takes that earlier path again instead of planning,
    /// and does not count as an attempt. Default off: the authors' loop, which plans every motion
    /// task again. Measured on UR5 navigate_maze (50 trials, the six planners side by side, on
    /// against off): FoliatedRepMap within one or two trials either way, MTG 92 against 90 %,
    /// ALEF 98 against 94 %.
    pub reuse_motions: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            max_attempts: 50,
            motion_time: 1.0,
            query_time: None,
            seed: 0,
            motion: MotionOptions::default(),
            loop_kind: LoopKind::default(),
            reuse_motions: false,
        }
    }
}

/// One segment of a solution: a path inside one manifold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// The manifold.
    pub manifold: ManifoldId,
    /// Its constraint (`None` = the robot is free, the object placed).
    pub constraint: Option<ConstraintSpec>,
    /// Waypoints (joint order of the problem).
    pub waypoints: Vec<Vec<f64>>,
}

/// Where the time of a query went (s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TimeSplit {
    /// Computing leads (incl. guidance).
    pub lead_s: f64,
    /// Motion planning.
    pub motion_s: f64,
    /// Planner updates.
    pub update_s: f64,
}

/// The outcome of one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Whether a verified solution was found.
    pub success: bool,
    /// Wall clock from the start of the query to success or giving up (s).
    pub planning_time_s: f64,
    /// Sum of joint-space segment lengths (rad), 0 on failure.
    pub solution_length: f64,
    /// Attempts made: motion tasks planned (and dead ends met) with the authors' loop, leads with the whole-lead loop.
    pub attempts: usize,
    /// Motion tasks planned.
    pub motion_tasks: usize,
    /// Motion tasks answered by a path solved earlier in the query
    /// ([`SolveOptions::reuse_motions`]); not counted in `motion_tasks`.
    #[serde(default)]
    pub reused_motions: usize,
    /// The time split.
    pub time: TimeSplit,
    /// Roadmap nodes in use at the end / in all.
    pub roadmap_used: usize,
    /// All roadmap nodes.
    pub roadmap_total: usize,
    /// Samples drawn by all motion queries.
    pub samples: usize,
    /// Why the query failed, if it did.
    pub failure: Option<String>,
    /// The solution's segments (empty on failure).
    pub segments: Vec<Segment>,
}

/// A motion result that failed for `reason` (nothing sampled).
pub fn motion_failure(reason: String) -> MotionResult {
    MotionResult {
        outcome: Outcome::PathRejected { reason },
        path: Vec::new(),
        goal_index: None,
        length: 0.0,
        time_s: 0.0,
        samples: Default::default(),
        draws: Default::default(),
        charts_usable: Vec::new(),
        atlas_charts: 0,
        tree_states: 0,
    }
}

/// Plans the motion tasks of the attempt loop: the one-manifold planner behind [`solve_with`].
/// [`WorldMotion`] plans in our FCL world with OMPL; the C ABI (`include/foliated.h`) plans with
/// an application's own constraints and collision checker.
pub trait MotionBackend {
    /// Plans `task` (motion task `index` of its lead) within `opts.motion_time`, seeded with
    /// `seed` ([`motion_seed`]). Never panics: every failure is a [`MotionResult`] that is not solved.
    fn plan(
        &mut self,
        problem: &Problem,
        task: &MotionTask,
        opts: &SolveOptions,
        seed: u64,
        index: usize,
    ) -> MotionResult;

    /// Whether the backend asked the query to end now (an application's termination condition,
    /// seen inside its motion callback); the loop then starts no further motion task. Default: never.
    fn stopped(&self) -> bool {
        false
    }
}

/// The motion backend of our own world: OMPL's constrained spaces over FCL collision checking.
pub struct WorldMotion<'a>(pub &'a mut World);

impl MotionBackend for WorldMotion<'_> {
    fn plan(
        &mut self,
        problem: &Problem,
        task: &MotionTask,
        opts: &SolveOptions,
        seed: u64,
        index: usize,
    ) -> MotionResult {
        plan_task(self.0, problem, task, opts, seed, index)
    }
}

/// The seed of motion task `index` of attempt `attempt` of a query seeded with `seed`.
pub fn motion_seed(seed: u64, attempt: usize, index: usize) -> u64 {
    seed.wrapping_mul(1_000_003)
        .wrapping_add((attempt * 64 + index) as u64)
}

/// Solves one query with `planner`, whose experience is reset first unless `keep_experience`.
/// `world` must hold the problem's scene.
pub fn solve(
    world: &mut World,
    problem: &Problem,
    planner: &mut dyn TaskPlanner,
    start: &Endpoint,
    goal: &Endpoint,
    opts: &SolveOptions,
    keep_experience: bool,
) -> TrialResult {
    let mut backend = WorldMotion(world);
    solve_with(
        &mut backend,
        problem,
        planner,
        start,
        goal,
        opts,
        keep_experience,
    )
}

/// [`solve`] with any motion backend.
pub fn solve_with(
    backend: &mut dyn MotionBackend,
    problem: &Problem,
    planner: &mut dyn TaskPlanner,
    start: &Endpoint,
    goal: &Endpoint,
    opts: &SolveOptions,
    keep_experience: bool,
) -> TrialResult {
    let started = Instant::now();
    if !keep_experience {
        planner.reset(problem);
    }
    planner.set_deadline(
        opts.query_time
            .and_then(|q| Duration::try_from_secs_f64(q).ok())
            .and_then(|q| started.checked_add(q)),
    );
    let mut run = Run {
        backend,
        problem,
        opts,
        started,
        solved: HashMap::new(),
        result: TrialResult {
            success: false,
            planning_time_s: 0.0,
            solution_length: 0.0,
            attempts: 0,
            motion_tasks: 0,
            reused_motions: 0,
            time: TimeSplit::default(),
            roadmap_used: 0,
            roadmap_total: 0,
            samples: 0,
            failure: None,
            segments: Vec::new(),
        },
    };
    let segments = match opts.loop_kind {
        LoopKind::Authors => run.authors(planner, start, goal),
        LoopKind::Lead => run.whole_leads(planner, start, goal),
    };
    let mut result = run.result;
    if let Some(segments) = segments {
        result.success = true;
        result.failure = None;
        result.solution_length = segments.iter().map(|s| path_length(&s.waypoints)).sum();
        result.segments = segments;
    }
    let (used, total) = planner.roadmap_size();
    result.roadmap_used = used;
    result.roadmap_total = total;
    result.planning_time_s = started.elapsed().as_secs_f64();
    result
}

/// Shortest motion time limit worth starting (s): below it the query's limit is treated as spent.
const MIN_MOTION_TIME: f64 = 1e-3;

/// Shortest time (s) a planner's share of the motion-time limit ([`MotionTask::budget`]) gives a
/// motion task, unless the limit itself is shorter. Below it even a motion task with a path
/// rarely ends: Fetch's feasible transports take up to 70 ms. Measured on the Fetch hard set
/// with a 0.05 s motion limit, without this floor (first tries of 6 ms): FoliatedRepMap 67–77 %
/// against 80–97 % with the whole limit.
pub const MIN_TASK_SHARE: f64 = 0.05;

/// A motion solved in a query: the exit it reached (`None`: the query's goal) and its path.
type SolvedMotion = (Option<usize>, Vec<Vec<f64>>);

/// The state of one query's attempt loop.
struct Run<'a> {
    backend: &'a mut dyn MotionBackend,
    problem: &'a Problem,
    opts: &'a SolveOptions,
    started: Instant,
    /// Paths solved in this query, by (manifold, entry intersection): the exit reached and the
    /// path ([`SolveOptions::reuse_motions`]).
    solved: HashMap<(ManifoldId, Option<usize>), Vec<SolvedMotion>>,
    result: TrialResult,
}

impl Run<'_> {
    /// The time limit of the next motion task: the motion limit, capped by what is left of the
    /// query's limit; `None` when the query's limit is spent.
    fn motion_limit(&self) -> Option<f64> {
        let left = self
            .opts
            .query_time
            .map_or(f64::INFINITY, |q| q - self.started.elapsed().as_secs_f64());
        let limit = self.opts.motion_time.min(left);
        (limit >= MIN_MOTION_TIME && !self.backend.stopped()).then_some(limit)
    }

    /// Why [`Run::motion_limit`] said no: the backend stopped the query, or its time limit is spent.
    fn limit_failure(&self) -> String {
        if self.backend.stopped() {
            "stopped by the motion backend (termination condition)".into()
        } else {
            "query time limit".into()
        }
    }

    /// Plans one motion task within `limit` and lets the planner learn from it.
    fn plan(
        &mut self,
        planner: &mut dyn TaskPlanner,
        task: &MotionTask,
        limit: f64,
        seed: u64,
        index: usize,
    ) -> MotionResult {
        // The planner's share of the motion limit, never below MIN_TASK_SHARE (or the whole limit).
        let floor = MIN_TASK_SHARE.min(self.opts.motion_time);
        let share = (self.opts.motion_time * task.budget.clamp(0.0, 1.0)).max(floor);
        let limit = limit.min(share.max(MIN_MOTION_TIME));
        let opts = SolveOptions {
            motion_time: limit,
            ..self.opts.clone()
        };
        let t = Instant::now();
        let r = match task.goals.iter().position(|g| close(&g.q, &task.start)) {
            // A goal at the start (an intersection chained on the same IK solution): reached as is.
            Some(i) => MotionResult {
                outcome: Outcome::Solved,
                path: vec![task.start.clone(), task.goals[i].q.clone()],
                goal_index: Some(i),
                ..motion_failure(String::new())
            },
            None => self.backend.plan(self.problem, task, &opts, seed, index),
        };
        self.result.time.motion_s += t.elapsed().as_secs_f64();
        if std::env::var_os("FOLIATED_TRACE").is_some() {
            eprintln!(
                "attempt {} task {index} {:?} (intersection {:?} -> {} goal(s) {:?}): {:?} in {:.3} s ({:.3} s wall), goal {:?}, {} samples {:?}",
                self.result.attempts - 1,
                task.manifold,
                task.entry,
                task.goals.len(),
                task.goals.iter().take(8).map(|g| g.exit).collect::<Vec<_>>(),
                r.outcome,
                r.time_s,
                t.elapsed().as_secs_f64(),
                r.goal_index,
                r.samples.len(),
                r.samples.counts().last
            );
        }
        self.result.motion_tasks += 1;
        self.result.samples += r.samples.counts().samples();
        // Learn from it, unless the query's time is spent: a query ends within its limit, and
        // its experience is only kept by `keep_experience` (C ABI, bench of one robot's queries).
        if self.motion_limit().is_some() {
            let t = Instant::now();
            planner.update(task, &r);
            self.result.time.update_s += t.elapsed().as_secs_f64();
        }
        r
    }

    fn failed(&mut self, task: &MotionTask, r: &MotionResult) {
        self.result.failure = Some(match &r.outcome {
            Outcome::PathRejected { reason } => reason.clone(),
            _ => format!(
                "motion task {} in {} timed out",
                self.result.motion_tasks - 1,
                self.problem.manifold_name(task.manifold)
            ),
        });
    }

    /// A path solved earlier in this query for `task` ([`SolveOptions::reuse_motions`]): the
    /// index of the task's goal it reached and the path. None when reuse is off, or when `chain`
    /// (the manifolds and entries of the partial solution) already holds the task's: reused paths
    /// alone could otherwise go round a cycle without planning.
    fn reusable(
        &self,
        task: &MotionTask,
        chain: &[(ManifoldId, Option<usize>)],
    ) -> Option<(usize, Vec<Vec<f64>>)> {
        if !self.opts.reuse_motions || chain.contains(&(task.manifold, task.entry)) {
            return None;
        }
        let paths = self.solved.get(&(task.manifold, task.entry))?;
        task.goals.iter().enumerate().find_map(|(i, g)| {
            paths
                .iter()
                .find(|(exit, _)| *exit == g.exit)
                .map(|(_, path)| (i, path.clone()))
        })
    }

    /// Answers `task` with a path solved earlier (see [`Run::reusable`]), or plans it.
    fn reuse_or_plan(
        &mut self,
        planner: &mut dyn TaskPlanner,
        task: &MotionTask,
        chain: &[(ManifoldId, Option<usize>)],
        (limit, seed, index): (f64, u64, usize),
    ) -> (MotionResult, bool) {
        if let Some((i, path)) = self.reusable(task, chain) {
            self.result.reused_motions += 1;
            if std::env::var_os("FOLIATED_TRACE").is_some() {
                eprintln!(
                    "reused task {index} {:?} (intersection {:?} -> goal {:?})",
                    task.manifold, task.entry, task.goals[i].exit
                );
            }
            let r = MotionResult {
                outcome: Outcome::Solved,
                path,
                goal_index: Some(i),
                ..motion_failure(String::new())
            };
            return (r, true);
        }
        let r = self.plan(planner, task, limit, seed, index);
        if r.solved() && self.opts.reuse_motions {
            if let Some(reached) = r.goal_index.and_then(|i| task.goals.get(i)) {
                let paths = self.solved.entry((task.manifold, task.entry)).or_default();
                if !paths.iter().any(|(exit, _)| *exit == reached.exit) {
                    paths.push((reached.exit, r.path.clone()));
                }
            }
        }
        (r, false)
    }

    /// [`LoopKind::Authors`]: the solution's segments, or `None` (the failure is in the result).
    /// An attempt is a motion task planned (or a dead end met); a reused motion is none.
    fn authors(
        &mut self,
        planner: &mut dyn TaskPlanner,
        start: &Endpoint,
        goal: &Endpoint,
    ) -> Option<Vec<Segment>> {
        let mut current = start.clone();
        let mut entry: Option<usize> = None;
        let mut segments: Vec<Segment> = Vec::new();
        let mut chain: Vec<(ManifoldId, Option<usize>)> = Vec::new();
        let mut attempt = 0;
        while attempt < self.opts.max_attempts {
            let Some(limit) = self.motion_limit() else {
                self.result.failure = Some(self.limit_failure());
                return None;
            };
            self.result.attempts = attempt + 1;
            let t = Instant::now();
            let task = planner.next_task(&current, entry, goal);
            self.result.time.lead_s += t.elapsed().as_secs_f64();
            let Some(task) = task else {
                if self.motion_limit().is_none() {
                    // The planner gave up its search at the query's deadline.
                    self.result.failure = Some(self.limit_failure());
                    return None;
                }
                if entry.is_none() {
                    self.result.failure =
                        Some("no lead from the start to the goal manifold".into());
                    return None;
                }
                // A dead end after an intersection: start over, as after a failed motion.
                self.result.failure = Some(format!(
                    "no lead from manifold {} to the goal manifold",
                    self.problem.manifold_name(current.manifold)
                ));
                (current, entry) = (start.clone(), None);
                segments.clear();
                chain.clear();
                attempt += 1;
                continue;
            };
            // What is left after computing the task (a roadmap search and its guidance).
            let Some(limit) = self.motion_limit().map(|l| l.min(limit)) else {
                self.result.failure = Some(self.limit_failure());
                return None;
            };
            let seed = motion_seed(self.opts.seed, attempt, 0);
            let (r, reused) =
                self.reuse_or_plan(planner, &task, &chain, (limit, seed, segments.len()));
            if !reused {
                attempt += 1;
            }
            if !r.solved() {
                self.failed(&task, &r);
                (current, entry) = (start.clone(), None);
                segments.clear();
                chain.clear();
                continue;
            }
            let reached = r.goal_index.and_then(|i| task.goals.get(i));
            let Some(reached) = reached else {
                self.result.failure = Some(format!(
                    "motion task {} reported goal {:?} of {}",
                    self.result.motion_tasks - 1,
                    r.goal_index,
                    task.goals.len()
                ));
                (current, entry) = (start.clone(), None);
                segments.clear();
                chain.clear();
                continue;
            };
            let exit = reached.exit;
            chain.push((task.manifold, task.entry));
            segments.push(Segment {
                manifold: task.manifold,
                constraint: self.problem.constraint(task.manifold),
                waypoints: r.path,
            });
            match exit {
                None => return Some(segments),
                Some(x) => {
                    let i = &self.problem.intersections[x];
                    let next = if i.a == task.manifold { i.b } else { i.a };
                    current = Endpoint {
                        manifold: next,
                        q: i.q.clone(),
                    };
                    entry = Some(x);
                }
            }
        }
        if self.result.failure.is_none() {
            self.result.failure = Some("no attempts".into());
        }
        None
    }

    /// [`LoopKind::Lead`]: the solution's segments, or `None` (the failure is in the result).
    fn whole_leads(
        &mut self,
        planner: &mut dyn TaskPlanner,
        start: &Endpoint,
        goal: &Endpoint,
    ) -> Option<Vec<Segment>> {
        for attempt in 0..self.opts.max_attempts {
            if self.motion_limit().is_none() {
                self.result.failure = Some(self.limit_failure());
                return None;
            }
            self.result.attempts = attempt + 1;
            let t = Instant::now();
            let tasks = planner.lead(start, goal);
            self.result.time.lead_s += t.elapsed().as_secs_f64();
            if tasks.is_empty() {
                self.result.failure = Some(if self.motion_limit().is_none() {
                    self.limit_failure()
                } else {
                    "no lead from the start to the goal manifold".into()
                });
                return None;
            }
            let mut segments = Vec::new();
            let mut chain = Vec::new();
            for (i, task) in tasks.iter().enumerate() {
                let Some(limit) = self.motion_limit() else {
                    self.result.failure = Some(self.limit_failure());
                    return None;
                };
                let seed = motion_seed(self.opts.seed, attempt, i);
                let (r, _) = self.reuse_or_plan(planner, task, &chain, (limit, seed, i));
                if !r.solved() {
                    self.failed(task, &r);
                    break;
                }
                chain.push((task.manifold, task.entry));
                segments.push(Segment {
                    manifold: task.manifold,
                    constraint: self.problem.constraint(task.manifold),
                    waypoints: r.path,
                });
            }
            if segments.len() == tasks.len() {
                return Some(segments);
            }
        }
        if self.result.failure.is_none() {
            self.result.failure = Some("no attempts".into());
        }
        None
    }
}

fn plan_task(
    world: &mut World,
    problem: &Problem,
    task: &MotionTask,
    opts: &SolveOptions,
    seed: u64,
    index: usize,
) -> MotionResult {
    if let Err(e) = problem.prepare_world(world, task.manifold) {
        return motion_failure(e.to_string());
    }
    let request = MotionRequest {
        constraint: problem.constraint(task.manifold),
        start: task.start.clone(),
        goals: task.goals.iter().map(|g| g.q.clone()).collect(),
        space: task.space,
        time_limit: opts.motion_time,
        seed,
        guidance: task.guidance.clone(),
        options: opts.motion,
    };
    match plan_in_manifold(world, &request) {
        Ok(r) => r,
        Err(e) => motion_failure(format!(
            "motion task {index} in {}: {e}",
            problem.manifold_name(task.manifold)
        )),
    }
}

pub use crate::joint_space::{close, path_length};
