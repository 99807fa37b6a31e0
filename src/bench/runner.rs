//! One benchmark trial: exactly what `foliated plan` does, reduced to one [`TrialRecord`] row.
//!
//! Problems are generated once per (robot, task, seed) in a [`Prepared`] and shared by every
//! planner and trial, so all planners see the same start/goal pairs (fairness).

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::foliation::Problem;
use crate::gmm::Gmm;
use crate::motion::SpaceKind;
use crate::planners::{
    close, motion_seed, MotionBackend, MotionTask, PlannerKind, Segment, SolveOptions, TaskGoal,
    WorldMotion,
};
use crate::query::{run_query, Query};
use crate::repmap::RepMapParams;
use crate::tasks::{load_problem, TaskSource};
use crate::world::{Robot, Scene, World};

/// Default time limit of one query in the bench (s). The paper had none; without one an MTG
/// failure on a hard task runs 50 attempts and takes 50+ s, which dominates a Table I run.
pub const DEFAULT_QUERY_TIME: f64 = 30.0;

/// One row of `results.jsonl`: one query (start/goal pair) solved by one planner.
///
/// `success` counts only verified solutions (`DESIGN.md`: a path that fails the re-check is a
/// failure). A trial that could not be run at all (no GMM, no problem) has `success = false`,
/// zero figures and the reason in `failure`, prefixed with `error:`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Robot name (`fetch`, `ur5`).
    pub robot: String,
    /// Task name.
    pub task: String,
    /// Planner name (one of [`crate::planners::PLANNERS`]).
    pub planner: String,
    /// Start/goal pair index (0-based).
    pub trial: usize,
    /// Seed of the problem generation; the query's seed is `seed ^ trial`, as in `plan`.
    pub seed: u64,
    /// The planner solved the query and the solution passed the independent check.
    pub success: bool,
    /// The planner reported a solution (OMPL's `solved`), before the independent check.
    #[serde(default)]
    pub claimed: bool,
    /// The planner's solution passed the independent check (false when there was none).
    pub verified: bool,
    /// Wall clock of planner construction (roadmap build) plus the query (s).
    pub planning_time_s: f64,
    /// Planner construction alone (s); part of `planning_time_s`.
    pub roadmap_build_s: f64,
    /// Joint-space length of the solution (rad); 0 on failure.
    pub solution_length: f64,
    /// Attempts made: motion tasks planned (and dead ends met) with the authors' loop, leads with the whole-lead loop.
    pub attempts: usize,
    /// Motion tasks planned.
    pub motion_tasks: usize,
    /// Motion tasks answered by a path solved earlier in the query (not planned).
    #[serde(default)]
    pub reused_motions: usize,
    /// Time computing leads (s).
    pub lead_s: f64,
    /// Time planning motions (s).
    pub motion_s: f64,
    /// Time updating the planner (s).
    pub update_s: f64,
    /// Roadmap nodes in use at the end.
    pub roadmap_used: usize,
    /// All roadmap nodes.
    pub roadmap_total: usize,
    /// Samples drawn by all motion queries.
    pub samples: usize,
    /// Why the trial failed, if it did.
    pub failure: Option<String>,
    /// The oracle lead's time (s): the found solution's manifolds and intersections re-planned
    /// with the same motion planner ([`oracle_time`]); `None` unless asked for and verified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub oracle_s: Option<f64>,
    /// Wall clock of the whole trial as the bench ran it (s): planning, the independent check
    /// and the oracle. The OMPL log's experiment time is their sum. 0 outside the bench.
    #[serde(default)]
    pub wall_s: f64,
    /// States of the claimed solution where FCL and the verifier's parry disagree by more than
    /// [`crate::verify::DISAGREEMENT_M`] (0 when nothing was claimed).
    #[serde(default)]
    pub disagreements: usize,
    /// Peak resident memory of the process that ran the trial, at its end (MB; Linux's
    /// `VmHWM`, `peak_memory_mb`); `None` where it cannot be read. The peak of the whole
    /// process: a run's largest figure is its peak.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_memory_mb: Option<f64>,
}

/// The peak resident memory of this process so far (MB), from `/proc/self/status` (`VmHWM`);
/// `None` off Linux or when it cannot be read.
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

