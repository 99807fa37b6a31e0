//! `foliated_planner_*` and `foliated_options_default`: the six task planners over a problem,
//! solving with our world or with the application's motion planner.

use std::cell::UnsafeCell;
use std::ffi::{c_char, c_void, CStr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::{
    call, check_out, foliated_gmm, foliated_manifold, foliated_motion_result, foliated_motion_task,
    foliated_problem, foliated_solution, free, handle, put_handle, sized_ref, text, Done, Fail,
    FOLIATED_ERROR_NOT_FOUND, FOLIATED_ERROR_UNSUPPORTED, FOLIATED_OK,
};
use crate::foliation::{Endpoint, Problem};
use crate::motion::{MotionResult, Outcome};
use crate::planners::{
    by_name, close, motion_failure, path_length, solve_with, MotionBackend, MotionTask,
    PlannerError, SolveOptions, TaskPlanner, TrialResult,
};
use crate::query::solve_verified;
use crate::repmap::{ParamError, RepMapParams};
use crate::verify::Verifier;
use crate::world::World;

/// `foliated_options`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_options {
    /// sizeof this struct.
    pub struct_size: usize,
    /// Attempts per query.
    pub max_attempts: u32,
    /// Keep experience across queries (1) or not (0).
    pub keep_experience: i32,
    /// Time limit of one motion task (s).
    pub motion_time: f64,
    /// Time limit of the query (s); <= 0 for none.
    pub query_time: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for foliated_options {
    fn default() -> Self {
        let d = SolveOptions::default();
        foliated_options {
            struct_size: std::mem::size_of::<foliated_options>(),
            max_attempts: d.max_attempts as u32,
            keep_experience: 0,
            motion_time: d.motion_time,
            query_time: d.query_time.unwrap_or(0.0),
            seed: d.seed,
        }
    }
}

/// `foliated_motion_fn`.
pub type foliated_motion_fn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        task: *const foliated_motion_task,
        result: *mut foliated_motion_result,
    ) -> i32,
>;

/// `foliated_planner`: a task planner with its experience, its problem and (for a problem
/// loaded from a task) its world, behind a flag that lets one call at a time in.
pub struct foliated_planner {
    /// Set while a call uses the planner ([`acquire`]); a second call meanwhile (another thread,
    /// or the motion callback of this planner's own solve) is refused with `FOLIATED_ERROR_BUSY`
    /// instead of racing on the state.
    busy: AtomicBool,
    state: UnsafeCell<PlannerState>,
}

/// What a planner handle holds.
struct PlannerState {
    problem: foliated_problem,
    planner: Box<dyn TaskPlanner>,
    world: Option<World>,
    /// What the planner was made from, to remake it when a parameter changes.
    name: String,
    gmm: Option<crate::gmm::Gmm>,
    params: RepMapParams,
}

/// Releases the planner's busy flag when a call ends (also on a panic).
struct InUse<'a>(&'a AtomicBool);

impl Drop for InUse<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// The state of `planner` for the duration of one call, or `FOLIATED_ERROR_BUSY` when another
/// call holds it.
///
/// # Safety
/// `planner` is NULL or a live handle from `foliated_planner_create`.
unsafe fn acquire<'a>(
    planner: *const foliated_planner,
) -> Result<(InUse<'a>, &'a mut PlannerState), Fail> {
    // SAFETY: NULL or a live handle (the caller's contract); only shared references are made to
    // the handle itself, the state is reached through its UnsafeCell once the flag is held.
    let h = unsafe { handle(planner, "planner")? };
    if h.busy
        .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
        .is_err()
    {
        return Err(Fail::new(
            super::FOLIATED_ERROR_BUSY,
            "the planner is in use by another call (another thread, or a motion callback of its \
             own solve); a planner takes one call at a time",
        ));
    }
    let guard = InUse(&h.busy);
    // SAFETY: the flag was false and is now ours: no other call holds a reference to the state.
    Ok((guard, unsafe { &mut *h.state.get() }))
}

