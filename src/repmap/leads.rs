//! Leads: the cheapest node sequence from the start node to the goal node (paper Sec. V-A.2,
//! Fig. 8), cut into motion tasks at intersection edges.

use super::graph::{Edge, NodeId, TaskEdge, TaskGraph};
use super::weights::{NodeWeights, RepMapParams};
use crate::search::{shortest_paths, Paths, Search, Stop};

/// One step of a lead: a node and the intersection crossed to reach it (if any).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeadStep {
    /// Node id.
    pub node: NodeId,
    /// Intersection crossed from the previous node.
    pub via: Option<usize>,
}

/// Weighted shortest paths from `source` over the task graph ([`shortest_paths`]). Edge cost =
/// w(u) + w(v) + the edge's base cost (an intersection's with its
/// [charged](NodeWeights::crossing) extra), the same in both directions, so the distances from a
/// goal are the distances to it. Nodes with `allowed(n) == false` are skipped; the search may stop
/// early ([`Stop`]).
pub type ShortestPaths = Paths<Edge>;

impl ShortestPaths {
    /// Runs the search.
    ///
    /// # Complexity
    /// O((|V| + |E|) log |V|) with |V| = manifolds × components; no weights are copied.
    pub fn new(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: NodeId,
        allowed: &dyn Fn(NodeId) -> bool,
        stop: Option<NodeId>,
    ) -> ShortestPaths {
        ShortestPaths::new_reusing(g, w, p, source, allowed, stop, Paths::empty())
    }

    /// [`ShortestPaths::new`] crossing only the intersections `x` with `crossable(x)`.
    pub fn crossing(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: NodeId,
        allowed: &dyn Fn(NodeId) -> bool,
        crossable: &dyn Fn(usize) -> bool,
        stop: Stop<'_>,
    ) -> ShortestPaths {
        ShortestPaths::toward(g, w, p, source, allowed, crossable, &[], stop)
    }

    /// [`ShortestPaths::crossing`] settling nodes in the order of distance + `h` (A*), `h` given
    /// per piece (node / k; empty = 0 everywhere; ∞ = never entered). With `h`
    /// consistent (|h(a) − h(b)| ≤ the cost of every edge a–b), every settled node's distance is
    /// exact, as without it; a node is settled earlier the nearer its manifold to where `h`
    /// points, so a search for one target settles fewer nodes.
    #[allow(clippy::too_many_arguments)]
    pub fn toward(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: NodeId,
        allowed: &dyn Fn(NodeId) -> bool,
        crossable: &dyn Fn(usize) -> bool,
        h: &[f64],
        stop: Stop<'_>,
    ) -> ShortestPaths {
        let spare = Paths::empty();
        let none = NodeHeuristic::none();
        ShortestPaths::toward_reusing(g, w, p, source, allowed, crossable, h, &none, stop, spare)
    }

    /// [`ShortestPaths::new`] in the storage of `spare` ([`crate::search::shortest_paths_reusing`]).
    pub fn new_reusing(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: NodeId,
        allowed: &dyn Fn(NodeId) -> bool,
        stop: Option<NodeId>,
        spare: ShortestPaths,
    ) -> ShortestPaths {
        let stop = stop.map_or(Stop::Never, |t| Stop::At(t.0));
        let none = NodeHeuristic::none();
        ShortestPaths::toward_reusing(g, w, p, source, allowed, &|_| true, &[], &none, stop, spare)
    }

