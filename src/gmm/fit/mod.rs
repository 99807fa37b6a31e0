//! Fitting a GMM to joint-space points (paper Sec. V-A.1(a)).
//!
//! Two methods, chosen by [`FitOptions::method`]:
//! * [`FitMethod::Dp`] — variational Bayesian GMM with a truncated stick-breaking
//!   Dirichlet-process prior and Normal-Wishart priors on the full covariances, exactly the
//!   updates of `reference/dpgmm.md` (Blei & Jordan 2006; Bishop PRML §10.2). This is the
//!   model of scikit-learn's `BayesianGaussianMixture(weight_concentration_prior_type=
//!   "dirichlet_process", covariance_type="full")`, which the paper's authors used.
//! * [`FitMethod::Em`] — maximum-likelihood EM with K fixed components.
//!
//! Both start the same way: k-means++ seeding plus a few Lloyd iterations give hard labels,
//! an M-step turns them into parameters, then E- and M-steps alternate until the change of
//! the *total* lower bound (summed over the samples) is below [`FitOptions::tol`] or
//! [`FitOptions::max_iter`] is reached. [`FitOptions::n_init`] restarts are run and the best
//! bound is kept.
//!
//! # Convergence
//! The stopping rule is scikit-learn's `BayesianGaussianMixture`: `|ΔL| < tol` on the total
//! bound `L` (its lower bound sums over the samples), i.e. `1e-3 / n` per sample for the
//! default `tol = 1e-3`, with at most 500 iterations. Only scikit-learn's plain-EM
//! `GaussianMixture` tests `1e-3` per sample. The difference matters for the Dirichlet
//! process: the stick-breaking prior switches off a duplicate component (a cluster that
//! k-means split in two) only slowly, over tens to hundreds of iterations in which the bound
//! still rises by far less than `1e-3` per sample. Stopped at `1e-3` per sample (this
//! module's rule before issue 18), fits side by side with scikit-learn on synthetic 7-D data
//! ended after 4–30 iterations and kept 83 of K = 91 components on 30 true clusters, where
//! scikit-learn keeps 30; with the total rule both keep 30 (`reference/dpgmm.md`). On the 10
//! elongated clusters of `tests/gmm_fit.rs`
//! (`dp_prunes_duplicates_at_three_times_the_true_count`, K = 30, 60,000 points) the
//! per-sample rule stops after 43 iterations with 12 components,
//! the total rule after 90 with 10, and a better held-out log-likelihood. The price is
//! time: proportionally more iterations per restart. On the shipped robots' path waypoints
//! (no true clusters, 300,000–480,000 points) the total rule runs into the 500-iteration
//! limit and switches nothing off at K = 91 / 127 (README, "Shipped GMMs").
//!
//! # Data layout
//! Points are one flat row-major `&[f64]`: `n` rows of `dof` values (one waypoint per row,
//! joints in the robot's order). [`fit_rows`] accepts `&[Vec<f64>]` and flattens it.
//!
//! # Performance
//! The E-step and the sufficient statistics run in one pass over fixed chunks of
//! [`CHUNK_ROWS`] points, in parallel with rayon. Each point is expanded to the features
//! `[1, x, vech(x xᵀ)]` (`D = 1 + d + d(d+1)/2`), so that all `log ρ_nk` of a chunk are one
//! matrix product `Θ (K × D) · F (D × n)` (nalgebra's blocked GEMM). A point's
//! responsibilities are 0 but for the components within `e^-36` of its nearest (about 40 of
//! K = 262 on 1,000 Fetch paths), so `exp` is evaluated for those alone and the statistics
//! `Σ_n r_nk [1, x, vech(x xᵀ)]` are summed over them point by point, not as a dense
//! `R (K × n) · Fᵀ` product of mostly zeros: a K = 262 fit of 1,000 Fetch paths (500
//! iterations) took 47 s instead of 78 s, with the same bound to 1e-12. Coordinates are centred
//! on the data mean first so that the one-pass scatter `Σ r x xᵀ / N_k − x̄ x̄ᵀ` keeps its
//! precision. Chunk results are summed in chunk order, so a fit is bit-for-bit the same for
//! a seed whatever the number of threads.
//!
//! # Numerical guards
//! `N_k` gets `10 ε` added (as scikit-learn does) so an empty component has well-defined
//! updates; every matrix that must be positive definite is factorised with increasing
//! diagonal jitter if needed; the prior scale `W0⁻¹` gets `reg_covar` on its diagonal so a
//! constant column cannot make it singular.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

mod em;
mod init;
mod passes;
mod vb;

use em::*;
use init::*;
use passes::*;
use vb::*;

