//! Gaussian mixture model (GMM) of a robot's self-collision-free configuration space.
//!
//! Paper Sec. V-A.1(a), "Creation of GMM-based self-collision-free-space roadmap": the
//! waypoints of many self-collision-free paths are clustered with a Dirichlet-process
//! Gaussian mixture; each component becomes a roadmap node, and two components are joined
//! when a training path passes directly from one to the other. The equations are in
//! `reference/dpgmm.md`, the constants in `reference/implementation-facts.md`.
//!
//! This module keeps the plain data ([`Gmm`], [`Component`], [`Edge`], [`FitMeta`]) apart
//! from the operations on it, one file per operation:
//!
//! | entry point | file | what it does |
//! |---|---|---|
//! | [`fit()`], [`fit_rows`], [`FitState`] | `fit.rs` | variational DP-GMM (or plain EM) on joint-space points |
//! | [`Gmm::predict`], [`Gmm::log_likelihood`], [`Gmm::mean_log_likelihood`] | `predict.rs` | assign a configuration to a component; score data |
//! | [`Gmm::sample_into`] | `sample.rs` | draw `μ + L z` into caller-owned memory |
//! | [`edges_from_paths`], [`connected_component_count`], [`is_connected`] | `edges.rs` | the roadmap's edges |
//! | [`save`], [`load`], [`load_for`], [`to_string`], [`from_str`] | `io.rs` | the `foliated-gmm` JSON file format |
//!
//! Typical use (outline):
//! ```text
//! let result = gmm::fit(&waypoints_flat, dof, &FitOptions::default())?;
//! let mut model = result.into_gmm("fetch", joint_names)?;
//! model.edges = gmm::edges_from_paths(&model, &paths)?;
//! gmm::save(&model, "data/gmm/fetch-91.json")?;
//! ```
//!
//! Every numeric routine here is allocation-free where it runs per sample ([`Gmm::predict`],
//! [`Gmm::sample_into`]) and deterministic for a seed whatever the number of rayon threads.

pub mod edges;
pub mod fit;
pub mod io;
pub mod paths;
pub mod predict;
pub mod sample;
mod special;

pub use edges::{connected_component_count, edges_from_paths, is_connected};
pub use fit::{fit, fit_observed, fit_rows, FitOptions, FitProgress, FitResult, FitState};
pub use io::{from_str, load, load_for, save, to_string};
pub use paths::{resample, training_paths, PathOptions};

/// Largest number of joints (degrees of freedom) a [`Gmm`] may have.
///
/// [`Gmm::predict`] and [`Gmm::sample_into`] work in a stack buffer of this many `f64`s so
/// that they never allocate; [`Gmm::new`], [`load`] and [`fit()`] reject models or data with
/// more columns. 16 covers every arm this project targets (Fetch 7, UR5 6) with room for a
/// mobile base.
pub const MAX_DOF: usize = 16;

/// Tolerance on `|Σ_k weight_k − 1|` accepted by [`Gmm::new`] and [`load`].
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-6;

/// Index of a component in [`Gmm::components`] (the paper's distribution `d`).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(transparent)]
pub struct ComponentId(pub usize);

/// How a model was fitted; stored in [`FitMeta::method`] as `"dp"` or `"em"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum FitMethod {
    /// Variational Bayesian GMM with a truncated stick-breaking Dirichlet-process prior
    /// (`reference/dpgmm.md`; scikit-learn's `BayesianGaussianMixture`). The paper's choice.
    #[default]
    #[serde(rename = "dp")]
    Dp,
    /// Maximum-likelihood EM with a fixed number of components (scikit-learn's
    /// `GaussianMixture`). A baseline and a cross-check.
    #[serde(rename = "em")]
    Em,
}

impl FitMethod {
    /// The name used in files and on the command line: `"dp"` or `"em"`.
    pub fn as_str(self) -> &'static str {
        match self {
            FitMethod::Dp => "dp",
            FitMethod::Em => "em",
        }
    }
}

