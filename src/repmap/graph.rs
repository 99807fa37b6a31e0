//! The FoliatedRepMap graph (paper Sec. V-A.1(b), Fig. 7): one copy of the GMM roadmap per
//! manifold — implicit, never materialised — joined by the problem's intersections.
//!
//! Node ids are dense: `node = piece × K + component`. A **piece** is a manifold, or, with the IK
//! branches of the intersections used ([`TaskGraph::new`] `split_branches`), the part of a
//! constrained manifold that one branch of its intersections lies on: intersections on different
//! branches of a thin manifold are, as the generator found them, in different connected pieces
//! of it (`Problem::joined_in`), so the roadmap joins them through other manifolds, or across at
//! a cost ([`Edge::Branch`]). Pieces
//! are numbered manifold by manifold, manifolds foliation by foliation. Component edges are
//! stored once and shared by every piece; only the intersection edges are stored per node that
//! has one.

use std::collections::{HashMap, HashSet};
use std::sync::OnceLock;

use petgraph::graph::{NodeIndex, UnGraph};

use petgraph::visit::{
    Data, EdgeRef, GraphBase, IntoEdgeReferences, IntoEdges, IntoNeighbors, NodeCount,
    NodeIndexable, Visitable,
};

use crate::foliation::{FoliationId, ManifoldId, Problem};
use crate::gmm::{ComponentId, Gmm};
use crate::search::{shortest_paths, Stop};

/// The paper's node ⟨Ξ, θ, d⟩, the identity of a node across graphs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeKey {
    /// Manifold ⟨Ξ, θ⟩.
    pub manifold: ManifoldId,
    /// GMM component d.
    pub component: ComponentId,
}

/// A node of one [`TaskGraph`] by its dense number, `piece × K + component` (module
/// documentation): what the searches, the weights and the atlases are indexed by. Across graphs
/// (another GMM, another split) a node is known by its [`NodeKey`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub usize);

/// Consecutive nodes of a [`TaskGraph`]: the nodes of one manifold, all its pieces
/// ([`TaskGraph::manifold_nodes`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeRange(std::ops::Range<usize>);

impl NodeRange {
    /// Whether `n` is one of them.
    pub fn contains(&self, n: NodeId) -> bool {
        self.0.contains(&n.0)
    }

    /// The nodes, in order.
    pub fn iter(&self) -> impl Iterator<Item = NodeId> {
        self.0.clone().map(NodeId)
    }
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
    /// First piece of each manifold (by manifold number), and the number of pieces last.
    pub first_piece: Vec<usize>,
    /// The manifold number of each piece.
    pub piece_manifold: Vec<usize>,
    /// Per intersection: its piece on side `a` and on side `b`.
    pub intersection_pieces: Vec<(usize, usize)>,
    /// GMM roadmap: neighbours of each component (by component number) with ‖μ_i − μ_j‖.
    pub components: Vec<Vec<(ComponentId, f64)>>,
    /// Intersection edges: node → (node on the other side, intersection index). Read-only after
    /// [`TaskGraph::new`]: [`TaskGraph::crossings_of`] asks a bit per node built from it first.
    pub crossings: HashMap<NodeId, Vec<(NodeId, usize)>>,
    /// One bit per node: whether it has an entry in `crossings` (most nodes have none; the
    /// searches ask every node they settle).
    crossing_bits: Vec<u64>,
    /// Component of each intersection's configuration.
    pub intersection_component: Vec<ComponentId>,
    /// The GMM roadmap alone: K nodes, its edges with length ‖μ_i − μ_j‖
    /// ([`TaskGraph::component_distances`]).
    roadmap: UnGraph<(), f64>,
    /// The rows of [`TaskGraph::component_distances`], each computed on first use.
    component_rows: Vec<OnceLock<Vec<f64>>>,
}

