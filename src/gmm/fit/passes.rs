//! The features `[1, x, vech(x xᵀ)]` of each point and the parallel passes over them: the
//! E-step (responsibilities and the bound's data term) and the sufficient statistics.

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::*;

pub(super) fn n_features(d: usize) -> usize {
    1 + d + d * (d + 1) / 2
}

/// Writes `[1, x − shift, vech((x − shift)(x − shift)ᵀ)]` (upper triangle, row by row) for
/// each row of `rows` into consecutive columns of `ft` (column-major `D × n`).
pub(super) fn fill_features(rows: &[f64], d: usize, shift: &[f64], ft: &mut [f64]) {
    let nf = n_features(d);
    let mut xs = [0.0; MAX_DOF];
    for (x, col) in rows.chunks_exact(d).zip(ft.chunks_exact_mut(nf)) {
        col[0] = 1.0;
        for i in 0..d {
            xs[i] = x[i] - shift[i];
            col[1 + i] = xs[i];
        }
        let mut p = 1 + d;
        for i in 0..d {
            for j in i..d {
                col[p] = xs[i] * xs[j];
                p += 1;
            }
        }
    }
}

/// One E-step pass: `log ρ = Θ F` per chunk, responsibilities by a stable softmax, and the
/// statistics `R Fᵀ` (`[N_k, Σ r x, Σ r vech(x xᵀ)]` per row k).
///
/// A point's responsibilities are 0 except for the few components within
/// [`SOFTMAX_CUTOFF`] of its largest `log ρ` (on the robots' waypoints, a handful of K = 91–262),
/// so the statistics are summed over those alone: `Σ_k r_nk f_n` point by point into the
/// chunk's `D × K` block, instead of a dense `R Fᵀ` product that multiplies zeros.
///
/// Returns `(Σ_n logsumexp_k log ρ_nk, statistics K × D)`.
pub(super) fn e_pass(
    data: &[f64],
    d: usize,
    shift: &[f64],
    theta: &DMatrix<f64>,
) -> (f64, DMatrix<f64>) {
    let k = theta.nrows();
    let nf = theta.ncols();
    let parts: Vec<(f64, Vec<f64>)> = data
        .par_chunks(CHUNK_ROWS * d)
        .map_init(
            // Scratch reused across the chunks of one rayon job (fully overwritten per chunk).
            || {
                (
                    DMatrix::<f64>::zeros(nf, CHUNK_ROWS),
                    DMatrix::<f64>::zeros(k, CHUNK_ROWS),
                    Vec::with_capacity(k),
                )
            },
            |(ft_buf, resp_buf, hits), rows| {
                let nc = rows.len() / d;
                if ft_buf.ncols() != nc {
                    *ft_buf = DMatrix::<f64>::zeros(nf, nc);
                    *resp_buf = DMatrix::<f64>::zeros(k, nc);
                }
                fill_features(rows, d, shift, ft_buf.as_mut_slice());
                resp_buf.gemm(1.0, theta, ft_buf, 0.0); // log ρ_nk, one column per point
                let mut lse_sum = 0.0;
                // Column j of this D × K block: Σ_n r_nj f_n.
                let mut stats_t = vec![0.0; nf * k];
                let features = ft_buf.as_slice().chunks_exact(nf);
                for (col, f) in resp_buf.as_mut_slice().chunks_exact_mut(k).zip(features) {
                    lse_sum += softmax_hits(col, hits);
                    for &j in hits.iter() {
                        let r = col[j];
                        for (s, x) in stats_t[j * nf..(j + 1) * nf].iter_mut().zip(f) {
                            *s += r * x;
                        }
                    }
                }
                (lse_sum, stats_t)
            },
        )
        .collect();
    let mut stats_t = vec![0.0; nf * k];
    let mut lse = 0.0;
    for (l, s) in parts {
        lse += l;
        for (a, b) in stats_t.iter_mut().zip(&s) {
            *a += b;
        }
    }
    (lse, DMatrix::from_column_slice(nf, k, &stats_t).transpose())
}

/// Log-ratio to the row's largest term below which a responsibility is set to 0:
/// `e^-36 ≈ 2.3e-16`, below the round-off of the row's sum (which contains a term equal to
/// 1). The per-sample bound then differs from the exact one by less than `K · 2.3e-16`, far
/// inside the tests' monotonicity tolerance, and the fast `exp` needs only cover
/// `[-36, 0]`.
pub const SOFTMAX_CUTOFF: f64 = -36.0;