/// Which lower bound [`FitMeta::tol`] was compared with (see `fit.rs`, "Convergence").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ToleranceScope {
    /// The change of the lower bound per sample (the rule of files that lack the key).
    #[default]
    #[serde(rename = "sample")]
    PerSample,
    /// The change of the total lower bound, summed over the samples (scikit-learn's
    /// `BayesianGaussianMixture`; what [`fit()`] does).
    #[serde(rename = "total")]
    Total,
}

/// One Gaussian of the mixture: weight π_k, mean μ_k and covariance Σ_k.
///
/// The Cholesky factor `L` (`L Lᵀ = Σ`) and the log-normaliser
/// `log π_k − ½ (d ln 2π + ln |Σ_k|)` are cached at construction ([`Component::new`]) and
/// are not serialised. The data fields are public for reading; **after changing any of them
/// call [`Component::refresh`]**, or the cached factor goes stale.
#[derive(Debug, Clone)]
pub struct Component {
    /// Mixture weight π_k in [0, 1]; the weights of a [`Gmm`] sum to 1.
    pub weight: f64,
    /// Mean μ_k, one value per joint, in the [`Gmm::joints`] order (radians or metres).
    pub mean: Vec<f64>,
    /// Covariance Σ_k, row-major `d × d`, symmetric positive definite.
    pub covariance: Vec<f64>,
    /// Lower Cholesky factor of `covariance`, row-major `d × d` (upper part zero).
    chol: Vec<f64>,
    /// `L⁻¹`, lower triangular, row-major: row i of `L⁻¹ (q − μ)` is then one dot product
    /// independent of the other rows (more instruction-level parallelism in predict than a
    /// forward substitution, whose rows depend on each other).
    inv_chol: Vec<f64>,
    /// `ln π_k − ½ (d ln 2π + ln |Σ_k|)`.
    log_norm: f64,
}

impl PartialEq for Component {
    /// Two components are equal when their weight, mean and covariance are; the cache is a
    /// function of those.
    fn eq(&self, other: &Self) -> bool {
        self.weight == other.weight
            && self.mean == other.mean
            && self.covariance == other.covariance
    }
}

impl Component {
    /// Builds a component and its cached Cholesky factor and log-normaliser.
    ///
    /// # Arguments
    /// * `weight` – mixture weight, finite and ≥ 0.
    /// * `mean` – length `d` with `1 ≤ d ≤ MAX_DOF`, finite.
    /// * `covariance` – row-major `d × d`, finite, symmetric (to 1e-9 relative) and positive
    ///   definite.
    ///
    /// # Returns
    /// [`GmmError::Model`] naming `weight`, `mean` or `covariance` when a check fails.
    ///
    /// # Example
    /// ```
    /// use foliated::gmm::Component;
    /// let c = Component::new(1.0, vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 4.0]).unwrap();
    /// assert_eq!(c.cholesky(), &[1.0, 0.0, 0.0, 2.0]);
    /// ```
    pub fn new(weight: f64, mean: Vec<f64>, covariance: Vec<f64>) -> Result<Self, GmmError> {
        let mut c = Component {
            weight,
            mean,
            covariance,
            chol: Vec::new(),
            inv_chol: Vec::new(),
            log_norm: 0.0,
        };
        c.refresh()?;
        Ok(c)
    }

