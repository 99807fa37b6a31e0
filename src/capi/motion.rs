//! Motion tasks handed to the application's motion planner, what it reports back, and the
//! guided sampler it may draw from (`foliated_motion_task_*`, `foliated_motion_result_*`,
//! `foliated_sampler_*`).

use std::ffi::c_char;

use super::{
    call, check_out, foliated_manifold, free, handle, handle_mut, put, put_handle, sized_put, text,
    values, values_mut, Done, Fail,
};
use crate::foliation::ManifoldId;
use crate::motion::{Guidance, GuidedSampler, SampleRecords, SampleStatus, SpaceKind, Stage};

/// `foliated_motion_task_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_motion_task_info {
    /// sizeof this struct.
    pub struct_size: usize,
    /// The manifold.
    pub manifold: foliated_manifold,
    /// Joints.
    pub dof: usize,
    /// Time limit (s).
    pub time_limit: f64,
    /// Seed.
    pub seed: u64,
    /// Atlas (1) or projection (0).
    pub use_atlas: i32,
    /// Index in the lead.
    pub index: usize,
    /// Chart seeds.
    pub charts: usize,
    /// Gaussian components.
    pub gaussians: usize,
}

/// `foliated_motion_task`: one motion task of a lead, as the application's planner sees it.
pub struct foliated_motion_task {
    pub(crate) manifold: ManifoldId,
    pub(crate) start: Vec<f64>,
    /// At least one.
    pub(crate) goals: Vec<Vec<f64>>,
    pub(crate) guidance: Guidance,
    pub(crate) space: SpaceKind,
    pub(crate) time_limit: f64,
    pub(crate) seed: u64,
    pub(crate) index: usize,
    pub(crate) bounds: Vec<(f64, f64)>,
}

/// `foliated_motion_result`: what the application's planner reports for one task.
pub struct foliated_motion_result {
    pub(crate) dof: usize,
    pub(crate) path: Option<Vec<Vec<f64>>>,
    pub(crate) samples: SampleRecords,
    pub(crate) failure: Option<String>,
}

impl foliated_motion_result {
    pub(crate) fn new(dof: usize) -> foliated_motion_result {
        foliated_motion_result {
            dof,
            path: None,
            samples: SampleRecords::with_dof(dof),
            failure: None,
        }
    }
}

/// `foliated_sampler`.
pub struct foliated_sampler {
    sampler: GuidedSampler,
    dof: usize,
    charts: usize,
}

fn check_dof(dof: usize, want: usize, what: &str) -> Done {
    if dof != want {
        return Err(Fail::size(format!(
            "`{what}` is {dof}, expected the task's {want} joints"
        )));
    }
    Ok(())
}

/// `foliated_motion_task_get_info`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_get_info(
    task: *const foliated_motion_task,
    info: *mut foliated_motion_task_info,
) -> i32 {
    call("foliated_motion_task_get_info", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        let value = foliated_motion_task_info {
            struct_size: std::mem::size_of::<foliated_motion_task_info>(),
            manifold: t.manifold.into(),
            dof: t.start.len(),
            time_limit: t.time_limit,
            seed: t.seed,
            use_atlas: i32::from(t.space == SpaceKind::Atlas),
            index: t.index,
            charts: t.guidance.charts.len(),
            gaussians: t.guidance.components.len(),
        };
        unsafe { sized_put(info, value, "info") }
    })
}

/// `foliated_motion_task_start`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_start(
    task: *const foliated_motion_task,
    q: *mut f64,
    dof: usize,
) -> i32 {
    call("foliated_motion_task_start", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        check_dof(dof, t.start.len(), "dof")?;
        unsafe { values_mut(q, dof, "q")? }.copy_from_slice(&t.start);
        Ok(())
    })
}

