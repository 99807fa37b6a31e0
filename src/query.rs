//! One query, the way every front end runs it: build the planner, solve, verify, and say what
//! happened with the claim and the verdict kept apart. `foliated plan`, `foliated demo`, the
//! bench and the C ABI all go through [`run_query`] (or, with a planner that keeps its experience
//! across queries, [`solve_verified`]), so a solution counts as a success in one way everywhere:
//! when [`crate::verify`] accepts it.

use std::time::Instant;

use crate::foliation::{Endpoint, Problem};
use crate::gmm::Gmm;
use crate::planners::{
    build, solve, PlannerError, PlannerKind, SolveOptions, TaskPlanner, TrialResult,
};
use crate::repmap::RepMapParams;
use crate::verify::{Report, Verifier, VerifyError, VerifyOptions};
use crate::world::{Robot, Scene, World, WorldError};

/// Errors that stop a query before it has an outcome (a failed query is a [`QueryRecord`]).
#[derive(Debug, thiserror::Error)]
pub enum QueryError {
    /// The trial index is beyond the problem's start/goal pairs.
    #[error("trial {trial} is out of range (the problem has {pairs} start/goal pairs)")]
    Trial {
        /// What was asked for.
        trial: usize,
        /// How many there are.
        pairs: usize,
    },
    /// The planner could not be built.
    #[error(transparent)]
    Planner(#[from] PlannerError),
    /// The world could not be built or queried.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The verifier could not be built.
    #[error(transparent)]
    Verify(#[from] VerifyError),
}

/// What to run: a problem, one of its start/goal pairs, a planner and its inputs.
#[derive(Debug, Clone, Copy)]
pub struct Query<'a> {
    /// The robot (the verifier rebuilds it from its URDF).
    pub robot: &'a Robot,
    /// The task's scene.
    pub scene: &'a Scene,
    /// The generated problem.
    pub problem: &'a Problem,
    /// Which planner.
    pub planner: PlannerKind,
    /// The robot's GMM; FoliatedRepMap variants need it.
    pub gmm: Option<&'a Gmm>,
    /// FoliatedRepMap tunables.
    pub params: &'a RepMapParams,
    /// Index of the start/goal pair.
    pub trial: usize,
    /// Limits; the query's seed is `opts.seed ^ trial`.
    pub opts: &'a SolveOptions,
}

/// How a query went.
#[derive(Debug, Clone)]
pub struct QueryRecord {
    /// The planner reported a solution (before the independent check).
    pub claimed: bool,
    /// The solution passed the independent check (false when there was none).
    pub verified: bool,
    /// Planner construction plus solving (s); the check is not included.
    pub time_s: f64,
    /// Planner construction alone (s), part of `time_s`.
    pub build_s: f64,
    /// Why the query has no verified solution (`None` when it has one).
    pub failure: Option<String>,
    /// The check's report (`None` when nothing was claimed).
    pub report: Option<Report>,
    /// The planner's outcome, segments included (kept also when the check rejected them, for
    /// diagnosis; `verified` says whether they count).
    pub result: TrialResult,
}

/// Runs one query with a freshly built planner on `world`, which must hold the query's robot and
/// scene; FCL's verdicts are compared with the verifier's on the way.
///
/// # Errors
/// [`QueryError`] when the trial does not exist or the planner or verifier cannot be built.
pub fn run_query(q: &Query, world: &mut World) -> Result<QueryRecord, QueryError> {
    let (start, goal) = q
        .problem
        .start_goal
        .get(q.trial)
        .cloned()
        .ok_or(QueryError::Trial {
            trial: q.trial,
            pairs: q.problem.start_goal.len(),
        })?;
    let mut verifier = Verifier::new(q.robot, q.scene)?;
    let built = Instant::now();
    let mut planner = build(q.planner, q.problem, q.gmm, q.params)?;
    let build_s = built.elapsed().as_secs_f64();
    let opts = SolveOptions {
        seed: q.opts.seed ^ (q.trial as u64),
        ..q.opts.clone()
    };
    let mut record = solve_verified(
        world,
        &mut verifier,
        q.problem,
        planner.as_mut(),
        (&start, &goal),
        &opts,
        false,
    )?;
    record.build_s = build_s;
    record.time_s += build_s;
    Ok(record)
}

/// Solves one query with an existing planner (`keep` = keep its experience from earlier queries)
/// and checks the claimed solution with `verifier`, comparing with FCL in `world`.
///
/// # Errors
/// [`QueryError::Verify`] or [`QueryError::World`] when the check itself fails to run.
pub fn solve_verified(
    world: &mut World,
    verifier: &mut Verifier,
    problem: &Problem,
    planner: &mut dyn TaskPlanner,
    (start, goal): (&Endpoint, &Endpoint),
    opts: &SolveOptions,
    keep: bool,
) -> Result<QueryRecord, QueryError> {
    let result = solve(world, problem, planner, start, goal, opts, keep);
    let report = if result.success {
        Some(verifier.verify(
            problem,
            start,
            goal,
            &result.segments,
            &VerifyOptions::default(),
            Some(world),
        )?)
    } else {
        None
    };
    let verified = report.as_ref().is_some_and(|r| r.valid);
    let failure = match report.as_ref().and_then(Report::error) {
        Some(e) => Some(format!("the solution failed the independent check: {e}")),
        None if verified => None,
        None => result
            .failure
            .clone()
            .or_else(|| Some("no solution".into())),
    };
    Ok(QueryRecord {
        claimed: result.success,
        verified,
        time_s: result.planning_time_s,
        build_s: 0.0,
        failure,
        report,
        result,
    })
}