impl TaskGraph {
    /// Builds the graph: O(|intersections| + |GMM edges|), no per-manifold copy. With
    /// `split_branches`, a constrained manifold whose intersections all carry an IK branch is one
    /// piece per branch (module documentation), unless its foliation holds a start or goal of the
    /// problem's pairs (an endpoint is on no branch); otherwise every manifold is one piece.
    pub fn new(problem: &Problem, gmm: &Gmm, split_branches: bool) -> TaskGraph {
        let k = gmm.components.len();
        let mut offsets = Vec::with_capacity(problem.foliations.len());
        let mut n = 0;
        for f in &problem.foliations {
            offsets.push(n);
            n += f.len();
        }
        let mut components = vec![Vec::new(); k];
        for e in &gmm.edges {
            components[e.a.0].push((e.b, e.mean_distance));
            components[e.b.0].push((e.a, e.mean_distance));
        }
        let index = |m: ManifoldId| offsets[m.foliation.0] + m.co_parameter;
        // The branches of each manifold's intersections (None: not split).
        let mut branches: Vec<Option<Vec<u32>>> = vec![Some(Vec::new()); n];
        let endpoint_foliations: Vec<usize> = problem
            .start_goal
            .iter()
            .flat_map(|(s, g)| [s.manifold.foliation.0, g.manifold.foliation.0])
            .collect();
        for (fi, f) in problem.foliations.iter().enumerate() {
            if !split_branches || f.tolerance.is_none() || endpoint_foliations.contains(&fi) {
                for c in 0..f.len() {
                    branches[offsets[fi] + c] = None;
                }
            }
        }
        for x in &problem.intersections {
            for m in [x.a, x.b] {
                let slot = &mut branches[index(m)];
                match (slot.as_mut(), x.branch) {
                    (Some(list), Some(b)) => list.push(b),
                    (Some(_), None) => *slot = None,
                    (None, _) => {}
                }
            }
        }
        for list in branches.iter_mut().flatten() {
            list.sort_unstable();
            list.dedup();
        }
        let mut first_piece = Vec::with_capacity(n + 1);
        let mut piece_manifold = Vec::new();
        for (mi, b) in branches.iter().enumerate() {
            first_piece.push(piece_manifold.len());
            let count = b.as_ref().map_or(1, |l| l.len().max(1));
            piece_manifold.extend(std::iter::repeat_n(mi, count));
        }
        first_piece.push(piece_manifold.len());
        let piece_of = |m: ManifoldId, branch: Option<u32>| {
            let mi = index(m);
            let local = match (&branches[mi], branch) {
                (Some(list), Some(b)) => list.binary_search(&b).unwrap_or(0),
                _ => 0,
            };
            first_piece[mi] + local
        };
        let intersection_pieces: Vec<(usize, usize)> = problem
            .intersections
            .iter()
            .map(|x| (piece_of(x.a, x.branch), piece_of(x.b, x.branch)))
            .collect();
        let mut g = TaskGraph {
            k,
            offsets,
            manifolds: n,
            first_piece,
            piece_manifold,
            intersection_pieces,
            components,
            crossings: HashMap::new(),
            crossing_bits: Vec::new(),
            intersection_component: Vec::new(),
            roadmap: UnGraph::from_edges(
                gmm.edges
                    .iter()
                    .map(|e| (e.a.0 as u32, e.b.0 as u32, e.mean_distance)),
            ),
            component_rows: (0..k).map(|_| OnceLock::new()).collect(),
        };
        for (i, x) in problem.intersections.iter().enumerate() {
            let d = gmm.try_predict(&x.q).unwrap_or(ComponentId(0));
            g.intersection_component.push(d);
            let (pa, pb) = g.intersection_pieces[i];
            let (a, b) = (NodeId(pa * k + d.0), NodeId(pb * k + d.0));
            g.crossings.entry(a).or_default().push((b, i));
            g.crossings.entry(b).or_default().push((a, i));
        }
        g.crossing_bits = vec![0; g.len().div_ceil(64)];
        for n in g.crossings.keys() {
            g.crossing_bits[n.0 / 64] |= 1 << (n.0 % 64);
        }
        g
    }

    /// The intersection edges of `node`: (node on the other side, intersection index), in the
    /// order the intersections are numbered.
    pub fn crossings_of(&self, node: NodeId) -> &[(NodeId, usize)] {
        let bit = self
            .crossing_bits
            .get(node.0 / 64)
            .map_or(0, |b| b >> (node.0 % 64) & 1);
        if bit == 0 {
            return &[];
        }
        self.crossings.get(&node).map_or(&[][..], Vec::as_slice)
    }

    /// Number of nodes (pieces × K).
    pub fn len(&self) -> usize {
        self.pieces() * self.k
    }

    /// Number of pieces (manifolds, or branches of them).
    pub fn pieces(&self) -> usize {
        self.piece_manifold.len()
    }

    /// The pieces of manifold `m`.
    pub fn pieces_of(&self, m: ManifoldId) -> std::ops::Range<usize> {
        let mi = self.manifold_index(m);
        self.first_piece[mi]..self.first_piece[mi + 1]
    }

