//! Maximum-likelihood EM: one component's parameters, the M-step and the log-density
//! coefficients of the E-step.

use nalgebra::DMatrix;

use super::*;
use crate::gmm::{cholesky_jitter, LN_2PI};

/// Maximum-likelihood parameters of one component.
#[derive(Debug, Clone)]
pub(super) struct EmComp {
    pub(super) weight: f64,
    pub(super) mean: Vec<f64>,
    pub(super) cov: Vec<f64>,
    pub(super) chol: Vec<f64>,
}

impl EmComp {
    pub(super) fn new(weight: f64, mean: Vec<f64>, cov: Vec<f64>, d: usize) -> EmComp {
        let chol = cholesky_jitter(&cov, d, 1e-12);
        EmComp {
            weight,
            mean,
            cov,
            chol,
        }
    }
}

/// M-step of EM: π_k = N_k/N, μ_k = x̄_k, Σ_k = S_k + reg I. A component with
/// `N_k < 1e-10` keeps `prev`'s mean and covariance (only its weight shrinks), so an empty
/// component cannot collapse onto the data mean.
pub(super) fn em_m_step(stats: &DMatrix<f64>, reg: f64, d: usize, prev: &[EmComp]) -> Vec<EmComp> {
    let k = stats.nrows();
    let nk: Vec<f64> = (0..k)
        .map(|j| stats[(j, 0)] + 10.0 * f64::EPSILON)
        .collect();
    let total: f64 = nk.iter().sum();
    (0..k)
        .map(|j| {
            let (raw, s1, s2) = unpack(stats, j, d);
            let weight = nk[j] / total; // π_k = N_k / N
            if raw < 1e-10 {
                let p = &prev[j];
                return EmComp {
                    weight,
                    mean: p.mean.clone(),
                    cov: p.cov.clone(),
                    chol: p.chol.clone(),
                };
            }
            let n = nk[j];
            let mean: Vec<f64> = s1.iter().map(|v| v / n).collect(); // μ_k = Σ r x / N_k
            let mut cov = vec![0.0; d * d];
            for r in 0..d {
                for c in 0..d {
                    // Σ_k = Σ r (x − μ)(x − μ)ᵀ / N_k + reg I
                    cov[r * d + c] = s2[r * d + c] / n - mean[r] * mean[c];
                }
                cov[r * d + r] += reg;
            }
            let cov = symmetrise(cov, d);
            let chol = cholesky_jitter(&cov, d, reg.max(1e-12));
            EmComp {
                weight,
                mean,
                cov,
                chol,
            }
        })
        .collect()
}

/// E-step coefficients of EM: log p_nk = log π_k − ½ (d log 2π + log |Σ_k|) − ½ (x − μ_k)ᵀ Σ_k⁻¹ (x − μ_k).
pub(super) fn em_theta(c: &[EmComp], d: usize) -> DMatrix<f64> {
    let mut theta = DMatrix::<f64>::zeros(c.len(), n_features(d));
    for (k, comp) in c.iter().enumerate() {
        // Σ⁻¹ = L⁻ᵀ L⁻¹ with L L ᵀ = Σ; ln |Σ| = −ln |Σ⁻¹|
        let (p, ln_det_p) = w_from_chol(&comp.chol, d);
        let c0 = comp.weight.ln() - 0.5 * (d as f64 * LN_2PI - ln_det_p);
        quad_coefficients(&mut theta, k, c0, &comp.mean, &p, d);
    }
    theta
}