/// `foliated_planner_create`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_create(
    name: *const c_char,
    problem: *const foliated_problem,
    gmm: *const foliated_gmm,
    out: *mut *mut foliated_planner,
) -> i32 {
    call("foliated_planner_create", || -> Done {
        // SAFETY: pointers as the header documents; `gmm` may be NULL.
        unsafe { check_out(out)? };
        let name = unsafe { text(name, "name")? };
        let p = unsafe { handle(problem, "problem")? };
        let g = unsafe { gmm.as_ref() }.map(|g| &g.gmm);
        if p.problem.foliations.is_empty() {
            return Err(Fail::invalid("the problem has no foliations"));
        }
        let params = RepMapParams::for_robot(&p.problem.robot);
        let planner = by_name(name, &p.problem, g, &params).map_err(|e| match e {
            PlannerError::Unknown(_) => Fail::new(FOLIATED_ERROR_NOT_FOUND, e.to_string()),
            PlannerError::Gmm { .. } => Fail::invalid(e.to_string()),
        })?;
        let handle = foliated_planner {
            busy: AtomicBool::new(false),
            state: UnsafeCell::new(PlannerState {
                problem: p.clone(),
                planner,
                world: None,
                name: name.to_owned(),
                gmm: g.cloned(),
                params,
            }),
        };
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, handle) };
        Ok(())
    })
}

/// `foliated_planner_set_param`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_set_param(
    planner: *mut foliated_planner,
    name: *const c_char,
    value: f64,
) -> i32 {
    call("foliated_planner_set_param", || -> Done {
        // SAFETY: pointers as the header documents.
        let (_in_use, p) = unsafe { acquire(planner)? };
        let key = unsafe { text(name, "name")? };
        let mut params = p.params.clone();
        params.set(key, value).map_err(|e| match e {
            ParamError::Unknown { .. } => Fail::new(FOLIATED_ERROR_NOT_FOUND, e.to_string()),
            ParamError::Invalid { .. } => Fail::invalid(e.to_string()),
        })?;
        let planner = by_name(&p.name, &p.problem.problem, p.gmm.as_ref(), &params)
            .map_err(|e| Fail::invalid(e.to_string()))?;
        p.planner = planner;
        p.params = params;
        Ok(())
    })
}

/// `foliated_planner_get_param`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_get_param(
    planner: *const foliated_planner,
    name: *const c_char,
    value: *mut f64,
) -> i32 {
    call("foliated_planner_get_param", || -> Done {
        // SAFETY: pointers as the header documents.
        let (_in_use, p) = unsafe { acquire(planner)? };
        let key = unsafe { text(name, "name")? };
        let v = p.params.get(key).ok_or_else(|| {
            Fail::new(
                FOLIATED_ERROR_NOT_FOUND,
                format!("`name` is `{key}`, not a planner parameter"),
            )
        })?;
        unsafe { super::put(value, v, "value") }
    })
}

/// `foliated_options_default`.
#[no_mangle]
pub unsafe extern "C" fn foliated_options_default(options: *mut foliated_options) -> i32 {
    call("foliated_options_default", || -> Done {
        // SAFETY: pointers as the header documents; the whole struct is written.
        unsafe { super::put(options, foliated_options::default(), "options") }
    })
}

/// Reads and checks the options (defaults for NULL).
unsafe fn options(p: *const foliated_options) -> Result<(SolveOptions, bool), Fail> {
    let o = if p.is_null() {
        foliated_options::default()
    } else {
        // SAFETY: non-null, size checked by `sized_ref`.
        *unsafe { sized_ref(p, "options")? }
    };
    if o.max_attempts == 0 {
        return Err(Fail::invalid(
            "`options.max_attempts` is 0, expected at least 1",
        ));
    }
    if !(o.motion_time.is_finite() && o.motion_time > 0.0) {
        return Err(Fail::invalid(format!(
            "`options.motion_time` is {}, expected a positive number of seconds",
            o.motion_time
        )));
    }
    if o.query_time.is_nan() || o.query_time == f64::INFINITY {
        return Err(Fail::invalid(format!(
            "`options.query_time` is {}, expected a finite number of seconds, or <= 0 for none",
            o.query_time
        )));
    }
    super::at_most(
        o.max_attempts as usize,
        crate::limits::MAX_ATTEMPTS,
        "options.max_attempts",
    )?;
    Ok((
        SolveOptions {
            max_attempts: o.max_attempts as usize,
            motion_time: o.motion_time,
            query_time: (o.query_time > 0.0).then_some(o.query_time),
            seed: o.seed,
            ..SolveOptions::default()
        },
        o.keep_experience != 0,
    ))
}

/// Checks the query index; returns the problem's dof.
fn query(problem: &Problem, query: usize) -> Result<usize, Fail> {
    if query >= problem.start_goal.len() {
        return Err(Fail::invalid(format!(
            "`query` is {query}, but the problem has {} queries",
            problem.start_goal.len()
        )));
    }
    Ok(problem.joints.len())
}

