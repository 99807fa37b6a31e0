//! Assigning configurations to components and scoring data. Used by the paper's
//! Sec. V-A.2 (the start and goal distributions d_s, d_g of a query) and Sec. V-A.3 /
//! Eq. (1) (every sample the motion planner returns is counted in the component that
//! maximises `log π_k + log N(q | μ_k, Σ_k)`, `reference/implementation-facts.md`).

use rayon::prelude::*;

use super::{Component, ComponentId, Gmm, GmmError, MAX_DOF};

/// `‖L⁻¹(q − μ)‖²` for `d`-dimensional `u = L⁻¹` (row-major), `mean`, `q`.
///
/// `#[inline(always)]` so that callers passing a literal `d` get a fully unrolled copy
/// without bounds checks; the rows of `L⁻¹ (q − μ)` are independent dot products.
#[inline(always)]
fn sq_mahalanobis_kernel(u: &[f64], mean: &[f64], q: &[f64], d: usize) -> f64 {
    let (u, mean, q) = (&u[..d * d], &mean[..d], &q[..d]);
    let mut diff = [0.0_f64; MAX_DOF];
    for i in 0..d {
        diff[i] = q[i] - mean[i];
    }
    let mut acc = 0.0;
    for i in 0..d {
        let row = &u[i * d..i * d + i + 1];
        let mut y = 0.0;
        for j in 0..=i {
            y += row[j] * diff[j]; // y_i = (L⁻¹ (q − μ))_i
        }
        acc += y * y;
    }
    acc
}

/// `log π_k + log N(q | μ_k, Σ_k)` for a `d`-dimensional component.
#[inline(always)]
fn score(c: &Component, q: &[f64], d: usize) -> f64 {
    c.log_normaliser() - 0.5 * sq_mahalanobis_kernel(c.inverse_cholesky(), &c.mean, q, d)
}

/// `argmax_k score`; ties go to the lower index.
#[inline(always)]
fn argmax_kernel(components: &[Component], q: &[f64], d: usize) -> usize {
    let mut best = 0;
    let mut best_score = f64::NEG_INFINITY;
    for (k, c) in components.iter().enumerate() {
        let s = score(c, q, d);
        if s > best_score {
            best_score = s;
            best = k;
        }
    }
    best
}

/// Rows per block of [`Gmm::try_predict_rows`]: each component is read once per block, and the
/// block's rows are independent lanes of the same arithmetic.
const BLOCK: usize = 8;

/// [`argmax_kernel`] of `BLOCK` rows at once (`rows[j][s]`: joint `j` of row `s`; `d ≤ D`): per
/// row the same operations in the same order, so the same component bit for bit.
#[inline(always)]
fn argmax_block_kernel<const D: usize>(
    components: &[Component],
    rows: &[[f64; BLOCK]; MAX_DOF],
    d: usize,
) -> [usize; BLOCK] {
    let mut best = [0; BLOCK];
    let mut best_score = [f64::NEG_INFINITY; BLOCK];
    for (k, c) in components.iter().enumerate() {
        let (u, mean) = (&c.inverse_cholesky()[..d * d], &c.mean[..d]);
        let mut diff = [[0.0_f64; BLOCK]; D];
        for j in 0..d {
            for s in 0..BLOCK {
                diff[j][s] = rows[j][s] - mean[j];
            }
        }
        let mut acc = [0.0_f64; BLOCK];
        for i in 0..d {
            let row = &u[i * d..i * d + i + 1];
            let mut y = [0.0_f64; BLOCK];
            for j in 0..=i {
                let a = row[j];
                for s in 0..BLOCK {
                    y[s] += a * diff[j][s]; // y_i = (L⁻¹ (q − μ))_i
                }
            }
            for s in 0..BLOCK {
                acc[s] += y[s] * y[s];
            }
        }
        let log_norm = c.log_normaliser();
        for s in 0..BLOCK {
            let score = log_norm - 0.5 * acc[s];
            if score > best_score[s] {
                best_score[s] = score;
                best[s] = k;
            }
        }
    }
    best
}