    /// [`ShortestPaths::toward`] in the storage of `spare` ([`crate::search::shortest_paths_reusing`]), the
    /// heuristic given per node on one manifold's nodes (`h_nodes`, in place of `h` of their
    /// pieces; [`NodeHeuristic::none`]: none), with the same condition of consistency.
    #[allow(clippy::too_many_arguments)]
    pub fn toward_reusing(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: NodeId,
        allowed: &dyn Fn(NodeId) -> bool,
        crossable: &dyn Fn(usize) -> bool,
        h: &[f64],
        h_nodes: &NodeHeuristic,
        stop: Stop<'_>,
        spare: ShortestPaths,
    ) -> ShortestPaths {
        // The loop of `shortest_paths_reusing` with the task graph's edges listed in place
        // (`TaskGraph::edges_of`'s order, so the same paths): a settled node's piece, heuristic and
        // d + w(u) are found once for all its edges, not per edge. Edge cost
        // d + w(u) + w(v) + base, summed in that order.
        let k = g.k.max(1);
        let hp = |piece: usize| h.get(piece).copied().unwrap_or(0.0);
        let hn = |v: usize| h_nodes.get(v).unwrap_or_else(|| hp(v / k));
        let mut search = Search::start(spare, g.len(), source.0, hn(source.0));
        let mut stop = stop;
        while let Some((u, d)) = search.next(&mut stop) {
            let (piece, c) = (u / k, u % k);
            let base = piece * k;
            let du = d + w.get(NodeId(u));
            let node = NodeId(u);
            // A piece's nodes share its heuristic unless they have their own.
            let (covered, hu) = (h_nodes.covers(u), hp(piece));
            for &(c2, distance) in &g.components[c] {
                let v = NodeId(base + c2.0);
                if allowed(v) {
                    let nd = du + w.get(v) + p.within_cost;
                    let hv = if covered { hn(v.0) } else { hu };
                    search.reach(u, v.0, nd, hv, Edge::Component { distance });
                }
            }
            let mi = g.piece_manifold[piece];
            for other in (g.first_piece[mi]..g.first_piece[mi + 1]).filter(|&o| o != piece) {
                let v = NodeId(other * k + c);
                if allowed(v) {
                    let nd = du + w.get(v) + p.branch_cost;
                    search.reach(u, v.0, nd, hn(v.0), Edge::Branch);
                }
            }
            for &(v, index) in g.crossings_of(node) {
                if allowed(v) && crossable(index) {
                    let nd = du + w.get(v) + (p.intersection_cost + w.crossing(index));
                    search.reach(u, v.0, nd, hn(v.0), Edge::Intersection { index });
                }
            }
        }
        search.finish()
    }

    /// The steps from the source to `target` (source first), or `None` when not reached.
    pub fn steps_to(&self, target: NodeId) -> Option<Vec<LeadStep>> {
        let path = self.path_to(target.0)?;
        Some(
            path.into_iter()
                .map(|(node, e)| LeadStep {
                    node: NodeId(node),
                    via: match e {
                        Some(Edge::Intersection { index }) => Some(index),
                        _ => None,
                    },
                })
                .collect(),
        )
    }
}

/// A search's heuristic on a range of consecutive nodes (one manifold's, [`TaskGraph::manifold_nodes`]),
/// one value per node ([`ShortestPaths::toward_reusing`]); elsewhere the per-piece one.
#[derive(Debug, Clone, Default)]
pub struct NodeHeuristic {
    /// The first node covered.
    first: usize,
    /// The values, node `first + i` at `i`.
    values: Vec<f64>,
}

impl NodeHeuristic {
    /// No node covered.
    pub fn none() -> NodeHeuristic {
        NodeHeuristic::default()
    }

    /// `values[i]` for node `first + i`.
    pub fn new(first: usize, values: Vec<f64>) -> NodeHeuristic {
        NodeHeuristic { first, values }
    }

    /// Whether node `v` has its own value.
    #[inline]
    pub fn covers(&self, v: usize) -> bool {
        v.wrapping_sub(self.first) < self.values.len()
    }

    /// Node `v`'s value, if covered.
    #[inline]
    pub fn get(&self, v: usize) -> Option<f64> {
        self.values.get(v.wrapping_sub(self.first)).copied()
    }
}

/// Cheapest lead from `start` to `goal`. Edge cost = w(u) + w(v) + the edge's base cost.
/// Nodes with `allowed(n) == false` are skipped (dynamic sub-roadmap).
///
/// # Complexity
/// O((|V| + |E|) log |V|) with |V| = manifolds × components; no weights are copied.
pub fn shortest_lead(
    g: &TaskGraph,
    w: &NodeWeights,
    p: &RepMapParams,
    start: NodeId,
    goal: NodeId,
    allowed: &dyn Fn(NodeId) -> bool,
) -> Option<(f64, Vec<LeadStep>)> {
    let paths = ShortestPaths::new(g, w, p, start, allowed, Some(goal));
    let steps = paths.steps_to(goal)?;
    Some((paths.dist[goal.0], steps))
}

