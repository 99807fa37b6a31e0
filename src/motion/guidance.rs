//! Guidance of the motion planner's sampler (paper Sec. V-A and V-B): Gaussian components of the
//! roadmap's distributions, atlas chart origins with weights, the ratio β between the two, and the
//! sampling ratio between guidance and uniform sampling.
//!
//! [`Guidance`] is plain data. For one planning query it becomes a [`GuidedSampler`], the object
//! `cpp/guided_sampler.cpp` calls once per sample (`GuidedStateSampler`, an OMPL state sampler):
//! every random decision of a query is made here, from one seeded ChaCha generator.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::MotionError;

/// One Gaussian component N(μ, L Lᵀ) of the guidance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianComponent {
    /// Mean μ (one value per joint).
    pub mean: Vec<f64>,
    /// Lower-triangular Cholesky factor L of the covariance, row-major dof × dof. Samples are
    /// μ + L z with z ~ N(0, I) (no covariance scaling, as the reference code).
    pub cholesky: Vec<f64>,
}

impl GaussianComponent {
    /// An isotropic component N(μ, σ² I).
    pub fn isotropic(mean: Vec<f64>, sigma: f64) -> GaussianComponent {
        let n = mean.len();
        let mut cholesky = vec![0.0; n * n];
        for i in 0..n {
            cholesky[i * n + i] = sigma;
        }
        GaussianComponent { mean, cholesky }
    }
}

/// An atlas chart to sample from: its origin (a configuration, projected onto the manifold before
/// use) and its weight among the guidance's charts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChartSeed {
    /// The chart's origin.
    pub origin: Vec<f64>,
    /// Relative weight (≥ 0) of choosing this chart; the paper uses the similarity.
    pub weight: f64,
}

/// What the motion planner samples from besides the uniform distribution over the joint limits.
///
/// A raw sample is drawn, with probability `sample_ratio`, from the guidance and otherwise
/// uniformly within the joint limits. A guided draw comes, with probability `beta`, from the
/// atlas (a chart chosen by weight, a tangent point uniform in the ball of radius ρ_s, mapped
/// through the chart) and otherwise from a Gaussian component chosen uniformly. Without charts
/// every guided draw is Gaussian, without components every guided draw uses a chart; without
/// either, sampling is uniform. The default is no guidance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Guidance {
    /// Gaussian components (the lead's distributions for this motion task).
    pub components: Vec<GaussianComponent>,
    /// Atlas chart origins with weights.
    pub charts: Vec<ChartSeed>,
    /// Probability in [0, 1] of the atlas over the Gaussians (paper's β_result).
    pub beta: f64,
    /// Probability in [0, 1] of a guided draw (0.95 for Fetch, 0.7 for UR5 in the paper).
    pub sample_ratio: f64,
}

impl Guidance {
    /// Guidance by Gaussian components only.
    pub fn gaussians(components: Vec<GaussianComponent>, sample_ratio: f64) -> Guidance {
        Guidance {
            components,
            charts: Vec::new(),
            beta: 0.0,
            sample_ratio,
        }
    }

    /// Checks dimensions and ranges against a robot with `dof` joints.
    ///
    /// # Errors
    /// [`MotionError::Guidance`] naming the offending field.
    pub fn validate(&self, dof: usize) -> Result<(), MotionError> {
        let bad = |field: String, message: String| Err(MotionError::Guidance { field, message });
        for (name, p) in [("sample_ratio", self.sample_ratio), ("beta", self.beta)] {
            if !(0.0..=1.0).contains(&p) {
                return bad(
                    name.into(),
                    format!("{p} is not a probability (expected 0..=1)"),
                );
            }
        }
        for (k, c) in self.components.iter().enumerate() {
            if c.mean.len() != dof {
                return bad(
                    format!("components[{k}].mean"),
                    format!("has {} values, expected {dof}", c.mean.len()),
                );
            }
            if c.cholesky.len() != dof * dof {
                return bad(
                    format!("components[{k}].cholesky"),
                    format!(
                        "has {} values, expected {dof} x {dof} = {}",
                        c.cholesky.len(),
                        dof * dof
                    ),
                );
            }
            if c.mean.iter().chain(&c.cholesky).any(|v| !v.is_finite()) {
                return bad(format!("components[{k}]"), "values must be finite".into());
            }
            for i in 0..dof {
                for j in i + 1..dof {
                    if c.cholesky[i * dof + j] != 0.0 {
                        return bad(
                            format!("components[{k}].cholesky"),
                            format!("entry ({i}, {j}) above the diagonal is not 0 (expected a lower-triangular factor)"),
                        );
                    }
                }
            }
        }
        for (k, c) in self.charts.iter().enumerate() {
            if c.origin.len() != dof {
                return bad(
                    format!("charts[{k}].origin"),
                    format!("has {} values, expected {dof}", c.origin.len()),
                );
            }
            if c.origin.iter().any(|v| !v.is_finite()) {
                return bad(
                    format!("charts[{k}].origin"),
                    "values must be finite".into(),
                );
            }
            if !(c.weight >= 0.0 && c.weight.is_finite()) {
                return bad(
                    format!("charts[{k}].weight"),
                    format!("{} is not a weight (expected >= 0)", c.weight),
                );
            }
        }
        Ok(())
    }
}