/// `log Σ_k exp(score_k)` by a running log-sum-exp (the partial sum is rescaled whenever
/// the maximum grows).
#[inline(always)]
fn log_sum_kernel(components: &[Component], q: &[f64], d: usize) -> f64 {
    let mut max = f64::NEG_INFINITY;
    let mut sum = 0.0;
    for c in components {
        let s = score(c, q, d);
        if s == f64::NEG_INFINITY {
            continue;
        }
        if s > max {
            sum = sum * (max - s).exp() + 1.0;
            max = s;
        } else {
            sum += (s - max).exp();
        }
    }
    max + sum.ln()
}

impl Component {
    /// `log π_k + log N(q | μ_k, Σ_k) = log_normaliser − ½ ‖L⁻¹(q − μ_k)‖²`.
    ///
    /// # Panics
    /// When `q.len() != self.dof()`.
    pub fn log_weighted_density(&self, q: &[f64]) -> f64 {
        assert_eq!(
            q.len(),
            self.dof(),
            "configuration length must equal the dof"
        );
        score(self, q, self.dof())
    }
}

impl Gmm {
    /// The component a configuration belongs to: `argmax_k log π_k + log N(q | μ_k, Σ_k)`.
    ///
    /// # Behavior
    /// Uses the cached (inverse) Cholesky factors; no allocation (a stack buffer of
    /// [`MAX_DOF`] values). Ties go to the lower index. For a `q` containing NaN the
    /// result is an unspecified valid id; use [`Gmm::try_predict`] to reject such input.
    ///
    /// # Panics
    /// When `q.len() != self.dof()` (a caller bug: the dof is fixed at load).
    ///
    /// # Performance
    /// About 1 µs for K = 91, d = 7 (`benchmarks/gmm.rs`).
    ///
    /// # Example
    /// ```
    /// use foliated::gmm::{Component, ComponentId, FitMeta, Gmm};
    /// let c = |x: f64| Component::new(0.5, vec![x], vec![1.0]).unwrap();
    /// let g = Gmm::new("r", vec!["j".into()], vec![c(0.0), c(10.0)], vec![], FitMeta::default()).unwrap();
    /// assert_eq!(g.predict(&[9.0]), ComponentId(1));
    /// ```
    pub fn predict(&self, q: &[f64]) -> ComponentId {
        assert_eq!(
            q.len(),
            self.dof(),
            "Gmm::predict: configuration has {} values, the model has {} joints",
            q.len(),
            self.dof()
        );
        // Unrolled copies for the arms' common sizes (6 = UR5, 7 = Fetch).
        ComponentId(match self.dof() {
            7 => argmax_kernel(&self.components, q, 7),
            6 => argmax_kernel(&self.components, q, 6),
            d => argmax_kernel(&self.components, q, d),
        })
    }

    /// [`Gmm::predict`] that never panics: `None` when `q.len() != dof()` or `q` has a
    /// non-finite value.
    pub fn try_predict(&self, q: &[f64]) -> Option<ComponentId> {
        if q.len() != self.dof() || q.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some(self.predict(q))
    }