    /// The node ⟨m, d⟩ in every piece of `m`.
    pub fn nodes(&self, m: ManifoldId, d: ComponentId) -> impl Iterator<Item = NodeId> + '_ {
        let k = self.k;
        self.pieces_of(m).map(move |p| NodeId(p * k + d.0))
    }

    /// The node of intersection `x` on its side in manifold `m` (one of its two manifolds).
    pub fn intersection_node(&self, x: usize, m: ManifoldId) -> NodeId {
        let (pa, pb) = self.intersection_pieces[x];
        let piece = if self.piece_manifold[pa] == self.manifold_index(m) {
            pa
        } else {
            pb
        };
        NodeId(piece * self.k + self.intersection_component[x].0)
    }

    /// Shortest distances over the GMM roadmap (edge length ‖μ_i − μ_j‖) from component `c` to
    /// every component (∞ where the roadmap does not reach): the distances between two nodes of
    /// one piece, the same in every piece of every manifold. Computed once per component, on first
    /// use, and kept (K² numbers at most: 14 MB at K = 1310).
    pub fn component_distances(&self, c: ComponentId) -> &[f64] {
        self.component_rows[c.0].get_or_init(|| {
            let k = self.k;
            let mut dist = if self.roadmap.node_count() > c.0 {
                let relax =
                    |d: f64, e: petgraph::graph::EdgeReference<'_, f64>| Some(d + e.weight());
                shortest_paths(
                    &self.roadmap,
                    NodeIndex::new(c.0),
                    relax,
                    &|_| 0.0,
                    Stop::Never,
                )
                .dist
            } else {
                Vec::new()
            };
            // Components on no roadmap edge are not nodes of `roadmap` (from_edges adds up to the
            // largest index only): unreachable, but for `c` itself.
            dist.resize(k, f64::INFINITY);
            dist[c.0] = 0.0;
            dist
        })
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Dense number of a manifold.
    pub fn manifold_index(&self, m: ManifoldId) -> usize {
        self.offsets[m.foliation.0] + m.co_parameter
    }

    /// Node id of ⟨m, d⟩ in the first piece of `m` (its only one unless split): the key under
    /// which what is learnt of ⟨m, d⟩ for all its pieces is kept (atlases, sample counts).
    pub fn node(&self, m: ManifoldId, d: ComponentId) -> NodeId {
        NodeId(self.first_piece[self.manifold_index(m)] * self.k + d.0)
    }

    /// The component d of a node ⟨Ξ, θ, d⟩.
    pub fn component_of(&self, node: NodeId) -> ComponentId {
        ComponentId(node.0 % self.k)
    }

    /// The key of a node id.
    pub fn key(&self, node: NodeId) -> NodeKey {
        let (gm, d) = (
            self.piece_manifold[node.0 / self.k],
            self.component_of(node),
        );
        let f = self.offsets.partition_point(|&o| o <= gm) - 1;
        NodeKey {
            manifold: ManifoldId {
                foliation: FoliationId(f),
                co_parameter: gm - self.offsets[f],
            },
            component: d,
        }
    }

    /// The nodes of manifold number `mi`, all its pieces (contiguous).
    pub fn manifold_nodes(&self, mi: usize) -> NodeRange {
        NodeRange(self.first_piece[mi] * self.k..self.first_piece[mi + 1] * self.k)
    }

    /// The manifold number of a node.
    pub fn manifold_of(&self, node: NodeId) -> usize {
        self.piece_manifold[node.0 / self.k]
    }

    /// The edges of `node` ([`Edges`]).
    pub fn edges_of(&self, node: NodeId) -> Edges<'_> {
        let (piece, d) = (node.0 / self.k, node.0 % self.k);
        let mi = self.piece_manifold[piece];
        Edges {
            node,
            base: node.0 - d,
            k: self.k,
            d,
            components: self.components[d].iter(),
            piece,
            pieces: self.first_piece[mi]..self.first_piece[mi + 1],
            crossings: self.crossings_of(node).iter(),
        }
    }
}

/// An edge of the [`TaskGraph`] from one of its nodes ([`petgraph::visit::EdgeRef`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskEdge {
    /// The node it leaves.
    pub source: NodeId,
    /// The node it reaches.
    pub target: NodeId,
    /// What kind of edge.
    pub edge: Edge,
}

impl EdgeRef for TaskEdge {
    type NodeId = NodeId;
    type EdgeId = TaskEdge;
    type Weight = Edge;
    fn source(&self) -> NodeId {
        self.source
    }
    fn target(&self) -> NodeId {
        self.target
    }
    fn weight(&self) -> &Edge {
        &self.edge
    }
    fn id(&self) -> TaskEdge {
        *self
    }
}