    /// Re-validates the public fields and recomputes the cached factor and log-normaliser.
    ///
    /// Call after editing `weight`, `mean` or `covariance`. On error the cache is left as it
    /// was and the error names the offending field (as [`Component::new`]).
    pub fn refresh(&mut self) -> Result<(), GmmError> {
        let d = self.mean.len();
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(model_err(
                "weight",
                "a finite number >= 0",
                format!("{}", self.weight),
            ));
        }
        if d == 0 || d > MAX_DOF {
            return Err(model_err(
                "mean",
                format!("between 1 and {MAX_DOF} values"),
                format!("{d} values"),
            ));
        }
        if let Some(i) = self.mean.iter().position(|v| !v.is_finite()) {
            return Err(model_err(
                format!("mean[{i}]"),
                "a finite number",
                format!("{}", self.mean[i]),
            ));
        }
        if self.covariance.len() != d * d {
            return Err(model_err(
                "covariance",
                format!("a {d}x{d} matrix ({} values) to match the mean", d * d),
                format!("{} values", self.covariance.len()),
            ));
        }
        if let Some(i) = self.covariance.iter().position(|v| !v.is_finite()) {
            return Err(model_err(
                format!("covariance[{}][{}]", i / d, i % d),
                "a finite number",
                format!("{}", self.covariance[i]),
            ));
        }
        let scale = (0..d)
            .map(|i| self.covariance[i * d + i].abs())
            .fold(0.0, f64::max);
        for i in 0..d {
            for j in 0..i {
                let (a, b) = (self.covariance[i * d + j], self.covariance[j * d + i]);
                if (a - b).abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
                    return Err(model_err(
                        format!("covariance[{i}][{j}]"),
                        format!("a symmetric matrix (equal to covariance[{j}][{i}] = {b})"),
                        format!("{a}"),
                    ));
                }
            }
        }
        let mut chol = vec![0.0; d * d];
        if let Err(pivot) = cholesky_lower(&self.covariance, d, &mut chol) {
            return Err(model_err(
                "covariance",
                format!("a positive-definite {d}x{d} matrix"),
                format!("a matrix whose Cholesky factorisation fails at row {pivot}"),
            ));
        }
        let inv_chol = lower_inverse(&chol, d);
        let half_log_det: f64 = (0..d).map(|i| chol[i * d + i].ln()).sum();
        self.log_norm = self.weight.ln() - 0.5 * d as f64 * LN_2PI - half_log_det;
        self.chol = chol;
        self.inv_chol = inv_chol;
        Ok(())
    }

    /// Number of joints `d` (length of the mean).
    pub fn dof(&self) -> usize {
        self.mean.len()
    }

    /// The cached lower Cholesky factor `L` of the covariance, row-major `d × d`
    /// (`L Lᵀ = Σ`, entries above the diagonal are zero).
    pub fn cholesky(&self) -> &[f64] {
        &self.chol
    }

    /// The cached `ln π_k − ½ (d ln 2π + ln |Σ_k|)`, so that
    /// `ln π_k + ln N(q | μ_k, Σ_k) = log_normaliser − ½ ‖L⁻¹(q − μ_k)‖²`.
    /// `-inf` when the weight is 0.
    pub fn log_normaliser(&self) -> f64 {
        self.log_norm
    }

    /// The cached inverse Cholesky factor `L⁻¹`, row-major `d × d`, lower triangular.
    pub fn inverse_cholesky(&self) -> &[f64] {
        &self.inv_chol
    }
}

/// An undirected roadmap edge: some training path stepped directly from a configuration in
/// component `a` to one in component `b` (paper Sec. V-A.1(a); always `a < b`).
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// Smaller component index.
    pub a: ComponentId,
    /// Larger component index.
    pub b: ComponentId,
    /// How many consecutive waypoint pairs of the training paths crossed between `a` and `b`.
    pub count: u64,
    /// `‖μ_a − μ_b‖` (Euclidean, joint space): the edge cost of the dynamic roadmap
    /// (`reference/implementation-facts.md`, "Dynamic roadmap").
    pub mean_distance: f64,
}

