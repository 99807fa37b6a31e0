//! Variational Bayes (`reference/dpgmm.md`): the Normal-Wishart and stick-breaking priors, the
//! M-step of the posterior parameters, the expected log weights and precisions, and the KL terms
//! of the lower bound.

use nalgebra::DMatrix;

use super::*;
use crate::gmm::special::{digamma, ln_gamma, ln_multigamma};
use crate::gmm::{cholesky_jitter, lower_inverse, LN_2PI};

/// Normal-Wishart and stick-breaking hyper-parameters, in centred coordinates (m0 = 0).
#[derive(Debug, Clone)]
pub(super) struct Prior {
    /// β0 = 1.
    pub(super) beta0: f64,
    /// ν0 = d.
    pub(super) nu0: f64,
    /// γ0 = 1/K unless set.
    pub(super) gamma0: f64,
    /// W0⁻¹ = data covariance + reg I (row-major d × d).
    pub(super) w0_inv: Vec<f64>,
    /// ln |W0⁻¹|.
    pub(super) ln_det_w0_inv: f64,
}

impl Prior {
    pub(super) fn new(mut cov: Vec<f64>, d: usize, k: usize, o: &FitOptions) -> Prior {
        for i in 0..d {
            cov[i * d + i] += o.reg_covar;
        }
        let chol = cholesky_jitter(&cov, d, o.reg_covar);
        Prior {
            beta0: 1.0,
            nu0: d as f64,
            gamma0: o.weight_concentration_prior.unwrap_or(1.0 / k as f64),
            ln_det_w0_inv: 2.0 * (0..d).map(|i| chol[i * d + i].ln()).sum::<f64>(),
            w0_inv: cov,
        }
    }
}

/// Variational posterior of one component: q(v_k) = Beta(a, b), q(μ_k, Λ_k) = NW(m, β, W, ν).
#[derive(Debug, Clone)]
pub(super) struct VbComp {
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) beta: f64,
    pub(super) nu: f64,
    pub(super) m: Vec<f64>,
    /// W_k⁻¹ (row-major d × d).
    pub(super) w_inv: Vec<f64>,
    /// Lower Cholesky factor of W_k⁻¹.
    pub(super) chol: Vec<f64>,
}

pub(super) fn symmetrise(mut a: Vec<f64>, d: usize) -> Vec<f64> {
    for i in 0..d {
        for j in 0..i {
            let v = 0.5 * (a[i * d + j] + a[j * d + i]);
            a[i * d + j] = v;
            a[j * d + i] = v;
        }
    }
    a
}

/// M-step of the variational fit from statistics `[N_k, Σ r x, Σ r x xᵀ]`.
pub(super) fn vb_m_step(stats: &DMatrix<f64>, prior: &Prior, reg: f64, d: usize) -> Vec<VbComp> {
    let k = stats.nrows();
    // N_k = Σ_n r_nk (+10 ε so an empty component stays well defined)
    let nk: Vec<f64> = (0..k)
        .map(|j| stats[(j, 0)] + 10.0 * f64::EPSILON)
        .collect();
    let mut tail = vec![0.0; k]; // Σ_{j>k} N_j
    for j in (0..k.saturating_sub(1)).rev() {
        tail[j] = tail[j + 1] + nk[j + 1];
    }
    (0..k)
        .map(|j| {
            let (_, s1, s2) = unpack(stats, j, d);
            let n = nk[j];
            let xbar: Vec<f64> = s1.iter().map(|v| v / n).collect(); // x̄_k = Σ r x / N_k
            let mut w_inv = prior.w0_inv.clone();
            let shrink = prior.beta0 * n / (prior.beta0 + n);
            for r in 0..d {
                for c in 0..d {
                    // S_k = Σ r (x − x̄)(x − x̄)ᵀ / N_k + reg I
                    let mut s = s2[r * d + c] / n - xbar[r] * xbar[c];
                    if r == c {
                        s += reg;
                    }
                    // W_k⁻¹ = W0⁻¹ + N_k S_k + β0 N_k/(β0 + N_k) (x̄ − m0)(x̄ − m0)ᵀ, m0 = 0
                    w_inv[r * d + c] += n * s + shrink * xbar[r] * xbar[c];
                }
            }
            let w_inv = symmetrise(w_inv, d);
            let chol = cholesky_jitter(&w_inv, d, reg.max(1e-12));
            let beta = prior.beta0 + n; // β_k = β0 + N_k
            VbComp {
                a: 1.0 + n,                // a_k = 1 + N_k
                b: prior.gamma0 + tail[j], // b_k = γ0 + Σ_{j>k} N_j
                beta,
                nu: prior.nu0 + n,                              // ν_k = ν0 + N_k
                m: xbar.iter().map(|x| n * x / beta).collect(), // m_k = (β0 m0 + N_k x̄_k)/β_k
                w_inv,
                chol,
            }
        })
        .collect()
}

