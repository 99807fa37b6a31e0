//! Roadmap edges from training paths (paper Sec. V-A.1(a): "we establish a connection
//! between two distributions if a self-collision-free trajectory across them directly
//! exists"), and connectivity of the resulting roadmap.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::{ComponentId, Edge, Gmm, GmmError};

/// Edges between the components visited by consecutive waypoints of `paths`.
///
/// # Behavior
/// Each waypoint is assigned with [`Gmm::predict`]; every consecutive pair predicted into
/// different components `a ≠ b` counts once for the undirected edge `{a, b}`. Returned edges
/// have `a < b`, are sorted by `(a, b)`, carry the number of crossings in `count` and
/// `mean_distance = ‖μ_a − μ_b‖`. Deterministic (prediction is parallel over paths, the
/// counting sequential in path order).
///
/// # Arguments
/// * `paths` – each path is a list of waypoints, each of `gmm.dof()` finite values.
///
/// # Returns
/// [`GmmError::Data`] naming the first waypoint (`paths[i][j]`) of the wrong length or with
/// a non-finite value.
///
/// # Example
/// ```
/// use foliated::gmm::{edges_from_paths, Component, ComponentId, FitMeta, Gmm};
/// let c = |x: f64| Component::new(0.5, vec![x], vec![1.0]).unwrap();
/// let g = Gmm::new("r", vec!["j".into()], vec![c(0.0), c(10.0)], vec![], FitMeta::default()).unwrap();
/// let e = edges_from_paths(&g, &[vec![vec![0.0], vec![4.0], vec![9.0]]]).unwrap();
/// assert_eq!((e[0].a, e[0].b, e[0].count), (ComponentId(0), ComponentId(1), 1));
/// ```
pub fn edges_from_paths(gmm: &Gmm, paths: &[Vec<Vec<f64>>]) -> Result<Vec<Edge>, GmmError> {
    let d = gmm.dof();
    for (i, p) in paths.iter().enumerate() {
        for (j, q) in p.iter().enumerate() {
            if q.len() != d {
                return Err(GmmError::Data {
                    context: "paths",
                    field: format!("paths[{i}][{j}]"),
                    expected: format!("{d} joint values"),
                    found: format!("{} values", q.len()),
                });
            }
            if let Some(c) = q.iter().position(|v| !v.is_finite()) {
                return Err(GmmError::Data {
                    context: "paths",
                    field: format!("paths[{i}][{j}][{c}]"),
                    expected: "a finite number".into(),
                    found: q[c].to_string(),
                });
            }
        }
    }
    let labels: Vec<Vec<ComponentId>> = paths
        .par_iter()
        .map(|p| p.iter().map(|q| gmm.predict(q)).collect())
        .collect();
    let mut counts: BTreeMap<(usize, usize), u64> = BTreeMap::new();
    for l in &labels {
        for w in l.windows(2) {
            let (x, y) = (w[0].0, w[1].0);
            if x != y {
                *counts.entry((x.min(y), x.max(y))).or_insert(0) += 1;
            }
        }
    }
    Ok(counts
        .into_iter()
        .map(|((a, b), count)| Edge {
            a: ComponentId(a),
            b: ComponentId(b),
            count,
            mean_distance: mean_distance(gmm, a, b),
        })
        .collect())
}

fn mean_distance(gmm: &Gmm, a: usize, b: usize) -> f64 {
    crate::joint_space::distance(&gmm.components[a].mean, &gmm.components[b].mean)
}

/// Number of connected components of the roadmap restricted to the components with
/// `weight > min_weight` (edges touching a lighter component are ignored).
///
/// # Returns
/// 0 when no component is heavy enough; 1 when the effective roadmap is connected.
///
/// # Complexity
/// O(K + |E|) with union-find.
pub fn connected_component_count(gmm: &Gmm, min_weight: f64) -> usize {
    let k = gmm.components.len();
    let keep: Vec<bool> = gmm
        .components
        .iter()
        .map(|c| c.weight > min_weight)
        .collect();
    let mut parent: Vec<usize> = (0..k).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for e in &gmm.edges {
        let (a, b) = (e.a.0, e.b.0);
        if a < k && b < k && keep[a] && keep[b] {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    (0..k)
        .filter(|&i| keep[i] && root(&mut parent, i) == i)
        .count()
}

/// Whether every component with `weight > min_weight` can reach every other through
/// [`Gmm::edges`] (see [`connected_component_count`]). `true` for an empty selection.
pub fn is_connected(gmm: &Gmm, min_weight: f64) -> bool {
    connected_component_count(gmm, min_weight) <= 1
}
