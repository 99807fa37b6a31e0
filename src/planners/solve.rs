//! The attempt loop shared by all task planners (`reference/implementation-facts.md`, "Outer
//! loop"): per query up to `max_attempts` attempts; each asks for a lead, plans its motion tasks
//! in order, and updates the planner with every motion result; the first failure ends the attempt.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{MotionTask, TaskPlanner};
use crate::foliation::{Endpoint, ManifoldId, Problem};
use crate::motion::{
    plan_in_manifold, ConstraintSpec, MotionOptions, MotionRequest, MotionResult, Outcome,
};
use crate::world::{Validity, World, WorldError};

/// Limits and seed of one query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolveOptions {
    /// Attempts (leads) per query. Default 50 (reference code).
    pub max_attempts: usize,
    /// Time limit of one motion task (s). Default 1.0 (reference code).
    pub motion_time: f64,
    /// Time limit of the whole query (s); none by default (the paper had none).
    pub query_time: Option<f64>,
    /// Seed of every motion query of the trial.
    pub seed: u64,
    /// Motion planner tunables.
    pub motion: MotionOptions,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            max_attempts: 50,
            motion_time: 1.0,
            query_time: None,
            seed: 0,
            motion: MotionOptions::default(),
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
    /// Leads tried.
    pub attempts: usize,
    /// Motion tasks planned.
    pub motion_tasks: usize,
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
    let mut time = TimeSplit::default();
    let mut result = TrialResult {
        success: false,
        planning_time_s: 0.0,
        solution_length: 0.0,
        attempts: 0,
        motion_tasks: 0,
        time,
        roadmap_used: 0,
        roadmap_total: 0,
        samples: 0,
        failure: None,
        segments: Vec::new(),
    };
    let out_of_time = |t: &Instant| {
        opts.query_time
            .is_some_and(|q| t.elapsed().as_secs_f64() > q)
    };
    for attempt in 0..opts.max_attempts {
        if out_of_time(&started) {
            result.failure = Some("query time limit".into());
            break;
        }
        result.attempts = attempt + 1;
        let t = Instant::now();
        let tasks = planner.lead(start, goal);
        time.lead_s += t.elapsed().as_secs_f64();
        if tasks.is_empty() {
            result.failure = Some("no lead from the start to the goal manifold".into());
            break;
        }
        let mut segments = Vec::new();
        let mut ok = true;
        for (i, task) in tasks.iter().enumerate() {
            let t = Instant::now();
            let r = backend.plan(problem, task, opts, motion_seed(opts.seed, attempt, i), i);
            time.motion_s += t.elapsed().as_secs_f64();
            if std::env::var_os("FOLIATED_TRACE").is_some() {
                eprintln!(
                    "attempt {attempt} task {i} {:?} (intersection {:?} -> {:?}): {:?} in {:.3} s ({:.3} s wall), {} samples {:?}",
                    task.manifold,
                    task.entry,
                    task.exit,
                    r.outcome,
                    r.time_s,
                    t.elapsed().as_secs_f64(),
                    r.samples.len(),
                    r.samples.counts().last
                );
            }
            result.motion_tasks += 1;
            result.samples += r.samples.counts().samples();
            let t = Instant::now();
            planner.update(task, &r);
            time.update_s += t.elapsed().as_secs_f64();
            if !r.solved() {
                result.failure = Some(match &r.outcome {
                    Outcome::PathRejected { reason } => reason.clone(),
                    _ => format!("motion task {i} in {:?} timed out", task.manifold),
                });
                ok = false;
                break;
            }
            segments.push(Segment {
                manifold: task.manifold,
                constraint: problem.constraint(task.manifold),
                waypoints: r.path,
            });
        }
        if ok {
            result.success = true;
            result.failure = None;
            result.solution_length = segments.iter().map(|s| path_length(&s.waypoints)).sum();
            result.segments = segments;
            break;
        }
    }
    let (used, total) = planner.roadmap_size();
    result.roadmap_used = used;
    result.roadmap_total = total;
    result.time = time;
    result.planning_time_s = started.elapsed().as_secs_f64();
    result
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
        goals: vec![task.goal.clone()],
        space: task.space,
        time_limit: opts.motion_time,
        seed,
        guidance: task.guidance.clone(),
        options: opts.motion,
    };
    match plan_in_manifold(world, &request) {
        Ok(r) => r,
        Err(e) => motion_failure(format!("motion task {index} in {:?}: {e}", task.manifold)),
    }
}

