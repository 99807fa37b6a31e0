//! The one shortest-path search of the planners: FoliatedRepMap's leads and goal searches
//! ([`crate::repmap::leads`]), the dynamic roadmap's distances, MTG's and ALEF's routes. Dijkstra,
//! or A* with a heuristic, over any graph with petgraph's visit traits ([`IntoEdges`] and
//! [`NodeIndexable`]), the cost of an edge given by a closure (petgraph style: the graph stores no
//! derived costs), with an early stop ([`Stop`]).
//!
//! Unlike `petgraph::algo::dijkstra` it keeps, per node, the edge that reached it (so the
//! cheapest path comes out with the intersections it crosses), settles nodes in a fixed order
//! (ties by node index, so a seed gives one lead), and may stop at a condition on the nodes
//! settled so far.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use petgraph::visit::{EdgeRef, IntoEdges, NodeIndexable};

/// A (cost, node index) entry of a search heap, ordered so that [`BinaryHeap`] pops the cheapest
/// first (ties by the smaller node index, so a search is deterministic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Item(pub f64, pub usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// Told of each node a search settles: (node index, key, distances, settled); `true` ends the
/// search ([`Stop::When`]).
pub type OnSettle<'a> = dyn FnMut(usize, f64, &[f64], &[bool]) -> bool + 'a;

/// When a shortest-path search may end before it has settled every node it can reach.
pub enum Stop<'a> {
    /// Settle every reachable node.
    Never,
    /// Once the node of this index is settled.
    At(usize),
    /// Asked at every node the search settles, before it is expanded: `f(node, key, dist,
    /// settled)`, with `key` the node's distance plus its heuristic (the distance without one:
    /// no later node has a smaller key), `dist` the distances so far (exact for the settled
    /// nodes, upper bounds or ∞ for the others) and `settled` which nodes are; `true` ends the
    /// search.
    When(&'a mut OnSettle<'a>),
}

/// The result of [`shortest_paths`]: the distance of every node from the source and, per node,
/// the edge (its weight) that reached it. Nodes are by index ([`NodeIndexable::to_index`]).
#[derive(Debug, Clone)]
pub struct Paths<E> {
    /// Distance of every node (∞ where not reached). Read-only by contract: a search given these
    /// paths as its spare clears only the nodes this search reached.
    pub dist: Vec<f64>,
    /// Per node: the previous node and the weight of the edge from it.
    prev: Vec<Option<(u32, E)>>,
    /// Per node: settled by the search.
    settled: Vec<bool>,
    /// The nodes the search reached (finite distance), each once.
    touched: Vec<u32>,
    /// The source's index.
    source: usize,
}

impl<E> Paths<E> {
    /// No paths, no storage: what [`shortest_paths_reusing`] is given when there is nothing to
    /// reuse.
    pub fn empty() -> Paths<E> {
        Paths {
            dist: Vec::new(),
            prev: Vec::new(),
            settled: Vec::new(),
            touched: Vec::new(),
            source: 0,
        }
    }
}

impl<E: Copy> Paths<E> {
    /// The source's index.
    pub fn source(&self) -> usize {
        self.source
    }

    /// The path from the source to `target` (source first): each node with the weight of the
    /// edge that reached it (`None` for the source); `None` when `target` was not reached.
    pub fn path_to(&self, target: usize) -> Option<Vec<(usize, Option<E>)>> {
        if !self.dist.get(target)?.is_finite() {
            return None;
        }
        let mut steps = Vec::new();
        let mut v = target;
        while v != self.source {
            let (u, e) = self.prev[v]?;
            steps.push((v, Some(e)));
            v = u as usize;
        }
        steps.push((self.source, None));
        steps.reverse();
        Some(steps)
    }
}

/// Shortest paths from `source`: Dijkstra, or A* when `h` is not 0.
///
/// - `relax(d, e)`: the distance through edge `e` of a path that reaches its source at distance
///   `d` (`d` plus the edge's cost, summed as the caller likes), or `None` when the search may
///   not take `e`. Costs must be ≥ 0.
/// - `h(v)`: the heuristic of the node of index `v` (0 for Dijkstra; ∞: never entered). With `h`
///   consistent (|h(a) − h(b)| ≤ the cost of every edge a–b) every settled node's distance is
///   exact, as without it; a node is settled earlier the smaller its heuristic.
/// - `stop`: when the search may end ([`Stop`]).
///
/// Nodes are settled in the order of distance + heuristic, ties by the smaller index; of two
/// edges giving a node the same distance, the first one relaxed stays.
///
/// # Complexity
/// O((|V| + |E|) log |V|) time, O(|V|) memory (|V| = [`NodeIndexable::node_bound`]).
pub fn shortest_paths<G, F>(
    g: G,
    source: G::NodeId,
    relax: F,
    h: &dyn Fn(usize) -> f64,
    stop: Stop<'_>,
) -> Paths<G::EdgeWeight>
where
    G: IntoEdges + NodeIndexable,
    G::EdgeWeight: Copy,
    F: FnMut(f64, G::EdgeRef) -> Option<f64>,
{
    shortest_paths_reusing(g, source, relax, h, stop, Paths::empty())
}

