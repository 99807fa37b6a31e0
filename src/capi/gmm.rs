//! `foliated_gmm_*`: the repetition roadmap's distributions, shipped or fitted to the
//! application's paths.

use std::ffi::c_char;

use super::{
    call, check_out, free, handle, put, put_handle, text, values, Done, Fail,
    FOLIATED_ERROR_NOT_FOUND,
};
use crate::gmm::{edges_from_paths, fit, FitOptions, Gmm};

/// `foliated_gmm`.
pub struct foliated_gmm {
    pub(crate) gmm: Gmm,
}

/// `foliated_gmm_load`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_load(
    name_or_path: *const c_char,
    out: *mut *mut foliated_gmm,
) -> i32 {
    call("foliated_gmm_load", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let name = unsafe { text(name_or_path, "name_or_path")? };
        // The robot only picks a default GMM; a name or a path is always given here.
        let gmm = crate::data::load_gmm("", Some(name))
            .map_err(|e| Fail::new(FOLIATED_ERROR_NOT_FOUND, e.to_string()))?;
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, foliated_gmm { gmm }) };
        Ok(())
    })
}

/// `foliated_gmm_fit`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn foliated_gmm_fit(
    configurations: *const f64,
    configuration_count: usize,
    dof: usize,
    path_lengths: *const usize,
    path_count: usize,
    components: usize,
    seed: u64,
    out: *mut *mut foliated_gmm,
) -> i32 {
    call("foliated_gmm_fit", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        if dof == 0 || components == 0 {
            return Err(Fail::size("`dof` and `components` must be at least 1"));
        }
        let len = configuration_count
            .checked_mul(dof)
            .ok_or_else(|| Fail::size("`configuration_count` × `dof` overflows"))?;
        let data = unsafe { values(configurations, len, "configurations")? };
        let lengths = unsafe { values(path_lengths, path_count, "path_lengths")? };
        if lengths.iter().sum::<usize>() != configuration_count {
            return Err(Fail::size(format!(
                "the path lengths sum to {}, but `configuration_count` is {configuration_count}",
                lengths.iter().sum::<usize>()
            )));
        }
        let options = FitOptions {
            components,
            seed,
            ..FitOptions::default()
        };
        let result = fit(data, dof, &options).map_err(|e| Fail::invalid(e.to_string()))?;
        let joints = (0..dof).map(|i| format!("q{i}")).collect();
        let mut gmm = result
            .into_gmm("custom", joints)
            .map_err(|e| Fail::invalid(e.to_string()))?;
        let mut paths = Vec::with_capacity(path_count);
        let mut at = 0;
        for &n in lengths {
            paths.push(
                (at..at + n)
                    .map(|i| data[i * dof..(i + 1) * dof].to_vec())
                    .collect::<Vec<_>>(),
            );
            at += n;
        }
        gmm.edges = edges_from_paths(&gmm, &paths).map_err(|e| Fail::invalid(e.to_string()))?;
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, foliated_gmm { gmm }) };
        Ok(())
    })
}

/// `foliated_gmm_size`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_size(
    gmm: *const foliated_gmm,
    components: *mut usize,
    dof: *mut usize,
) -> i32 {
    call("foliated_gmm_size", || -> Done {
        // SAFETY: pointers as the header documents.
        let g = unsafe { handle(gmm, "gmm")? };
        unsafe {
            put(components, g.gmm.components.len(), "components")?;
            put(dof, g.gmm.dof(), "dof")
        }
    })
}

/// `foliated_gmm_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_free(gmm: *mut foliated_gmm) {
    // SAFETY: a handle from foliated_gmm_load/fit, released once.
    unsafe { free(gmm) }
}