/// Shortest distances from `source` over the graph with edge length ‖μ_i − μ_j‖ (0 across
/// intersections and between the pieces of a manifold): the Distance() of the dynamic roadmap's
/// heuristic (Sec. V-C), the same as [`distances_over_nodes`] but searched over the
/// intersections alone. Inside a manifold every piece is a copy of the GMM roadmap, its pieces
/// joined at every component for free, so a node's distance is the least, over the intersection
/// sides in its manifold (and the source, when there), of that side's distance plus the roadmap
/// distance from its component ([`TaskGraph::component_distances`]); the sides' distances come
/// from a Dijkstra search whose steps are the crossings (length 0) and the moves between two
/// sides in one manifold. Its graph is implicit (every pair of sides in a manifold is an edge),
/// hence its own loop rather than [`shortest_paths`], which walks stored edges.
///
/// # Complexity
/// O(Σ_m P_m² log P + P·K + |V|) for P intersection sides, P_m of them in manifold m, K
/// components and |V| nodes (the result), against O(|E| log |V|) for a search over every node;
/// plus, once per graph and component used, a search of the GMM roadmap.
pub fn distances(g: &TaskGraph, source: NodeId) -> Vec<f64> {
    use crate::search::Item;
    use std::collections::BinaryHeap;
    if g.is_empty() {
        return Vec::new();
    }
    let (k, nx) = (g.k, g.intersection_pieces.len());
    // Side 2x + 0 of intersection x is its `a` side, 2x + 1 its `b` side; the source is side 2nx.
    let src = 2 * nx;
    let piece_of = |side: usize| match side {
        s if s == src => source.0 / k,
        s if s % 2 == 0 => g.intersection_pieces[s / 2].0,
        s => g.intersection_pieces[s / 2].1,
    };
    let component = |side: usize| match side {
        s if s == src => g.component_of(source),
        s => g.intersection_component[s / 2],
    };
    let mut sides: Vec<Vec<usize>> = vec![Vec::new(); g.manifolds];
    for side in 0..=src {
        sides[g.piece_manifold[piece_of(side)]].push(side);
    }
    let mut dist = vec![f64::INFINITY; src + 1];
    let mut heap = BinaryHeap::new();
    dist[src] = 0.0;
    heap.push(Item(0.0, src));
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        let row = g.component_distances(component(u));
        let crossing = (u != src).then_some(u ^ 1).map(|v| (v, d));
        let within = sides[g.piece_manifold[piece_of(u)]]
            .iter()
            .map(|&v| (v, d + row[component(v).0]));
        for (v, nd) in crossing.into_iter().chain(within) {
            if nd < dist[v] {
                dist[v] = nd;
                heap.push(Item(nd, v));
            }
        }
    }
    let mut out = vec![f64::INFINITY; g.len()];
    let mut best = vec![f64::INFINITY; k];
    for (mi, list) in sides.iter().enumerate() {
        best.fill(f64::INFINITY);
        for &side in list.iter().filter(|&&s| dist[s].is_finite()) {
            let row = g.component_distances(component(side));
            for (b, r) in best.iter_mut().zip(row) {
                *b = b.min(dist[side] + r);
            }
        }
        for nodes in out[g.first_piece[mi] * k..g.first_piece[mi + 1] * k].chunks_mut(k) {
            nodes.copy_from_slice(&best);
        }
    }
    out
}

