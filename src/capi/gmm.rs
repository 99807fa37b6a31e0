//! `foliated_gmm_*`: the repetition roadmap's distributions, shipped or fitted to the
//! application's paths, and read back component by component.

use std::ffi::c_char;

use super::{
    at_most, call, check_out, checked_mul, free, handle, put, put_handle, sized_put, sized_ref,
    text, values, values_mut, Done, Fail, FOLIATED_ERROR_NOT_FOUND,
};
use crate::gmm::{edges_from_paths, fit, FitMethod, FitOptions, Gmm, GmmError};

/// A GMM error as a status: a limit is `FOLIATED_ERROR_RANGE`, the rest `FOLIATED_ERROR_INVALID`.
fn gmm_fail(e: GmmError) -> Fail {
    match e {
        GmmError::Limit(_) => Fail::range(e.to_string()),
        _ => Fail::invalid(e.to_string()),
    }
}

/// `FOLIATED_GMM_DP`: the variational Dirichlet-process fit.
pub const FOLIATED_GMM_DP: i32 = 0;
/// `FOLIATED_GMM_EM`: maximum-likelihood EM.
pub const FOLIATED_GMM_EM: i32 = 1;

/// `foliated_gmm`.
pub struct foliated_gmm {
    pub(crate) gmm: Gmm,
}

/// `foliated_gmm_fit_options`: the [`FitOptions`] the C ABI exposes.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_gmm_fit_options {
    /// sizeof this struct.
    pub struct_size: usize,
    /// `FOLIATED_GMM_DP` or `FOLIATED_GMM_EM`.
    pub method: i32,
    /// K.
    pub components: usize,
    /// Restarts (`n_init`).
    pub restarts: usize,
    /// On the total lower bound (`tol`).
    pub tolerance: f64,
    /// Per restart (`max_iter`).
    pub max_iterations: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for foliated_gmm_fit_options {
    fn default() -> Self {
        let d = FitOptions::default();
        foliated_gmm_fit_options {
            struct_size: std::mem::size_of::<foliated_gmm_fit_options>(),
            method: FOLIATED_GMM_DP,
            components: d.components,
            restarts: d.n_init,
            tolerance: d.tol,
            max_iterations: d.max_iter,
            seed: d.seed,
        }
    }
}

impl foliated_gmm_fit_options {
    /// The Rust options; the method is checked here, the rest by [`fit`].
    fn to_options(self) -> Result<FitOptions, Fail> {
        let method = match self.method {
            FOLIATED_GMM_DP => FitMethod::Dp,
            FOLIATED_GMM_EM => FitMethod::Em,
            m => {
                return Err(Fail::invalid(format!(
                    "`options.method` is {m}, expected FOLIATED_GMM_DP ({FOLIATED_GMM_DP}) or \
                     FOLIATED_GMM_EM ({FOLIATED_GMM_EM})"
                )))
            }
        };
        Ok(FitOptions {
            components: self.components,
            method,
            max_iter: self.max_iterations,
            tol: self.tolerance,
            n_init: self.restarts,
            seed: self.seed,
            ..FitOptions::default()
        })
    }
}

/// `foliated_gmm_info`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct foliated_gmm_info {
    /// sizeof this struct.
    pub struct_size: usize,
    /// K.
    pub components: usize,
    /// Joints.
    pub dof: usize,
    /// Roadmap edges.
    pub edges: usize,
    /// `FOLIATED_GMM_DP` or `FOLIATED_GMM_EM`.
    pub method: i32,
    /// 1 when the kept restart met the tolerance.
    pub converged: i32,
    /// Iterations of the kept restart.
    pub iterations: usize,
    /// Lower bound per sample.
    pub lower_bound: f64,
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
        let gmm = crate::data::load_gmm("", Some(name)).map_err(|e| {
            let status = match e {
                GmmError::Io { .. } => FOLIATED_ERROR_NOT_FOUND,
                GmmError::Limit(_) => super::FOLIATED_ERROR_RANGE,
                _ => super::FOLIATED_ERROR_INVALID,
            };
            Fail::new(status, e.to_string())
        })?;
        // SAFETY: `out` checked above.
        unsafe { put_handle(out, foliated_gmm { gmm }) };
        Ok(())
    })
}