/// How many draws of each kind a [`GuidedSampler`] made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct DrawCounts {
    /// Uniform draws within the joint limits.
    pub uniform: usize,
    /// Draws from a Gaussian component.
    pub gaussian: usize,
    /// Draws from an atlas chart.
    pub chart: usize,
}

/// The sampler of one query: [`Guidance`] with its seeded generator, called by C++ once per
/// sample. Never allocates or panics while drawing.
pub struct GuidedSampler {
    rng: ChaCha8Rng,
    dof: usize,
    lower: Vec<f64>,
    width: Vec<f64>,
    means: Vec<f64>,
    factors: Vec<f64>,
    components: usize,
    z: Vec<f64>,
    /// Cumulative weights of the usable charts, and their indices among the chart seeds.
    chart_cumulative: Vec<f64>,
    chart_ids: Vec<usize>,
    weights: Vec<f64>,
    rho_s: f64,
    beta: f64,
    sample_ratio: f64,
    counts: DrawCounts,
}

impl GuidedSampler {
    /// A sampler for a robot with joint `bounds`, from a validated guidance.
    pub(crate) fn new(guidance: &Guidance, bounds: &[(f64, f64)], seed: u64) -> GuidedSampler {
        let dof = bounds.len();
        GuidedSampler {
            rng: ChaCha8Rng::seed_from_u64(seed),
            dof,
            lower: bounds.iter().map(|b| b.0).collect(),
            width: bounds.iter().map(|b| b.1 - b.0).collect(),
            means: guidance
                .components
                .iter()
                .flat_map(|c| c.mean.iter().copied())
                .collect(),
            factors: guidance
                .components
                .iter()
                .flat_map(|c| c.cholesky.iter().copied())
                .collect(),
            components: guidance.components.len(),
            z: vec![0.0; dof],
            chart_cumulative: Vec::with_capacity(guidance.charts.len()),
            chart_ids: Vec::with_capacity(guidance.charts.len()),
            weights: guidance.charts.iter().map(|c| c.weight).collect(),
            rho_s: 0.0,
            beta: guidance.beta,
            sample_ratio: guidance.sample_ratio,
            counts: DrawCounts::default(),
        }
    }

    /// Draw counts so far.
    pub(crate) fn counts(&self) -> DrawCounts {
        self.counts
    }

    /// Called by C++ once the charts are built: which chart seeds exist there (1) and the radius
    /// of their tangent balls. Charts that could not be made (degenerate, or their origin could not
    /// be projected) are never drawn.
    pub(crate) fn set_charts(&mut self, usable: &[u8], rho_s: f64) {
        self.chart_cumulative.clear();
        self.chart_ids.clear();
        self.rho_s = if rho_s.is_finite() && rho_s > 0.0 {
            rho_s
        } else {
            0.0
        };
        let mut total = 0.0;
        for (i, (&u, &w)) in usable.iter().zip(&self.weights).enumerate() {
            if u == 1 && w > 0.0 {
                total += w;
                self.chart_cumulative.push(total);
                self.chart_ids.push(i);
            }
        }
        if self.rho_s == 0.0 {
            self.chart_cumulative.clear();
            self.chart_ids.clear();
        }
    }

    /// One raw sample into OMPL's memory: returns -1 with a configuration in `q`, i ≥ 0 with a
    /// tangent point of chart i in `u`, or -2 when `q` does not have one value per joint.
    pub(crate) fn draw(&mut self, q: &mut [f64], u: &mut [f64]) -> i64 {
        if q.len() != self.dof {
            return -2;
        }
        let has_charts = !self.chart_ids.is_empty() && !u.is_empty();
        let has_gaussians = self.components > 0;
        if (has_charts || has_gaussians) && self.rng.gen::<f64>() < self.sample_ratio {
            let use_chart = has_charts && (!has_gaussians || self.rng.gen::<f64>() < self.beta);
            if use_chart {
                if let Some(i) = self.draw_chart(u) {
                    self.counts.chart += 1;
                    return i as i64;
                }
            } else {
                self.draw_gaussian(q);
                self.counts.gaussian += 1;
                return -1;
            }
        }
        for ((v, lo), w) in q.iter_mut().zip(&self.lower).zip(&self.width) {
            *v = lo + w * self.rng.gen::<f64>();
        }
        self.counts.uniform += 1;
        -1
    }

    fn draw_gaussian(&mut self, q: &mut [f64]) {
        let n = self.dof;
        let k = self.rng.gen_range(0..self.components);
        for z in self.z.iter_mut() {
            *z = self.rng.sample(StandardNormal);
        }
        let (Some(mean), Some(factor)) = (
            self.means.get(k * n..(k + 1) * n),
            self.factors.get(k * n * n..(k + 1) * n * n),
        ) else {
            return;
        };
        for (i, v) in q.iter_mut().enumerate() {
            // q = μ + L z, L lower-triangular (row i uses z[0..=i]).
            let row = &factor[i * n..i * n + i + 1];
            *v = mean[i] + row.iter().zip(&self.z).map(|(l, z)| l * z).sum::<f64>();
        }
    }