use super::{Component, FitMeta, FitMethod, Gmm, GmmError, ToleranceScope, MAX_DOF};

/// Points per work item of the parallel passes. Fixed (never derived from the thread count)
/// so that results do not depend on the number of threads.
pub const CHUNK_ROWS: usize = 4096;

/// Settings of [`fit()`]. `impl Default` is the one place the defaults are written.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitOptions {
    /// Number of components K (the truncation level for `Dp`). Default 91: the paper's
    /// choice for Fetch (Sec. VI, "91 distributions"; also 112 / 262 / 1310 in the appendix).
    pub components: usize,
    /// Fitting method. Default [`FitMethod::Dp`], the paper's Dirichlet-process fit.
    pub method: FitMethod,
    /// Maximum E/M iterations per restart, ≥ 1. Default 500: what scikit-learn's
    /// `BayesianGaussianMixture` is run with in practice (`reference/dpgmm.md`; its
    /// constructor default is 100), enough for the DP prior to switch duplicates off.
    pub max_iter: usize,
    /// Convergence tolerance on the change of the **total** lower bound between two
    /// iterations (nats summed over all samples, not per sample), > 0. Default 1e-3, as
    /// scikit-learn's `BayesianGaussianMixture` (≈ 1e-3 / n per sample; see the module docs,
    /// "Convergence", for why per sample stops too early). To reproduce the per-sample rule
    /// of scikit-learn's `GaussianMixture` (plain EM), pass `1e-3 · n`.
    pub tol: f64,
    /// Number of restarts (different k-means++ seeds), the best bound is kept; ≥ 1.
    /// Default 4 (the authors' `n_init`, `reference/implementation-facts.md`).
    pub n_init: usize,
    /// Added to the diagonal of every component scatter S_k (and of the prior scale W0⁻¹),
    /// in squared joint units; ≥ 0. Default 1e-6 (scikit-learn; `reference/dpgmm.md`).
    pub reg_covar: f64,
    /// Seed of the k-means++ initialisation; restart `r` uses ChaCha8 stream `r`.
    /// Default 0.
    pub seed: u64,
    /// Stick-breaking concentration γ0 of the DP prior (`Dp` only), > 0. `None` = 1/K
    /// (scikit-learn's default; `reference/dpgmm.md`). Larger values keep more components.
    pub weight_concentration_prior: Option<f64>,
    /// Lloyd iterations after k-means++ seeding (stops early when no label changes).
    /// Default 10 ("a few"; scikit-learn runs k-means to convergence).
    pub kmeans_iter: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            components: 91,
            method: FitMethod::Dp,
            max_iter: 500,
            tol: 1e-3,
            n_init: 4,
            reg_covar: 1e-6,
            seed: 0,
            weight_concentration_prior: None,
            kmeans_iter: 10,
        }
    }
}

/// What [`fit()`] returns: the point-estimate components and how the fit went.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResult {
    /// The K components of the kept restart (weights sum to 1; for `Dp` many are ~0).
    /// Point estimates: `E[π_k]`, `μ_k = m_k`, `Σ_k = W_k⁻¹ / ν_k` (`reference/dpgmm.md`).
    pub components: Vec<Component>,
    /// Method, options and outcome; `paths` and `resolution` are left 0 for the caller.
    pub meta: FitMeta,
    /// Lower bound per sample at each iteration of the kept restart, evaluated at the
    /// iteration's E-step (ELBO for `Dp`, mean log-likelihood for `Em`). Non-decreasing up
    /// to round-off; the last entry is `meta.lower_bound`.
    pub lower_bounds: Vec<f64>,
    /// Final lower bound per sample of every restart, in restart order.
    pub restart_bounds: Vec<f64>,
}

impl FitResult {
    /// Wraps the components into a [`Gmm`] for `robot` with joint names `joints` (in data
    /// column order) and no edges (add them with [`super::edges_from_paths`]).
    ///
    /// # Returns
    /// [`GmmError::Model`] when `joints.len()` differs from the fitted dimension.
    pub fn into_gmm(self, robot: impl Into<String>, joints: Vec<String>) -> Result<Gmm, GmmError> {
        Gmm::new(robot, joints, self.components, Vec::new(), self.meta)
    }
}