/// How a [`Gmm`] was made; informational, stored in the file's `"meta"` object.
///
/// Fields unknown at fit time (`paths`, `resolution`) are 0 until the caller fills them in.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitMeta {
    /// Fitting method, `"dp"` or `"em"`.
    pub method: FitMethod,
    /// Truncation level / number of components asked for (K).
    pub components_requested: usize,
    /// Seed of the fit ([`FitOptions::seed`]).
    pub seed: u64,
    /// Number of training paths the waypoints came from (0 = not recorded).
    pub paths: usize,
    /// Number of training points (waypoints) fitted.
    pub waypoints: usize,
    /// Joint-space spacing of the waypoints along the paths, radians (0 = raw waypoints).
    pub resolution: f64,
    /// E/M iterations run by the kept restart.
    pub iterations: usize,
    /// Lower bound per sample of the kept restart at its last iteration (the ELBO for
    /// `"dp"`, the mean log-likelihood for `"em"`).
    pub lower_bound: f64,
    /// Number of restarts run ([`FitOptions::n_init`]).
    pub restarts: usize,
    /// Index of the kept restart (the best bound).
    pub best_restart: usize,
    /// Whether the kept restart met the tolerance before `max_iter`.
    pub converged: bool,
    /// Convergence tolerance used ([`FitOptions::tol`]), on the bound [`FitMeta::tol_scope`]
    /// says.
    pub tol: f64,
    /// Whether [`FitMeta::tol`] was tested on the total bound (`"total"`, every fit by this
    /// version) or per sample (`"sample"`: files fitted before the stopping rule was
    /// corrected, which do not have this key).
    pub tol_scope: ToleranceScope,
    /// Diagonal regulariser used ([`FitOptions::reg_covar`]).
    pub reg_covar: f64,
    /// Stick-breaking concentration γ0 used (`"dp"` only).
    pub weight_concentration_prior: Option<f64>,
    /// Mean log-likelihood of held-out waypoints (paths not used for the fit), if measured.
    pub heldout_loglik: Option<f64>,
    /// Number of held-out waypoints behind [`FitMeta::heldout_loglik`].
    pub heldout_waypoints: usize,
    /// Wall-clock time of the training paths and of the fit (s), if recorded.
    pub time_s: Option<f64>,
}

/// A fitted mixture over one robot's joints, plus its roadmap edges.
///
/// Build one with [`Gmm::new`] (validates), [`FitResult::into_gmm`] or [`load`].
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    /// Robot name, e.g. `"fetch"`; [`load_for`] checks it.
    pub robot: String,
    /// Joint names in the order of every mean and covariance row; [`load_for`] checks it.
    pub joints: Vec<String>,
    /// The mixture components; [`ComponentId`] indexes this vector.
    pub components: Vec<Component>,
    /// Roadmap edges, sorted by `(a, b)`, each with `a < b`.
    pub edges: Vec<Edge>,
    /// How the model was made.
    pub meta: FitMeta,
}

impl Gmm {
    /// Builds a model, checking that it is consistent.
    ///
    /// # Behavior
    /// Checks: `robot` non-empty; `joints` non-empty, at most [`MAX_DOF`], no duplicates;
    /// at least one component, each with `joints.len()` dimensions; weights summing to 1
    /// within [`WEIGHT_SUM_TOLERANCE`]; every edge with `a < b < components.len()` and a
    /// finite, non-negative `mean_distance`; finite numbers in `meta` (JSON has no NaN).
    ///
    /// # Returns
    /// [`GmmError::Model`] with the failing field path (e.g. `components[3].mean`).
    pub fn new(
        robot: impl Into<String>,
        joints: Vec<String>,
        components: Vec<Component>,
        edges: Vec<Edge>,
        meta: FitMeta,
    ) -> Result<Self, GmmError> {
        let g = Gmm {
            robot: robot.into(),
            joints,
            components,
            edges,
            meta,
        };
        g.validate()?;
        Ok(g)
    }