/// `foliated_planner_solve`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_solve(
    planner: *mut foliated_planner,
    query_index: usize,
    options: *const foliated_options,
    out: *mut *mut foliated_solution,
) -> i32 {
    call("foliated_planner_solve", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let (_in_use, p) = unsafe { acquire(planner)? };
        let (opts, keep) = unsafe { self::options(options)? };
        let dof = query(&p.problem.problem, query_index)?;
        let Some(source) = &p.problem.world else {
            return Err(Fail::new(
                FOLIATED_ERROR_UNSUPPORTED,
                "the problem was built by the application: solve it with foliated_planner_solve_with",
            ));
        };
        if p.world.is_none() {
            let mut w = World::new(&source.robot).map_err(|e| Fail::invalid(e.to_string()))?;
            w.set_scene(&source.scene)
                .map_err(|e| Fail::invalid(e.to_string()))?;
            p.world = Some(w);
        }
        let world = p.world.as_mut().ok_or_else(|| Fail::invalid("no world"))?;
        let problem = &p.problem.problem;
        let (start, goal) = problem.start_goal[query_index].clone();
        let mut verifier = Verifier::new(&source.robot, &source.scene)
            .map_err(|e| Fail::invalid(e.to_string()))?;
        let record = solve_verified(
            world,
            &mut verifier,
            problem,
            p.planner.as_mut(),
            (&start, &goal),
            &opts,
            keep,
        )
        .map_err(|e| Fail::invalid(e.to_string()))?;
        let mut result = record.result;
        // A solution counts only when the check accepts it.
        result.success = record.verified;
        result.failure = record.failure;
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, foliated_solution::new(result, dof)) };
        Ok(())
    })
}

/// The application's motion planner behind [`solve_with`]: one callback per motion task.
struct Callback {
    motion: unsafe extern "C" fn(
        *mut c_void,
        *const foliated_motion_task,
        *mut foliated_motion_result,
    ) -> i32,
    user_data: *mut c_void,
    bounds: Vec<(f64, f64)>,
    /// The first status other than FOLIATED_OK (and FOLIATED_STOPPED) the callback returned, with
    /// the message then.
    aborted: Option<(i32, String)>,
    /// The callback returned FOLIATED_STOPPED: the query ends without a further motion task.
    stopped: bool,
}

impl MotionBackend for Callback {
    fn plan(
        &mut self,
        _problem: &Problem,
        task: &MotionTask,
        opts: &SolveOptions,
        seed: u64,
        index: usize,
    ) -> MotionResult {
        if self.aborted.is_some() {
            return motion_failure("the query was aborted by the motion callback".into());
        }
        if self.stopped {
            return motion_failure("the query was stopped by the motion callback".into());
        }
        let started = Instant::now();
        let handle = foliated_motion_task {
            manifold: task.manifold,
            start: task.start.clone(),
            goals: task.goals.iter().map(|g| g.q.clone()).collect(),
            guidance: task.guidance.clone(),
            space: task.space,
            time_limit: opts.motion_time,
            seed,
            index,
            bounds: self.bounds.clone(),
        };
        let mut reply = foliated_motion_result::new(self.bounds.len());
        // SAFETY: the application's callback, called with the user data it registered and two
        // handles that live until it returns; the header forbids unwinding out of it.
        let status = unsafe { (self.motion)(self.user_data, &handle, &mut reply) };
        if status == super::FOLIATED_STOPPED {
            // The samples drawn so far still teach the planner; no path is taken from a stopped task.
            self.stopped = true;
            return MotionResult {
                samples: reply.samples,
                time_s: started.elapsed().as_secs_f64(),
                ..motion_failure("stopped by the motion callback".into())
            };
        }
        if status != FOLIATED_OK {
            // SAFETY: foliated_last_error returns a valid NUL-terminated string.
            let message = unsafe { CStr::from_ptr(super::foliated_last_error()) }
                .to_string_lossy()
                .into_owned();
            self.aborted = Some((status, message));
            return motion_failure("the motion callback returned an error".into());
        }
        let time_s = started.elapsed().as_secs_f64();
        let reached = |path: &[Vec<f64>]| {
            let last = &path[path.len() - 1];
            task.goals.iter().position(|g| close(last, &g.q))
        };
        let mut goal_index = None;
        let (outcome, path) = match reply.path {
            Some(path) if !close(&path[0], &task.start) => (
                Outcome::PathRejected {
                    reason: "the reported path does not begin at the task's start".into(),
                },
                Vec::new(),
            ),
            Some(path) if reached(&path).is_none() => (
                Outcome::PathRejected {
                    reason: "the reported path does not end at any of the task's goals".into(),
                },
                Vec::new(),
            ),
            Some(path) => {
                goal_index = reached(&path);
                (Outcome::Solved, path)
            }
            None => match reply.failure {
                Some(reason) => (Outcome::PathRejected { reason }, Vec::new()),
                None => (Outcome::Timeout, Vec::new()),
            },
        };
        MotionResult {
            length: path_length(&path),
            goal_index,
            outcome,
            path,
            time_s,
            samples: reply.samples,
            draws: Default::default(),
            charts_usable: Vec::new(),
            atlas_charts: 0,
            tree_states: 0,
        }
    }