impl TrialRecord {
    /// A row for a trial that could not be run: `message` goes into `failure` as `error: ...`.
    pub fn error(
        robot: &str,
        task: &str,
        planner: &str,
        trial: usize,
        seed: u64,
        message: &str,
    ) -> TrialRecord {
        TrialRecord {
            robot: robot.to_owned(),
            task: task.to_owned(),
            planner: planner.to_owned(),
            trial,
            seed,
            success: false,
            claimed: false,
            verified: false,
            planning_time_s: 0.0,
            roadmap_build_s: 0.0,
            solution_length: 0.0,
            attempts: 0,
            motion_tasks: 0,
            reused_motions: 0,
            lead_s: 0.0,
            motion_s: 0.0,
            update_s: 0.0,
            roadmap_used: 0,
            roadmap_total: 0,
            samples: 0,
            failure: Some(format!("error: {message}")),
            oracle_s: None,
            wall_s: 0.0,
            disagreements: 0,
            peak_memory_mb: None,
        }
    }

    /// Whether the trial could not be run at all (as opposed to a planner failure).
    pub fn is_error(&self) -> bool {
        self.failure
            .as_deref()
            .is_some_and(|f| f.starts_with("error:"))
    }
}

/// A problem generated once for (robot, task, seed), with its scene, shared by all planners.
pub struct Prepared {
    /// The robot.
    pub robot: Robot,
    /// The task's name as given (`slide_cup`, or a task file).
    pub task: String,
    /// The seed the problem was generated with.
    pub seed: u64,
    /// The generated problem.
    pub problem: Problem,
    /// The task's scene.
    pub scene: Scene,
}

impl Prepared {
    /// Resolves the task of `robot` and generates (or reads from the cache) its problem.
    pub fn new(robot: &Robot, task: &str, seed: u64) -> Result<Prepared, crate::Error> {
        Prepared::with_grasps(robot, task, seed, None)
    }

    /// [`Prepared::new`] with every grasp set of `grasps` grasps when given
    /// ([`TaskSource::with_grasps`]).
    pub fn with_grasps(
        robot: &Robot,
        task: &str,
        seed: u64,
        grasps: Option<usize>,
    ) -> Result<Prepared, crate::Error> {
        let source = TaskSource::resolve_with(&robot.name, task, grasps)?;
        let spec = source.spec()?;
        let scene = source.scene(&spec)?;
        let (problem, _) = load_problem(robot, &source, seed, true)?;
        Ok(Prepared {
            robot: robot.clone(),
            task: task.to_owned(),
            seed,
            problem,
            scene,
        })
    }
}

/// Runs one trial on a prepared problem: a fresh world with the task's scene and
/// [`run_query`] (build, solve, verify), exactly as `foliated plan`. `gmm` is the robot's GMM (or why it
/// could not be loaded); only the FoliatedRepMap planners need it. Never panics on bad input:
/// anything that stops the trial becomes an error row.
pub fn run_prepared(
    prep: &Prepared,
    gmm: Result<&Gmm, &str>,
    planner: &str,
    trial: usize,
    opts: &SolveOptions,
    extras: &TrialExtras,
) -> TrialRecord {
    let (robot, task, seed) = (
        prep.robot.name.as_str(),
        prep.problem.task.as_str(),
        prep.seed,
    );
    let err = |m: &str| TrialRecord::error(robot, task, planner, trial, seed, m);
    let problem = &prep.problem;
    let kind = match PlannerKind::parse(planner) {
        Ok(k) => k,
        Err(e) => return err(&e.to_string()),
    };
    let gmm = if kind.needs_gmm() {
        match gmm {
            Ok(g) => Some(g),
            Err(e) => return err(&format!("no GMM for `{robot}`: {e}")),
        }
    } else {
        None
    };
    let mut params = RepMapParams::for_robot(robot);
    if extras.paper_exact {
        params = params.paper_exact();
    }
    for (name, value) in &extras.params {
        if let Err(e) = params.set(name, *value) {
            return err(&e.to_string());
        }
    }
    let mut world =
        match World::new(&prep.robot).and_then(|mut w| w.set_scene(&prep.scene).map(|()| w)) {
            Ok(w) => w,
            Err(e) => return err(&e.to_string()),
        };
    let query = Query {
        robot: &prep.robot,
        scene: &prep.scene,
        problem,
        planner: kind,
        gmm,
        params: &params,
        trial,
        opts,
    };
    let record = match run_query(&query, &mut world) {
        Ok(r) => r,
        Err(e) => return err(&e.to_string()),
    };
    let verified = record.verified;
    let opts = SolveOptions {
        seed: seed ^ (trial as u64),
        ..opts.clone()
    };
    let oracle_s = (extras.oracle && verified)
        .then(|| oracle_time(&mut world, problem, &record.result.segments, &opts))
        .flatten();
    let result = &record.result;
    TrialRecord {
        robot: robot.to_owned(),
        task: task.to_owned(),
        planner: planner.to_owned(),
        trial,
        seed,
        success: verified,
        claimed: record.claimed,
        verified,
        planning_time_s: record.time_s,
        roadmap_build_s: record.build_s,
        solution_length: if verified {
            result.solution_length
        } else {
            0.0
        },
        attempts: result.attempts,
        motion_tasks: result.motion_tasks,
        reused_motions: result.reused_motions,
        lead_s: result.time.lead_s,
        motion_s: result.time.motion_s,
        update_s: result.time.update_s,
        roadmap_used: result.roadmap_used,
        roadmap_total: result.roadmap_total,
        samples: result.samples,
        failure: record.failure.clone(),
        oracle_s,
        disagreements: record.report.as_ref().map_or(0, |r| r.disagreements.len()),
        wall_s: 0.0,
        peak_memory_mb: peak_memory_mb(),
    }
}