/// Goal `i` of a task into `q`.
unsafe fn goal_into(t: &foliated_motion_task, i: usize, q: *mut f64, dof: usize) -> Done {
    let g = t.goals.get(i).ok_or_else(|| {
        Fail::invalid(format!(
            "`i` is {i}, but the task has {} goal(s)",
            t.goals.len()
        ))
    })?;
    check_dof(dof, g.len(), "dof")?;
    // SAFETY: `q` as the header documents, `dof` values checked above.
    unsafe { values_mut(q, dof, "q")? }.copy_from_slice(g);
    Ok(())
}

/// `foliated_motion_task_goal`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_goal(
    task: *const foliated_motion_task,
    q: *mut f64,
    dof: usize,
) -> i32 {
    call("foliated_motion_task_goal", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        unsafe { goal_into(t, 0, q, dof) }
    })
}

/// `foliated_motion_task_goal_count`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_goal_count(
    task: *const foliated_motion_task,
    count: *mut usize,
) -> i32 {
    call("foliated_motion_task_goal_count", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        unsafe { put(count, t.goals.len(), "count") }
    })
}

/// `foliated_motion_task_goal_at`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_goal_at(
    task: *const foliated_motion_task,
    i: usize,
    q: *mut f64,
    dof: usize,
) -> i32 {
    call("foliated_motion_task_goal_at", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        unsafe { goal_into(t, i, q, dof) }
    })
}

/// `foliated_motion_task_chart`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_task_chart(
    task: *const foliated_motion_task,
    i: usize,
    origin: *mut f64,
    dof: usize,
    weight: *mut f64,
) -> i32 {
    call("foliated_motion_task_chart", || -> Done {
        // SAFETY: pointers as the header documents.
        let t = unsafe { handle(task, "task")? };
        let c = t.guidance.charts.get(i).ok_or_else(|| {
            Fail::invalid(format!(
                "`i` is {i}, but the task has {} chart seed(s)",
                t.guidance.charts.len()
            ))
        })?;
        check_dof(dof, c.origin.len(), "dof")?;
        unsafe {
            values_mut(origin, dof, "origin")?.copy_from_slice(&c.origin);
            put(weight, c.weight, "weight")
        }
    })
}

/// `foliated_motion_result_set_path`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_result_set_path(
    result: *mut foliated_motion_result,
    waypoints: *const f64,
    waypoint_count: usize,
    len: usize,
) -> i32 {
    call("foliated_motion_result_set_path", || -> Done {
        // SAFETY: pointers as the header documents.
        let r = unsafe { handle_mut(result, "result")? };
        if waypoint_count < 2 || Some(len) != waypoint_count.checked_mul(r.dof) {
            return Err(Fail::size(format!(
                "`len` is {len} for {waypoint_count} waypoint(s), expected waypoint_count × {} \
                 with at least 2 waypoints",
                r.dof
            )));
        }
        let w = unsafe { values(waypoints, len, "waypoints")? };
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(Fail::invalid(format!("`waypoints[{i}]` is not finite")));
        }
        r.path = Some(w.chunks(r.dof).map(<[f64]>::to_vec).collect());
        r.failure = None;
        Ok(())
    })
}

/// `foliated_motion_result_add_sample`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_result_add_sample(
    result: *mut foliated_motion_result,
    q: *const f64,
    dof: usize,
    stage: i32,
    status: i32,
) -> i32 {
    call("foliated_motion_result_add_sample", || -> Done {
        // SAFETY: pointers as the header documents.
        let r = unsafe { handle_mut(result, "result")? };
        check_dof(dof, r.dof, "dof")?;
        let q = unsafe { values(q, dof, "q")? };
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(Fail::invalid(format!("`q[{i}]` is {}, not finite", q[i])));
        }
        if r.samples.len() >= crate::limits::MAX_TASK_SAMPLES {
            return Err(Fail::range(format!(
                "the task already has {} samples, the limit",
                crate::limits::MAX_TASK_SAMPLES
            )));
        }
        let stage = match stage {
            0 => Stage::Before,
            1 => Stage::After,
            s => {
                return Err(Fail::invalid(format!(
                    "`stage` is {s}, expected FOLIATED_STAGE_BEFORE (0) or FOLIATED_STAGE_AFTER (1)"
                )))
            }
        };
        let status = usize::try_from(status)
            .ok()
            .and_then(|s| SampleStatus::ALL.get(s).copied())
            .ok_or_else(|| {
                Fail::invalid(format!(
                    "`status` is {status}, expected a FOLIATED_SAMPLE_* code (0..=4)"
                ))
            })?;
        r.samples.push(q, stage, status).map_err(Fail::invalid)
    })
}