/// Sets `hits` to the indices of the entries of the log-weights `col` within
/// [`SOFTMAX_CUTOFF`] of the maximum (in order), replaces those entries by their
/// responsibilities `exp(col − logsumexp(col))` and returns the log-sum-exp. The other entries
/// are left as they are: their responsibilities are 0.
///
/// The max uses four fixed partial accumulators (a fixed order, so deterministic) and
/// vectorises; the scan for the hits tests blocks of eight at once; `exp` ([`exp_reduced`]) is evaluated for
/// the hits only, which are few (a point lies near a handful of components).
#[inline]
pub(super) fn softmax_hits(col: &mut [f64], hits: &mut Vec<usize>) -> f64 {
    let mut m4 = [f64::NEG_INFINITY; 4];
    let mut chunks = col.chunks_exact(4);
    for c in &mut chunks {
        for (m, v) in m4.iter_mut().zip(c) {
            *m = m.max(*v);
        }
    }
    let max = chunks
        .remainder()
        .iter()
        .fold(m4[0].max(m4[1]).max(m4[2].max(m4[3])), |a, &v| a.max(v));
    // Blocks of eight with no hit (most of them) cost one vectorised test.
    hits.clear();
    for (b, block) in col.chunks(8).enumerate() {
        let any = block
            .iter()
            .fold(false, |a, v| a | (*v - max > SOFTMAX_CUTOFF));
        if any {
            let hit = block
                .iter()
                .enumerate()
                .filter(|(_, v)| **v - max > SOFTMAX_CUTOFF);
            hits.extend(hit.map(|(j, _)| 8 * b + j));
        }
    }
    let mut s = 0.0;
    for &i in hits.iter() {
        let e = exp_reduced(col[i] - max);
        col[i] = e;
        s += e;
    }
    // r_nk = exp(log ρ_nk − logsumexp_j log ρ_nj)
    let inv = 1.0 / s;
    for &i in hits.iter() {
        col[i] *= inv;
    }
    max + s.ln()
}

/// `e^x` for `x` in `[-700, 0]`, within 2 ulp of `f64::exp`, branch-free so that loops over
/// it vectorise. `x = k ln 2 + r` with `|r| ≤ ln 2 / 2` (Cody–Waite, two-part ln 2), `e^r`
/// by its Taylor series to `r¹³/13!` (truncation < 5e-18 relative), `2^k` by building the
/// exponent bits.
#[inline(always)]
pub(super) fn exp_reduced(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_e-1; // 32 significant bits: k · LN2_HI is exact
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: t = x/ln2 + SHIFT rounds to k
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0; // 1/13!
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    // 2^k: k sits in the low bits of t (its ulp is 1); add the exponent bias and shift.
    let k_bits = t.to_bits().wrapping_sub(SHIFT.to_bits());
    p * f64::from_bits(k_bits.wrapping_add(1023) << 52)
}

/// Statistics of hard labels (the k-means initialisation), same layout as [`e_pass`].
pub(super) fn label_stats(
    data: &[f64],
    d: usize,
    shift: &[f64],
    labels: &[u32],
    k: usize,
) -> DMatrix<f64> {
    let nf = n_features(d);
    let parts: Vec<DMatrix<f64>> = data
        .par_chunks(CHUNK_ROWS * d)
        .zip(labels.par_chunks(CHUNK_ROWS))
        .map(|(rows, labs)| {
            let mut stats = DMatrix::<f64>::zeros(k, nf);
            let mut feat = vec![0.0; nf];
            for (x, &l) in rows.chunks_exact(d).zip(labs) {
                fill_features(x, d, shift, &mut feat);
                let l = l as usize;
                for (j, f) in feat.iter().enumerate() {
                    stats[(l, j)] += f;
                }
            }
            stats
        })
        .collect();
    let mut stats = DMatrix::<f64>::zeros(k, nf);
    for s in parts {
        stats += s;
    }
    stats
}

/// Per-component statistics unpacked: `(N_k, Σ r x, Σ r x xᵀ as full d × d)`.
pub(super) fn unpack(stats: &DMatrix<f64>, k: usize, d: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let n = stats[(k, 0)];
    let s1: Vec<f64> = (0..d).map(|i| stats[(k, 1 + i)]).collect();
    let mut s2 = vec![0.0; d * d];
    let mut p = 1 + d;
    for i in 0..d {
        for j in i..d {
            s2[i * d + j] = stats[(k, p)];
            s2[j * d + i] = stats[(k, p)];
            p += 1;
        }
    }
    (n, s1, s2)
}

/// Mean and covariance (denominator n − 1, as `np.cov`) of the rows, in two ordered passes.
pub(super) fn data_moments(data: &[f64], d: usize) -> (Vec<f64>, Vec<f64>) {
    let n = data.len() / d;
    let sums: Vec<Vec<f64>> = data
        .par_chunks(CHUNK_ROWS * d)
        .map(|rows| {
            let mut s = vec![0.0; d];
            for x in rows.chunks_exact(d) {
                for i in 0..d {
                    s[i] += x[i];
                }
            }
            s
        })
        .collect();
    let mut mean = vec![0.0; d];
    for s in &sums {
        for i in 0..d {
            mean[i] += s[i];
        }
    }
    for m in mean.iter_mut() {
        *m /= n as f64;
    }
    let scat: Vec<Vec<f64>> = data
        .par_chunks(CHUNK_ROWS * d)
        .map(|rows| {
            let mut s = vec![0.0; d * d];
            for x in rows.chunks_exact(d) {
                for i in 0..d {
                    let xi = x[i] - mean[i];
                    for j in i..d {
                        s[i * d + j] += xi * (x[j] - mean[j]);
                    }
                }
            }
            s
        })
        .collect();
    let mut cov = vec![0.0; d * d];
    for s in &scat {
        for (c, v) in cov.iter_mut().zip(s) {
            *c += v;
        }
    }
    let denom = (n.max(2) - 1) as f64;
    for i in 0..d {
        for j in i..d {
            let v = cov[i * d + j] / denom;
            cov[i * d + j] = v;
            cov[j * d + i] = v;
        }
    }
    (mean, cov)
}
