//! `foliated_solution_*`: what a query found, and its figures.

use std::ffi::{c_char, CString};

use super::{call, foliated_manifold, free, handle, put, sized_put, values_mut, Done, Fail};
use crate::planners::TrialResult;

/// `foliated_solution_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_solution_info {
    /// sizeof this struct.
    pub struct_size: usize,
    /// 1 on success.
    pub success: i32,
    /// Segments.
    pub segments: usize,
    /// Joints.
    pub dof: usize,
    /// Wall clock (s).
    pub planning_time_s: f64,
    /// Joint-space length.
    pub solution_length: f64,
    /// Lead time (s).
    pub lead_s: f64,
    /// Motion time (s).
    pub motion_s: f64,
    /// Update time (s).
    pub update_s: f64,
    /// Leads tried.
    pub attempts: usize,
    /// Motion tasks planned.
    pub motion_tasks: usize,
    /// Samples drawn.
    pub samples: usize,
    /// Roadmap nodes in use.
    pub roadmap_used: usize,
    /// Roadmap nodes in all.
    pub roadmap_total: usize,
}

/// `foliated_solution`.
pub struct foliated_solution {
    result: TrialResult,
    dof: usize,
    failure: CString,
}

impl foliated_solution {
    pub(crate) fn new(result: TrialResult, dof: usize) -> foliated_solution {
        let failure = match (&result.failure, result.success) {
            (_, true) | (None, false) => String::new(),
            (Some(f), false) => f.clone(),
        };
        foliated_solution {
            result,
            dof,
            failure: CString::new(failure.replace('\0', " ")).unwrap_or_default(),
        }
    }

    fn segment(&self, i: usize) -> Result<&crate::planners::Segment, Fail> {
        self.result.segments.get(i).ok_or_else(|| {
            Fail::invalid(format!(
                "`i` is {i}, but the solution has {} segment(s)",
                self.result.segments.len()
            ))
        })
    }
}

/// `foliated_solution_get_info`.
#[no_mangle]
pub unsafe extern "C" fn foliated_solution_get_info(
    solution: *const foliated_solution,
    info: *mut foliated_solution_info,
) -> i32 {
    call("foliated_solution_get_info", || -> Done {
        // SAFETY: pointers as the header documents.
        let s = unsafe { handle(solution, "solution")? };
        let r = &s.result;
        let value = foliated_solution_info {
            struct_size: std::mem::size_of::<foliated_solution_info>(),
            success: i32::from(r.success),
            segments: r.segments.len(),
            dof: s.dof,
            planning_time_s: r.planning_time_s,
            solution_length: r.solution_length,
            lead_s: r.time.lead_s,
            motion_s: r.time.motion_s,
            update_s: r.time.update_s,
            attempts: r.attempts,
            motion_tasks: r.motion_tasks,
            samples: r.samples,
            roadmap_used: r.roadmap_used,
            roadmap_total: r.roadmap_total,
        };
        unsafe { sized_put(info, value, "info") }
    })
}

/// `foliated_solution_failure`.
#[no_mangle]
pub unsafe extern "C" fn foliated_solution_failure(
    solution: *const foliated_solution,
) -> *const c_char {
    // SAFETY: null or a handle from this library; the string lives as long as the handle.
    match unsafe { solution.as_ref() } {
        Some(s) => s.failure.as_ptr(),
        None => c"".as_ptr(),
    }
}

/// `foliated_solution_segment`.
#[no_mangle]
pub unsafe extern "C" fn foliated_solution_segment(
    solution: *const foliated_solution,
    i: usize,
    manifold: *mut foliated_manifold,
    waypoint_count: *mut usize,
) -> i32 {
    call("foliated_solution_segment", || -> Done {
        // SAFETY: pointers as the header documents.
        let s = unsafe { handle(solution, "solution")? };
        let seg = s.segment(i)?;
        unsafe {
            put(manifold, seg.manifold.into(), "manifold")?;
            put(waypoint_count, seg.waypoints.len(), "waypoint_count")
        }
    })
}

/// `foliated_solution_waypoints`.
#[no_mangle]
pub unsafe extern "C" fn foliated_solution_waypoints(
    solution: *const foliated_solution,
    i: usize,
    out: *mut f64,
    len: usize,
) -> i32 {
    call("foliated_solution_waypoints", || -> Done {
        // SAFETY: pointers as the header documents.
        let s = unsafe { handle(solution, "solution")? };
        let seg = s.segment(i)?;
        let want = seg.waypoints.len() * s.dof;
        if len != want {
            return Err(Fail::size(format!(
                "`len` is {len}, expected {} waypoints × {} joints = {want}",
                seg.waypoints.len(),
                s.dof
            )));
        }
        let out = unsafe { values_mut(out, len, "out")? };
        for (chunk, w) in out.chunks_mut(s.dof).zip(&seg.waypoints) {
            chunk.copy_from_slice(w);
        }
        Ok(())
    })
}

/// `foliated_solution_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_solution_free(solution: *mut foliated_solution) {
    // SAFETY: a handle from foliated_planner_solve(_with), released once.
    unsafe { free(solution) }
}