/// [`shortest_paths`] in the storage of `spare`, the result of an earlier search (of any graph),
/// whose paths it replaces: a planner that searches a large graph many times keeps its arrays
/// instead of allocating (and the kernel zeroing) new ones for every search, and clears only the
/// nodes the earlier search reached, so a search that stays in a small part of a large graph
/// costs that part alone.
pub fn shortest_paths_reusing<G, F>(
    g: G,
    source: G::NodeId,
    mut relax: F,
    h: &dyn Fn(usize) -> f64,
    stop: Stop<'_>,
    spare: Paths<G::EdgeWeight>,
) -> Paths<G::EdgeWeight>
where
    G: IntoEdges + NodeIndexable,
    G::EdgeWeight: Copy,
    F: FnMut(f64, G::EdgeRef) -> Option<f64>,
{
    let s = g.to_index(source);
    let mut search = Search::start(spare, g.node_bound(), s, h(s));
    let mut stop = stop;
    while let Some((u, d)) = search.next(&mut stop) {
        for e in g.edges(g.from_index(u)) {
            let Some(nd) = relax(d, e) else {
                continue;
            };
            let v = g.to_index(e.target());
            search.reach(u, v, nd, h(v), *e.weight());
        }
    }
    search.finish()
}

/// The state of one [`shortest_paths`] search, for a caller that walks its graph's edges itself
/// (a graph whose edges it can list faster than through [`IntoEdges`]): [`Search::next`] settles
/// the next node, [`Search::reach`] offers a path to a node. The order of settling, the ties and
/// the stop are [`shortest_paths`]'s, so a caller that offers the same edges in the same order
/// gets the same paths.
pub struct Search<E> {
    paths: Paths<E>,
    heap: BinaryHeap<Item>,
    /// The nodes whose distance is finite, each once (what the next search must clear).
    touched: Vec<u32>,
}

impl<E: Copy> Search<E> {
    /// A search from node `s` (heuristic `hs`) over `n` nodes in the storage of `spare`.
    pub fn start(spare: Paths<E>, n: usize, s: usize, hs: f64) -> Search<E> {
        let Paths {
            mut dist,
            mut prev,
            mut settled,
            mut touched,
            ..
        } = spare;
        if dist.len() == n && prev.len() == n && settled.len() == n {
            for &i in &touched {
                let i = i as usize;
                dist[i] = f64::INFINITY;
                prev[i] = None;
                settled[i] = false;
            }
        } else {
            dist.clear();
            dist.resize(n, f64::INFINITY);
            prev.clear();
            prev.resize(n, None);
            settled.clear();
            settled.resize(n, false);
        }
        touched.clear();
        let mut heap = BinaryHeap::new();
        dist[s] = 0.0;
        touched.push(s as u32);
        heap.push(Item(hs, s));
        Search {
            paths: Paths {
                dist,
                prev,
                settled,
                touched: Vec::new(),
                source: s,
            },
            heap,
            touched,
        }
    }

    /// Settles the next node (the least distance + heuristic, ties by index) and returns it with
    /// its distance, or `None` when no node is left or `stop` says to end.
    #[inline]
    pub fn next(&mut self, stop: &mut Stop<'_>) -> Option<(usize, f64)> {
        let p = &mut self.paths;
        while let Some(Item(key, u)) = self.heap.pop() {
            if p.settled[u] {
                continue;
            }
            p.settled[u] = true;
            let done = match stop {
                Stop::Never => false,
                Stop::At(x) => *x == u,
                Stop::When(f) => f(u, key, &p.dist, &p.settled),
            };
            return (!done).then(|| (u, p.dist[u]));
        }
        None
    }

    /// Offers node `v` (heuristic `hv`) the distance `nd` through the edge `e` from `u`: kept when
    /// shorter than its distance so far and `hv` is finite.
    #[inline]
    pub fn reach(&mut self, u: usize, v: usize, nd: f64, hv: f64, e: E) {
        let p = &mut self.paths;
        if nd < p.dist[v] && hv.is_finite() {
            if p.dist[v] == f64::INFINITY {
                self.touched.push(v as u32);
            }
            p.dist[v] = nd;
            p.prev[v] = Some((u as u32, e));
            self.heap.push(Item(nd + hv, v));
        }
    }