/// `foliated_gmm_fit_options_default`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_fit_options_default(
    options: *mut foliated_gmm_fit_options,
) -> i32 {
    call("foliated_gmm_fit_options_default", || -> Done {
        // SAFETY: pointers as the header documents; the whole struct is written.
        unsafe { put(options, foliated_gmm_fit_options::default(), "options") }
    })
}

/// `foliated_gmm_fit`: [`foliated_gmm_fit_with`] with the default options but K and the seed.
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
        let options = foliated_gmm_fit_options {
            components,
            seed,
            ..foliated_gmm_fit_options::default()
        };
        // SAFETY: pointers as the header documents, passed on unchanged.
        unsafe {
            fit_paths(
                configurations,
                configuration_count,
                dof,
                path_lengths,
                path_count,
                options,
                out,
            )
        }
    })
}

/// `foliated_gmm_fit_with`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_fit_with(
    configurations: *const f64,
    configuration_count: usize,
    dof: usize,
    path_lengths: *const usize,
    path_count: usize,
    options: *const foliated_gmm_fit_options,
    out: *mut *mut foliated_gmm,
) -> i32 {
    call("foliated_gmm_fit_with", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { check_out(out)? };
        let options = unsafe { *sized_ref(options, "options")? };
        // SAFETY: as above.
        unsafe {
            fit_paths(
                configurations,
                configuration_count,
                dof,
                path_lengths,
                path_count,
                options,
                out,
            )
        }
    })
}

/// The body of both fits: checks the buffers, fits, adds the edges of the paths.
unsafe fn fit_paths(
    configurations: *const f64,
    configuration_count: usize,
    dof: usize,
    path_lengths: *const usize,
    path_count: usize,
    options: foliated_gmm_fit_options,
    out: *mut *mut foliated_gmm,
) -> Done {
    // SAFETY: pointers as the header documents.
    unsafe { check_out(out)? };
    if dof == 0 || options.components == 0 {
        return Err(Fail::size("`dof` and `components` must be at least 1"));
    }
    at_most(dof, crate::gmm::MAX_DOF, "dof")?;
    at_most(
        options.components,
        crate::limits::MAX_GMM_COMPONENTS,
        "components",
    )?;
    let options = options.to_options()?;
    let len = checked_mul(configuration_count, dof, "configuration_count x dof")?;
    let data = unsafe { values(configurations, len, "configurations")? };
    let lengths = unsafe { values(path_lengths, path_count, "path_lengths")? };
    let total = lengths
        .iter()
        .try_fold(0usize, |a, &n| a.checked_add(n))
        .ok_or_else(|| Fail::range("the path lengths overflow size_t when summed"))?;
    if total != configuration_count {
        return Err(Fail::size(format!(
            "the path lengths sum to {total}, but `configuration_count` is {configuration_count}"
        )));
    }
    let result = fit(data, dof, &options).map_err(gmm_fail)?;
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
    gmm.meta.paths = path_count;
    // SAFETY: `out` checked above.
    unsafe { put_handle(out, foliated_gmm { gmm }) };
    Ok(())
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

/// `foliated_gmm_get_info`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_get_info(
    gmm: *const foliated_gmm,
    info: *mut foliated_gmm_info,
) -> i32 {
    call("foliated_gmm_get_info", || -> Done {
        // SAFETY: pointers as the header documents.
        let g = &unsafe { handle(gmm, "gmm")? }.gmm;
        let value = foliated_gmm_info {
            struct_size: std::mem::size_of::<foliated_gmm_info>(),
            components: g.components.len(),
            dof: g.dof(),
            edges: g.edges.len(),
            method: match g.meta.method {
                FitMethod::Dp => FOLIATED_GMM_DP,
                FitMethod::Em => FOLIATED_GMM_EM,
            },
            converged: i32::from(g.meta.converged),
            iterations: g.meta.iterations,
            lower_bound: g.meta.lower_bound,
        };
        unsafe { sized_put(info, value, "info") }
    })
}

/// `foliated_gmm_effective_components`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_effective_components(
    gmm: *const foliated_gmm,
    threshold: f64,
    count: *mut usize,
) -> i32 {
    call("foliated_gmm_effective_components", || -> Done {
        // SAFETY: pointers as the header documents.
        let g = unsafe { handle(gmm, "gmm")? };
        if !(0.0..1.0).contains(&threshold) {
            return Err(Fail::invalid(format!(
                "`threshold` is {threshold}, expected a weight in [0, 1) (1e-3 as `foliated gmm \
                 info`)"
            )));
        }
        unsafe { put(count, g.gmm.effective_components(threshold), "count") }
    })
}

