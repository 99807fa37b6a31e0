//! Co-parameter similarity s(θ, θ') in [0, 1] (paper Sec. IV; constants in
//! `reference/implementation-facts.md`, "Co-parameter similarity").
//!
//! Grasp foliations use a Gaussian kernel on the distance between grasp translations, normalised
//! so that the most distant pair of the foliation gets 0; placement foliations use the identity.

use nalgebra::Isometry3;

/// Kernel width σ of the grasp similarity (m). Default 0.1 (reference code).
pub const GRASP_SIGMA: f64 = 0.1;
/// Similarities below this are set to 0 (reference code).
pub const SIMILARITY_CUTOFF: f64 = 0.001;

/// How the similarity of a foliation's co-parameters is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimilarityKind {
    /// 1 with itself, 0 otherwise (placement foliations).
    #[default]
    Identity,
    /// Normalised Gaussian kernel on grasp translations (grasp foliations).
    GraspKernel,
}

/// A dense symmetric similarity matrix over a foliation's co-parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Similarity {
    n: usize,
    values: Vec<f32>,
}

impl Similarity {
    /// The identity similarity over `n` co-parameters.
    pub fn identity(n: usize) -> Similarity {
        let mut values = vec![0.0; n * n];
        for i in 0..n {
            values[i * n + i] = 1.0;
        }
        Similarity { n, values }
    }

    /// The grasp kernel over grasp poses (only their translations matter):
    /// s = (exp(−d²/2σ²) − exp(−d_max²/2σ²)) / (1 − exp(−d_max²/2σ²)), s = 0 below the cutoff.
    pub fn grasp_kernel(grasps: &[Isometry3<f64>], sigma: f64) -> Similarity {
        let n = grasps.len();
        let dist = |i: usize, j: usize| {
            (grasps[i].translation.vector - grasps[j].translation.vector).norm()
        };
        let mut d_max: f64 = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                d_max = d_max.max(dist(i, j));
            }
        }
        let kernel = |d: f64| (-d * d / (2.0 * sigma * sigma)).exp();
        let floor = kernel(d_max);
        let mut out = Similarity::identity(n);
        if d_max <= 0.0 {
            out.values.iter_mut().for_each(|v| *v = 1.0);
            return out;
        }
        for i in 0..n {
            for j in i + 1..n {
                let mut s = (kernel(dist(i, j)) - floor) / (1.0 - floor);
                if s < SIMILARITY_CUTOFF {
                    s = 0.0;
                }
                out.values[i * n + j] = s as f32;
                out.values[j * n + i] = s as f32;
            }
        }
        out
    }

    /// A similarity given as a row-major `n × n` matrix: symmetric, values in [0, 1], ones on the
    /// diagonal; values below [`SIMILARITY_CUTOFF`] become 0. Says what is wrong otherwise.
    pub fn from_matrix(n: usize, values: &[f64]) -> Result<Similarity, String> {
        if values.len() != n * n {
            return Err(format!(
                "the similarity matrix has {} values, expected {n} × {n} = {}",
                values.len(),
                n * n
            ));
        }
        let mut out = Similarity::identity(n);
        for i in 0..n {
            for j in 0..n {
                let v = values[i * n + j];
                if !(0.0..=1.0).contains(&v) {
                    return Err(format!("similarity ({i}, {j}) = {v} is outside [0, 1]"));
                }
                if i == j && v != 1.0 {
                    return Err(format!(
                        "similarity ({i}, {i}) = {v}, expected 1 on the diagonal"
                    ));
                }
                if (v - values[j * n + i]).abs() > 1e-12 {
                    return Err(format!(
                        "the similarity matrix is not symmetric at ({i}, {j})"
                    ));
                }
                out.values[i * n + j] = if v < SIMILARITY_CUTOFF { 0.0 } else { v as f32 };
            }
        }
        Ok(out)
    }

    /// The matrix, row-major.
    pub fn to_matrix(&self) -> Vec<f64> {
        self.values.iter().map(|&v| f64::from(v)).collect()
    }

    /// Number of co-parameters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the matrix is empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// s(θ_i, θ_j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.n + j] as f64
    }

    /// Co-parameters j with s(i, j) > 0, with their similarity.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.values[i * self.n..(i + 1) * self.n]
            .iter()
            .enumerate()
            .filter(|(_, s)| **s > 0.0)
            .map(|(j, s)| (j, *s as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    fn grasps() -> Vec<Isometry3<f64>> {
        (0..12)
            .map(|i| {
                let a = i as f64 * 0.5;
                Isometry3::from_parts(
                    Translation3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.01 * i as f64),
                    Default::default(),
                )
            })
            .collect()
    }

    #[test]
    fn kernel_is_symmetric_unit_diagonal_and_bounded() {
        let s = Similarity::grasp_kernel(&grasps(), GRASP_SIGMA);
        for i in 0..s.len() {
            assert_eq!(s.get(i, i), 1.0);
            for j in 0..s.len() {
                assert_eq!(s.get(i, j), s.get(j, i));
                assert!((0.0..=1.0).contains(&s.get(i, j)));
            }
        }
    }

    #[test]
    fn most_distant_pair_is_zero_and_closer_is_more_similar() {
        let g = grasps();
        let s = Similarity::grasp_kernel(&g, GRASP_SIGMA);
        let (mut best, mut far) = (0.0, (0, 0));
        for i in 0..g.len() {
            for j in i + 1..g.len() {
                let d = (g[i].translation.vector - g[j].translation.vector).norm();
                if d > best {
                    best = d;
                    far = (i, j);
                }
            }
        }
        assert_eq!(s.get(far.0, far.1), 0.0);
        // Grasp 0 is closer to grasp 1 than to grasp 6.
        assert!(s.get(0, 1) > s.get(0, 6));
    }

    #[test]
    fn from_matrix_checks_shape_range_diagonal_and_symmetry() {
        let ok = Similarity::from_matrix(2, &[1.0, 0.5, 0.5, 1.0]).unwrap();
        assert_eq!(ok.get(0, 1), 0.5);
        assert_eq!(ok.to_matrix(), vec![1.0, 0.5, 0.5, 1.0]);
        let err = |v: &[f64]| Similarity::from_matrix(2, v).unwrap_err();
        assert!(err(&[1.0, 0.5, 0.5]).contains("expected 2 × 2"));
        assert!(err(&[1.0, 1.5, 1.5, 1.0]).contains("outside [0, 1]"));
        assert!(err(&[0.5, 0.5, 0.5, 1.0]).contains("diagonal"));
        assert!(err(&[1.0, 0.5, 0.4, 1.0]).contains("not symmetric"));
    }

    #[test]
    fn identity_has_no_neighbours_but_itself() {
        let s = Similarity::identity(4);
        assert_eq!(s.neighbours(2).collect::<Vec<_>>(), vec![(2, 1.0)]);
    }
}