    /// [`Gmm::try_predict`] of many configurations, `rows` holding them one after the other
    /// (`dof()` values each, e.g. a motion result's samples): one entry per row, `None` for a row
    /// with a non-finite value and for a trailing remainder shorter than a row.
    ///
    /// # Behavior
    /// The same component as [`Gmm::try_predict`] for every row, bit for bit (the same
    /// arithmetic in the same order), but the rows go through the components eight at a time,
    /// so each component is read once per eight rows and the rows' sums are independent
    /// (`benchmarks/gmm.rs`, `predict_rows`).
    ///
    /// # Example
    /// ```
    /// use foliated::gmm::{Component, ComponentId, FitMeta, Gmm};
    /// let c = |x: f64| Component::new(0.5, vec![x], vec![1.0]).unwrap();
    /// let g = Gmm::new("r", vec!["j".into()], vec![c(0.0), c(10.0)], vec![], FitMeta::default()).unwrap();
    /// let ids = g.try_predict_rows(&[9.0, f64::NAN, 1.0]);
    /// assert_eq!(ids, vec![Some(ComponentId(1)), None, Some(ComponentId(0))]);
    /// ```
    pub fn try_predict_rows(&self, rows: &[f64]) -> Vec<Option<ComponentId>> {
        let d = self.dof();
        let n = rows.len().div_ceil(d);
        let mut out = Vec::with_capacity(n);
        let mut first = 0;
        while first < n {
            let count = BLOCK.min(n - first);
            // The block's rows by joint; a non-finite or partial row and the block's padding are
            // computed as zeros and reported as `None`.
            let mut block = [[0.0_f64; BLOCK]; MAX_DOF];
            let mut usable = [false; BLOCK];
            for (s, ok) in usable.iter_mut().enumerate().take(count) {
                let start = (first + s) * d;
                let Some(q) = rows.get(start..start + d) else {
                    continue;
                };
                if q.iter().all(|v| v.is_finite()) {
                    *ok = true;
                    for (j, v) in q.iter().enumerate() {
                        block[j][s] = *v;
                    }
                }
            }
            let best = match d {
                7 => argmax_block_kernel::<7>(&self.components, &block, 7),
                6 => argmax_block_kernel::<6>(&self.components, &block, 6),
                d => argmax_block_kernel::<MAX_DOF>(&self.components, &block, d),
            };
            out.extend((0..count).map(|s| usable[s].then_some(ComponentId(best[s]))));
            first += count;
        }
        out
    }

    /// `log Σ_k π_k N(q | μ_k, Σ_k)`, computed stably (running log-sum-exp), no allocation.
    ///
    /// # Panics
    /// When `q.len() != self.dof()`.
    pub fn log_likelihood(&self, q: &[f64]) -> f64 {
        assert_eq!(
            q.len(),
            self.dof(),
            "Gmm::log_likelihood: configuration has {} values, the model has {} joints",
            q.len(),
            self.dof()
        );
        match self.dof() {
            7 => log_sum_kernel(&self.components, q, 7),
            6 => log_sum_kernel(&self.components, q, 6),
            d => log_sum_kernel(&self.components, q, d),
        }
    }

