//! Drawing configurations from one component: `q = μ_k + L_k z`, `z ~ N(0, I)`, with `L_k`
//! the cached Cholesky factor (no covariance scaling; `reference/implementation-facts.md`,
//! "Sampling inside the motion planner").

use rand::Rng;
use rand_distr::StandardNormal;

use super::{Component, ComponentId, Gmm, MAX_DOF};

impl Component {
    /// Writes `μ + L z` with `z ~ N(0, I)` into `out`; no allocation.
    ///
    /// # Returns
    /// `false` (and `out` untouched) when `out.len() != self.dof()`.
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) -> bool {
        let d = self.dof();
        if out.len() != d {
            return false;
        }
        let mut z = [0.0_f64; MAX_DOF];
        for v in z[..d].iter_mut() {
            *v = rng.sample(StandardNormal);
        }
        let l = self.cholesky();
        for (i, o) in out.iter_mut().enumerate() {
            let row = &l[i * d..i * d + i + 1];
            *o = self.mean[i] + row.iter().zip(&z[..=i]).map(|(a, b)| a * b).sum::<f64>();
        }
        true
    }
}

impl Gmm {
    /// Draws one configuration from component `k` into `out` (OMPL's state memory, say).
    ///
    /// # Behavior
    /// `out = μ_k + L_k z`, `z ~ N(0, I)` drawn from `rng` (exactly `dof()` standard normals
    /// per call, so a seeded rng gives a reproducible stream). No allocation, no panic.
    ///
    /// # Returns
    /// `false` (and `out` untouched) when `k` is out of range or `out.len() != dof()`; the
    /// caller then falls back to uniform sampling.
    ///
    /// # Example
    /// ```
    /// use foliated::gmm::{Component, ComponentId, FitMeta, Gmm};
    /// use rand::SeedableRng;
    /// let c = Component::new(1.0, vec![1.0, 2.0], vec![0.01, 0.0, 0.0, 0.01]).unwrap();
    /// let g = Gmm::new("r", vec!["a".into(), "b".into()], vec![c], vec![], FitMeta::default()).unwrap();
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    /// let mut q = [0.0; 2];
    /// assert!(g.sample_into(ComponentId(0), &mut rng, &mut q));
    /// assert!((q[0] - 1.0).abs() < 1.0);
    /// ```
    pub fn sample_into<R: Rng + ?Sized>(
        &self,
        k: ComponentId,
        rng: &mut R,
        out: &mut [f64],
    ) -> bool {
        match self.components.get(k.0) {
            Some(c) => c.sample_into(rng, out),
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn rejects_bad_lengths_and_ids() {
        let c = Component::new(1.0, vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0]).unwrap();
        let g = Gmm::new(
            "r",
            vec!["a".into(), "b".into()],
            vec![c],
            vec![],
            super::super::FitMeta::default(),
        )
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut out = [7.0; 3];
        assert!(!g.sample_into(ComponentId(0), &mut rng, &mut out));
        assert_eq!(out, [7.0; 3]);
        let mut out = [7.0; 2];
        assert!(!g.sample_into(ComponentId(1), &mut rng, &mut out));
        assert!(g.sample_into(ComponentId(0), &mut rng, &mut out));
    }
}