/// Fits a GMM to `data` (row-major, `dof` columns) as set by `options`.
///
/// # Behavior
/// Runs `options.n_init` restarts of [`FitState`] (k-means++ init, M-step, then E/M until
/// the total bound changes by less than `tol`, at most `max_iter` times) and keeps the
/// restart with the highest final bound (the earliest on ties). Parallel over rayon's
/// current pool (use `ThreadPool::install` to choose one); on a given machine the result
/// depends only on the data and the options, not on the number of threads (bit-for-bit;
/// across CPUs the last bits may differ, as GEMM kernels and `libm` are chosen per CPU).
///
/// # Arguments
/// * `data` – `n × dof` values, row-major, all finite; `n ≥ options.components`.
/// * `dof` – columns, `1 ..= MAX_DOF`.
///
/// # Returns
/// [`GmmError::Data`] for NaN/∞, a length not a multiple of `dof`, or too few rows;
/// [`GmmError::Options`] for out-of-range options. Not converging within `max_iter` is not
/// an error: see `meta.converged`.
///
/// # Performance
/// One iteration costs about `2 n K D` multiply-adds (`D = 1 + d + d(d+1)/2`) plus `n K`
/// exponentials; see `benchmarks/gmm.rs`.
///
/// # Example
/// ```
/// use foliated::gmm::{fit, FitOptions};
/// // Two clusters on a line.
/// let data: Vec<f64> = (0..200).map(|i| if i < 100 { 0.01 * i as f64 } else { 5.0 + 0.01 * i as f64 }).collect();
/// let opts = FitOptions { components: 4, n_init: 1, ..FitOptions::default() };
/// let result = fit(&data, 1, &opts).unwrap();
/// assert_eq!(result.components.len(), 4);
/// ```
pub fn fit(data: &[f64], dof: usize, options: &FitOptions) -> Result<FitResult, GmmError> {
    fit_observed(data, dof, options, &mut |_| {})
}

/// Where a fit is: reported by [`fit_observed`] after every iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitProgress {
    /// The restart running, `0 .. n_init`.
    pub restart: usize,
    /// Iterations done in this restart, `1 ..= max_iter`.
    pub iteration: usize,
    /// The lower bound per sample after this iteration.
    pub bound: f64,
    /// Whether this restart has converged (its last report).
    pub converged: bool,
}

/// [`fit()`], calling `progress` after every iteration of every restart (for a progress
/// bar: a restart ends at `max_iter` iterations or at its report with `converged`).
///
/// # Errors
/// As [`fit()`].
pub fn fit_observed(
    data: &[f64],
    dof: usize,
    options: &FitOptions,
    progress: &mut dyn FnMut(FitProgress),
) -> Result<FitResult, GmmError> {
    validate_options(options)?;
    validate_data(data, dof, options.components)?;
    let mut best: Option<(FitState<'_>, bool, usize)> = None;
    let mut restart_bounds = Vec::with_capacity(options.n_init);
    for restart in 0..options.n_init {
        let mut state = FitState::new(data, dof, options, restart)?;
        let mut converged = false;
        let mut prev = f64::NEG_INFINITY;
        for iteration in 1..=options.max_iter {
            let bound = state.step();
            // |ΔL| < tol on the total bound L = n · (per-sample bound), as scikit-learn's
            // BayesianGaussianMixture (module docs, "Convergence").
            converged = (bound - prev).abs() * (state.n as f64) < options.tol;
            progress(FitProgress {
                restart,
                iteration,
                bound,
                converged,
            });
            if converged {
                break;
            }
            prev = bound;
        }
        let bound = state.lower_bound();
        restart_bounds.push(bound);
        let better = match &best {
            None => true,
            Some((b, _, _)) => bound > b.lower_bound(),
        };
        if better {
            best = Some((state, converged, restart));
        }
    }
    let (state, converged, best_restart) = best.ok_or(GmmError::Options {
        field: "n_init",
        expected: "at least 1 restart",
        found: "0".into(),
    })?;
    let components = state.components()?;
    let meta = FitMeta {
        method: options.method,
        components_requested: options.components,
        seed: options.seed,
        paths: 0,
        waypoints: state.n,
        resolution: 0.0,
        iterations: state.bounds.len(),
        lower_bound: state.lower_bound(),
        restarts: options.n_init,
        best_restart,
        converged,
        tol: options.tol,
        tol_scope: ToleranceScope::Total,
        reg_covar: options.reg_covar,
        weight_concentration_prior: match options.method {
            FitMethod::Dp => Some(state.prior.gamma0),
            FitMethod::Em => None,
        },
        heldout_loglik: None,
        heldout_waypoints: 0,
        time_s: None,
    };
    Ok(FitResult {
        components,
        meta,
        lower_bounds: state.bounds,
        restart_bounds,
    })
}

/// [`fit()`] for points given as rows (`rows[i]` = one configuration; all the same length).
///
/// # Returns
/// [`GmmError::Data`] naming the first row whose length differs from `rows[0]`, or for an
/// empty input; otherwise as [`fit()`].
pub fn fit_rows(rows: &[Vec<f64>], options: &FitOptions) -> Result<FitResult, GmmError> {
    let dof = rows.first().map(Vec::len).ok_or_else(|| GmmError::Data {
        context: "fit data",
        field: "rows".into(),
        expected: "at least one row".into(),
        found: "no rows".into(),
    })?;
    let mut flat = Vec::with_capacity(rows.len() * dof);
    for (i, r) in rows.iter().enumerate() {
        if r.len() != dof {
            return Err(GmmError::Data {
                context: "fit data",
                field: format!("rows[{i}]"),
                expected: format!("{dof} values like rows[0]"),
                found: format!("{} values", r.len()),
            });
        }
        flat.extend_from_slice(r);
    }
    fit(&flat, dof, options)
}

/// One restart of the fit, advanced an iteration at a time; what [`fit()`] runs.
///
/// Exposed for benchmarks and diagnostics (timing one E+M iteration, watching the bound).
///
/// # Example outline
/// ```text
/// let mut s = FitState::new(&data, 7, &opts, 0)?;   // k-means++ init + first M-step
/// for _ in 0..10 { let bound = s.step(); }          // E-step + M-step each
/// let components = s.components()?;
/// ```
#[derive(Clone)]
pub struct FitState<'a> {
    data: &'a [f64],
    d: usize,
    n: usize,
    reg_covar: f64,
    /// Data mean; all parameters below live in coordinates centred on it.
    shift: Vec<f64>,
    prior: Prior,
    params: Params,
    bounds: Vec<f64>,
}