    /// Mean of [`Gmm::log_likelihood`] over the rows of `data` (row-major, `dof()` columns):
    /// the held-out score of `foliated gmm info`. Parallel, deterministic for any thread
    /// count.
    ///
    /// # Returns
    /// [`GmmError::Data`] for an empty input, a length not a multiple of `dof()`, or a
    /// non-finite value (naming its row and column).
    pub fn mean_log_likelihood(&self, data: &[f64]) -> Result<f64, GmmError> {
        let d = self.dof();
        let err = |field: String, expected: String, found: String| GmmError::Data {
            context: "log-likelihood data",
            field,
            expected,
            found,
        };
        if data.is_empty() || data.len() % d != 0 {
            return Err(err(
                "data".into(),
                format!("a non-empty multiple of dof = {d} values"),
                format!("{} values", data.len()),
            ));
        }
        if let Some(i) = data.par_iter().position_first(|v| !v.is_finite()) {
            return Err(err(
                format!("data[{}][{}]", i / d, i % d),
                "a finite number".into(),
                data[i].to_string(),
            ));
        }
        let sums: Vec<f64> = data
            .par_chunks(super::fit::CHUNK_ROWS * d)
            .map(|rows| rows.chunks_exact(d).map(|q| self.log_likelihood(q)).sum())
            .collect();
        Ok(sums.iter().sum::<f64>() / (data.len() / d) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::super::FitMeta;
    use super::*;

    fn model() -> Gmm {
        let comps = vec![
            Component::new(0.2, vec![0.0, 0.0], vec![1.0, 0.3, 0.3, 0.5]).unwrap(),
            Component::new(0.5, vec![2.0, 1.0], vec![0.2, 0.0, 0.0, 0.2]).unwrap(),
            Component::new(0.3, vec![-1.0, 2.0], vec![2.0, -0.5, -0.5, 1.0]).unwrap(),
        ];
        Gmm::new(
            "r",
            vec!["a".into(), "b".into()],
            comps,
            vec![],
            FitMeta::default(),
        )
        .unwrap()
    }

    #[test]
    fn predict_is_argmax_of_scores() {
        let g = model();
        for i in 0..400 {
            let q = [-3.0 + 0.017 * i as f64, (i as f64 * 0.37).sin() * 3.0];
            let full = (0..3)
                .map(|k| g.components[k].log_weighted_density(&q))
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |b, (k, s)| if s > b.1 { (k, s) } else { b },
                );
            assert_eq!(g.predict(&q), ComponentId(full.0));
        }
    }

    /// Eight rows at a time give every row's own `try_predict`, on the shipped Fetch (7 joints)
    /// and UR5 (6) models and the 2-joint model: rows near the means (where the argmax is
    /// contested) and far out, row counts that are not multiples of the block, non-finite rows and
    /// a trailing partial row.
    #[test]
    fn predict_rows_gives_each_rows_own_component() {
        use rand::{Rng, SeedableRng};
        let shipped = |name: &str| crate::gmm::from_str(crate::data::gmm(name).unwrap(), name);
        let models = [
            shipped("fetch-k262-refit").unwrap(),
            shipped("ur5-k127").unwrap(),
            model(),
        ];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for g in &models {
            let d = g.dof();
            for n in [0, 1, 7, 8, 9, 61] {
                let mut rows = Vec::with_capacity(n * d);
                for i in 0..n {
                    let c = &g.components[rng.gen_range(0..g.components.len())];
                    let spread = if i % 3 == 0 { 2.0 } else { 0.05 };
                    rows.extend(c.mean.iter().map(|m| m + rng.gen_range(-spread..spread)));
                }
                if n > 4 {
                    rows[3 * d + d / 2] = f64::NAN;
                    rows[4 * d] = f64::INFINITY;
                }
                let got = g.try_predict_rows(&rows);
                let want: Vec<_> = rows.chunks(d).map(|q| g.try_predict(q)).collect();
                assert_eq!(got, want, "{} joints, {n} rows", d);
                if n > 4 {
                    assert_eq!((got[3], got[4]), (None, None));
                }
                rows.push(0.5); // a partial row
                let got = g.try_predict_rows(&rows);
                assert_eq!((got.len(), got.last()), (n + 1, Some(&None)));
            }
        }
    }

    #[test]
    fn try_predict_rejects_bad_input() {
        let g = model();
        assert_eq!(g.try_predict(&[0.0]), None);
        assert_eq!(g.try_predict(&[0.0, f64::NAN]), None);
        assert_eq!(g.try_predict(&[2.0, 1.0]), Some(ComponentId(1)));
    }

    #[test]
    fn mean_log_likelihood_checks_input() {
        let g = model();
        assert!(g.mean_log_likelihood(&[0.0, 1.0, 2.0]).is_err());
        let e = g
            .mean_log_likelihood(&[0.0, 1.0, 2.0, f64::INFINITY])
            .unwrap_err();
        assert!(e.to_string().contains("data[1][1]"), "{e}");
        let m = g.mean_log_likelihood(&[0.0, 1.0, 2.0, 0.5]).unwrap();
        let expect = 0.5 * (g.log_likelihood(&[0.0, 1.0]) + g.log_likelihood(&[2.0, 0.5]));
        assert!((m - expect).abs() < 1e-14);
    }
}