/// `W = L⁻ᵀ L⁻¹` from the Cholesky factor L of W⁻¹, and `ln |W| = −2 Σ ln L_ii`.
pub(super) fn w_from_chol(chol: &[f64], d: usize) -> (Vec<f64>, f64) {
    let linv = lower_inverse(chol, d);
    let mut w = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..=i {
            let mut s = 0.0;
            for p in i..d {
                s += linv[p * d + i] * linv[p * d + j];
            }
            w[i * d + j] = s;
            w[j * d + i] = s;
        }
    }
    let ln_det = -2.0 * (0..d).map(|i| chol[i * d + i].ln()).sum::<f64>();
    (w, ln_det)
}

/// E[log π_k] for every k: E[log v_k] + Σ_{j<k} E[log(1 − v_j)].
pub(super) fn vb_elog_pi(c: &[VbComp]) -> Vec<f64> {
    let mut out = Vec::with_capacity(c.len());
    let mut acc = 0.0;
    for comp in c {
        let dab = digamma(comp.a + comp.b);
        out.push(digamma(comp.a) - dab + acc); // E[log v_k] = ψ(a_k) − ψ(a_k + b_k)
        acc += digamma(comp.b) - dab; // E[log(1 − v_k)] = ψ(b_k) − ψ(a_k + b_k)
    }
    out
}

/// E[log |Λ_k|] = Σ_{i=1..d} ψ((ν_k + 1 − i)/2) + d log 2 + log |W_k|.
pub(super) fn vb_elog_det(nu: f64, ln_det_w: f64, d: usize) -> f64 {
    (1..=d)
        .map(|i| digamma((nu + 1.0 - i as f64) / 2.0))
        .sum::<f64>()
        + d as f64 * std::f64::consts::LN_2
        + ln_det_w
}

/// Writes the coefficients of `log ρ_nk = θ_k · [1, x, vech(x xᵀ)]` for a Gaussian term
/// `c0 − ½ (x − m)ᵀ P (x − m)` into row `k` of `theta`.
pub(super) fn quad_coefficients(
    theta: &mut DMatrix<f64>,
    k: usize,
    c0: f64,
    m: &[f64],
    p: &[f64],
    d: usize,
) {
    let pm: Vec<f64> = (0..d)
        .map(|i| (0..d).map(|j| p[i * d + j] * m[j]).sum())
        .collect();
    let mpm: f64 = m.iter().zip(&pm).map(|(a, b)| a * b).sum();
    theta[(k, 0)] = c0 - 0.5 * mpm;
    for i in 0..d {
        theta[(k, 1 + i)] = pm[i];
    }
    let mut q = 1 + d;
    for i in 0..d {
        for j in i..d {
            theta[(k, q)] = if i == j {
                -0.5 * p[i * d + i]
            } else {
                -p[i * d + j]
            };
            q += 1;
        }
    }
}

