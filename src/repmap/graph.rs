//! The FoliatedRepMap graph (paper Sec. V-A.1(b), Fig. 7): one copy of the GMM roadmap per
//! manifold — implicit, never materialised — joined by the problem's intersections.
//!
//! Node ids are dense: `node = manifold × K + component`, with manifolds numbered foliation by
//! foliation. Component edges are stored once and shared by every manifold; only the
//! intersection edges are stored per node that has one.

use std::collections::HashMap;

use crate::foliation::{FoliationId, ManifoldId, Problem};
use crate::gmm::Gmm;

/// The paper's node ⟨Ξ, θ, d⟩, the identity of a node across graphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeKey {
    /// Manifold ⟨Ξ, θ⟩.
    pub manifold: ManifoldId,
    /// GMM component d.
    pub component: usize,
}

/// The implicit task graph of one problem and one GMM.
#[derive(Debug, Clone)]
pub struct TaskGraph {
    /// Components K.
    pub k: usize,
    /// First manifold number of each foliation.
    pub offsets: Vec<usize>,
    /// Number of manifolds.
    pub manifolds: usize,
    /// GMM roadmap: neighbours of each component with ‖μ_i − μ_j‖.
    pub components: Vec<Vec<(usize, f64)>>,
    /// Intersection edges: node → (node on the other side, intersection index).
    pub crossings: HashMap<usize, Vec<(usize, usize)>>,
    /// Component of each intersection's configuration.
    pub intersection_component: Vec<usize>,
}

impl TaskGraph {
    /// Builds the graph: O(|intersections| + |GMM edges|), no per-manifold copy.
    pub fn new(problem: &Problem, gmm: &Gmm) -> TaskGraph {
        let k = gmm.components.len();
        let mut offsets = Vec::with_capacity(problem.foliations.len());
        let mut n = 0;
        for f in &problem.foliations {
            offsets.push(n);
            n += f.len();
        }
        let mut components = vec![Vec::new(); k];
        for e in &gmm.edges {
            components[e.a.0].push((e.b.0, e.mean_distance));
            components[e.b.0].push((e.a.0, e.mean_distance));
        }
        let mut g = TaskGraph {
            k,
            offsets,
            manifolds: n,
            components,
            crossings: HashMap::new(),
            intersection_component: Vec::new(),
        };
        for (i, x) in problem.intersections.iter().enumerate() {
            let d = gmm.try_predict(&x.q).map_or(0, |c| c.0);
            g.intersection_component.push(d);
            let (a, b) = (g.node(x.a, d), g.node(x.b, d));
            g.crossings.entry(a).or_default().push((b, i));
            g.crossings.entry(b).or_default().push((a, i));
        }
        g
    }

    /// Number of nodes (manifolds × K).
    pub fn len(&self) -> usize {
        self.manifolds * self.k
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Dense number of a manifold.
    pub fn manifold_index(&self, m: ManifoldId) -> usize {
        self.offsets[m.foliation.0] + m.co_parameter
    }

    /// Node id of ⟨m, d⟩.
    pub fn node(&self, m: ManifoldId, d: usize) -> usize {
        self.manifold_index(m) * self.k + d
    }

    /// The key of a node id.
    pub fn key(&self, node: usize) -> NodeKey {
        let (gm, d) = (node / self.k, node % self.k);
        let f = self.offsets.partition_point(|&o| o <= gm) - 1;
        NodeKey {
            manifold: ManifoldId {
                foliation: FoliationId(f),
                co_parameter: gm - self.offsets[f],
            },
            component: d,
        }
    }

    /// Calls `visit(neighbour, edge)` for every neighbour of `node`.
    pub fn for_each_neighbour(&self, node: usize, mut visit: impl FnMut(usize, Edge)) {
        let base = node - node % self.k;
        for &(d2, dist) in &self.components[node % self.k] {
            visit(base + d2, Edge::Component { distance: dist });
        }
        if let Some(list) = self.crossings.get(&node) {
            for &(other, x) in list {
                visit(other, Edge::Intersection { index: x });
            }
        }
    }
}

/// The kind of an edge of the task graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge {
    /// Between two components of the same manifold (GMM roadmap edge).
    Component {
        /// ‖μ_i − μ_j‖.
        distance: f64,
    },
    /// An intersection between two manifolds (same component on both sides).
    Intersection {
        /// Index into the problem's intersections.
        index: usize,
    },
}