/// The edges of one node of a [`TaskGraph`], in a fixed order: its component's neighbours in its
/// piece ([`Edge::Component`]), the same component in the other pieces of its manifold
/// ([`Edge::Branch`]), and the far sides of its intersections ([`Edge::Intersection`]).
#[derive(Debug, Clone)]
pub struct Edges<'a> {
    node: NodeId,
    /// The number of the node of component 0 in this piece.
    base: usize,
    k: usize,
    d: usize,
    components: std::slice::Iter<'a, (ComponentId, f64)>,
    piece: usize,
    pieces: std::ops::Range<usize>,
    crossings: std::slice::Iter<'a, (NodeId, usize)>,
}

impl Iterator for Edges<'_> {
    type Item = TaskEdge;
    fn next(&mut self) -> Option<TaskEdge> {
        let (source, piece) = (self.node, self.piece);
        let at = |target, edge| TaskEdge {
            source,
            target,
            edge,
        };
        if let Some(&(d2, distance)) = self.components.next() {
            return Some(at(NodeId(self.base + d2.0), Edge::Component { distance }));
        }
        if let Some(p) = self.pieces.by_ref().find(|&p| p != piece) {
            return Some(at(NodeId(p * self.k + self.d), Edge::Branch));
        }
        let &(other, index) = self.crossings.next()?;
        Some(at(other, Edge::Intersection { index }))
    }
}

/// Every edge of a [`TaskGraph`], node by node, each in both directions
/// ([`petgraph::visit::IntoEdgeReferences`]).
#[derive(Debug, Clone)]
pub struct AllEdges<'a> {
    graph: &'a TaskGraph,
    next_node: usize,
    current: Option<Edges<'a>>,
}

impl Iterator for AllEdges<'_> {
    type Item = TaskEdge;
    fn next(&mut self) -> Option<TaskEdge> {
        loop {
            if let Some(e) = self.current.as_mut().and_then(Iterator::next) {
                return Some(e);
            }
            if self.next_node >= self.graph.len() {
                return None;
            }
            self.current = Some(self.graph.edges_of(NodeId(self.next_node)));
            self.next_node += 1;
        }
    }
}

// petgraph's visit traits: the implicit task graph is a graph petgraph's algorithms (and
// [`crate::search::shortest_paths`]) walk, node ids the dense numbers ([`NodeId`]), both
// directions of every edge listed (the graph is symmetric).
impl GraphBase for TaskGraph {
    type NodeId = NodeId;
    type EdgeId = TaskEdge;
}

impl Data for TaskGraph {
    type NodeWeight = ();
    type EdgeWeight = Edge;
}

impl NodeIndexable for TaskGraph {
    fn node_bound(&self) -> usize {
        self.len()
    }
    fn to_index(&self, a: NodeId) -> usize {
        a.0
    }
    fn from_index(&self, i: usize) -> NodeId {
        NodeId(i)
    }
}

impl NodeCount for TaskGraph {
    fn node_count(&self) -> usize {
        self.len()
    }
}

impl Visitable for TaskGraph {
    type Map = HashSet<NodeId>;
    fn visit_map(&self) -> HashSet<NodeId> {
        HashSet::new()
    }
    fn reset_map(&self, map: &mut HashSet<NodeId>) {
        map.clear();
    }
}

impl<'a> IntoNeighbors for &'a TaskGraph {
    type Neighbors = std::iter::Map<Edges<'a>, fn(TaskEdge) -> NodeId>;
    fn neighbors(self, a: NodeId) -> Self::Neighbors {
        self.edges_of(a).map(|e| e.target)
    }
}

impl<'a> IntoEdgeReferences for &'a TaskGraph {
    type EdgeRef = TaskEdge;
    type EdgeReferences = AllEdges<'a>;
    fn edge_references(self) -> AllEdges<'a> {
        AllEdges {
            graph: self,
            next_node: 0,
            current: None,
        }
    }
}

impl<'a> IntoEdges for &'a TaskGraph {
    type Edges = Edges<'a>;
    fn edges(self, a: NodeId) -> Edges<'a> {
        self.edges_of(a)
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
    /// Between two pieces of one manifold (two IK branches of its intersections), same
    /// component: the generator found no continuation of the arm between them, which is not
    /// proof that none exists, so the roadmap may still cross, at a cost
    /// ([`RepMapParams::branch_cost`](crate::repmap::RepMapParams::branch_cost)).
    Branch,
    /// An intersection between two manifolds (same component on both sides).
    Intersection {
        /// Index into the problem's intersections.
        index: usize,
    },
}