impl std::fmt::Debug for FitState<'_> {
    /// A summary (not the data, which may be millions of values).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (method, k) = match &self.params {
            Params::Vb(c) => ("dp", c.len()),
            Params::Em(c) => ("em", c.len()),
        };
        f.debug_struct("FitState")
            .field("method", &method)
            .field("points", &self.n)
            .field("dof", &self.d)
            .field("components", &k)
            .field("iterations", &self.bounds.len())
            .field("lower_bound", &self.lower_bound())
            .finish()
    }
}

impl<'a> FitState<'a> {
    /// Validates the input, seeds k-means++ with ChaCha8 (`options.seed`, stream
    /// `restart`), runs `options.kmeans_iter` Lloyd iterations and the first M-step from the
    /// hard labels. Errors as [`fit()`].
    pub fn new(
        data: &'a [f64],
        dof: usize,
        options: &FitOptions,
        restart: usize,
    ) -> Result<Self, GmmError> {
        validate_options(options)?;
        validate_data(data, dof, options.components)?;
        let d = dof;
        let n = data.len() / d;
        let k = options.components;
        let (shift, cov) = data_moments(data, d);
        let prior = Prior::new(cov, d, k, options);
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        rng.set_stream(restart as u64);
        let (centres, labels) = kmeans(data, d, k, options.kmeans_iter, &mut rng);
        let stats = label_stats(data, d, &shift, &labels, k);
        let params = match options.method {
            FitMethod::Dp => Params::Vb(vb_m_step(&stats, &prior, options.reg_covar, d)),
            FitMethod::Em => {
                // Fallback for a component that k-means left empty: its centre, prior scale.
                let fallback: Vec<EmComp> = (0..k)
                    .map(|j| {
                        let mean: Vec<f64> =
                            (0..d).map(|i| centres[j * d + i] - shift[i]).collect();
                        EmComp::new(1.0 / k as f64, mean, prior.w0_inv.clone(), d)
                    })
                    .collect();
                Params::Em(em_m_step(&stats, options.reg_covar, d, &fallback))
            }
        };
        Ok(FitState {
            data,
            d,
            n,
            reg_covar: options.reg_covar,
            shift,
            prior,
            params,
            bounds: Vec::new(),
        })
    }

