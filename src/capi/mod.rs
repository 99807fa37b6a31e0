//! The C ABI of `include/foliated.h`: opaque handles over problems, GMMs, planners and solutions,
//! for C and C++ applications (the C++ layer is `include/foliated/*.h`).
//!
//! Every exported function returns a status, never panics across the boundary (each body runs
//! under `call`, which catches panics) and records a message for `foliated_last_error` on
//! failure. The header and these exports are checked against each other at compile time
//! (`build.rs` runs bindgen on the header; see `header_agrees`).
//!
//! # Safety
//! The exported functions are `unsafe extern "C"`: every pointer argument must be null or valid
//! for the access the header documents (handles from this library, buffers of the given length).
//! Null pointers and wrong lengths are detected and rejected; dangling pointers cannot be.
#![allow(unsafe_code, non_camel_case_types, clippy::missing_safety_doc)]

mod gmm;
mod motion;
mod planner;
mod problem;
mod solution;

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub use gmm::*;
pub use motion::*;
pub use planner::*;
pub use problem::*;
pub use solution::*;

/// `foliated_status` of the header.
pub type foliated_status = i32;
/// Success.
pub const FOLIATED_OK: foliated_status = 0;
/// A required pointer was null.
pub const FOLIATED_ERROR_NULL: foliated_status = 1;
/// A length or `struct_size` did not match.
pub const FOLIATED_ERROR_SIZE: foliated_status = 2;
/// An argument is out of range or malformed.
pub const FOLIATED_ERROR_INVALID: foliated_status = 3;
/// A name is unknown or a file could not be read.
pub const FOLIATED_ERROR_NOT_FOUND: foliated_status = 4;
/// Not possible on this handle.
pub const FOLIATED_ERROR_UNSUPPORTED: foliated_status = 5;
/// An internal failure.
pub const FOLIATED_ERROR_INTERNAL: foliated_status = 6;
/// Returned by a motion callback: end the query now (not an error).
pub const FOLIATED_STOPPED: foliated_status = 7;
/// A count or size beyond a documented limit ([`crate::limits`]), or a size computation that
/// would overflow.
pub const FOLIATED_ERROR_RANGE: foliated_status = 8;
/// The handle is in use by another call: from another thread, or from a motion callback of the
/// same handle's solve.
pub const FOLIATED_ERROR_BUSY: foliated_status = 9;
/// The ABI version (`FOLIATED_ABI_VERSION` of the header).
pub const FOLIATED_ABI_VERSION: u32 = 1;

/// A failed call: its status and message.
#[derive(Debug)]
pub(crate) struct Fail {
    status: foliated_status,
    message: String,
}

impl Fail {
    pub(crate) fn new(status: foliated_status, message: impl Into<String>) -> Fail {
        Fail {
            status,
            message: message.into(),
        }
    }
    pub(crate) fn invalid(message: impl Into<String>) -> Fail {
        Fail::new(FOLIATED_ERROR_INVALID, message)
    }
    pub(crate) fn size(message: impl Into<String>) -> Fail {
        Fail::new(FOLIATED_ERROR_SIZE, message)
    }
    pub(crate) fn range(message: impl Into<String>) -> Fail {
        Fail::new(FOLIATED_ERROR_RANGE, message)
    }
}

/// `a * b`, or a range failure naming `what` when the product overflows `size_t`.
pub(crate) fn checked_mul(a: usize, b: usize, what: &str) -> Result<usize, Fail> {
    a.checked_mul(b)
        .ok_or_else(|| Fail::range(format!("`{what}` = {a} x {b} overflows size_t")))
}

/// `value`, or a range failure when it exceeds `max` (a limit of [`crate::limits`]).
pub(crate) fn at_most(value: usize, max: usize, what: &str) -> Result<usize, Fail> {
    if value > max {
        return Err(Fail::range(format!(
            "`{what}` is {value}, beyond the limit (at most {max})"
        )));
    }
    Ok(value)
}

