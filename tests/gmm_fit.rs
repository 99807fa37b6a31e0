//! Integration tests of `foliated::gmm`: fitting (DP and EM) on known mixtures, prediction
//! and sampling against dense reference computations, the lower bound, the file format,
//! roadmap edges, and determinism across thread counts.

use foliated::gmm::{
    self, connected_component_count, edges_from_paths, fit, fit_rows, is_connected, Component,
    ComponentId, Edge, FitMeta, FitMethod, FitOptions, FitResult, Gmm, GmmError,
};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ----------------------------------------------------------------------------------------
// Helpers

/// A known mixture to draw from: (weight, mean, covariance row-major).
struct Truth {
    d: usize,
    parts: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl Truth {
    fn sample(&self, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let comps: Vec<Component> = self
            .parts
            .iter()
            .map(|(w, m, c)| Component::new(*w, m.clone(), c.clone()).unwrap())
            .collect();
        let mut out = vec![0.0; n * self.d];
        for row in out.chunks_exact_mut(self.d) {
            let mut u: f64 = rng.gen();
            let mut k = 0;
            while k + 1 < comps.len() && u >= comps[k].weight {
                u -= comps[k].weight;
                k += 1;
            }
            assert!(comps[k].sample_into(&mut rng, row));
        }
        out
    }
}

/// Random symmetric positive-definite d×d matrix `s² (A Aᵀ/d + 0.3 I)`.
fn random_spd(rng: &mut ChaCha8Rng, d: usize, s: f64) -> Vec<f64> {
    let a = DMatrix::<f64>::from_fn(d, d, |_, _| rng.gen_range(-1.0..1.0));
    let m = (&a * a.transpose()) / d as f64 + DMatrix::<f64>::identity(d, d) * 0.3;
    let mut out = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            out[i * d + j] = s * s * 0.5 * (m[(i, j)] + m[(j, i)]);
        }
    }
    out
}

fn truth_7d() -> Truth {
    let d = 7;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let means = [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.5, -1.0, 0.5, 1.5, 0.0, -2.0, 1.0],
        [-2.0, 2.0, -1.5, 0.0, 1.0, 1.0, -1.0],
        [1.0, 2.5, 2.0, -2.0, -1.5, 0.5, 0.0],
    ];
    let weights = [0.4, 0.25, 0.2, 0.15];
    Truth {
        d,
        parts: means
            .iter()
            .zip(weights)
            .map(|(m, w)| (w, m.to_vec(), random_spd(&mut rng, d, 0.3)))
            .collect(),
    }
}