    /// One iteration: E-step with the current parameters (responsibilities and sufficient
    /// statistics in one parallel pass), the lower bound at that point, then the M-step.
    ///
    /// # Returns
    /// The lower bound per sample of the parameters the E-step used (also appended to
    /// [`FitState::lower_bounds`]).
    pub fn step(&mut self) -> f64 {
        let theta = match &self.params {
            Params::Vb(c) => vb_theta(c, self.d),
            Params::Em(c) => em_theta(c, self.d),
        };
        let (lse_sum, stats) = e_pass(self.data, self.d, &self.shift, &theta);
        // L = Σ_n log Σ_k ρ_nk − Σ_k KL(q(v_k)‖p(v_k)) − Σ_k KL(q(μ_k,Λ_k)‖p(μ_k,Λ_k))
        // (r_nk optimal ⇒ Σ_k r_nk (log ρ_nk − log r_nk) = log Σ_k ρ_nk); EM: log-likelihood.
        let bound = match &self.params {
            Params::Vb(c) => (lse_sum - vb_kl(c, &self.prior, self.d)) / self.n as f64,
            Params::Em(_) => lse_sum / self.n as f64,
        };
        self.params = match &self.params {
            Params::Vb(_) => Params::Vb(vb_m_step(&stats, &self.prior, self.reg_covar, self.d)),
            Params::Em(prev) => Params::Em(em_m_step(&stats, self.reg_covar, self.d, prev)),
        };
        self.bounds.push(bound);
        bound
    }

    /// The per-sample lower bound of every [`FitState::step`] so far.
    pub fn lower_bounds(&self) -> &[f64] {
        &self.bounds
    }

    /// The last per-sample bound, `-inf` before the first step.
    pub fn lower_bound(&self) -> f64 {
        self.bounds.last().copied().unwrap_or(f64::NEG_INFINITY)
    }

    /// Number of points being fitted.
    pub fn points(&self) -> usize {
        self.n
    }

