//! Criterion benchmarks of the GMM module (`src/gmm/`): the per-sample operations the
//! planner calls (predict, log-likelihood, sampling) at the paper's size (K = 91, d = 7), a
//! motion result's samples predicted at once at K = 91, 262 and 1310,
//! and one E+M iteration of the DP fit on 100k points.
//!
//! Run: `cargo bench --bench gmm`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use foliated::gmm::{fit::FitState, Component, ComponentId, FitMeta, FitMethod, FitOptions, Gmm};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const K: usize = 91;
const D: usize = 7;

/// A K = 91, d = 7 mixture with random means in [-2.5, 2.5]^7 and random SPD covariances.
fn model(rng: &mut ChaCha8Rng) -> Gmm {
    model_of(K, rng)
}

/// [`model`] with `k` components.
fn model_of(k: usize, rng: &mut ChaCha8Rng) -> Gmm {
    let comps: Vec<Component> = (0..k)
        .map(|_| {
            let mean: Vec<f64> = (0..D).map(|_| rng.gen_range(-2.5..2.5)).collect();
            let a: Vec<f64> = (0..D * D).map(|_| rng.gen_range(-0.5..0.5)).collect();
            let mut cov = vec![0.0; D * D];
            for i in 0..D {
                for j in 0..D {
                    let s: f64 = (0..D).map(|p| a[i * D + p] * a[j * D + p]).sum();
                    cov[i * D + j] = s / D as f64 + if i == j { 0.05 } else { 0.0 };
                }
            }
            Component::new(1.0 / k as f64, mean, cov).expect("SPD by construction")
        })
        .collect();
    let joints = (0..D).map(|i| format!("joint_{i}")).collect();
    Gmm::new("bench", joints, comps, vec![], FitMeta::default()).expect("valid model")
}

/// `n` points drawn from `g` (so queries land where real samples would).
fn points(g: &Gmm, n: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut out = vec![0.0; n * D];
    for row in out.chunks_exact_mut(D) {
        let k = ComponentId(rng.gen_range(0..g.components.len()));
        g.sample_into(k, rng, row);
    }
    out
}

fn per_sample(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let g = model(&mut rng);
    let qs = points(&g, 1024, &mut rng);
    let mut i = 0;
    c.bench_function("gmm/predict K=91 d=7", |b| {
        b.iter(|| {
            i = (i + 1) % 1024;
            black_box(g.predict(black_box(&qs[i * D..(i + 1) * D])))
        })
    });
    c.bench_function("gmm/log_likelihood K=91 d=7", |b| {
        b.iter(|| {
            i = (i + 1) % 1024;
            black_box(g.log_likelihood(black_box(&qs[i * D..(i + 1) * D])))
        })
    });
    let mut out = [0.0; D];
    c.bench_function("gmm/sample_into d=7", |b| {
        b.iter(|| {
            i = (i + 1) % K;
            black_box(g.sample_into(ComponentId(i), &mut rng, &mut out))
        })
    });
}

fn fit_iteration(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let g = model(&mut rng);
    let data = points(&g, 100_000, &mut rng);
    let mut group = c.benchmark_group("gmm/fit");
    group.sample_size(10);
    for method in [FitMethod::Dp, FitMethod::Em] {
        let opts = FitOptions {
            components: K,
            method,
            n_init: 1,
            ..FitOptions::default()
        };
        let mut state = FitState::new(&data, D, &opts, 0).expect("valid data");
        group.bench_function(
            format!("one E+M iteration, {} N=100k K=91 d=7", method.as_str()),
            |b| b.iter(|| black_box(state.step())),
        );
    }
    group.finish();
}

/// A motion result's worth of samples (1,024) assigned one at a time and eight at a time
/// (`Gmm::try_predict_rows`, what the planner's Eq. 1 update uses), at the paper's K.
fn predict_rows(c: &mut Criterion) {
    let mut group = c.benchmark_group("gmm/predict 1024 rows d=7");
    for k in [91, 262, 1310] {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let g = model_of(k, &mut rng);
        let qs = points(&g, 1024, &mut rng);
        group.bench_function(format!("one at a time K={k}"), |b| {
            b.iter(|| {
                qs.chunks(D)
                    .map(|q| g.predict(black_box(q)).0)
                    .sum::<usize>()
            })
        });
        group.bench_function(format!("try_predict_rows K={k}"), |b| {
            b.iter(|| g.try_predict_rows(black_box(&qs)).len())
        });
    }
    group.finish();
}

criterion_group!(benches, per_sample, predict_rows, fit_iteration);
criterion_main!(benches);
