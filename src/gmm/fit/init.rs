//! The start of every fit: k-means++ seeding (D² sampling) and Lloyd iterations give hard
//! labels.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::*;

pub(super) fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// k-means++ seeding (D² sampling) then up to `iters` Lloyd iterations.
/// Returns `(centres K × d, labels)`; labels come from the last assignment step.
pub(super) fn kmeans(
    data: &[f64],
    d: usize,
    k: usize,
    iters: usize,
    rng: &mut ChaCha8Rng,
) -> (Vec<f64>, Vec<u32>) {
    let n = data.len() / d;
    let mut centres = Vec::with_capacity(k * d);
    let first = rng.gen_range(0..n);
    centres.extend_from_slice(&data[first * d..(first + 1) * d]);
    let mut d2 = vec![0.0; n];
    d2.par_chunks_mut(CHUNK_ROWS)
        .zip(data.par_chunks(CHUNK_ROWS * d))
        .for_each(|(dc, xc)| {
            for (v, x) in dc.iter_mut().zip(xc.chunks_exact(d)) {
                *v = sq_dist(x, &centres[..d]);
            }
        });
    for _ in 1..k {
        let sums: Vec<f64> = d2.par_chunks(CHUNK_ROWS).map(|c| c.iter().sum()).collect();
        let total: f64 = sums.iter().sum();
        let idx = if total > 0.0 && total.is_finite() {
            let target = rng.gen::<f64>() * total;
            pick_weighted(&d2, &sums, target)
        } else {
            rng.gen_range(0..n) // all points coincide with a centre: any point will do
        };
        let c: Vec<f64> = data[idx * d..(idx + 1) * d].to_vec();
        d2.par_chunks_mut(CHUNK_ROWS)
            .zip(data.par_chunks(CHUNK_ROWS * d))
            .for_each(|(dc, xc)| {
                for (v, x) in dc.iter_mut().zip(xc.chunks_exact(d)) {
                    let e = sq_dist(x, &c);
                    if e < *v {
                        *v = e;
                    }
                }
            });
        centres.extend_from_slice(&c);
    }

    let mut labels = vec![u32::MAX; n];
    for _ in 0..iters.max(1) {
        let parts: Vec<(Vec<f64>, Vec<f64>, usize)> = data
            .par_chunks(CHUNK_ROWS * d)
            .zip(labels.par_chunks_mut(CHUNK_ROWS))
            .map(|(xc, lc)| {
                let mut sums = vec![0.0; k * d];
                let mut counts = vec![0.0; k];
                let mut changed = 0;
                for (x, l) in xc.chunks_exact(d).zip(lc.iter_mut()) {
                    let mut best = 0;
                    let mut best_d = f64::INFINITY;
                    for (j, c) in centres.chunks_exact(d).enumerate() {
                        let e = sq_dist(x, c);
                        if e < best_d {
                            best_d = e;
                            best = j;
                        }
                    }
                    if *l != best as u32 {
                        *l = best as u32;
                        changed += 1;
                    }
                    counts[best] += 1.0;
                    for i in 0..d {
                        sums[best * d + i] += x[i];
                    }
                }
                (sums, counts, changed)
            })
            .collect();
        let mut sums = vec![0.0; k * d];
        let mut counts = vec![0.0; k];
        let mut changed = 0;
        for (s, c, ch) in parts {
            for (a, b) in sums.iter_mut().zip(&s) {
                *a += b;
            }
            for (a, b) in counts.iter_mut().zip(&c) {
                *a += b;
            }
            changed += ch;
        }
        if changed == 0 {
            break;
        }
        for j in 0..k {
            if counts[j] > 0.0 {
                for i in 0..d {
                    centres[j * d + i] = sums[j * d + i] / counts[j];
                }
            } // an empty cluster keeps its centre
        }
    }
    (centres, labels)
}

/// Index `i` with cumulative weight first exceeding `target`, skipping zero weights.
pub(super) fn pick_weighted(w: &[f64], chunk_sums: &[f64], target: f64) -> usize {
    let mut acc = 0.0;
    for (c, &s) in chunk_sums.iter().enumerate() {
        if acc + s > target {
            let start = c * CHUNK_ROWS;
            let end = (start + CHUNK_ROWS).min(w.len());
            for (i, &v) in w[start..end].iter().enumerate() {
                acc += v;
                if acc > target && v > 0.0 {
                    return start + i;
                }
            }
        } else {
            acc += s;
        }
    }
    // Round-off at the very end: the last point with positive weight.
    w.iter().rposition(|&v| v > 0.0).unwrap_or(0)
}