    /// Checks the invariants listed at [`Gmm::new`]; use after editing the public fields.
    pub fn validate(&self) -> Result<(), GmmError> {
        if self.robot.is_empty() {
            return Err(model_err("robot", "a non-empty robot name", "\"\""));
        }
        let d = self.joints.len();
        if d == 0 || d > MAX_DOF {
            return Err(model_err(
                "joints",
                format!("between 1 and {MAX_DOF} joint names"),
                format!("{d} names"),
            ));
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(p) = self.joints[..i].iter().position(|x| x == j) {
                return Err(model_err(
                    format!("joints[{i}]"),
                    "distinct joint names",
                    format!("\"{j}\", already joints[{p}]"),
                ));
            }
        }
        if self.components.is_empty() {
            return Err(model_err("components", "at least one component", "none"));
        }
        for (k, c) in self.components.iter().enumerate() {
            if c.dof() != d {
                return Err(model_err(
                    format!("components[{k}].mean"),
                    format!("{d} values, one per joint"),
                    format!("{} values", c.dof()),
                ));
            }
            if c.covariance.len() != d * d || c.chol.len() != d * d {
                return Err(model_err(
                    format!("components[{k}].covariance"),
                    format!("a {d}x{d} matrix"),
                    format!("{} values", c.covariance.len()),
                ));
            }
        }
        let sum: f64 = self.components.iter().map(|c| c.weight).sum();
        if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE || !sum.is_finite() {
            return Err(model_err(
                "components[*].weight",
                format!("weights summing to 1 (within {WEIGHT_SUM_TOLERANCE})"),
                format!("a sum of {sum}"),
            ));
        }
        let m = &self.meta;
        for (field, v) in [
            ("meta.resolution", m.resolution),
            ("meta.lower_bound", m.lower_bound),
            ("meta.tol", m.tol),
            ("meta.reg_covar", m.reg_covar),
            (
                "meta.weight_concentration_prior",
                m.weight_concentration_prior.unwrap_or(0.0),
            ),
        ] {
            // JSON has no NaN or infinity: a non-finite value could not be saved and read back.
            if !v.is_finite() {
                return Err(model_err(field, "a finite number", v.to_string()));
            }
        }
        let k = self.components.len();
        for (i, e) in self.edges.iter().enumerate() {
            if e.b.0 >= k {
                return Err(model_err(
                    format!("edges[{i}].b"),
                    format!("a component index below {k}"),
                    e.b.0.to_string(),
                ));
            }
            if e.a.0 >= e.b.0 {
                return Err(model_err(
                    format!("edges[{i}].a"),
                    format!("an index smaller than edges[{i}].b = {}", e.b.0),
                    e.a.0.to_string(),
                ));
            }
            if !(e.mean_distance.is_finite() && e.mean_distance >= 0.0) {
                return Err(model_err(
                    format!("edges[{i}].mean_distance"),
                    "a finite number >= 0",
                    e.mean_distance.to_string(),
                ));
            }
        }
        Ok(())
    }

    /// Number of joints `d`.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of components whose weight exceeds `threshold` (the DP prior drives unused
    /// components' weights towards 0; scikit-learn users commonly take 1e-2 for small K).
    pub fn effective_components(&self, threshold: f64) -> usize {
        self.components
            .iter()
            .filter(|c| c.weight > threshold)
            .count()
    }

    /// The component with id `k`, or `None` when out of range.
    pub fn component(&self, k: ComponentId) -> Option<&Component> {
        self.components.get(k.0)
    }
}