    /// Point-estimate components of the current parameters (weights normalised to sum 1).
    ///
    /// `Dp`: `E[π_k] = a_k/(a_k+b_k) Π_{j<k} b_j/(a_j+b_j)`, `μ_k = m_k`,
    /// `Σ_k = W_k⁻¹ / ν_k`. `Em`: the ML estimates.
    pub fn components(&self) -> Result<Vec<Component>, GmmError> {
        let d = self.d;
        let (weights, means, covs): (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) = match &self.params {
            Params::Vb(c) => {
                let mut w = Vec::with_capacity(c.len());
                let mut rest = 1.0;
                for comp in c {
                    // E[π_k] = a_k/(a_k+b_k) · Π_{j<k} b_j/(a_j+b_j)
                    w.push(rest * comp.a / (comp.a + comp.b));
                    rest *= comp.b / (comp.a + comp.b);
                }
                let covs = c
                    .iter()
                    .map(|comp| comp.w_inv.iter().map(|v| v / comp.nu).collect()) // Σ_k = W_k⁻¹/ν_k
                    .collect();
                let means = c.iter().map(|comp| comp.m.clone()).collect();
                (w, means, covs)
            }
            Params::Em(c) => (
                c.iter().map(|comp| comp.weight).collect(),
                c.iter().map(|comp| comp.mean.clone()).collect(),
                c.iter().map(|comp| comp.cov.clone()).collect(),
            ),
        };
        let total: f64 = weights.iter().sum();
        weights
            .into_iter()
            .zip(means)
            .zip(covs)
            .map(|((w, m), cov)| {
                let mean = m.iter().zip(&self.shift).map(|(a, s)| a + s).collect();
                Component::new(w / total, mean, symmetrise(cov, d))
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------------
// Validation

fn validate_options(o: &FitOptions) -> Result<(), GmmError> {
    let bad = |field, expected, found: String| {
        Err(GmmError::Options {
            field,
            expected,
            found,
        })
    };
    if o.components == 0 {
        return bad("components", "at least 1", "0".into());
    }
    if o.components > crate::limits::MAX_GMM_COMPONENTS {
        return Err(crate::limits::LimitError::new(
            "fit options",
            "components",
            o.components,
            format!("at most {}", crate::limits::MAX_GMM_COMPONENTS),
        )
        .into());
    }
    if o.n_init > crate::limits::MAX_GMM_RESTARTS {
        return Err(crate::limits::LimitError::new(
            "fit options",
            "n_init",
            o.n_init,
            format!("at most {}", crate::limits::MAX_GMM_RESTARTS),
        )
        .into());
    }
    if o.max_iter == 0 {
        return bad("max_iter", "at least 1", "0".into());
    }
    if o.max_iter > crate::limits::MAX_GMM_ITERATIONS {
        return Err(crate::limits::LimitError::new(
            "fit options",
            "max_iter",
            o.max_iter,
            format!("at most {}", crate::limits::MAX_GMM_ITERATIONS),
        )
        .into());
    }
    if !(o.tol > 0.0 && o.tol.is_finite()) {
        return bad("tol", "a finite number > 0", o.tol.to_string());
    }
    if o.n_init == 0 {
        return bad("n_init", "at least 1", "0".into());
    }
    if !(o.reg_covar >= 0.0 && o.reg_covar.is_finite()) {
        return bad("reg_covar", "a finite number >= 0", o.reg_covar.to_string());
    }
    if let Some(g) = o.weight_concentration_prior {
        if !(g > 0.0 && g.is_finite()) {
            return bad(
                "weight_concentration_prior",
                "a finite number > 0, or None for 1/components",
                g.to_string(),
            );
        }
    }
    Ok(())
}

fn validate_data(data: &[f64], dof: usize, k: usize) -> Result<(), GmmError> {
    let err = |field: String, expected: String, found: String| GmmError::Data {
        context: "fit data",
        field,
        expected,
        found,
    };
    if dof == 0 || dof > MAX_DOF {
        return Err(err(
            "dof".into(),
            format!("between 1 and {MAX_DOF} columns"),
            dof.to_string(),
        ));
    }
    if data.len() % dof != 0 {
        return Err(err(
            "data".into(),
            format!("a multiple of dof = {dof} values (row-major rows)"),
            format!("{} values", data.len()),
        ));
    }
    let n = data.len() / dof;
    // The work and the per-chunk statistics grow as n × K: bounded before any is allocated.
    if n.saturating_mul(k) > crate::limits::MAX_FIT_CELLS {
        return Err(crate::limits::LimitError::new(
            "fit data",
            "rows x components",
            format!("{n} x {k}"),
            format!("at most {} in all", crate::limits::MAX_FIT_CELLS),
        )
        .into());
    }
    if n < k {
        return Err(err(
            "data".into(),
            format!("at least as many rows as components ({k})"),
            format!("{n} rows"),
        ));
    }
    if let Some(i) = data.par_iter().position_first(|v| !v.is_finite()) {
        return Err(err(
            format!("data[{}][{}]", i / dof, i % dof),
            "a finite number".into(),
            data[i].to_string(),
        ));
    }
    Ok(())
}

#[derive(Debug, Clone)]
enum Params {
    Vb(Vec<VbComp>),
    Em(Vec<EmComp>),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gmm::cholesky_jitter;
    use crate::gmm::special::ln_multigamma;
    use nalgebra::DMatrix;
    use rand::Rng;

    #[test]
    fn features_and_theta_reproduce_a_quadratic_form() {
        let d = 3;
        let m = [0.3, -0.2, 0.5];
        let p = [2.0, 0.3, 0.1, 0.3, 1.5, -0.2, 0.1, -0.2, 1.0];
        let mut theta = DMatrix::<f64>::zeros(1, n_features(d));
        quad_coefficients(&mut theta, 0, 0.7, &m, &p, d);
        let x = [1.0, 2.0, -0.5];
        let mut f = vec![0.0; n_features(d)];
        fill_features(&x, d, &[0.0; 3], &mut f);
        let got: f64 = (0..f.len()).map(|j| theta[(0, j)] * f[j]).sum();
        let mut q = 0.0;
        for i in 0..d {
            for j in 0..d {
                q += (x[i] - m[i]) * p[i * d + j] * (x[j] - m[j]);
            }
        }
        assert!((got - (0.7 - 0.5 * q)).abs() < 1e-12, "{got}");
    }

    #[test]
    fn exp_reduced_matches_std_exp() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -700.0 * i as f64 / 200_000.0;
            let (a, b) = (exp_reduced(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        for &x in &[
            0.0,
            -1e-300,
            -0.5 * std::f64::consts::LN_2,
            -1.0,
            -36.0,
            -699.9,
        ] {
            let (a, b) = (exp_reduced(x), f64::exp(x));
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(
            worst <= 4.0 * f64::EPSILON,
            "worst relative error {worst:e}"
        );
        assert_eq!(exp_reduced(0.0), 1.0);
    }

    #[test]
    fn softmax_matches_direct_formula() {
        let col0: Vec<f64> = (0..91)
            .map(|i| -0.45 * i as f64 + (i as f64).sin())
            .collect();
        let mut col = col0.clone();
        let mut hits = Vec::new();
        let lse = softmax_hits(&mut col, &mut hits);
        let max = col0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let direct = max + col0.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
        assert!((lse - direct).abs() < 1e-13);
        for &i in &hits {
            let expect = (col0[i] - direct).exp();
            assert!((col[i] - expect).abs() < 1e-14, "{} vs {expect}", col[i]);
        }
        let expect_hits: Vec<usize> = (0..col0.len())
            .filter(|&i| col0[i] - max > SOFTMAX_CUTOFF)
            .collect();
        assert_eq!(hits, expect_hits);
        assert!(hits.len() < col0.len(), "the test should cut some entries");
    }

    #[test]
    fn e_pass_sums_the_responsibilities_of_every_point() {
        // Over two chunks, with log ρ far apart so that many responsibilities are cut: the
        // sparse statistics equal a dense sum of r_nk f_n, and the bound term the
        // log-sum-exps.
        let (d, k, n) = (3, 7, CHUNK_ROWS + 321);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let data: Vec<f64> = (0..n * d).map(|_| rng.gen_range(-2.0..2.0)).collect();
        let shift = vec![0.1, -0.2, 0.3];
        let nf = passes::n_features(d);
        let theta = DMatrix::from_fn(k, nf, |_, _| rng.gen_range(-30.0..30.0));
        let (lse, stats) = e_pass(&data, d, &shift, &theta);
        let (mut lse_direct, mut direct) = (0.0, DMatrix::<f64>::zeros(k, nf));
        let mut f = vec![0.0; nf];
        let mut cut = 0;
        for x in data.chunks_exact(d) {
            passes::fill_features(x, d, &shift, &mut f);
            let logs: Vec<f64> = (0..k)
                .map(|j| (0..nf).map(|c| theta[(j, c)] * f[c]).sum())
                .collect();
            let max = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let l = max + logs.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
            lse_direct += l;
            for j in 0..k {
                if logs[j] - max <= SOFTMAX_CUTOFF {
                    cut += 1;
                    continue;
                }
                let r = (logs[j] - l).exp();
                for c in 0..nf {
                    direct[(j, c)] += r * f[c];
                }
            }
        }
        assert!(cut > n, "the test should cut responsibilities ({cut})");
        assert!(
            (lse - lse_direct).abs() <= 1e-9 * lse_direct.abs(),
            "{lse} vs {lse_direct}"
        );
        for j in 0..k {
            for c in 0..nf {
                let (a, b) = (stats[(j, c)], direct[(j, c)]);
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "({j}, {c}): {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn pick_weighted_skips_zero_weights() {
        let w = vec![0.0, 1.0, 0.0, 2.0];
        let sums = vec![3.0];
        assert_eq!(pick_weighted(&w, &sums, 0.0), 1);
        assert_eq!(pick_weighted(&w, &sums, 0.99), 1);
        assert_eq!(pick_weighted(&w, &sums, 1.0), 3);
        assert_eq!(pick_weighted(&w, &sums, 2.999), 3);
        assert_eq!(pick_weighted(&w, &sums, 3.0), 3);
    }

    #[test]
    fn kl_of_posterior_equal_to_prior_is_zero() {
        let d = 2;
        let o = FitOptions {
            components: 1,
            ..FitOptions::default()
        };
        let prior = Prior::new(vec![1.0, 0.2, 0.2, 0.5], d, 1, &o);
        let chol = cholesky_jitter(&prior.w0_inv, d, 0.0);
        let c = VbComp {
            a: 1.0,
            b: prior.gamma0,
            beta: prior.beta0,
            nu: prior.nu0,
            m: vec![0.0; d],
            w_inv: prior.w0_inv.clone(),
            chol,
        };
        assert!(vb_kl(&[c], &prior, d).abs() < 1e-12);
    }

    #[test]
    fn kl_is_positive_away_from_the_prior() {
        let d = 3;
        let o = FitOptions {
            components: 5,
            ..FitOptions::default()
        };
        let prior = Prior::new(vec![1.0, 0.2, 0.1, 0.2, 0.5, 0.0, 0.1, 0.0, 2.0], d, 5, &o);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let a: Vec<f64> = (0..d * d).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let mut w_inv = vec![0.0; d * d];
            for i in 0..d {
                for j in 0..d {
                    w_inv[i * d + j] = (0..d).map(|p| a[i * d + p] * a[j * d + p]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let chol = cholesky_jitter(&w_inv, d, 0.0);
            let c = VbComp {
                a: rng.gen_range(0.1..50.0),
                b: rng.gen_range(0.01..50.0),
                beta: rng.gen_range(0.5..100.0),
                nu: rng.gen_range(d as f64..100.0),
                m: (0..d).map(|_| rng.gen_range(-2.0..2.0)).collect(),
                w_inv,
                chol,
            };
            let kl = vb_kl(std::slice::from_ref(&c), &prior, d);
            assert!(kl > 0.0, "KL {kl} for {c:?}");
        }
    }

    #[test]
    fn one_component_bound_is_just_below_the_log_likelihood() {
        // For K = 1 the ELBO is the Gaussian log-likelihood minus an O(log N / N) Occam
        // term (≈ (#parameters / 2) ln N / N = 5/2 · ln 2000 / 2000 ≈ 0.0095 here).
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let data: Vec<f64> = (0..2000)
            .flat_map(|_| {
                let (u, v): (f64, f64) = (
                    rng.sample(rand_distr::StandardNormal),
                    rng.sample(rand_distr::StandardNormal),
                );
                [1.0 + 0.5 * u, -2.0 + 0.3 * u + 0.2 * v]
            })
            .collect();
        let base = FitOptions {
            components: 1,
            n_init: 1,
            max_iter: 20,
            tol: 1e-12,
            reg_covar: 0.0,
            ..FitOptions::default()
        };
        let dp = fit(&data, 2, &base).unwrap();
        let em = fit(
            &data,
            2,
            &FitOptions {
                method: FitMethod::Em,
                ..base
            },
        )
        .unwrap();
        let gap = em.meta.lower_bound - dp.meta.lower_bound;
        assert!(gap > 0.0 && gap < 0.02, "gap {gap}");
    }

    #[test]
    fn one_component_bound_equals_the_exact_evidence() {
        // With K = 1 the mean-field posterior is exact, so the ELBO equals the closed-form
        // log evidence: Normal-Wishart marginal likelihood (Murphy 2007, "Conjugate
        // Bayesian analysis of the Gaussian distribution", Eq. 266) plus the stick term
        // ln B(1 + N, γ0) − ln B(1, γ0).
        let d = 2;
        let n = 500;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let data: Vec<f64> = (0..n)
            .flat_map(|_| {
                let u: f64 = rng.sample(rand_distr::StandardNormal);
                let v: f64 = rng.sample(rand_distr::StandardNormal);
                [0.5 * u, 3.0 + 0.3 * u + 0.2 * v]
            })
            .collect();
        let opts = FitOptions {
            components: 1,
            n_init: 1,
            max_iter: 3,
            tol: 1e-300,
            reg_covar: 0.0,
            ..FitOptions::default()
        };
        let r = fit(&data, d, &opts).unwrap();
        let (_, cov) = data_moments(&data, d); // W0⁻¹ = T0 (sample covariance)
        let nf = n as f64;
        let scatter: Vec<f64> = cov.iter().map(|c| c * (nf - 1.0)).collect();
        let tn: Vec<f64> = cov.iter().zip(&scatter).map(|(c, s)| c + s).collect(); // m0 = x̄
        let ln_det = |m: &[f64]| (m[0] * m[3] - m[1] * m[2]).ln();
        let (nu0, beta0, g0) = (d as f64, 1.0, 1.0);
        let (nun, betan) = (nu0 + nf, beta0 + nf);
        let evidence = -0.5 * nf * d as f64 * std::f64::consts::PI.ln()
            + ln_multigamma(0.5 * nun, d)
            - ln_multigamma(0.5 * nu0, d)
            + 0.5 * nu0 * ln_det(&cov)
            - 0.5 * nun * ln_det(&tn)
            + 0.5 * d as f64 * (beta0 / betan).ln()
            + ln_beta(1.0 + nf, g0)
            - ln_beta(1.0, g0);
        for &b in &r.lower_bounds[1..] {
            assert!(
                (b * nf - evidence).abs() < 1e-8 * evidence.abs(),
                "{} vs {evidence}",
                b * nf
            );
        }
    }

    #[test]
    fn rejects_bad_options() {
        let data = vec![0.0; 20];
        for (o, field) in [
            (
                FitOptions {
                    components: 0,
                    ..FitOptions::default()
                },
                "components",
            ),
            (
                FitOptions {
                    tol: 0.0,
                    ..FitOptions::default()
                },
                "tol",
            ),
            (
                FitOptions {
                    n_init: 0,
                    ..FitOptions::default()
                },
                "n_init",
            ),
            (
                FitOptions {
                    weight_concentration_prior: Some(-1.0),
                    ..FitOptions::default()
                },
                "weight_concentration_prior",
            ),
        ] {
            let e = fit(&data, 2, &o).unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
    }

    /// The paper's largest fit (fetch-k1310: 479,340 waypoints × K = 1310) is within the
    /// rows × components limit, one row more than the limit allows is refused before the fit
    /// allocates anything, naming the limit.
    #[test]
    fn the_cell_limit_admits_k1310_and_refuses_beyond() {
        let max = crate::limits::MAX_FIT_CELLS;
        assert!(479_340 * 1310 <= max);
        let k = 2000;
        let data = vec![0.0; max / k + 1];
        let o = FitOptions {
            components: k,
            ..FitOptions::default()
        };
        let e = fit(&data, 1, &o).unwrap_err().to_string();
        assert!(
            e.contains("rows x components") && e.contains(&max.to_string()),
            "{e}"
        );
    }
}