    /// The paths found.
    pub fn finish(self) -> Paths<E> {
        let mut paths = self.paths;
        paths.touched = self.touched;
        paths
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use petgraph::graph::{NodeIndex, UnGraph};

    /// ```text
    ///   0 --1-- 1 --1-- 3
    ///    \             /
    ///     2 ----5-----/      (0-2: 1, 2-3: 5)
    /// ```
    fn diamond() -> UnGraph<(), f64> {
        UnGraph::from_edges([(0u32, 1, 1.0), (1, 3, 1.0), (0, 2, 1.0), (2, 3, 5.0)])
    }

    #[test]
    fn dijkstra_finds_the_cheapest_path_and_its_edges() {
        let g = diamond();
        let p = shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|_| 0.0,
            Stop::Never,
        );
        assert_eq!(p.dist, vec![0.0, 1.0, 1.0, 2.0]);
        let path = p.path_to(3).unwrap();
        assert_eq!(path, vec![(0, None), (1, Some(1.0)), (3, Some(1.0))]);
        // petgraph's own Dijkstra agrees.
        let theirs = petgraph::algo::dijkstra(&g, NodeIndex::new(0), None, |e| *e.weight());
        for (node, d) in theirs {
            assert_eq!(p.dist[node.index()], d);
        }
    }

    #[test]
    fn refused_edges_and_infinite_heuristics_are_never_taken() {
        let g = diamond();
        // Without the edge 1-3 the path goes round through 2.
        let p = shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| {
                let (a, b) = (e.source().index(), e.target().index());
                (a.min(b), a.max(b)).ne(&(1, 3)).then(|| d + e.weight())
            },
            &|_| 0.0,
            Stop::Never,
        );
        assert_eq!(p.dist[3], 6.0);
        // A node with an infinite heuristic is not entered.
        let p = shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|v| if v == 1 { f64::INFINITY } else { 0.0 },
            Stop::Never,
        );
        assert!(p.dist[1].is_infinite());
        assert_eq!(p.dist[3], 6.0);
        assert!(p.path_to(1).is_none());
    }

    #[test]
    fn a_search_stops_where_it_is_told() {
        let g = diamond();
        // Stopped once node 1 is settled, before it is expanded: node 2 was reached from 0, node 3
        // not at all.
        let p = shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|_| 0.0,
            Stop::At(1),
        );
        assert_eq!(p.dist[1], 1.0);
        assert_eq!(p.dist[2], 1.0);
        assert!(p.dist[3].is_infinite());
        // A condition sees the distances so far.
        let mut seen = Vec::new();
        let mut until = |v: usize, key: f64, dist: &[f64], settled: &[bool]| {
            seen.push((v, key));
            assert!(settled[v] && dist[v] == key);
            v == 2
        };
        shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|_| 0.0,
            Stop::When(&mut until),
        );
        // Ties by index: 1 before 2.
        assert_eq!(seen, vec![(0, 0.0), (1, 1.0), (2, 1.0)]);
    }

    /// A search in the storage of an earlier one (of a larger graph, stopped early, with a
    /// refused edge) gives what a fresh search gives: nothing of the old paths is left.
    #[test]
    fn a_search_reusing_storage_gives_the_fresh_result() {
        let g = diamond();
        let big = UnGraph::<(), f64>::from_edges((0u32..9).map(|i| (i, i + 1, 0.5)));
        // It settles nodes 0 to 4: a stale `settled` would stop the new search at once.
        let old = shortest_paths(
            &big,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|_| 0.0,
            Stop::At(4),
        );
        let relax = |d: f64, e: petgraph::graph::EdgeReference<'_, f64>| {
            (e.target().index() != 1).then(|| d + e.weight())
        };
        let fresh = shortest_paths(&g, NodeIndex::new(0), relax, &|_| 0.0, Stop::Never);
        let reused =
            shortest_paths_reusing(&g, NodeIndex::new(0), relax, &|_| 0.0, Stop::Never, old);
        assert_eq!(reused.dist, fresh.dist);
        assert_eq!(reused.source(), fresh.source());
        for v in 0..4 {
            assert_eq!(reused.path_to(v), fresh.path_to(v), "node {v}");
        }
        assert!(reused.path_to(1).is_none());
    }

    #[test]
    fn a_consistent_heuristic_keeps_the_distances_exact() {
        let g = diamond();
        // h = the true distance to 3 (consistent): node 2 (key 1 + 3) is settled after 3 (key 2).
        let to3 = [2.0, 1.0, 3.0, 0.0];
        let mut order = Vec::new();
        let mut record = |v: usize, _: f64, _: &[f64], _: &[bool]| {
            order.push(v);
            false
        };
        let p = shortest_paths(
            &g,
            NodeIndex::new(0),
            |d, e| Some(d + e.weight()),
            &|v| to3[v],
            Stop::When(&mut record),
        );
        assert_eq!(p.dist, vec![0.0, 1.0, 1.0, 2.0]);
        assert_eq!(order, vec![0, 1, 3, 2]);
    }
}