type Done = Result<(), Fail>;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    let c = CString::new(message.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Runs the body of an exported function: its failure or panic becomes a status and the thread's
/// last error. `function` names the call in messages.
pub(crate) fn call(function: &str, body: impl FnOnce() -> Done) -> foliated_status {
    // The last error describes the latest call only: a success clears it.
    set_last_error("");
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => FOLIATED_OK,
        Ok(Err(f)) => {
            set_last_error(&format!("{function}: {}", f.message));
            f.status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(&format!("{function}: internal error: {what}"));
            FOLIATED_ERROR_INTERNAL
        }
    }
}

/// The handle behind `p`, or a null-pointer failure naming `what`.
pub(crate) unsafe fn handle<'a, T>(p: *const T, what: &str) -> Result<&'a T, Fail> {
    // SAFETY: the caller passes null or a pointer from this library's *_create functions.
    unsafe { p.as_ref() }.ok_or_else(|| Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")))
}

/// The mutable handle behind `p`.
pub(crate) unsafe fn handle_mut<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, Fail> {
    // SAFETY: as `handle`; the header allows one thread per handle at a time.
    unsafe { p.as_mut() }.ok_or_else(|| Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")))
}

/// Fails when `len` values of `T` cannot be one slice (more than `isize::MAX` bytes): no buffer
/// of that length exists, so the length is wrong.
fn slice_bytes<T>(len: usize, what: &str) -> Done {
    match len.checked_mul(std::mem::size_of::<T>()) {
        Some(b) if b <= isize::MAX as usize => Ok(()),
        _ => Err(Fail::range(format!(
            "`{what}` length {len} x {} bytes is larger than any buffer",
            std::mem::size_of::<T>()
        ))),
    }
}

/// `len` values at `p` (which may be null only when `len` is 0).
pub(crate) unsafe fn values<'a, T>(p: *const T, len: usize, what: &str) -> Result<&'a [T], Fail> {
    if len == 0 {
        return Ok(&[]);
    }
    slice_bytes::<T>(len, what)?;
    if p.is_null() {
        return Err(Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")));
    }
    // SAFETY: non-null, and the caller promises `len` readable values (the header's contract).
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// `len` writable values at `p` (which may be null only when `len` is 0).
pub(crate) unsafe fn values_mut<'a, T>(
    p: *mut T,
    len: usize,
    what: &str,
) -> Result<&'a mut [T], Fail> {
    if len == 0 {
        return Ok(&mut []);
    }
    slice_bytes::<T>(len, what)?;
    if p.is_null() {
        return Err(Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")));
    }
    // SAFETY: non-null, and the caller promises `len` writable values (the header's contract).
    Ok(unsafe { std::slice::from_raw_parts_mut(p, len) })
}

/// The UTF-8 string at `p`.
pub(crate) unsafe fn text<'a>(p: *const c_char, what: &str) -> Result<&'a str, Fail> {
    if p.is_null() {
        return Err(Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")));
    }
    // SAFETY: non-null, and the caller passes a NUL-terminated string (the header's contract).
    unsafe { CStr::from_ptr(p) }
        .to_str()
        .map_err(|_| Fail::invalid(format!("`{what}` is not UTF-8")))
}

/// Writes `value` through the out-pointer `p`.
pub(crate) unsafe fn put<T>(p: *mut T, value: T, what: &str) -> Done {
    // SAFETY: the caller passes null or a writable pointer (the header's contract).
    let slot = unsafe { p.as_mut() }
        .ok_or_else(|| Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")))?;
    *slot = value;
    Ok(())
}

/// Writes a new handle through `out` (null-checked before any work by [`check_out`]).
pub(crate) unsafe fn put_handle<T>(out: *mut *mut T, value: T) {
    // SAFETY: `out` was checked non-null by `check_out` at the start of the call.
    unsafe { *out = Box::into_raw(Box::new(value)) };
}

/// Fails when the out-pointer is null; sets it to null otherwise (so it is null on failure).
pub(crate) unsafe fn check_out<T>(out: *mut *mut T) -> Done {
    // SAFETY: the caller passes null or a writable pointer (the header's contract).
    unsafe { put(out, std::ptr::null_mut(), "out") }
}

/// Releases a handle made by [`put_handle`].
pub(crate) unsafe fn free<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: `p` came from `Box::into_raw` in `put_handle` and is released once (the header's
        // contract); dropping cannot unwind into C: our handles' destructors do not panic.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(p) })));
    }
}

/// Fails unless `got` (a struct's `struct_size`) equals the size of `T`.
pub(crate) fn struct_size<T>(got: usize, what: &str) -> Done {
    let want = std::mem::size_of::<T>();
    if got != want {
        return Err(Fail::size(format!(
            "`{what}.struct_size` is {got}, expected {want} (set it to sizeof the struct)"
        )));
    }
    Ok(())
}

/// Reads a struct whose first field is its `struct_size`, after checking that size.
pub(crate) unsafe fn sized_ref<'a, T>(p: *const T, what: &str) -> Result<&'a T, Fail> {
    if p.is_null() {
        return Err(Fail::new(FOLIATED_ERROR_NULL, format!("`{what}` is NULL")));
    }
    // SAFETY: non-null; the first field of every sized struct of the header is a size_t, so it is
    // read before the rest, whose size it vouches for.
    let size = unsafe { *(p as *const usize) };
    struct_size::<T>(size, what)?;
    // SAFETY: the struct is as large as `T`, as its caller declared.
    Ok(unsafe { &*p })
}

/// Writes a struct whose first field is its `struct_size`, after checking that size.
pub(crate) unsafe fn sized_put<T>(p: *mut T, value: T, what: &str) -> Done {
    // SAFETY: as `sized_ref`.
    unsafe { sized_ref(p as *const T, what)? };
    // SAFETY: checked non-null and of the right size above.
    unsafe { *p = value };
    Ok(())
}

/// `foliated_abi_version`.
#[no_mangle]
pub extern "C" fn foliated_abi_version() -> u32 {
    FOLIATED_ABI_VERSION
}

/// `foliated_version`.
#[no_mangle]
pub extern "C" fn foliated_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// `foliated_last_error`.
#[no_mangle]
pub extern "C" fn foliated_last_error() -> *const c_char {
    // The CString lives in the thread-local until the next call on this thread.
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Compile-time agreement of `include/foliated.h` with these exports: `build.rs` runs bindgen on
/// the header and writes, for every function it declares, a constant of the header's function
/// pointer type initialised with our export of that name (so a missing export or a different
/// signature does not compile), the header's constants compared with ours, and the header's
/// structs, whose layout the tests compare with ours.
#[cfg(test)]
mod header_agrees {
    #[allow(dead_code, non_upper_case_globals, clippy::all)]
    mod header {
        include!(concat!(env!("OUT_DIR"), "/foliated_h_types.rs"));
    }
    mod signatures {
        #[allow(unused_imports)]
        use crate::capi::*;
        include!(concat!(env!("OUT_DIR"), "/foliated_h_check.rs"));
    }

    use std::mem::{align_of, offset_of, size_of};

    macro_rules! same_layout {
        ($t:ident { $($f:ident),* }) => {{
            assert_eq!(size_of::<header::$t>(), size_of::<super::$t>(), "size of {}", stringify!($t));
            assert_eq!(align_of::<header::$t>(), align_of::<super::$t>(), "alignment of {}", stringify!($t));
            $(assert_eq!(
                offset_of!(header::$t, $f),
                offset_of!(super::$t, $f),
                "offset of {}.{}", stringify!($t), stringify!($f)
            );)*
        }};
    }

    #[test]
    fn structs_have_the_header_layout() {
        same_layout!(foliated_manifold {
            foliation,
            co_parameter
        });
        same_layout!(foliated_problem_info {
            struct_size,
            dof,
            foliations,
            manifolds,
            intersections,
            queries,
            has_world
        });
        same_layout!(foliated_options {
            struct_size,
            max_attempts,
            keep_experience,
            motion_time,
            query_time,
            seed
        });
        same_layout!(foliated_motion_task_info {
            struct_size,
            manifold,
            dof,
            time_limit,
            seed,
            use_atlas,
            index,
            charts,
            gaussians
        });
        same_layout!(foliated_solution_info {
            struct_size,
            success,
            segments,
            dof,
            planning_time_s,
            solution_length,
            lead_s,
            motion_s,
            update_s,
            attempts,
            motion_tasks,
            samples,
            roadmap_used,
            roadmap_total
        });
        same_layout!(foliated_gmm_fit_options {
            struct_size,
            method,
            components,
            restarts,
            tolerance,
            max_iterations,
            seed
        });
        same_layout!(foliated_gmm_info {
            struct_size,
            components,
            dof,
            edges,
            method,
            converged,
            iterations,
            lower_bound
        });
    }

    /// The header's `#define`s have our values.
    #[test]
    fn constants_have_the_header_values() {
        use super::*;
        for (name, header, ours) in [
            (
                "FOLIATED_OK",
                header::FOLIATED_OK as i64,
                FOLIATED_OK as i64,
            ),
            (
                "FOLIATED_ERROR_NULL",
                header::FOLIATED_ERROR_NULL as i64,
                FOLIATED_ERROR_NULL as i64,
            ),
            (
                "FOLIATED_ERROR_SIZE",
                header::FOLIATED_ERROR_SIZE as i64,
                FOLIATED_ERROR_SIZE as i64,
            ),
            (
                "FOLIATED_ERROR_INVALID",
                header::FOLIATED_ERROR_INVALID as i64,
                FOLIATED_ERROR_INVALID as i64,
            ),
            (
                "FOLIATED_ERROR_NOT_FOUND",
                header::FOLIATED_ERROR_NOT_FOUND as i64,
                FOLIATED_ERROR_NOT_FOUND as i64,
            ),
            (
                "FOLIATED_ERROR_UNSUPPORTED",
                header::FOLIATED_ERROR_UNSUPPORTED as i64,
                FOLIATED_ERROR_UNSUPPORTED as i64,
            ),
            (
                "FOLIATED_ERROR_INTERNAL",
                header::FOLIATED_ERROR_INTERNAL as i64,
                FOLIATED_ERROR_INTERNAL as i64,
            ),
            (
                "FOLIATED_STOPPED",
                header::FOLIATED_STOPPED as i64,
                FOLIATED_STOPPED as i64,
            ),
            (
                "FOLIATED_ERROR_RANGE",
                header::FOLIATED_ERROR_RANGE as i64,
                FOLIATED_ERROR_RANGE as i64,
            ),
            (
                "FOLIATED_ERROR_BUSY",
                header::FOLIATED_ERROR_BUSY as i64,
                FOLIATED_ERROR_BUSY as i64,
            ),
            (
                "FOLIATED_ABI_VERSION",
                header::FOLIATED_ABI_VERSION as i64,
                FOLIATED_ABI_VERSION as i64,
            ),
            (
                "FOLIATED_GMM_DP",
                header::FOLIATED_GMM_DP as i64,
                FOLIATED_GMM_DP as i64,
            ),
            (
                "FOLIATED_GMM_EM",
                header::FOLIATED_GMM_EM as i64,
                FOLIATED_GMM_EM as i64,
            ),
        ] {
            assert_eq!(header, ours, "{name}");
        }
    }

    /// Every `extern "C"` function of `src/capi/` is declared by the header.
    #[test]
    fn every_export_is_in_the_header() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/src/capi");
        let mut exports = Vec::new();
        for entry in std::fs::read_dir(dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            for line in text.lines() {
                let line = line.trim_start();
                if let Some(rest) = line
                    .strip_prefix("pub unsafe extern \"C\" fn ")
                    .or_else(|| line.strip_prefix("pub extern \"C\" fn "))
                {
                    exports.push(rest.split('(').next().unwrap().to_string());
                }
            }
        }
        assert!(exports.len() > 30, "found only {exports:?}");
        for e in &exports {
            assert!(
                signatures::HEADER_FUNCTIONS.contains(&e.as_str()),
                "`{e}` is exported but not declared in include/foliated.h"
            );
        }
        assert_eq!(exports.len(), signatures::HEADER_FUNCTIONS.len());
    }
}