    fn draw_chart(&mut self, u: &mut [f64]) -> Option<usize> {
        let total = *self.chart_cumulative.last()?;
        let r = self.rng.gen::<f64>() * total;
        let slot = self
            .chart_cumulative
            .partition_point(|&c| c <= r)
            .min(self.chart_ids.len() - 1);
        // Uniform in the k-ball of radius rho_s: a Gaussian direction, radius rho_s U^(1/k).
        let mut norm2 = 0.0;
        for v in u.iter_mut() {
            *v = self.rng.sample(StandardNormal);
            norm2 += *v * *v;
        }
        let k = u.len() as f64;
        let radius = self.rho_s * self.rng.gen::<f64>().powf(1.0 / k);
        let scale = if norm2 > 0.0 {
            radius / norm2.sqrt()
        } else {
            0.0
        };
        for v in u.iter_mut() {
            *v *= scale;
        }
        self.chart_ids.get(slot).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bounds() -> Vec<(f64, f64)> {
        vec![(-1.0, 1.0), (0.0, 2.0), (-3.0, -2.0)]
    }

    #[test]
    fn uniform_draws_stay_within_bounds() {
        let mut s = GuidedSampler::new(&Guidance::default(), &bounds(), 3);
        let mut q = [0.0; 3];
        let mut u = [0.0; 2];
        for _ in 0..1000 {
            assert_eq!(s.draw(&mut q, &mut u), -1);
            for (v, (lo, hi)) in q.iter().zip(bounds()) {
                assert!(*v >= lo && *v <= hi);
            }
        }
        assert_eq!(s.counts().uniform, 1000);
    }

    #[test]
    fn gaussian_draws_have_the_component_moments() {
        let mut c = GaussianComponent::isotropic(vec![0.5, 1.0, -2.5], 0.1);
        c.cholesky[3] = 0.05; // L[1][0]: correlates joint 1 with joint 0
        let g = Guidance::gaussians(vec![c], 1.0);
        g.validate(3).unwrap();
        let mut s = GuidedSampler::new(&g, &bounds(), 9);
        let (mut q, mut u) = ([0.0; 3], [0.0; 2]);
        let n = 20000;
        let (mut m0, mut m1, mut c01) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            s.draw(&mut q, &mut u);
            m0 += q[0];
            m1 += q[1];
            c01 += (q[0] - 0.5) * (q[1] - 1.0);
        }
        let n = n as f64;
        assert!((m0 / n - 0.5).abs() < 0.005 && (m1 / n - 1.0).abs() < 0.005);
        // Cov(q0, q1) = L00 L10 = 0.1 * 0.05.
        assert!((c01 / n - 0.005).abs() < 0.0005, "{}", c01 / n);
    }

    #[test]
    fn chart_draws_lie_in_the_ball_and_follow_the_weights() {
        let g = Guidance {
            charts: vec![
                ChartSeed {
                    origin: vec![0.0; 3],
                    weight: 1.0,
                },
                ChartSeed {
                    origin: vec![0.0; 3],
                    weight: 3.0,
                },
                ChartSeed {
                    origin: vec![0.0; 3],
                    weight: 5.0,
                },
            ],
            beta: 1.0,
            sample_ratio: 1.0,
            ..Guidance::default()
        };
        let mut s = GuidedSampler::new(&g, &bounds(), 1);
        s.set_charts(&[1, 1, 0], 0.5); // chart 2 could not be built
        let (mut q, mut u) = ([0.0; 3], [0.0; 2]);
        let mut hits = [0usize; 3];
        for _ in 0..8000 {
            let i = s.draw(&mut q, &mut u);
            assert!((0..2).contains(&i), "{i}");
            hits[i as usize] += 1;
            assert!(u.iter().map(|v| v * v).sum::<f64>().sqrt() <= 0.5 + 1e-12);
        }
        let ratio = hits[1] as f64 / hits[0] as f64;
        assert!((ratio - 3.0).abs() < 0.3, "{hits:?}");
    }

    #[test]
    fn wrong_buffer_sizes_are_refused_not_panicked_on() {
        let mut s = GuidedSampler::new(&Guidance::default(), &bounds(), 0);
        assert_eq!(s.draw(&mut [0.0; 2], &mut [0.0; 2]), -2);
    }

    #[test]
    fn same_seed_same_draws() {
        let g = Guidance::gaussians(
            vec![GaussianComponent::isotropic(vec![0.0, 1.0, -2.5], 0.2)],
            0.5,
        );
        let draws = |seed| {
            let mut s = GuidedSampler::new(&g, &bounds(), seed);
            let (mut q, mut u) = ([0.0; 3], [0.0; 2]);
            (0..50)
                .flat_map(|_| {
                    s.draw(&mut q, &mut u);
                    q
                })
                .collect::<Vec<f64>>()
        };
        assert_eq!(draws(4), draws(4));
        assert_ne!(draws(4), draws(5));
    }
}