    fn stopped(&self) -> bool {
        self.stopped
    }
}

/// The start and goal of one solve, read from the planner's problem (or checked against it).
type Endpoints<'a> = &'a dyn Fn(&foliated_problem) -> Result<(Endpoint, Endpoint), Fail>;

/// Solves from `endpoints` (a query of the problem, or the start and goal given by the caller)
/// through the application's motion callback; the body of both `solve_with` functions.
unsafe fn solve_through_callback(
    planner: *mut foliated_planner,
    endpoints: Endpoints<'_>,
    options: *const foliated_options,
    motion: foliated_motion_fn,
    user_data: *mut c_void,
    out: *mut *mut foliated_solution,
    name: &'static str,
) -> i32 {
    let mut aborted = None;
    let status = call(name, || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let (_in_use, p) = unsafe { acquire(planner)? };
        let (opts, keep) = unsafe { self::options(options)? };
        let motion =
            motion.ok_or_else(|| Fail::new(super::FOLIATED_ERROR_NULL, "`motion` is NULL"))?;
        let (start, goal) = endpoints(&p.problem)?;
        let dof = p.problem.problem.joints.len();
        let mut backend = Callback {
            motion,
            user_data,
            bounds: p.problem.bounds.clone(),
            aborted: None,
            stopped: false,
        };
        let problem = &p.problem.problem;
        let result: TrialResult = solve_with(
            &mut backend,
            problem,
            p.planner.as_mut(),
            &start,
            &goal,
            &opts,
            keep,
        );
        if let Some(a) = backend.aborted {
            aborted = Some(a);
            return Ok(());
        }
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, foliated_solution::new(result, dof)) };
        Ok(())
    });
    match aborted {
        // The callback's own status and message (foliated_last_error still holds it, prefixed).
        Some((s, m)) => call(name, || {
            Err(Fail::new(s, format!("the motion callback failed: {m}")))
        }),
        None => status,
    }
}

/// `foliated_planner_solve_with`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_solve_with(
    planner: *mut foliated_planner,
    query_index: usize,
    options: *const foliated_options,
    motion: foliated_motion_fn,
    user_data: *mut c_void,
    out: *mut *mut foliated_solution,
) -> i32 {
    let endpoints = |p: &foliated_problem| {
        query(&p.problem, query_index)?;
        Ok(p.problem.start_goal[query_index].clone())
    };
    // SAFETY: pointers as the header documents, checked by the callee.
    unsafe {
        solve_through_callback(
            planner,
            &endpoints,
            options,
            motion,
            user_data,
            out,
            "foliated_planner_solve_with",
        )
    }
}

/// `foliated_planner_solve_between_with`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_solve_between_with(
    planner: *mut foliated_planner,
    start_manifold: foliated_manifold,
    start: *const f64,
    goal_manifold: foliated_manifold,
    goal: *const f64,
    dof: usize,
    options: *const foliated_options,
    motion: foliated_motion_fn,
    user_data: *mut c_void,
    out: *mut *mut foliated_solution,
) -> i32 {
    // SAFETY: `start` and `goal` hold `dof` values as the header documents (checked for NULL).
    let endpoints = |p: &foliated_problem| unsafe {
        p.endpoints(start_manifold, start, goal_manifold, goal, dof)
    };
    // SAFETY: pointers as the header documents, checked by the callee.
    unsafe {
        solve_through_callback(
            planner,
            &endpoints,
            options,
            motion,
            user_data,
            out,
            "foliated_planner_solve_between_with",
        )
    }
}

/// `foliated_planner_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_planner_free(planner: *mut foliated_planner) {
    // SAFETY: a handle from foliated_planner_create, released once.
    unsafe { free(planner) }
}