/// [`distances`] by a search over every node of the graph: the definition, kept as the reference
/// the intersection search is checked against.
pub fn distances_over_nodes(g: &TaskGraph, source: NodeId) -> Vec<f64> {
    let relax = |d: f64, e: TaskEdge| {
        Some(match e.edge {
            Edge::Component { distance } => d + distance,
            Edge::Branch | Edge::Intersection { .. } => d + 0.0,
        })
    };
    shortest_paths(g, source, relax, &|_| 0.0, Stop::Never).dist
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gmm::ComponentId;
    use crate::repmap::weights::{apply_update, StageCounts};
    use rand::{Rng, SeedableRng};

    /// The lead search's own loop over the task graph ([`ShortestPaths::toward_reusing`]) gives
    /// the paths of the generic search ([`shortest_paths`] walking [`TaskGraph::edges_of`]) bit for
    /// bit: distances, and the path to every node, on Fetch slide_cup split by IK branch (branch
    /// edges), under Atlas weights from random Eq. 1 updates and β, charged crossings, a random
    /// sub-roadmap and crossable set, a per-piece heuristic with ∞ in it and a per-node one on a
    /// manifold ([`NodeHeuristic`]), both stops, and storage reused from searches of other
    /// extents.
    #[test]
    fn the_lead_search_loop_gives_the_generic_searchs_paths() {
        let robot = crate::world::Robot::resolve("fetch", None).unwrap();
        let source = crate::tasks::TaskSource::resolve("fetch", "slide_cup").unwrap();
        let (problem, _) = crate::tasks::load_problem(&robot, &source, 0, true).unwrap();
        let gmm = crate::data::load_gmm("fetch", None).unwrap();
        let g = TaskGraph::new(&problem, &gmm, true);
        assert!(g.pieces() > g.manifolds, "slide_cup is split by branch");
        let p = RepMapParams::for_robot("fetch");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut w = NodeWeights::new(g.len(), true);
        for _ in 0..60 {
            let x = &problem.intersections[rng.gen_range(0..problem.intersections.len())];
            let m = if rng.gen_bool(0.5) { x.a } else { x.b };
            let mut counts = || StageCounts {
                by_component: (0..8)
                    .map(|_| {
                        let n = [rng.gen_range(0..50), rng.gen_range(0..5), 0, 3, 1];
                        (ComponentId(rng.gen_range(0..g.k)), n)
                    })
                    .collect(),
            };
            let (before, after) = (counts(), counts());
            apply_update(&mut w, &g, &problem, m, &before, &after, &p, &|_| true);
            let n = NodeId(rng.gen_range(0..g.len()));
            w.set_beta(n, rng.gen_range(0.0..1.0));
            w.charge_crossing(rng.gen_range(0..problem.intersections.len()), 2.5);
        }
        let xs = problem.intersections.len();
        let mut spare = Paths::empty();
        for round in 0..24 {
            let src = NodeId(rng.gen_range(0..g.len()));
            let keep: Vec<bool> = (0..g.len())
                .map(|_| round % 3 == 0 || rng.gen_bool(0.8))
                .collect();
            let cross: Vec<bool> = (0..xs)
                .map(|_| round % 2 == 0 || rng.gen_bool(0.7))
                .collect();
            let mut h: Vec<f64> = match round % 4 {
                0 => Vec::new(),
                _ => (0..g.pieces())
                    .map(|_| match rng.gen_range(0..10) {
                        0 => f64::INFINITY,
                        r => r as f64 * 0.05,
                    })
                    .collect(),
            };
            if let Some(hs) = h.get_mut(src.0 / g.k) {
                *hs = 0.0; // a source that is never entered searches nothing
            }
            let target = rng.gen_range(0..g.len());
            let stop = || {
                if round % 5 == 1 {
                    Stop::At(target)
                } else {
                    Stop::Never
                }
            };
            let allowed = |n: NodeId| keep[n.0];
            let crossable = |x: usize| cross[x];
            // Every third round, a per-node heuristic on a random manifold's nodes (the source's
            // manifold on some), ∞ on some of them.
            let hn = if round % 3 == 2 {
                let mi = if round % 2 == 0 {
                    g.manifold_of(src)
                } else {
                    rng.gen_range(0..g.manifolds)
                };
                let nodes = g.manifold_nodes(mi);
                let first = nodes.iter().next().map_or(0, |n| n.0);
                let values = nodes
                    .iter()
                    .map(|n| match rng.gen_range(0..12) {
                        0 if n != src => f64::INFINITY,
                        r => r as f64 * 0.03,
                    })
                    .collect();
                NodeHeuristic::new(first, values)
            } else {
                NodeHeuristic::none()
            };
            let ours = ShortestPaths::toward_reusing(
                &g,
                &w,
                &p,
                src,
                &allowed,
                &crossable,
                &h,
                &hn,
                stop(),
                spare,
            );
            let relax = |d: f64, e: TaskEdge| {
                if !allowed(e.target) {
                    return None;
                }
                let base = match e.edge {
                    Edge::Component { .. } => p.within_cost,
                    Edge::Branch => p.branch_cost,
                    Edge::Intersection { index } if crossable(index) => {
                        p.intersection_cost + w.crossing(index)
                    }
                    Edge::Intersection { .. } => return None,
                };
                Some(d + w.get(e.source) + w.get(e.target) + base)
            };
            let hg = |v: usize| {
                hn.get(v)
                    .unwrap_or_else(|| h.get(v / g.k).copied().unwrap_or(0.0))
            };
            let theirs = shortest_paths(&g, src, relax, &hg, stop());
            let reached = theirs.dist.iter().filter(|d| d.is_finite()).count();
            assert!(reached > 1, "round {round}: the search went nowhere");
            for n in 0..g.len() {
                assert_eq!(
                    ours.dist[n].to_bits(),
                    theirs.dist[n].to_bits(),
                    "round {round}, node {n}"
                );
                assert_eq!(
                    ours.path_to(n),
                    theirs.path_to(n),
                    "round {round}, node {n}"
                );
            }
            spare = ours;
        }
    }
}