/// E-step coefficients of the variational fit:
/// log ρ_nk = E[log π_k] + ½ E[log |Λ_k|] − (d/2) log 2π − ½ (d/β_k + ν_k (x − m_k)ᵀ W_k (x − m_k)).
pub(super) fn vb_theta(c: &[VbComp], d: usize) -> DMatrix<f64> {
    let elog_pi = vb_elog_pi(c);
    let mut theta = DMatrix::<f64>::zeros(c.len(), n_features(d));
    for (k, comp) in c.iter().enumerate() {
        let (w, ln_det_w) = w_from_chol(&comp.chol, d);
        let elog_det = vb_elog_det(comp.nu, ln_det_w, d);
        let p: Vec<f64> = w.iter().map(|v| comp.nu * v).collect(); // ν_k W_k
        let c0 = elog_pi[k] + 0.5 * elog_det - 0.5 * d as f64 * LN_2PI - 0.5 * d as f64 / comp.beta;
        quad_coefficients(&mut theta, k, c0, &comp.m, &p, d);
    }
    theta
}

/// ln B(x, y) = ln Γ(x) + ln Γ(y) − ln Γ(x + y).
pub(super) fn ln_beta(x: f64, y: f64) -> f64 {
    ln_gamma(x) + ln_gamma(y) - ln_gamma(x + y)
}

/// Wishart log-normaliser ln B(W, ν) = −(ν/2) ln |W| − (ν d/2) ln 2 − ln Γ_d(ν/2).
pub(super) fn ln_wishart_norm(ln_det_w: f64, nu: f64, d: usize) -> f64 {
    -0.5 * nu * ln_det_w - 0.5 * nu * d as f64 * std::f64::consts::LN_2 - ln_multigamma(0.5 * nu, d)
}

/// Σ_k KL(q(v_k) ‖ Beta(1, γ0)) + KL(q(μ_k, Λ_k) ‖ NW(m0, β0, W0, ν0)).
pub(super) fn vb_kl(c: &[VbComp], prior: &Prior, d: usize) -> f64 {
    let df = d as f64;
    let g0 = prior.gamma0;
    let ln_b0 = ln_wishart_norm(-prior.ln_det_w0_inv, prior.nu0, d);
    let mut kl = 0.0;
    for comp in c {
        let (a, b) = (comp.a, comp.b);
        let dab = digamma(a + b);
        // KL(Beta(a,b) ‖ Beta(1,γ0)) = ln B(1,γ0) − ln B(a,b) + (a−1)ψ(a) + (b−γ0)ψ(b) + (1+γ0−a−b)ψ(a+b)
        kl += ln_beta(1.0, g0) - ln_beta(a, b)
            + (a - 1.0) * digamma(a)
            + (b - g0) * digamma(b)
            + (1.0 + g0 - a - b) * dab;
        let (w, ln_det_w) = w_from_chol(&comp.chol, d);
        let elog_det = vb_elog_det(comp.nu, ln_det_w, d);
        let tr: f64 = prior.w0_inv.iter().zip(&w).map(|(x, y)| x * y).sum(); // tr(W0⁻¹ W_k)
                                                                             // KL(W(W_k,ν_k) ‖ W(W0,ν0)) = ln B(W_k,ν_k) − ln B(W0,ν0) + (ν_k−ν0)/2 E[ln|Λ_k|] − ν_k d/2 + ν_k/2 tr(W0⁻¹W_k)
        kl += ln_wishart_norm(ln_det_w, comp.nu, d) - ln_b0
            + 0.5 * (comp.nu - prior.nu0) * elog_det
            - 0.5 * comp.nu * df
            + 0.5 * comp.nu * tr;
        let mwm: f64 = (0..d)
            .map(|i| {
                (0..d)
                    .map(|j| comp.m[i] * w[i * d + j] * comp.m[j])
                    .sum::<f64>()
            })
            .sum();
        // E_Λ KL(N(m_k,(β_kΛ)⁻¹) ‖ N(m0,(β0Λ)⁻¹)) = ½ [d β0/β_k − d + β0 ν_k (m_k−m0)ᵀW_k(m_k−m0) + d ln(β_k/β0)]
        kl += 0.5
            * (df * prior.beta0 / comp.beta - df
                + prior.beta0 * comp.nu * mwm
                + df * (comp.beta / prior.beta0).ln());
    }
    kl
}