/// What a trial does besides solving, and planner variants the bench can run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialExtras {
    /// Time the oracle lead of a verified solution ([`oracle_time`]).
    pub oracle: bool,
    /// FoliatedRepMap exactly as the paper: Eq. 1 alone, no failure penalty, no IK branches
    /// ([`RepMapParams::failure_penalty`] = 0).
    pub paper_exact: bool,
    /// FoliatedRepMap tunables set by name after the above ([`RepMapParams::set`]; checked
    /// before the run).
    pub params: Vec<(String, f64)>,
}

impl TrialExtras {
    /// The `--param` settings as `name=value` separated by spaces, `none` when there are none.
    pub fn params_text(&self) -> String {
        if self.params.is_empty() {
            return "none".into();
        }
        let set: Vec<String> = self
            .params
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        set.join(" ")
    }
}

/// Tries per segment of the oracle lead.
pub const ORACLE_TRIES: usize = 50;

/// The oracle lead of a found solution: the same manifolds and intersections (each segment from
/// its first to its last waypoint), planned with the same motion planner and motion time limit
/// but without guidance, each segment tried until solved (at most [`ORACLE_TRIES`] times). The
/// total motion time of all tries (s) is what planning would cost if the task planner knew the
/// lead; `None` when a segment fails every try.
pub fn oracle_time(
    world: &mut World,
    problem: &Problem,
    segments: &[Segment],
    opts: &SolveOptions,
) -> Option<f64> {
    let started = Instant::now();
    let mut backend = WorldMotion(world);
    for (i, s) in segments.iter().enumerate() {
        let (a, b) = (s.waypoints.first()?, s.waypoints.last()?);
        if close(a, b) {
            continue;
        }
        let task = MotionTask {
            manifold: s.manifold,
            start: a.clone(),
            entry: None,
            goals: vec![TaskGoal {
                q: b.clone(),
                exit: None,
            }],
            guidance: Default::default(),
            space: SpaceKind::Projected,
            nodes: Vec::new(),
            budget: 1.0,
        };
        let solved = (0..ORACLE_TRIES).any(|k| {
            let seed = motion_seed(opts.seed ^ 0x0ac1e, k, i);
            backend.plan(problem, &task, opts, seed, i).solved()
        });
        if !solved {
            return None;
        }
    }
    Some(started.elapsed().as_secs_f64())
}

/// Runs one trial from scratch: resolves `robot` (`fetch`, `ur5`), generates the problem of `task`
/// for `seed`, loads the robot's shipped GMM when `planner` needs it, and calls
/// [`run_prepared`]. Any error becomes an error row.
pub fn run_trial(
    robot: &str,
    task: &str,
    planner: &str,
    trial: usize,
    seed: u64,
    opts: &SolveOptions,
) -> TrialRecord {
    let r = match Robot::resolve(robot, None) {
        Ok(r) => r,
        Err(e) => return TrialRecord::error(robot, task, planner, trial, seed, &e.to_string()),
    };
    let prep = match Prepared::new(&r, task, seed) {
        Ok(p) => p,
        Err(e) => return TrialRecord::error(&r.name, task, planner, trial, seed, &e.to_string()),
    };
    let gmm = if PlannerKind::parse(planner).is_ok_and(PlannerKind::needs_gmm) {
        crate::data::load_robot_gmm(&r, None).map_err(|e| e.to_string())
    } else {
        Err("not needed".to_owned())
    };
    run_prepared(
        &prep,
        gmm.as_ref().map_err(String::as_str),
        planner,
        trial,
        opts,
        &TrialExtras::default(),
    )
}