/// Errors of the GMM module: bad fit input, an inconsistent model, or a bad model file.
///
/// Every message names where the problem is (the file, the field path such as
/// `components[3].covariance`, or the option) and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum GmmError {
    /// Training paths could not be planned (the robot does not load, or no self-collision-free
    /// configuration exists). Fix: check the robot with `foliated robot check`.
    #[error("training paths: {0}")]
    Training(String),
    /// The points given to [`fit()`], [`Gmm::mean_log_likelihood`] or [`edges_from_paths`]
    /// are unusable: a NaN or infinite value, a length that is not a multiple of the number
    /// of joints, rows of different lengths, or fewer points than components.
    /// Fix: clean the data (the field names the first bad row and column), or ask for fewer
    /// components.
    #[error("{context}: `{field}`: expected {expected}, found {found}")]
    Data {
        /// What was being processed, e.g. `"fit data"` or `"paths"`.
        context: &'static str,
        /// Where in the input, e.g. `data[12][3]`.
        field: String,
        /// What would have been accepted.
        expected: String,
        /// What was there.
        found: String,
    },
    /// A [`FitOptions`] field is out of range (e.g. `components = 0`, `tol <= 0`).
    /// Fix: use the range the message gives, or start from `FitOptions::default()`.
    #[error("fit options: `{field}`: expected {expected}, found {found}")]
    Options {
        /// The option's field name.
        field: &'static str,
        /// The accepted range.
        expected: &'static str,
        /// The value given.
        found: String,
    },
    /// A model built in memory ([`Component::new`], [`Gmm::new`]) is inconsistent: wrong
    /// dimensions, a covariance that is not symmetric positive definite, weights that do not
    /// sum to 1, an edge index out of range. Fix: correct the named field.
    #[error("GMM model: `{field}`: expected {expected}, found {found}")]
    Model {
        /// Field path, e.g. `components[2].covariance`.
        field: String,
        /// What would have been accepted.
        expected: String,
        /// What was there.
        found: String,
    },
    /// A GMM of the paper's tables ([`crate::data::GMM_RECIPES`]) that is neither shipped nor
    /// made yet. Fix: run the command the message gives (it writes the file the name is then
    /// read from).
    #[error("GMM `{name}` is not shipped and has not been made yet ({file} does not exist): make it with `{command}` (about {minutes} min on 2 cores)")]
    NotMade {
        /// The recipe's name, e.g. `fetch-k1310`.
        name: String,
        /// The `foliated gmm fit` command that makes it.
        command: String,
        /// Roughly how long that takes on an idle 2-core machine, in minutes.
        minutes: u32,
        /// Where the command writes it.
        file: String,
    },
    /// A count or size beyond its documented limit ([`crate::limits`]). Fix: ask for less.
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitError),
    /// The model file could not be read or written. Fix: check the path and permissions.
    #[error("{file}: cannot {action}: {source}")]
    Io {
        /// The file's path.
        file: String,
        /// `"read"` or `"write"`.
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file ends in the middle of the JSON document (empty, cut short by a crash or an
    /// interrupted copy). Fix: regenerate it with `foliated gmm fit`.
    #[error("{file}: truncated: the JSON document ends early at line {line}, column {column} (expected a complete foliated-gmm file)")]
    Truncated {
        /// The file's path.
        file: String,
        /// Line where the text ended (1-based).
        line: usize,
        /// Column where the text ended (1-based).
        column: usize,
    },
    /// The file is not valid JSON (corrupted or not a model file). Fix: regenerate it.
    #[error("{file}: not valid JSON at line {line}, column {column}: {message}")]
    Json {
        /// The file's path.
        file: String,
        /// Line of the error (1-based).
        line: usize,
        /// Column of the error (1-based).
        column: usize,
        /// The JSON parser's description.
        message: String,
    },
    /// The file's `version` is not one this build reads. Fix: regenerate the model with this
    /// build (`foliated gmm fit`), or use the build that wrote it.
    #[error("{file}: `version`: expected {expected} (the foliated-gmm version this build reads), found {found}")]
    Version {
        /// The file's path.
        file: String,
        /// The version found (as text, it may not even be a number).
        found: String,
        /// The version this build reads.
        expected: u64,
    },
    /// A field of the file is missing, of the wrong type, or fails a model check (dimension,
    /// positive definiteness, weight sum, edge range). Fix: correct or regenerate the file;
    /// the field path says where.
    #[error("{file}: `{field}`: expected {expected}, found {found}")]
    Field {
        /// The file's path.
        file: String,
        /// Field path, e.g. `components[3].covariance[2]`.
        field: String,
        /// What would have been accepted.
        expected: String,
        /// What was there.
        found: String,
    },
    /// [`load_for`]: the file was fitted for another robot. Fix: load the right robot's model
    /// (`data/gmm/<robot>-*.json`) or fit one.
    #[error("{file}: `robot`: expected \"{expected}\", found \"{found}\" (this model belongs to another robot)")]
    RobotMismatch {
        /// The file's path.
        file: String,
        /// The robot asked for.
        expected: String,
        /// The robot named in the file.
        found: String,
    },
    /// [`load_for`]: the file's joints differ from the robot's, or are in another order, so
    /// means would be applied to the wrong joints. Fix: refit for this joint order.
    #[error("{file}: `joints`: expected {expected:?} in this order, found {found:?}")]
    JointMismatch {
        /// The file's path.
        file: String,
        /// The robot's joint order.
        expected: Vec<String>,
        /// The file's joint order.
        found: Vec<String>,
    },
}

/// `ln(2π)`.
pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_3;

pub(crate) fn model_err(
    field: impl Into<String>,
    expected: impl Into<String>,
    found: impl Into<String>,
) -> GmmError {
    GmmError::Model {
        field: field.into(),
        expected: expected.into(),
        found: found.into(),
    }
}

/// Lower Cholesky factor of the symmetric row-major `d × d` matrix `a` into `out`
/// (row-major, upper part set to 0). Reads only the lower triangle of `a`.
///
/// Returns `Err(row)` when the pivot of `row` is not positive (relative to the largest
/// diagonal entry), i.e. the matrix is not numerically positive definite.
pub(crate) fn cholesky_lower(a: &[f64], d: usize, out: &mut [f64]) -> Result<(), usize> {
    let scale = (0..d).map(|i| a[i * d + i].abs()).fold(0.0, f64::max);
    let floor = 1e-14 * scale;
    out[..d * d].fill(0.0);
    for i in 0..d {
        for j in 0..=i {
            let mut s = a[i * d + j];
            for p in 0..j {
                s -= out[i * d + p] * out[j * d + p];
            }
            if i == j {
                if s.is_nan() || s <= floor || !s.is_finite() {
                    return Err(i);
                }
                out[i * d + i] = s.sqrt();
            } else {
                out[i * d + j] = s / out[j * d + j];
            }
        }
    }
    Ok(())
}

/// Cholesky factor of `a`, adding `jitter · 10^t · I` (t = 0, 1, …) until it succeeds.
/// Used by the fit, where a matrix that should be positive definite may miss by round-off;
/// never fails for a finite symmetric input with a positive `jitter`.
pub(crate) fn cholesky_jitter(a: &[f64], d: usize, jitter: f64) -> Vec<f64> {
    let mut out = vec![0.0; d * d];
    if cholesky_lower(a, d, &mut out).is_ok() {
        return out;
    }
    let scale = (0..d).map(|i| a[i * d + i].abs()).fold(0.0, f64::max);
    let mut eps = jitter.max(1e-12 * scale).max(f64::MIN_POSITIVE);
    let mut b = a.to_vec();
    for _ in 0..40 {
        b.copy_from_slice(a);
        for i in 0..d {
            b[i * d + i] += eps;
        }
        if cholesky_lower(&b, d, &mut out).is_ok() {
            return out;
        }
        eps *= 10.0;
    }
    // Only reachable for non-finite input: fall back to a scaled identity.
    out.fill(0.0);
    for i in 0..d {
        out[i * d + i] = 1.0;
    }
    out
}

/// Inverse of a lower-triangular row-major `d × d` matrix (also lower triangular).
pub(crate) fn lower_inverse(l: &[f64], d: usize) -> Vec<f64> {
    let mut inv = vec![0.0; d * d];
    for j in 0..d {
        inv[j * d + j] = 1.0 / l[j * d + j];
        for i in (j + 1)..d {
            let mut s = 0.0;
            for p in j..i {
                s -= l[i * d + p] * inv[p * d + j];
            }
            inv[i * d + j] = s / l[i * d + i];
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_of_known_matrix() {
        let a = [4.0, 2.0, 2.0, 3.0];
        let mut l = [0.0; 4];
        cholesky_lower(&a, 2, &mut l).unwrap();
        assert_eq!(l, [2.0, 0.0, 1.0, 2.0_f64.sqrt()]);
        let inv = lower_inverse(&l, 2);
        // L * L^{-1} = I
        let p = [
            l[0] * inv[0],
            0.0,
            l[2] * inv[0] + l[3] * inv[2],
            l[3] * inv[3],
        ];
        for (x, y) in p.iter().zip([1.0, 0.0, 0.0, 1.0]) {
            assert!((x - y).abs() < 1e-15);
        }
    }

    #[test]
    fn cholesky_rejects_indefinite_and_jitter_repairs() {
        let a = [1.0, 1.0, 1.0, 1.0];
        let mut l = [0.0; 4];
        assert_eq!(cholesky_lower(&a, 2, &mut l), Err(1));
        let l = cholesky_jitter(&a, 2, 1e-6);
        assert!(l[3] > 0.0);
    }

    #[test]
    fn component_checks_fields() {
        let e = Component::new(0.5, vec![0.0, 1.0], vec![1.0, 2.0, 2.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("covariance"), "{e}");
        let e = Component::new(-0.1, vec![0.0], vec![1.0]).unwrap_err();
        assert!(e.to_string().contains("weight"), "{e}");
        let e = Component::new(0.1, vec![0.0, f64::NAN], vec![1.0; 4]).unwrap_err();
        assert!(e.to_string().contains("mean[1]"), "{e}");
        let e = Component::new(0.1, vec![0.0, 0.0], vec![1.0, 0.5, 0.4, 1.0]).unwrap_err();
        assert!(e.to_string().contains("symmetric"), "{e}");
        let e = Component::new(0.1, vec![0.0, 0.0], vec![1.0; 3]).unwrap_err();
        assert!(e.to_string().contains("2x2"), "{e}");
    }

    #[test]
    fn log_normaliser_matches_formula() {
        let c = Component::new(0.25, vec![1.0, -1.0], vec![2.0, 0.5, 0.5, 1.0]).unwrap();
        let det: f64 = 2.0 * 1.0 - 0.25;
        let expect = 0.25_f64.ln() - 0.5 * (2.0 * LN_2PI + det.ln());
        assert!((c.log_normaliser() - expect).abs() < 1e-14);
    }

    #[test]
    fn gmm_new_validates() {
        let c = |w: f64| Component::new(w, vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
        let joints = vec!["a".to_string(), "b".to_string()];
        let ok = Gmm::new(
            "r",
            joints.clone(),
            vec![c(0.5), c(0.5)],
            vec![],
            FitMeta::default(),
        );
        assert!(ok.is_ok());
        let e = Gmm::new(
            "r",
            joints.clone(),
            vec![c(0.5), c(0.4)],
            vec![],
            FitMeta::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("weight"), "{e}");
        let edge = Edge {
            a: ComponentId(0),
            b: ComponentId(2),
            count: 1,
            mean_distance: 0.0,
        };
        let e = Gmm::new(
            "r",
            joints.clone(),
            vec![c(0.5), c(0.5)],
            vec![edge],
            FitMeta::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("edges[0].b"), "{e}");
        let e = Gmm::new(
            "r",
            vec!["a".into(), "a".into()],
            vec![c(1.0)],
            vec![],
            FitMeta::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("joints[1]"), "{e}");
    }
}