fn truth_2d() -> Truth {
    Truth {
        d: 2,
        parts: vec![
            (0.5, vec![0.0, 0.0], vec![0.09, 0.03, 0.03, 0.05]),
            (0.3, vec![2.0, 0.5], vec![0.04, -0.01, -0.01, 0.06]),
            (0.2, vec![0.5, 2.0], vec![0.05, 0.0, 0.0, 0.03]),
        ],
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// For every true component, the fitted component (among those with weight > 1e-2) whose
/// mean is nearest; asserts the matching is one-to-one and within the tolerances.
fn assert_recovers(truth: &Truth, comps: &[Component], mean_tol: f64, weight_tol: f64) {
    let eff: Vec<&Component> = comps.iter().filter(|c| c.weight > 1e-2).collect();
    let mut used = vec![false; eff.len()];
    for (w, m, _) in &truth.parts {
        let (j, c) = eff
            .iter()
            .enumerate()
            .min_by(|a, b| dist(&a.1.mean, m).total_cmp(&dist(&b.1.mean, m)))
            .unwrap();
        assert!(!used[j], "two true components matched the same fitted one");
        used[j] = true;
        let e = dist(&c.mean, m);
        assert!(e < mean_tol, "mean {:?} vs true {m:?}: error {e}", c.mean);
        assert!(
            (c.weight - w).abs() < weight_tol,
            "weight {} vs true {w}",
            c.weight
        );
    }
}

fn hand_model() -> Gmm {
    let c =
        |w: f64, x: f64, y: f64| Component::new(w, vec![x, y], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
    Gmm::new(
        "testbot",
        vec!["j1".into(), "j2".into()],
        vec![
            c(0.3, 0.0, 0.0),
            c(0.3, 5.0, 0.0),
            c(0.395, 10.0, 0.0),
            c(0.005, 0.0, 50.0),
        ],
        vec![],
        FitMeta::default(),
    )
    .unwrap()
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-gmm-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn fitted_model() -> Gmm {
    let truth = truth_2d();
    let data = truth.sample(1500, 3);
    let opts = FitOptions {
        components: 5,
        n_init: 1,
        ..FitOptions::default()
    };
    let mut g = fit(&data, 2, &opts)
        .unwrap()
        .into_gmm("testbot", vec!["j1".into(), "j2".into()])
        .unwrap();
    let paths: Vec<Vec<Vec<f64>>> = (0..20)
        .map(|p| {
            let row = |i: usize| data[(p * 30 + i) * 2..(p * 30 + i) * 2 + 2].to_vec();
            (0..30).map(row).collect()
        })
        .collect();
    g.edges = edges_from_paths(&g, &paths).unwrap();
    g.meta.paths = paths.len();
    g.meta.resolution = 0.05;
    g
}

// ----------------------------------------------------------------------------------------
// (1) Recovery of known mixtures

#[test]
fn dp_recovers_three_components_in_2d() {
    let truth = truth_2d();
    let data = truth.sample(3000, 11);
    let opts = FitOptions {
        components: 10,
        n_init: 2,
        // The default stopping rule (1e-3 on the total bound, at most 500 iterations) runs
        // long enough for the DP to switch off a cluster that k-means split in two.
        seed: 1,
        ..FitOptions::default()
    };
    let r = fit(&data, 2, &opts).unwrap();
    assert_eq!(r.components.len(), 10);
    assert!(
        r.meta.converged,
        "did not converge in {} iterations",
        r.meta.iterations
    );
    let g = r
        .into_gmm("testbot", vec!["j1".into(), "j2".into()])
        .unwrap();
    assert_eq!(g.effective_components(1e-2), 3);
    assert_recovers(&truth, &g.components, 0.1, 0.05);
}

#[test]
fn dp_recovers_four_components_in_7d() {
    let truth = truth_7d();
    let data = truth.sample(4000, 12);
    let opts = FitOptions {
        components: 10,
        n_init: 2,
        seed: 2,
        ..FitOptions::default()
    };
    let r = fit(&data, 7, &opts).unwrap();
    let eff = r.components.iter().filter(|c| c.weight > 1e-2).count();
    assert_eq!(
        eff,
        4,
        "weights {:?}",
        r.components.iter().map(|c| c.weight).collect::<Vec<_>>()
    );
    assert_recovers(&truth, &r.components, 0.1, 0.05);
    assert_eq!(r.meta.method, FitMethod::Dp);
    assert_eq!(r.meta.waypoints, 4000);
    assert_eq!(r.restart_bounds.len(), 2);
    assert!(r.restart_bounds.iter().all(|&b| b <= r.meta.lower_bound));
}

/// `c` separated clusters in 7-D of unequal weights (`w_i ∝ 0.75^i`, 16 % down to 1.3 % for
/// c = 10): means drawn in `[-6, 6]⁷` at least 4 apart (rejection), covariances `random_spd`
/// with scale 0.3 plus a variance of 1 along a random direction, so each cluster is elongated
/// (standard deviation ≈ 1 along it, ≈ 0.2–0.4 across) and k-means cuts it into pieces that
/// the Dirichlet process has to merge again.
fn elongated_7d(c: usize, seed: u64) -> Truth {
    let d = 7;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut means: Vec<Vec<f64>> = Vec::new();
    while means.len() < c {
        let m: Vec<f64> = (0..d).map(|_| rng.gen_range(-6.0..6.0)).collect();
        if means.iter().all(|o| dist(o, &m) > 4.0) {
            means.push(m);
        }
    }
    let total: f64 = (0..c).map(|i| 0.75_f64.powi(i as i32)).sum();
    Truth {
        d,
        parts: means
            .into_iter()
            .enumerate()
            .map(|(i, m)| {
                let mut cov = random_spd(&mut rng, d, 0.3);
                let u: Vec<f64> = (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let norm2: f64 = u.iter().map(|x| x * x).sum();
                for r in 0..d {
                    for k in 0..d {
                        cov[r * d + k] += u[r] * u[k] / norm2;
                    }
                }
                (0.75_f64.powi(i as i32) / total, m, cov)
            })
            .collect(),
    }
}

/// The issue-18 check: at K = 3 × the true count the Dirichlet process keeps the true number
/// of clusters (± 1) once the fit stops on the total bound, and the held-out log-likelihood
/// does not drop against the old rule (1e-3 per sample, at most 100 iterations). On this data
/// the old rule stops after 43 iterations keeping 12 of K = 30 (two clusters still split);
/// the total rule runs 90 and keeps 10. Prints both fits' iterations, time, components kept
/// and held-out log-likelihood.
#[test]
fn dp_prunes_duplicates_at_three_times_the_true_count() {
    let c = 10;
    let truth = elongated_7d(c, 18);
    let n = 60_000;
    let data = truth.sample(n, 19);
    let heldout = truth.sample(20_000, 20);
    let total_rule = FitOptions {
        components: 3 * c,
        seed: 3,
        ..FitOptions::default()
    };
    let per_sample_rule = FitOptions {
        tol: 1e-3 * n as f64, // |ΔL| / n < 1e-3
        max_iter: 100,
        ..total_rule.clone()
    };
    let joints: Vec<String> = (0..7).map(|i| format!("j{i}")).collect();
    let run = |name: &str, opts: &FitOptions| {
        let started = std::time::Instant::now();
        let g = fit(&data, 7, opts)
            .unwrap()
            .into_gmm("testbot", joints.clone())
            .unwrap();
        let seconds = started.elapsed().as_secs_f64();
        let ll = g.mean_log_likelihood(&heldout).unwrap();
        eprintln!(
            "{name}: {} iterations (converged {}), {seconds:.2} s, kept {} of K = {} \
             (weight > 1e-3), held-out log-likelihood {ll:.5}",
            g.meta.iterations,
            g.meta.converged,
            g.effective_components(1e-3),
            3 * c,
        );
        (g, ll)
    };
    let (new, new_ll) = run("total bound, 1e-3", &total_rule);
    let (_, old_ll) = run("per sample, 1e-3 (old rule)", &per_sample_rule);
    assert!(new.meta.converged, "{} iterations", new.meta.iterations);
    assert_eq!(new.meta.tol_scope, gmm::ToleranceScope::Total);
    let kept = new.effective_components(1e-3);
    assert!(
        kept.abs_diff(c) <= 1,
        "kept {kept} of K = {}, expected {c} ± 1; weights {:?}",
        3 * c,
        new.components.iter().map(|x| x.weight).collect::<Vec<_>>()
    );
    assert!(
        new_ll >= old_ll,
        "held-out log-likelihood dropped: {new_ll} (total rule) < {old_ll} (per-sample rule)"
    );
}

#[test]
fn em_recovers_means_with_true_k() {
    let truth = truth_7d();
    let data = truth.sample(4000, 13);
    let opts = FitOptions {
        components: 4,
        method: FitMethod::Em,
        n_init: 2,
        max_iter: 300,
        seed: 3,
        ..FitOptions::default()
    };
    let r = fit(&data, 7, &opts).unwrap();
    assert_eq!(r.meta.method, FitMethod::Em);
    assert_eq!(r.meta.weight_concentration_prior, None);
    assert_recovers(&truth, &r.components, 0.1, 0.05);
}

#[test]
fn fit_rows_matches_flat_fit() {
    let truth = truth_2d();
    let flat = truth.sample(600, 4);
    let rows: Vec<Vec<f64>> = flat.chunks(2).map(<[f64]>::to_vec).collect();
    let opts = FitOptions {
        components: 4,
        n_init: 1,
        ..FitOptions::default()
    };
    assert_eq!(
        fit(&flat, 2, &opts).unwrap(),
        fit_rows(&rows, &opts).unwrap()
    );
    let mut bad = rows.clone();
    bad[5].push(1.0);
    let e = fit_rows(&bad, &opts).unwrap_err().to_string();
    assert!(e.contains("rows[5]"), "{e}");
}

#[test]
fn bad_fit_input_is_an_error() {
    let opts = FitOptions {
        components: 3,
        n_init: 1,
        ..FitOptions::default()
    };
    let mut data = truth_2d().sample(100, 5);
    assert!(matches!(
        fit(&data[..199], 2, &opts),
        Err(GmmError::Data { .. })
    ));
    let e = fit(&data[..4], 2, &opts).unwrap_err().to_string();
    assert!(e.contains("at least as many rows as components"), "{e}");
    data[37] = f64::NAN;
    let e = fit(&data, 2, &opts).unwrap_err().to_string();
    assert!(e.contains("data[18][1]"), "{e}");
    data[37] = f64::INFINITY;
    assert!(fit(&data, 2, &opts).is_err());
    let e = fit(&[0.0; 34], 17, &opts).unwrap_err().to_string();
    assert!(e.contains("dof"), "{e}");
}

#[test]
fn degenerate_data_does_not_panic() {
    // A constant column and many duplicate points: the prior scale and the covariances are
    // regularised instead of failing.
    let mut data = Vec::new();
    for i in 0..300 {
        data.extend_from_slice(&[(i % 3) as f64, 1.0]);
    }
    for method in [FitMethod::Dp, FitMethod::Em] {
        let opts = FitOptions {
            components: 6,
            method,
            n_init: 1,
            ..FitOptions::default()
        };
        let r = fit(&data, 2, &opts).unwrap();
        assert!(r.lower_bounds.iter().all(|b| b.is_finite()));
        let g = r.into_gmm("r", vec!["a".into(), "b".into()]).unwrap();
        assert!(g.log_likelihood(&[1.0, 1.0]).is_finite());
    }
}

// ----------------------------------------------------------------------------------------
// (2) predict / log_likelihood / sample_into against dense computations

#[test]
fn predict_and_log_likelihood_match_dense_computation() {
    let d = 5;
    let k = 7;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let raw: Vec<f64> = (0..k).map(|_| rng.gen_range(0.1..1.0)).collect();
    let total: f64 = raw.iter().sum();
    let comps: Vec<Component> = raw
        .iter()
        .map(|w| {
            let mean: Vec<f64> = (0..d).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let s = rng.gen_range(0.3..1.2);
            Component::new(w / total, mean, random_spd(&mut rng, d, s)).unwrap()
        })
        .collect();
    let joints = (0..d).map(|i| format!("j{i}")).collect();
    let g = Gmm::new("r", joints, comps, vec![], FitMeta::default()).unwrap();
    // Dense reference: explicit inverse and determinant.
    let dense: Vec<(f64, DMatrix<f64>, DVector<f64>, f64)> = g
        .components
        .iter()
        .map(|c| {
            let s = DMatrix::from_row_slice(d, d, &c.covariance);
            let inv = s.clone().try_inverse().unwrap();
            (
                c.weight.ln(),
                inv,
                DVector::from_vec(c.mean.clone()),
                s.determinant(),
            )
        })
        .collect();
    for _ in 0..500 {
        let q: Vec<f64> = (0..d).map(|_| rng.gen_range(-4.0..4.0)).collect();
        let x = DVector::from_vec(q.clone());
        let scores: Vec<f64> = dense
            .iter()
            .map(|(lw, inv, mu, det)| {
                let diff = &x - mu;
                let m = (diff.transpose() * inv * &diff)[(0, 0)];
                lw - 0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + det.ln()) - 0.5 * m
            })
            .collect();
        let best = (0..k)
            .max_by(|&a, &b| scores[a].total_cmp(&scores[b]))
            .unwrap();
        assert_eq!(g.predict(&q), ComponentId(best));
        assert_eq!(g.try_predict(&q), Some(ComponentId(best)));
        let max = scores[best];
        let lse = max + scores.iter().map(|s| (s - max).exp()).sum::<f64>().ln();
        let ll = g.log_likelihood(&q);
        assert!((ll - lse).abs() < 1e-9 * (1.0 + lse.abs()), "{ll} vs {lse}");
        for (c, s) in g.components.iter().zip(&scores) {
            assert!((c.log_weighted_density(&q) - s).abs() < 1e-9 * (1.0 + s.abs()));
        }
    }
}

#[test]
fn sample_into_matches_component_moments() {
    let d = 3;
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let cov = random_spd(&mut rng, d, 0.8);
    let mean = vec![1.0, -2.0, 0.5];
    let c = Component::new(1.0, mean.clone(), cov.clone()).unwrap();
    let g = Gmm::new(
        "r",
        vec!["a".into(), "b".into(), "c".into()],
        vec![c],
        vec![],
        FitMeta::default(),
    )
    .unwrap();
    let n = 200_000;
    let mut sum = [0.0; 3];
    let mut sq = [0.0; 9];
    let mut q = [0.0; 3];
    for _ in 0..n {
        assert!(g.sample_into(ComponentId(0), &mut rng, &mut q));
        for i in 0..d {
            sum[i] += q[i];
            for j in 0..d {
                sq[i * d + j] += (q[i] - mean[i]) * (q[j] - mean[j]);
            }
        }
    }
    for i in 0..d {
        assert!((sum[i] / n as f64 - mean[i]).abs() < 0.01, "mean[{i}]");
        for j in 0..d {
            let e = sq[i * d + j] / n as f64;
            assert!(
                (e - cov[i * d + j]).abs() < 0.02 * cov[i * d + i].max(cov[j * d + j]),
                "cov[{i}][{j}] {e} vs {}",
                cov[i * d + j]
            );
        }
    }
}

// ----------------------------------------------------------------------------------------
// (3) The lower bound

#[test]
fn dp_lower_bound_never_decreases() {
    let truth = truth_7d();
    let data = truth.sample(3000, 41);
    let opts = FitOptions {
        components: 12,
        n_init: 2,
        max_iter: 200,
        tol: 1e-9,
        seed: 5,
        ..FitOptions::default()
    };
    let r = fit(&data, 7, &opts).unwrap();
    assert!(r.lower_bounds.len() > 10);
    for w in r.lower_bounds.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-10,
            "bound decreased: {} -> {}",
            w[0],
            w[1]
        );
    }
    assert_eq!(*r.lower_bounds.last().unwrap(), r.meta.lower_bound);
}

#[test]
fn em_log_likelihood_never_decreases() {
    let truth = truth_2d();
    let data = truth.sample(2000, 42);
    let opts = FitOptions {
        components: 3,
        method: FitMethod::Em,
        n_init: 1,
        max_iter: 200,
        tol: 1e-10,
        reg_covar: 0.0,
        ..FitOptions::default()
    };
    let r = fit(&data, 2, &opts).unwrap();
    for w in r.lower_bounds.windows(2) {
        assert!(
            w[1] >= w[0] - 1e-10,
            "log-likelihood decreased: {} -> {}",
            w[0],
            w[1]
        );
    }
    let g = r.into_gmm("r", vec!["a".into(), "b".into()]).unwrap();
    // The bound of the last E-step is the mean log-likelihood of the parameters it used;
    // the returned ones come from the M-step after it, so they score at least as well.
    let ll = g.mean_log_likelihood(&data).unwrap();
    assert!(
        ll >= g.meta.lower_bound - 1e-9,
        "{ll} < {}",
        g.meta.lower_bound
    );
}

// ----------------------------------------------------------------------------------------
// (4) The file format

#[test]
fn file_round_trip() {
    let g = fitted_model();
    assert!(!g.edges.is_empty());
    let path = temp_path("round_trip.json");
    gmm::save(&g, &path).unwrap();
    let back = gmm::load(&path).unwrap();
    assert_eq!(back.robot, g.robot);
    assert_eq!(back.joints, g.joints);
    assert_eq!(back.meta, g.meta);
    assert_eq!(back.components.len(), g.components.len());
    // serde_json's default float parser may be up to 2 ulp off (measured on 1e6 values; see
    // the io module docs); with its `float_roundtrip` feature the round trip is exact.
    let close = |a: f64, b: f64| a.to_bits().abs_diff(b.to_bits()) <= 2 || a == b;
    for (a, b) in back.components.iter().zip(&g.components) {
        assert!(close(a.weight, b.weight));
        assert!(a.mean.iter().zip(&b.mean).all(|(x, y)| close(*x, *y)));
        assert!(a
            .covariance
            .iter()
            .zip(&b.covariance)
            .all(|(x, y)| close(*x, *y)));
    }
    assert_eq!(back.edges.len(), g.edges.len());
    for (a, b) in back.edges.iter().zip(&g.edges) {
        assert_eq!((a.a, a.b, a.count), (b.a, b.b, b.count));
        assert!(close(a.mean_distance, b.mean_distance));
    }
    let exact_parser =
        serde_json::from_str::<f64>("1.6726033234124937").unwrap() == 1.672_603_323_412_493_7_f64;
    if exact_parser {
        assert_eq!(back, g);
    }
    // Writing what was read gives the same text again, and the same model.
    let text = gmm::to_string(&back);
    assert_eq!(gmm::from_str(&text, "<again>").unwrap(), back);
    let g2 = gmm::load_for(&path, "testbot", &["j1", "j2"]).unwrap();
    assert_eq!(g2, back);
    std::fs::remove_file(&path).unwrap();
}

fn expect_field_error(text: &str, field: &str) {
    let e = gmm::from_str(text, "model.json").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("model.json:"), "{msg}");
    assert!(
        msg.contains(field),
        "expected the message to name `{field}`: {msg}"
    );
}

#[test]
fn truncated_and_corrupt_files_are_rejected() {
    let text = gmm::to_string(&fitted_model());
    let cut = &text[..text.len() / 2];
    let e = gmm::from_str(cut, "model.json").unwrap_err();
    assert!(matches!(e, GmmError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains("truncated"), "{e}");
    assert!(matches!(
        gmm::from_str("", "model.json"),
        Err(GmmError::Truncated { .. })
    ));
    let corrupt = text.replacen("\"weight\":", "\"weight\" ", 1);
    let e = gmm::from_str(&corrupt, "model.json").unwrap_err();
    assert!(matches!(e, GmmError::Json { .. }), "{e}");
    assert!(e.to_string().contains("line"), "{e}");
    // A file on disk cut short.
    let path = temp_path("truncated.json");
    std::fs::write(&path, cut).unwrap();
    let e = gmm::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("truncated.json") && e.contains("truncated"),
        "{e}"
    );
    let e = gmm::load(temp_path("missing.json")).unwrap_err();
    assert!(matches!(e, GmmError::Io { .. }), "{e}");
}

#[test]
fn wrong_version_and_format_are_rejected() {
    let text = gmm::to_string(&fitted_model());
    let v2 = text.replacen("\"version\": 1", "\"version\": 2", 1);
    let e = gmm::from_str(&v2, "model.json").unwrap_err();
    assert!(matches!(e, GmmError::Version { .. }), "{e}");
    assert!(e.to_string().contains("version"), "{e}");
    let no_version = text.replacen("\"version\": 1,", "", 1);
    assert!(matches!(
        gmm::from_str(&no_version, "model.json"),
        Err(GmmError::Version { .. })
    ));
    expect_field_error(
        &text.replacen("\"foliated-gmm\"", "\"other\"", 1),
        "`format`",
    );
}

#[test]
fn wrong_robot_and_joint_order_are_rejected() {
    let g = fitted_model();
    let path = temp_path("robot.json");
    gmm::save(&g, &path).unwrap();
    let e = gmm::load_for(&path, "ur5", &["j1", "j2"]).unwrap_err();
    assert!(matches!(e, GmmError::RobotMismatch { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("robot.json") && msg.contains("`robot`") && msg.contains("ur5"),
        "{msg}"
    );
    let e = gmm::load_for(&path, "testbot", &["j2", "j1"]).unwrap_err();
    assert!(matches!(e, GmmError::JointMismatch { .. }), "{e}");
    assert!(e.to_string().contains("`joints`"), "{e}");
    let e = gmm::load_for(&path, "testbot", &["j1"]).unwrap_err();
    assert!(matches!(e, GmmError::JointMismatch { .. }), "{e}");
    std::fs::remove_file(&path).unwrap();
}

fn small_doc(components: &str, edges: &str) -> String {
    format!(
        r#"{{"format": "foliated-gmm", "version": 1, "robot": "r", "joints": ["a", "b"],
            "components": [{components}], "edges": [{edges}]}}"#
    )
}

#[test]
fn tolerance_scope_is_stored_and_old_files_read_as_per_sample() {
    let one = r#"{"weight": 1, "mean": [0, 0], "covariance": [[1, 0], [0, 1]]}"#;
    let old = small_doc(one, "").replace(
        r#""edges": []"#,
        r#""edges": [], "meta": {"method": "dp", "tol": 0.001, "iterations": 27}"#,
    );
    let g = gmm::from_str(&old, "old.json").unwrap();
    assert_eq!(g.meta.tol_scope, gmm::ToleranceScope::PerSample);
    let g = fitted_model();
    assert_eq!(g.meta.tol_scope, gmm::ToleranceScope::Total);
    let text = gmm::to_string(&g);
    assert!(text.contains(r#""tol_scope": "total""#), "{text}");
    assert_eq!(gmm::from_str(&text, "new.json").unwrap().meta, g.meta);
    let bad = text.replace(r#""tol_scope": "total""#, r#""tol_scope": "both""#);
    let e = gmm::from_str(&bad, "bad.json").unwrap_err().to_string();
    assert!(e.contains("meta"), "{e}");
}

#[test]
fn bad_fields_are_rejected_with_their_path() {
    let ok = r#"{"weight": 0.5, "mean": [0, 0], "covariance": [[1, 0], [0, 1]]}"#;
    assert!(gmm::from_str(&small_doc(&format!("{ok}, {ok}"), ""), "model.json").is_ok());
    // Non-positive-definite covariance.
    let npd = r#"{"weight": 0.5, "mean": [0, 0], "covariance": [[1, 2], [2, 1]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {npd}"), ""),
        "components[1].covariance",
    );
    // Mean of the wrong length.
    let short = r#"{"weight": 0.5, "mean": [0], "covariance": [[1, 0], [0, 1]]}"#;
    expect_field_error(
        &small_doc(&format!("{short}, {ok}"), ""),
        "components[0].mean",
    );
    // Covariance not d×d.
    let bad_cov = r#"{"weight": 0.5, "mean": [0, 0], "covariance": [[1, 0, 0], [0, 1, 0]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {bad_cov}"), ""),
        "components[1].covariance[0]",
    );
    let bad_rows = r#"{"weight": 0.5, "mean": [0, 0], "covariance": [[1, 0]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {bad_rows}"), ""),
        "components[1].covariance",
    );
    // Negative weight; weights not summing to 1.
    let neg = r#"{"weight": -0.5, "mean": [0, 0], "covariance": [[1, 0], [0, 1]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {neg}"), ""),
        "components[1].weight",
    );
    expect_field_error(&small_doc(ok, ""), "components[*].weight");
    // Wrong type.
    let text_w = r#"{"weight": "half", "mean": [0, 0], "covariance": [[1, 0], [0, 1]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {text_w}"), ""),
        "components[1].weight",
    );
    // Missing field.
    let no_mean = r#"{"weight": 0.5, "covariance": [[1, 0], [0, 1]]}"#;
    expect_field_error(
        &small_doc(&format!("{ok}, {no_mean}"), ""),
        "components[1].mean",
    );
    // Edge index out of range, and a < b violated.
    let two = format!("{ok}, {ok}");
    expect_field_error(
        &small_doc(&two, r#"{"a": 0, "b": 2, "count": 1, "mean_distance": 0}"#),
        "edges[0].b",
    );
    expect_field_error(
        &small_doc(&two, r#"{"a": 1, "b": 1, "count": 1, "mean_distance": 0}"#),
        "edges[0].a",
    );
    expect_field_error(
        &small_doc(&two, r#"{"a": 0, "b": -1, "count": 1, "mean_distance": 0}"#),
        "edges[0].b",
    );
}

// ----------------------------------------------------------------------------------------
// (5) Edges, connectivity, determinism

#[test]
fn edges_from_hand_made_paths() {
    let g = hand_model();
    let p = |pts: &[(f64, f64)]| pts.iter().map(|&(x, y)| vec![x, y]).collect::<Vec<_>>();
    let paths = vec![
        p(&[
            (0.0, 0.0),
            (1.0, 0.0),
            (4.0, 0.0),
            (5.0, 0.0),
            (6.0, 0.0),
            (9.0, 0.0),
        ]),
        p(&[(9.0, 0.0), (4.0, 0.0), (1.0, 0.0)]),
        p(&[(0.0, 0.0), (10.0, 0.0)]),
        p(&[(0.5, 0.0)]),
        vec![],
    ];
    let edges = edges_from_paths(&g, &paths).unwrap();
    let expect = vec![
        Edge {
            a: ComponentId(0),
            b: ComponentId(1),
            count: 2,
            mean_distance: 5.0,
        },
        Edge {
            a: ComponentId(0),
            b: ComponentId(2),
            count: 1,
            mean_distance: 10.0,
        },
        Edge {
            a: ComponentId(1),
            b: ComponentId(2),
            count: 2,
            mean_distance: 5.0,
        },
    ];
    assert_eq!(edges, expect);
    let mut g = g;
    g.edges = edges;
    g.validate().unwrap();
    // Component 3 (weight 0.005) has no edge.
    assert_eq!(connected_component_count(&g, 0.0), 2);
    assert!(!is_connected(&g, 0.0));
    assert_eq!(connected_component_count(&g, 0.01), 1);
    assert!(is_connected(&g, 0.01));
    assert_eq!(connected_component_count(&g, 0.5), 0);
    g.edges.truncate(1);
    assert_eq!(connected_component_count(&g, 0.01), 2);

    let e = edges_from_paths(&g, &[p(&[(0.0, 0.0)]), vec![vec![1.0, 2.0, 3.0]]]).unwrap_err();
    assert!(e.to_string().contains("paths[1][0]"), "{e}");
    let e = edges_from_paths(&g, &[vec![vec![0.0, f64::NAN]]]).unwrap_err();
    assert!(e.to_string().contains("paths[0][0][1]"), "{e}");
}

fn fit_in_pool(threads: usize, data: &[f64], opts: &FitOptions) -> FitResult {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| fit(data, 4, opts).unwrap())
}

#[test]
fn same_seed_gives_identical_model_for_any_thread_count() {
    // 20k points = 5 chunks of CHUNK_ROWS, so the passes really run in parallel.
    let truth = Truth {
        d: 4,
        parts: (0..5)
            .map(|i| {
                let mut m = vec![0.0; 4];
                m[i % 4] = 2.0 * i as f64;
                let mut c = vec![0.0; 16];
                for j in 0..4 {
                    c[j * 4 + j] = 0.2 + 0.05 * j as f64;
                }
                (0.2, m, c)
            })
            .collect(),
    };
    let data = truth.sample(20_000, 51);
    for method in [FitMethod::Dp, FitMethod::Em] {
        let opts = FitOptions {
            components: 8,
            method,
            n_init: 2,
            max_iter: 20,
            seed: 9,
            ..FitOptions::default()
        };
        let one = fit_in_pool(1, &data, &opts);
        let two = fit_in_pool(2, &data, &opts);
        let again = fit_in_pool(2, &data, &opts);
        assert_eq!(one, two, "{method:?}: 1 vs 2 threads differ");
        assert_eq!(two, again, "{method:?}: two runs differ");
        let other = fit_in_pool(
            2,
            &data,
            &FitOptions {
                seed: 10,
                ..opts.clone()
            },
        );
        assert_ne!(other.lower_bounds, two.lower_bounds, "seed has no effect");
    }
}