/// `foliated_motion_result_set_failure`.
#[no_mangle]
pub unsafe extern "C" fn foliated_motion_result_set_failure(
    result: *mut foliated_motion_result,
    reason: *const c_char,
) -> i32 {
    call("foliated_motion_result_set_failure", || -> Done {
        // SAFETY: pointers as the header documents.
        let r = unsafe { handle_mut(result, "result")? };
        let reason = if reason.is_null() {
            "the application's motion planner failed".to_owned()
        } else {
            unsafe { text(reason, "reason")? }.to_owned()
        };
        r.path = None;
        r.failure = Some(reason);
        Ok(())
    })
}

/// `foliated_sampler_create`.
#[no_mangle]
pub unsafe extern "C" fn foliated_sampler_create(
    task: *const foliated_motion_task,
    out: *mut *mut foliated_sampler,
) -> i32 {
    call("foliated_sampler_create", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let t = unsafe { handle(task, "task")? };
        let sampler = foliated_sampler {
            sampler: GuidedSampler::new(&t.guidance, &t.bounds, t.seed),
            dof: t.bounds.len(),
            charts: t.guidance.charts.len(),
        };
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, sampler) };
        Ok(())
    })
}

/// `foliated_sampler_set_charts`.
#[no_mangle]
pub unsafe extern "C" fn foliated_sampler_set_charts(
    sampler: *mut foliated_sampler,
    usable: *const u8,
    count: usize,
    radius: f64,
) -> i32 {
    call("foliated_sampler_set_charts", || -> Done {
        // SAFETY: pointers as the header documents.
        let s = unsafe { handle_mut(sampler, "sampler")? };
        if count != s.charts {
            return Err(Fail::size(format!(
                "`count` is {count}, expected the task's {} chart seed(s)",
                s.charts
            )));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(Fail::invalid(format!("`radius` is {radius}, expected > 0")));
        }
        let u = unsafe { values(usable, count, "usable")? };
        s.sampler.set_charts(u, radius);
        Ok(())
    })
}

/// `foliated_sampler_draw`.
#[no_mangle]
pub unsafe extern "C" fn foliated_sampler_draw(
    sampler: *mut foliated_sampler,
    q: *mut f64,
    dof: usize,
    u: *mut f64,
    k: usize,
    chart: *mut i64,
) -> i32 {
    call("foliated_sampler_draw", || -> Done {
        // SAFETY: pointers as the header documents.
        let s = unsafe { handle_mut(sampler, "sampler")? };
        check_dof(dof, s.dof, "dof")?;
        if chart.is_null() {
            return Err(Fail::new(super::FOLIATED_ERROR_NULL, "`chart` is NULL"));
        }
        let (q, u) = unsafe { (values_mut(q, dof, "q")?, values_mut(u, k, "u")?) };
        let which = s.sampler.draw(q, u);
        if which < -1 {
            return Err(Fail::size("the sample buffers do not fit the task"));
        }
        unsafe { put(chart, which, "chart") }
    })
}

/// `foliated_sampler_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_sampler_free(sampler: *mut foliated_sampler) {
    // SAFETY: a handle from foliated_sampler_create, released once.
    unsafe { free(sampler) }
}
