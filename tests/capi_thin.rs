//! Thin foliations declared through the C ABI (`foliated_problem_set_thin`): the Atlas variants
//! ask for an atlas (`foliated_motion_task_info::use_atlas`) in the manifolds of a foliation
//! declared thin and in no other; the other variants never do; a problem built through the C ABI
//! without a declaration gets no atlas (its foliations describe no constraint), and -1 restores
//! that.
#![allow(unsafe_code)]

use std::ffi::{c_void, CStr};
use std::ptr::{null, null_mut};

use foliated::capi::*;

fn last_error() -> String {
    // SAFETY: the library returns a NUL-terminated string valid until the next call.
    unsafe { CStr::from_ptr(foliated_last_error()) }
        .to_string_lossy()
        .into_owned()
}

const LO: [f64; 2] = [-1.0, -1.0];
const HI: [f64; 2] = [1.0, 1.0];

/// A 2-joint problem of two one-manifold foliations `a` and `b`, one intersection at the origin,
/// one query from `a` to `b`; foliation `a` declared `thin_a` (None: no call).
unsafe fn problem(thin_a: Option<i32>) -> *mut foliated_problem {
    let mut p = null_mut();
    let (a, b) = (
        foliated_manifold {
            foliation: 0,
            co_parameter: 0,
        },
        foliated_manifold {
            foliation: 1,
            co_parameter: 0,
        },
    );
    unsafe {
        assert_eq!(
            foliated_problem_create(LO.as_ptr(), HI.as_ptr(), 2, &mut p),
            FOLIATED_OK
        );
        for name in [c"a", c"b"] {
            assert_eq!(
                foliated_problem_add_foliation(p, name.as_ptr(), 1, null(), 0, null_mut()),
                FOLIATED_OK
            );
        }
        if let Some(t) = thin_a {
            assert_eq!(
                foliated_problem_set_thin(p, 0, t),
                FOLIATED_OK,
                "{}",
                last_error()
            );
        }
        assert_eq!(
            foliated_problem_add_intersection(p, a, b, [0.0, 0.0].as_ptr(), 2),
            FOLIATED_OK
        );
        assert_eq!(
            foliated_problem_add_query(
                p,
                a,
                [-0.5, 0.0].as_ptr(),
                b,
                [0.5, 0.0].as_ptr(),
                2,
                null_mut()
            ),
            FOLIATED_OK
        );
    }
    p
}

/// A small GMM of straight paths across the square.
unsafe fn gmm() -> *mut foliated_gmm {
    let mut q = Vec::new();
    let mut lengths = Vec::new();
    for i in 0..12 {
        let t = i as f64 / 12.0 * std::f64::consts::TAU;
        let (a, b) = (
            [0.9 * t.cos(), 0.9 * t.sin()],
            [-0.8 * t.sin(), 0.7 * t.cos()],
        );
        for k in 0..10 {
            let s = k as f64 / 9.0;
            q.extend([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
        }
        lengths.push(10);
    }
    let mut g = null_mut();
    unsafe {
        assert_eq!(
            foliated_gmm_fit(
                q.as_ptr(),
                q.len() / 2,
                2,
                lengths.as_ptr(),
                lengths.len(),
                4,
                1,
                &mut g
            ),
            FOLIATED_OK,
            "{}",
            last_error()
        );
    }
    g
}

/// (foliation, use_atlas) of every motion task.
type Seen = Vec<(usize, i32)>;

unsafe extern "C" fn motion(
    user: *mut c_void,
    task: *const foliated_motion_task,
    result: *mut foliated_motion_result,
) -> i32 {
    unsafe {
        let seen = &mut *(user as *mut Seen);
        let mut info: foliated_motion_task_info = std::mem::zeroed();
        info.struct_size = std::mem::size_of::<foliated_motion_task_info>();
        if foliated_motion_task_get_info(task, &mut info) != FOLIATED_OK {
            return FOLIATED_ERROR_INTERNAL;
        }
        seen.push((info.manifold.foliation, info.use_atlas));
        let (mut start, mut goal) = ([0.0; 2], [0.0; 2]);
        foliated_motion_task_start(task, start.as_mut_ptr(), 2);
        foliated_motion_task_goal(task, goal.as_mut_ptr(), 2);
        let path = [start[0], start[1], goal[0], goal[1]];
        foliated_motion_result_set_path(result, path.as_ptr(), 2, 4)
    }
}

/// The motion tasks planner `name` hands out for the query of `problem(thin_a)`, solved.
fn tasks(name: &CStr, thin_a: Option<i32>) -> Seen {
    unsafe {
        let p = problem(thin_a);
        let g = gmm();
        let mut planner = null_mut();
        assert_eq!(
            foliated_planner_create(name.as_ptr(), p, g, &mut planner),
            FOLIATED_OK,
            "{}",
            last_error()
        );
        let mut seen: Seen = Vec::new();
        let mut s = null_mut();
        assert_eq!(
            foliated_planner_solve_with(
                planner,
                0,
                null(),
                Some(motion),
                &mut seen as *mut Seen as *mut c_void,
                &mut s
            ),
            FOLIATED_OK,
            "{}",
            last_error()
        );
        let mut info: foliated_solution_info = std::mem::zeroed();
        info.struct_size = std::mem::size_of::<foliated_solution_info>();
        assert_eq!(foliated_solution_get_info(s, &mut info), FOLIATED_OK);
        assert_eq!(info.success, 1, "{name:?}: the query is not solved");
        foliated_solution_free(s);
        foliated_planner_free(planner);
        foliated_gmm_free(g);
        foliated_problem_free(p);
        assert!(
            seen.iter().any(|t| t.0 == 0) && seen.iter().any(|t| t.0 == 1),
            "{name:?}: tasks {seen:?} do not cover both foliations"
        );
        seen
    }
}

#[test]
fn atlas_variants_plan_declared_thin_foliations_on_an_atlas() {
    for name in [c"repmap-atlas", c"repmap-atlas-dynamic"] {
        let seen = tasks(name, Some(1));
        for (foliation, atlas) in &seen {
            assert_eq!(
                *atlas,
                i32::from(*foliation == 0),
                "{name:?}: only foliation 0 is thin: {seen:?}"
            );
        }
    }
}

#[test]
fn without_a_declaration_or_with_another_variant_no_task_is_on_an_atlas() {
    for (name, thin) in [
        (c"repmap-atlas", None),
        (c"repmap-atlas", Some(-1)),
        (c"repmap-atlas", Some(0)),
        (c"repmap", Some(1)),
        (c"repmap-dynamic", Some(1)),
        (c"mtg", Some(1)),
        (c"alef", Some(1)),
    ] {
        let seen = tasks(name, thin);
        assert!(
            seen.iter().all(|t| t.1 == 0),
            "{name:?} with thin {thin:?}: {seen:?}"
        );
    }
}

#[test]
fn a_bad_declaration_is_refused() {
    unsafe {
        let p = problem(None);
        assert_eq!(
            foliated_problem_set_thin(null_mut(), 0, 1),
            FOLIATED_ERROR_NULL
        );
        assert_eq!(foliated_problem_set_thin(p, 2, 1), FOLIATED_ERROR_INVALID);
        assert!(last_error().contains("2 foliation(s)"), "{}", last_error());
        assert_eq!(foliated_problem_set_thin(p, 0, 7), FOLIATED_ERROR_INVALID);
        assert!(last_error().contains("`thin` is 7"), "{}", last_error());
        foliated_problem_free(p);
    }
}