/// Checks that the caller's buffer holds `per` values per component and fills it with `fill`.
unsafe fn per_component(
    gmm: *const foliated_gmm,
    out: *mut f64,
    len: usize,
    what: &str,
    per: impl Fn(usize) -> Option<usize>,
    fill: impl Fn(&crate::gmm::Component) -> &[f64],
) -> Done {
    // SAFETY: pointers as the header documents.
    let g = &unsafe { handle(gmm, "gmm")? }.gmm;
    let k = g.components.len();
    let want = per(g.dof())
        .and_then(|p| p.checked_mul(k))
        .ok_or_else(|| Fail::range(format!("the size of `{what}` overflows size_t")))?;
    if len != want {
        return Err(Fail::size(format!(
            "`len` is {len}, expected {want} for `{what}` ({k} components of {} joints)",
            g.dof()
        )));
    }
    let buf = unsafe { values_mut(out, len, what)? };
    if k == 0 || want == 0 {
        return Ok(());
    }
    let step = want / k;
    for (c, chunk) in g.components.iter().zip(buf.chunks_exact_mut(step)) {
        chunk.copy_from_slice(fill(c));
    }
    Ok(())
}

/// `foliated_gmm_weights`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_weights(
    gmm: *const foliated_gmm,
    weights: *mut f64,
    len: usize,
) -> i32 {
    call("foliated_gmm_weights", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe {
            per_component(
                gmm,
                weights,
                len,
                "weights",
                |_| Some(1),
                |c| std::slice::from_ref(&c.weight),
            )
        }
    })
}

/// `foliated_gmm_means`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_means(
    gmm: *const foliated_gmm,
    means: *mut f64,
    len: usize,
) -> i32 {
    call("foliated_gmm_means", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe { per_component(gmm, means, len, "means", Some, |c| &c.mean) }
    })
}

/// `foliated_gmm_covariances`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_covariances(
    gmm: *const foliated_gmm,
    covariances: *mut f64,
    len: usize,
) -> i32 {
    call("foliated_gmm_covariances", || -> Done {
        // SAFETY: pointers as the header documents.
        unsafe {
            per_component(
                gmm,
                covariances,
                len,
                "covariances",
                |d| d.checked_mul(d),
                |c| &c.covariance,
            )
        }
    })
}

/// `foliated_gmm_predict`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_predict(
    gmm: *const foliated_gmm,
    q: *const f64,
    dof: usize,
    component: *mut usize,
) -> i32 {
    call("foliated_gmm_predict", || -> Done {
        // SAFETY: pointers as the header documents.
        let g = &unsafe { handle(gmm, "gmm")? }.gmm;
        if dof != g.dof() {
            return Err(Fail::size(format!(
                "`dof` is {dof}, the GMM has {} joints",
                g.dof()
            )));
        }
        let q = unsafe { values(q, dof, "q")? };
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(Fail::invalid(format!(
                "`q[{i}]` is {}, expected a finite number",
                q[i]
            )));
        }
        let k = g
            .try_predict(q)
            .ok_or_else(|| Fail::invalid("`q` cannot be assigned to a component"))?;
        unsafe { put(component, k.0, "component") }
    })
}

/// `foliated_gmm_save`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_save(gmm: *const foliated_gmm, path: *const c_char) -> i32 {
    call("foliated_gmm_save", || -> Done {
        // SAFETY: pointers as the header documents.
        let g = &unsafe { handle(gmm, "gmm")? }.gmm;
        let path = unsafe { text(path, "path")? };
        if path.is_empty() {
            return Err(Fail::invalid("`path` is empty"));
        }
        crate::gmm::save(g, path).map_err(|e| Fail::new(FOLIATED_ERROR_NOT_FOUND, e.to_string()))
    })
}

/// `foliated_gmm_free`.
#[no_mangle]
pub unsafe extern "C" fn foliated_gmm_free(gmm: *mut foliated_gmm) {
    // SAFETY: a handle from foliated_gmm_load/fit, released once.
    unsafe { free(gmm) }
}