/// Sum of joint-space distances between consecutive waypoints.
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

/// Whether two configurations are equal within 1e-6 per joint.
pub(crate) fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6)
}

/// Constraint violation (m, rad beyond the tolerance band) a verified waypoint may have: ten times
/// the projection tolerance.
pub const VERIFY_TOLERANCE: f64 = 1e-3;
/// Joint step (rad) at which [`verify_solution`] checks the chords between waypoints: twice the
/// motion planner's default `check_step`, whose re-check then visits every point checked here.
pub const VERIFY_STEP: f64 = 0.02;

/// [`verify_solution`] of a successful `result` with [`VERIFY_TOLERANCE`] and [`VERIFY_STEP`]:
/// why its solution fails the check, or `None` when it passes (or the query failed anyway).
pub fn verification_error(
    world: &mut World,
    problem: &Problem,
    start: &Endpoint,
    goal: &Endpoint,
    result: &TrialResult,
) -> Option<String> {
    if !result.success {
        return None;
    }
    verify_solution(
        world,
        problem,
        start,
        goal,
        &result.segments,
        VERIFY_TOLERANCE,
        VERIFY_STEP,
    )
    .err()
}

/// Checks a solution independently of the planner that produced it: it starts at `start` and ends
/// at `goal`, consecutive segments meet at an intersection of their two manifolds, every waypoint
/// is collision-free and inside its manifold's constraint (within `tolerance`, from forward
/// kinematics), and straight chords between waypoints are collision-free every `step` rad.
pub fn verify_solution(
    world: &mut World,
    problem: &Problem,
    start: &Endpoint,
    goal: &Endpoint,
    segments: &[Segment],
    tolerance: f64,
    step: f64,
) -> Result<(), String> {
    let first = segments.first().ok_or("no segments")?;
    let last = segments.last().ok_or("no segments")?;
    if first.manifold != start.manifold
        || !first.waypoints.first().is_some_and(|q| close(q, &start.q))
    {
        return Err("the solution does not begin at the start".into());
    }
    if last.manifold != goal.manifold || !last.waypoints.last().is_some_and(|q| close(q, &goal.q)) {
        return Err("the solution does not end at the goal".into());
    }
    for (i, w) in segments.windows(2).enumerate() {
        let (a, b) = (
            w[0].waypoints.last().ok_or("empty segment")?,
            w[1].waypoints.first().ok_or("empty segment")?,
        );
        if !close(a, b) {
            return Err(format!("segments {i} and {} do not meet", i + 1));
        }
        let joined = problem.intersections.iter().any(|x| {
            ((x.a == w[0].manifold && x.b == w[1].manifold)
                || (x.b == w[0].manifold && x.a == w[1].manifold))
                && close(&x.q, a)
        });
        if !joined {
            return Err(format!(
                "segments {i} and {} meet outside an intersection of their manifolds",
                i + 1
            ));
        }
    }
    let err = |e: WorldError| e.to_string();
    for (i, s) in segments.iter().enumerate() {
        if problem.constraint(s.manifold) != s.constraint {
            return Err(format!("segment {i}: its constraint is not its manifold's"));
        }
        problem.prepare_world(world, s.manifold).map_err(err)?;
        for (k, q) in s.waypoints.iter().enumerate() {
            let v = world.check(q).map_err(err)?;
            if v != Validity::Valid {
                return Err(format!("segment {i} waypoint {k}: {}", v.as_str()));
            }
            if let Some(c) = &s.constraint {
                let viol = c.violation(world, q).map_err(|e| e.to_string())?;
                if viol > tolerance {
                    return Err(format!(
                        "segment {i} waypoint {k}: constraint violated by {viol:.2e}"
                    ));
                }
            }
        }
        for (k, w) in s.waypoints.windows(2).enumerate() {
            let n = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| ((a - b).abs() / step).ceil() as usize)
                .max()
                .unwrap_or(1)
                .max(1);
            for j in 1..n {
                let t = j as f64 / n as f64;
                let q: Vec<f64> = w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(a, b)| a + (b - a) * t)
                    .collect();
                let v = world.check(&q).map_err(err)?;
                if v != Validity::Valid {
                    return Err(format!(
                        "segment {i} between waypoints {k} and {}: {}",
                        k + 1,
                        v.as_str()
                    ));
                }
            }
        }
    }
    Ok(())
}
