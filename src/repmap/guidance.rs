//! Guidance of a motion task: the Gaussians of its node sequence, and with the Atlas variant the
//! combined atlas and the sampling ratio β_result of paper Alg. 1 (BuildGuidance).

use std::collections::HashMap;

use super::graph::{NodeId, TaskGraph};
use super::weights::{NodeWeights, RepMapParams};
use crate::foliation::{ManifoldId, Problem};
use crate::gmm::{ComponentId, Gmm};
use crate::motion::{ChartSeed, GaussianComponent, Guidance};

/// Per-node atlases: chart origins (valid projected configurations) of node ⟨Ξ, θ, d⟩.
pub type Atlases = HashMap<NodeId, Vec<Vec<f64>>>;

/// The Gaussian of GMM component `d` as sampling guidance (μ + L z, no scaling).
pub fn gaussian(gmm: &Gmm, d: ComponentId) -> Option<GaussianComponent> {
    let c = gmm.component(d)?;
    Some(GaussianComponent {
        mean: c.mean.clone(),
        cholesky: c.cholesky().to_vec(),
    })
}

/// Softmax of `xs`.
pub fn softmax(xs: &[f64]) -> Vec<f64> {
    let m = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = xs.iter().map(|x| (x - m).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|x| x / s).collect()
}

/// Paper Alg. 1: the guidance of a motion task in manifold `m` whose node sequence has the
/// components `components`. Atlases of the same component in every co-parameter θ' of the
/// foliation with s(θ, θ') ≥ `p.atlas_similarity` are gathered, sorted by similarity (highest
/// first) and their chart origins added with weight s (Alg. 2 keeps only one chart per region;
/// OMPL's atlas does that when the charts are anchored); the start and every goal are charts of
/// weight 1.
/// β_result = Σ_i softmax(s)_i β_i (Alg. 1 lines 24-28), scaled by the fraction of the task's
/// nodes that have a related atlas. Without atlases (`atlases = None`) only the Gaussians are set.
#[allow(clippy::too_many_arguments)]
pub fn build_guidance(
    graph: &TaskGraph,
    problem: &Problem,
    gmm: &Gmm,
    weights: &NodeWeights,
    atlases: Option<&Atlases>,
    m: ManifoldId,
    components: &[ComponentId],
    start: &[f64],
    goals: &[&[f64]],
    p: &RepMapParams,
) -> Guidance {
    let mut g = Guidance::gaussians(
        components
            .iter()
            .filter_map(|d| gaussian(gmm, *d))
            .collect(),
        p.sample_ratio,
    );
    let Some(atlases) = atlases else { return g };
    let f = problem.foliation(m.foliation);
    let mut alpha: Vec<(f64, NodeId)> = Vec::new();
    let mut beta: Vec<(f64, f64)> = Vec::new();
    let mut with_atlas = 0;
    for d in components {
        let mut found = false;
        for (theta, s) in f.similarity.neighbours(m.co_parameter) {
            let node = graph.node(
                ManifoldId {
                    foliation: m.foliation,
                    co_parameter: theta,
                },
                *d,
            );
            if s >= p.atlas_similarity && atlases.get(&node).is_some_and(|a| !a.is_empty()) {
                alpha.push((s, node));
                beta.push((s, weights.beta(node)));
                found = true;
            }
        }
        with_atlas += found as usize;
    }
    alpha.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1))); // Alg. 1 line 17
    let mut charts: Vec<ChartSeed> = std::iter::once(start)
        .chain(goals.iter().copied())
        .map(|q| ChartSeed {
            origin: q.to_vec(),
            weight: 1.0,
        })
        .collect();
    'outer: for (s, node) in &alpha {
        for q in &atlases[node] {
            if charts.len() >= p.max_charts {
                break 'outer;
            }
            charts.push(ChartSeed {
                origin: q.clone(),
                weight: *s,
            });
        }
    }
    let sm = softmax(&beta.iter().map(|b| b.0).collect::<Vec<_>>());
    let beta_result: f64 = sm.iter().zip(&beta).map(|(w, b)| w * b.1).sum(); // Alg. 1 lines 24-28
    g.beta = if components.is_empty() {
        0.0
    } else {
        (beta_result * with_atlas as f64 / components.len() as f64).clamp(0.0, 1.0)
    };
    if alpha.is_empty() {
        g.beta = 0.0;
    }
    g.charts = charts;
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_sums_to_one_and_orders() {
        let s = softmax(&[1.0, 0.5, 0.3]);
        assert!((s.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(s[0] > s[1] && s[1] > s[2]);
        assert!((s[0] / s[1] - (0.5f64).exp()).abs() < 1e-12);
    }
}