#[cfg(test)]
mod tests {
    use std::ffi::{CStr, CString};
    use std::ptr::{null, null_mut};

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::capi::{
        foliated_last_error, FOLIATED_ERROR_INVALID, FOLIATED_ERROR_NULL, FOLIATED_ERROR_RANGE,
        FOLIATED_ERROR_SIZE, FOLIATED_OK,
    };

    const DOF: usize = 3;

    /// 30 paths of 20 waypoints, each 10 scattered points around one of 3 centres, then 10
    /// around the next one (so the paths cross between components).
    fn paths() -> (Vec<f64>, Vec<usize>) {
        let centres = [[0.0, 0.0, 0.0], [3.0, 0.0, 1.0], [0.0, 3.0, -1.0]];
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let mut data = Vec::new();
        let mut lengths = Vec::new();
        for p in 0..30 {
            for i in 0..20 {
                let c = centres[(p + i / 10) % 3];
                data.extend(c.iter().map(|x| x + rng.gen_range(-0.4..0.4)));
            }
            lengths.push(20);
        }
        (data, lengths)
    }

    fn last_error() -> String {
        // SAFETY: the library's thread-local message, valid until the next call.
        unsafe { CStr::from_ptr(foliated_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    /// Asserts `status` is `want` and the message names `needle`.
    fn rejects(status: i32, want: i32, needle: &str) {
        let msg = last_error();
        assert_eq!(status, want, "status for `{needle}`: {msg}");
        assert!(
            msg.contains(needle),
            "message `{msg}` does not name `{needle}`"
        );
    }

    fn fitted(options: &foliated_gmm_fit_options) -> *mut foliated_gmm {
        let (data, lengths) = paths();
        let mut g = null_mut();
        // SAFETY: buffers of the lengths given.
        let s = unsafe {
            foliated_gmm_fit_with(
                data.as_ptr(),
                data.len() / DOF,
                DOF,
                lengths.as_ptr(),
                lengths.len(),
                options,
                &mut g,
            )
        };
        assert_eq!(s, FOLIATED_OK, "{}", last_error());
        g
    }

    fn dp_options() -> foliated_gmm_fit_options {
        let mut o = foliated_gmm_fit_options {
            struct_size: 0,
            method: -1,
            components: 0,
            restarts: 0,
            tolerance: 0.0,
            max_iterations: 0,
            seed: 7,
        };
        // SAFETY: a writable struct.
        assert_eq!(
            unsafe { foliated_gmm_fit_options_default(&mut o) },
            FOLIATED_OK
        );
        assert_eq!(
            o.struct_size,
            std::mem::size_of::<foliated_gmm_fit_options>()
        );
        assert_eq!(
            (o.method, o.components, o.restarts),
            (FOLIATED_GMM_DP, 91, 4)
        );
        assert_eq!((o.tolerance, o.max_iterations, o.seed), (1e-3, 500, 0));
        foliated_gmm_fit_options {
            components: 9,
            restarts: 2,
            seed: 1,
            ..o
        }
    }

    /// Everything the accessors return, in one tuple.
    #[allow(clippy::type_complexity)]
    fn read(g: *const foliated_gmm) -> (usize, Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut k, mut dof) = (0, 0);
        // SAFETY: a valid handle and buffers of the lengths given.
        unsafe {
            assert_eq!(foliated_gmm_size(g, &mut k, &mut dof), FOLIATED_OK);
            let mut w = vec![0.0; k];
            let mut m = vec![0.0; k * dof];
            let mut c = vec![0.0; k * dof * dof];
            assert_eq!(
                foliated_gmm_weights(g, w.as_mut_ptr(), w.len()),
                FOLIATED_OK
            );
            assert_eq!(foliated_gmm_means(g, m.as_mut_ptr(), m.len()), FOLIATED_OK);
            assert_eq!(
                foliated_gmm_covariances(g, c.as_mut_ptr(), c.len()),
                FOLIATED_OK
            );
            (dof, w, m, c)
        }
    }

    fn predict(g: *const foliated_gmm, q: &[f64]) -> usize {
        let mut k = usize::MAX;
        // SAFETY: a valid handle, `q` of the length given.
        let s = unsafe { foliated_gmm_predict(g, q.as_ptr(), q.len(), &mut k) };
        assert_eq!(s, FOLIATED_OK, "{}", last_error());
        k
    }

    #[test]
    fn fit_options_reach_the_fit_and_accessors_read_the_model() {
        let g = fitted(&dp_options());
        // SAFETY: `g` is a live handle until freed at the end.
        let model = &unsafe { &*g }.gmm;
        let mut info = foliated_gmm_info {
            struct_size: std::mem::size_of::<foliated_gmm_info>(),
            components: 0,
            dof: 0,
            edges: 0,
            method: -1,
            converged: 0,
            iterations: 0,
            lower_bound: 0.0,
        };
        assert_eq!(unsafe { foliated_gmm_get_info(g, &mut info) }, FOLIATED_OK);
        assert_eq!(
            (info.components, info.dof, info.method),
            (9, DOF, FOLIATED_GMM_DP)
        );
        assert_eq!(info.converged, 1, "{info:?}");
        assert!(info.iterations > 1 && info.iterations <= 500, "{info:?}");
        assert!(info.edges > 0 && info.lower_bound.is_finite());
        assert_eq!(model.meta.restarts, 2);
        let mut kept = 0;
        assert_eq!(
            unsafe { foliated_gmm_effective_components(g, 1e-3, &mut kept) },
            FOLIATED_OK
        );
        assert_eq!(kept, 3, "the DP keeps the 3 clusters of the paths");
        let mut all = 0;
        assert_eq!(
            unsafe { foliated_gmm_effective_components(g, 0.0, &mut all) },
            FOLIATED_OK
        );
        assert_eq!(
            all,
            model.components.iter().filter(|c| c.weight > 0.0).count()
        );
        let (dof, w, m, c) = read(g);
        assert_eq!(dof, DOF);
        for (k, comp) in model.components.iter().enumerate() {
            assert_eq!(w[k], comp.weight);
            assert_eq!(&m[k * DOF..(k + 1) * DOF], &comp.mean[..]);
            assert_eq!(&c[k * DOF * DOF..(k + 1) * DOF * DOF], &comp.covariance[..]);
        }
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let (data, _) = paths();
        for q in data.chunks(DOF) {
            assert_eq!(predict(g, q), model.predict(q).0);
        }
        unsafe { foliated_gmm_free(g) };

        // EM with an iteration limit of 1: the method and the limit are those asked for.
        let em = fitted(&foliated_gmm_fit_options {
            method: FOLIATED_GMM_EM,
            max_iterations: 1,
            ..dp_options()
        });
        assert_eq!(unsafe { foliated_gmm_get_info(em, &mut info) }, FOLIATED_OK);
        assert_eq!(
            (info.method, info.iterations, info.converged),
            (FOLIATED_GMM_EM, 1, 0)
        );
        unsafe { foliated_gmm_free(em) };
    }

    #[test]
    fn save_and_load_round_trip_with_identical_predictions() {
        let g = fitted(&dp_options());
        let dir = std::env::temp_dir().join(format!("foliated-capi-gmm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = CString::new(dir.join("fit.json").to_str().unwrap()).unwrap();
        assert_eq!(
            unsafe { foliated_gmm_save(g, path.as_ptr()) },
            FOLIATED_OK,
            "{}",
            last_error()
        );
        let mut back = null_mut();
        assert_eq!(
            unsafe { foliated_gmm_load(path.as_ptr(), &mut back) },
            FOLIATED_OK
        );
        assert_eq!(
            read(g),
            read(back),
            "weights, means and covariances differ after the round trip"
        );
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut seen = std::collections::HashSet::new();
        for _ in 0..5000 {
            let q: Vec<f64> = (0..DOF).map(|_| rng.gen_range(-2.0..5.0)).collect();
            let k = predict(g, &q);
            assert_eq!(k, predict(back, &q), "at {q:?}");
            seen.insert(k);
        }
        assert!(seen.len() >= 3, "the points reach only components {seen:?}");
        // SAFETY: both handles are live.
        let (a, b) = unsafe { (&(*g).gmm, &(*back).gmm) };
        assert_eq!(a.edges, b.edges);
        assert_eq!(a.meta, b.meta);
        unsafe {
            foliated_gmm_free(g);
            foliated_gmm_free(back);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn misuse_is_rejected_with_a_status_and_a_message() {
        let (data, lengths) = paths();
        let n = data.len() / DOF;
        let o = dp_options();
        let mut g = null_mut();
        // SAFETY: every call gets NULL or a buffer of the length given; the rest is the test.
        unsafe {
            let fit_with = |data: *const f64, count, dof, lens: *const usize, paths, o, out| {
                foliated_gmm_fit_with(data, count, dof, lens, paths, o, out)
            };
            let l = lengths.as_ptr();
            let p = lengths.len();
            rejects(
                fit_with(data.as_ptr(), n, DOF, l, p, &o, null_mut()),
                FOLIATED_ERROR_NULL,
                "out",
            );
            rejects(
                fit_with(null(), n, DOF, l, p, &o, &mut g),
                FOLIATED_ERROR_NULL,
                "configurations",
            );
            rejects(
                fit_with(data.as_ptr(), n, DOF, null(), p, &o, &mut g),
                FOLIATED_ERROR_NULL,
                "path_lengths",
            );
            rejects(
                fit_with(data.as_ptr(), n, DOF, l, p, null(), &mut g),
                FOLIATED_ERROR_NULL,
                "options",
            );
            let small = foliated_gmm_fit_options {
                struct_size: 8,
                ..o
            };
            rejects(
                fit_with(data.as_ptr(), n, DOF, l, p, &small, &mut g),
                FOLIATED_ERROR_SIZE,
                "struct_size",
            );
            rejects(
                fit_with(data.as_ptr(), usize::MAX, 2, l, p, &o, &mut g),
                FOLIATED_ERROR_RANGE,
                "overflows",
            );
            rejects(
                fit_with(data.as_ptr(), n - 1, DOF, l, p, &o, &mut g),
                FOLIATED_ERROR_SIZE,
                "sum to",
            );
            let huge = [usize::MAX, 2];
            rejects(
                fit_with(data.as_ptr(), n, DOF, huge.as_ptr(), 2, &o, &mut g),
                FOLIATED_ERROR_RANGE,
                "overflow",
            );
            rejects(
                fit_with(data.as_ptr(), n, 0, l, p, &o, &mut g),
                FOLIATED_ERROR_SIZE,
                "dof",
            );
            for (bad, field) in [
                (foliated_gmm_fit_options { method: 2, ..o }, "method"),
                (
                    foliated_gmm_fit_options {
                        tolerance: 0.0,
                        ..o
                    },
                    "tol",
                ),
                (
                    foliated_gmm_fit_options {
                        tolerance: f64::NAN,
                        ..o
                    },
                    "tol",
                ),
                (foliated_gmm_fit_options { restarts: 0, ..o }, "n_init"),
                (
                    foliated_gmm_fit_options {
                        max_iterations: 0,
                        ..o
                    },
                    "max_iter",
                ),
                (
                    foliated_gmm_fit_options {
                        components: n + 1,
                        ..o
                    },
                    "as many rows as components",
                ),
            ] {
                rejects(
                    fit_with(data.as_ptr(), n, DOF, l, p, &bad, &mut g),
                    FOLIATED_ERROR_INVALID,
                    field,
                );
                assert!(g.is_null(), "out is NULL after a failure");
            }
            let zero = foliated_gmm_fit_options { components: 0, ..o };
            rejects(
                fit_with(data.as_ptr(), n, DOF, l, p, &zero, &mut g),
                FOLIATED_ERROR_SIZE,
                "components",
            );
            rejects(
                foliated_gmm_fit(data.as_ptr(), n, DOF, l, p, 3, 0, null_mut()),
                FOLIATED_ERROR_NULL,
                "out",
            );
            rejects(
                foliated_gmm_fit_options_default(null_mut()),
                FOLIATED_ERROR_NULL,
                "options",
            );

            let g = fitted(&o);
            let mut x = 0usize;
            let mut buf = vec![0.0; 9 * DOF * DOF];
            rejects(
                foliated_gmm_size(null(), &mut x, &mut x.clone()),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            rejects(
                foliated_gmm_size(g, null_mut(), &mut x),
                FOLIATED_ERROR_NULL,
                "components",
            );
            let mut info = foliated_gmm_info {
                struct_size: 3,
                components: 0,
                dof: 0,
                edges: 0,
                method: 0,
                converged: 0,
                iterations: 0,
                lower_bound: 0.0,
            };
            rejects(
                foliated_gmm_get_info(g, &mut info),
                FOLIATED_ERROR_SIZE,
                "struct_size",
            );
            rejects(
                foliated_gmm_get_info(g, null_mut()),
                FOLIATED_ERROR_NULL,
                "info",
            );
            rejects(
                foliated_gmm_get_info(null(), &mut info),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            rejects(
                foliated_gmm_effective_components(null(), 1e-3, &mut x),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            rejects(
                foliated_gmm_effective_components(g, 1e-3, null_mut()),
                FOLIATED_ERROR_NULL,
                "count",
            );
            for t in [-0.1, 1.0, f64::NAN, f64::INFINITY] {
                rejects(
                    foliated_gmm_effective_components(g, t, &mut x),
                    FOLIATED_ERROR_INVALID,
                    "threshold",
                );
            }
            let b = buf.as_mut_ptr();
            rejects(
                foliated_gmm_weights(null(), b, 9),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            rejects(
                foliated_gmm_weights(g, null_mut(), 9),
                FOLIATED_ERROR_NULL,
                "weights",
            );
            rejects(
                foliated_gmm_weights(g, b, 8),
                FOLIATED_ERROR_SIZE,
                "expected 9",
            );
            rejects(
                foliated_gmm_means(g, b, 9),
                FOLIATED_ERROR_SIZE,
                "expected 27",
            );
            rejects(
                foliated_gmm_means(g, null_mut(), 27),
                FOLIATED_ERROR_NULL,
                "means",
            );
            rejects(
                foliated_gmm_covariances(g, b, 27),
                FOLIATED_ERROR_SIZE,
                "expected 81",
            );
            rejects(
                foliated_gmm_covariances(g, b, usize::MAX),
                FOLIATED_ERROR_SIZE,
                "expected 81",
            );
            rejects(
                foliated_gmm_covariances(null(), b, 81),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            let q = [0.0, 0.0, 0.0];
            rejects(
                foliated_gmm_predict(null(), q.as_ptr(), 3, &mut x),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            rejects(
                foliated_gmm_predict(g, null(), 3, &mut x),
                FOLIATED_ERROR_NULL,
                "q",
            );
            rejects(
                foliated_gmm_predict(g, q.as_ptr(), 2, &mut x),
                FOLIATED_ERROR_SIZE,
                "dof",
            );
            rejects(
                foliated_gmm_predict(g, q.as_ptr(), 3, null_mut()),
                FOLIATED_ERROR_NULL,
                "component",
            );
            let nan = [0.0, f64::NAN, 0.0];
            rejects(
                foliated_gmm_predict(g, nan.as_ptr(), 3, &mut x),
                FOLIATED_ERROR_INVALID,
                "q[1]",
            );
            let missing = CString::new("/nonexistent-dir-foliated/x/fit.json").unwrap();
            rejects(
                foliated_gmm_save(g, missing.as_ptr()),
                FOLIATED_ERROR_NOT_FOUND,
                "cannot write",
            );
            rejects(foliated_gmm_save(g, null()), FOLIATED_ERROR_NULL, "path");
            rejects(
                foliated_gmm_save(null(), missing.as_ptr()),
                FOLIATED_ERROR_NULL,
                "gmm",
            );
            let empty = CString::new("").unwrap();
            rejects(
                foliated_gmm_save(g, empty.as_ptr()),
                FOLIATED_ERROR_INVALID,
                "path",
            );
            let mut back = null_mut();
            rejects(
                foliated_gmm_load(missing.as_ptr(), &mut back),
                FOLIATED_ERROR_NOT_FOUND,
                "cannot read",
            );
            let dir =
                std::env::temp_dir().join(format!("foliated-capi-bad-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let bad = dir.join("bad.json");
            std::fs::write(&bad, "{\"format\": \"foliated-gmm\", \"version\": 1}").unwrap();
            let bad = CString::new(bad.to_str().unwrap()).unwrap();
            rejects(
                foliated_gmm_load(bad.as_ptr(), &mut back),
                FOLIATED_ERROR_INVALID,
                "robot",
            );
            assert!(back.is_null());
            std::fs::remove_dir_all(&dir).unwrap();
            foliated_gmm_free(g);
            foliated_gmm_free(null_mut());
        }
    }
}
