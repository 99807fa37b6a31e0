//! The C ABI under misuse (issue 14): sizes beyond the documented limits and size products that
//! wrap, configurations outside the joint bounds or not finite, a planner used from two threads at
//! once or reentrantly from its own motion callback, and a last error that never goes stale. Each
//! returns a status with a message; nothing aborts.
#![allow(unsafe_code)]

use std::ffi::{c_void, CStr};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::Duration;

use foliated::capi::*;

fn last_error() -> String {
    // SAFETY: the library returns a NUL-terminated string valid until the next call.
    unsafe { CStr::from_ptr(foliated_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn rejects(status: i32, want: i32, needle: &str) {
    let msg = last_error();
    assert_eq!(status, want, "`{needle}`: {msg}");
    assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
}

const LO: [f64; 2] = [-1.0, -1.0];
const HI: [f64; 2] = [1.0, 1.0];

/// A 2-joint problem of two one-manifold foliations, one intersection at the origin, one query.
unsafe fn problem() -> *mut foliated_problem {
    let mut p = null_mut();
    unsafe {
        assert_eq!(
            foliated_problem_create(LO.as_ptr(), HI.as_ptr(), 2, &mut p),
            FOLIATED_OK
        );
        assert_eq!(
            foliated_problem_add_foliation(p, c"a".as_ptr(), 1, null(), 0, null_mut()),
            FOLIATED_OK
        );
        assert_eq!(
            foliated_problem_add_foliation(p, c"b".as_ptr(), 1, null(), 0, null_mut()),
            FOLIATED_OK
        );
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

#[test]
fn sizes_beyond_the_limits_and_wrapping_products_are_range_errors() {
    unsafe {
        let p = problem();
        let t = std::time::Instant::now();
        let mut i = 0usize;
        rejects(
            foliated_problem_add_foliation(p, c"x".as_ptr(), 100_000, null(), 0, &mut i),
            FOLIATED_ERROR_RANGE,
            "`co_parameters` is 100000, beyond the limit (at most 4096)",
        );
        // 2^32 co-parameters: co_parameters² wraps a 64-bit size to 0.
        let one = [1.0];
        rejects(
            foliated_problem_add_foliation(p, c"x".as_ptr(), 1 << 32, one.as_ptr(), 0, &mut i),
            FOLIATED_ERROR_RANGE,
            "co_parameters",
        );
        assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
        let mut q = null_mut();
        rejects(
            foliated_problem_create(LO.as_ptr(), HI.as_ptr(), 1_000_000, &mut q),
            FOLIATED_ERROR_RANGE,
            "`dof` is 1000000",
        );
        assert!(q.is_null());
        // A buffer length whose byte size cannot exist.
        let mut lo = [0.0; 2];
        rejects(
            foliated_problem_bounds(p, lo.as_mut_ptr(), lo.as_mut_ptr(), usize::MAX),
            FOLIATED_ERROR_SIZE,
            "`dof`",
        );
        // GMM fits: a configuration count whose product with dof wraps, path lengths whose sum wraps.
        let data = [0.0; 8];
        let lengths = [usize::MAX, 2];
        let mut g = null_mut();
        rejects(
            foliated_gmm_fit(
                data.as_ptr(),
                usize::MAX / 2 + 1,
                2,
                lengths.as_ptr(),
                2,
                2,
                0,
                &mut g,
            ),
            FOLIATED_ERROR_RANGE,
            "overflows",
        );
        rejects(
            foliated_gmm_fit(data.as_ptr(), 4, 2, lengths.as_ptr(), 2, 2, 0, &mut g),
            FOLIATED_ERROR_RANGE,
            "overflow",
        );
        rejects(
            foliated_gmm_fit(
                data.as_ptr(),
                4,
                2,
                [4usize].as_ptr(),
                1,
                1_000_000,
                0,
                &mut g,
            ),
            FOLIATED_ERROR_RANGE,
            "`components` is 1000000",
        );
        assert!(g.is_null());
        foliated_problem_free(p);
    }
}

#[test]
fn configurations_outside_the_bounds_or_not_finite_are_invalid() {
    unsafe {
        let p = problem();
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
        for (q, needle) in [
            ([2.0, 0.0], "outside the joint bounds"),
            ([0.0, -1.5], "outside the joint bounds"),
            ([f64::NAN, 0.0], "not finite"),
            ([0.0, f64::INFINITY], "not finite"),
        ] {
            rejects(
                foliated_problem_add_intersection(p, a, b, q.as_ptr(), 2),
                FOLIATED_ERROR_INVALID,
                needle,
            );
            rejects(
                foliated_problem_add_query(p, a, q.as_ptr(), b, [0.0, 0.0].as_ptr(), 2, null_mut()),
                FOLIATED_ERROR_INVALID,
                needle,
            );
        }
        let mut info = foliated_problem_info {
            struct_size: std::mem::size_of::<foliated_problem_info>(),
            dof: 0,
            foliations: 0,
            manifolds: 0,
            intersections: 0,
            queries: 0,
            has_world: 0,
        };
        assert_eq!(foliated_problem_get_info(p, &mut info), FOLIATED_OK);
        assert_eq!(
            (info.intersections, info.queries),
            (1, 1),
            "nothing was added"
        );
        foliated_problem_free(p);
    }
}

#[test]
fn the_last_error_describes_the_latest_call_only() {
    unsafe {
        let mut p = null_mut();
        assert_ne!(
            foliated_problem_create(LO.as_ptr(), HI.as_ptr(), 0, &mut p),
            FOLIATED_OK
        );
        assert!(!last_error().is_empty());
        assert_eq!(
            foliated_problem_create(LO.as_ptr(), HI.as_ptr(), 2, &mut p),
            FOLIATED_OK
        );
        assert_eq!(last_error(), "", "a success leaves a stale message");
        foliated_problem_free(p);
    }
}

/// Shared with the motion callback.
struct Shared {
    planner: *mut foliated_planner,
    /// Status of the reentrant call made from inside the callback.
    reentrant: AtomicI32,
    /// Status of a NaN sample recorded from inside the callback.
    nan_sample: AtomicI32,
    sleep: Duration,
}

unsafe extern "C" fn motion(
    user: *mut c_void,
    task: *const foliated_motion_task,
    result: *mut foliated_motion_result,
) -> i32 {
    unsafe {
        let shared = &*(user as *const Shared);
        let mut s = null_mut();
        shared.reentrant.store(
            foliated_planner_solve_with(shared.planner, 0, null(), Some(motion), user, &mut s),
            Ordering::SeqCst,
        );
        foliated_solution_free(s);
        shared.nan_sample.store(
            foliated_motion_result_add_sample(result, [f64::NAN, 0.0].as_ptr(), 2, 0, 0),
            Ordering::SeqCst,
        );
        std::thread::sleep(shared.sleep);
        let (mut start, mut goal) = ([0.0; 2], [0.0; 2]);
        foliated_motion_task_start(task, start.as_mut_ptr(), 2);
        foliated_motion_task_goal(task, goal.as_mut_ptr(), 2);
        let path = [start[0], start[1], goal[0], goal[1]];
        foliated_motion_result_set_path(result, path.as_ptr(), 2, 4)
    }
}

struct SendPtr(*mut foliated_planner);
// SAFETY: the test hands the planner to another thread on purpose, to see the library refuse it.
unsafe impl Send for SendPtr {}

#[test]
fn a_planner_in_use_refuses_a_second_call_with_busy() {
    unsafe {
        let p = problem();
        let mut planner = null_mut();
        assert_eq!(
            foliated_planner_create(c"mtg".as_ptr(), p, null(), &mut planner),
            FOLIATED_OK
        );
        let shared = Shared {
            planner,
            reentrant: AtomicI32::new(-1),
            nan_sample: AtomicI32::new(-1),
            sleep: Duration::from_millis(300),
        };
        let other = SendPtr(planner);
        let probe = std::thread::spawn(move || {
            let other = other;
            std::thread::sleep(Duration::from_millis(100));
            let mut v = 0.0;
            // A live planner; the library must refuse the concurrent call.
            let status = foliated_planner_get_param(other.0, c"p_small".as_ptr(), &mut v);
            (status, last_error())
        });
        let mut s = null_mut();
        let status = foliated_planner_solve_with(
            planner,
            0,
            null(),
            Some(motion),
            &shared as *const Shared as *mut c_void,
            &mut s,
        );
        assert_eq!(status, FOLIATED_OK, "{}", last_error());
        let (busy, msg) = probe.join().unwrap();
        assert_eq!(busy, FOLIATED_ERROR_BUSY, "concurrent call: {msg}");
        assert!(msg.contains("in use"), "{msg}");
        assert_eq!(
            shared.reentrant.load(Ordering::SeqCst),
            FOLIATED_ERROR_BUSY,
            "reentrant call"
        );
        assert_eq!(
            shared.nan_sample.load(Ordering::SeqCst),
            FOLIATED_ERROR_INVALID,
            "NaN sample"
        );
        // Free again once the solve returned.
        let mut v = 0.0;
        assert_eq!(
            foliated_planner_get_param(planner, c"p_small".as_ptr(), &mut v),
            FOLIATED_OK
        );
        foliated_solution_free(s);
        foliated_planner_free(planner);
        foliated_problem_free(p);
    }
}
