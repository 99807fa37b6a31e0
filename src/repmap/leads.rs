//! Leads: the cheapest node sequence from the start node to the goal node (paper Sec. V-A.2,
//! Fig. 8), cut into motion tasks at intersection edges.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::graph::{Edge, TaskGraph};
use super::weights::{NodeWeights, RepMapParams};

/// A (cost, node) entry of a Dijkstra heap, ordered so that `BinaryHeap` pops the cheapest
/// first (ties by node, so the search is deterministic).
#[derive(PartialEq)]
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

/// One step of a lead: a node and the intersection crossed to reach it (if any).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeadStep {
    /// Node id.
    pub node: usize,
    /// Intersection crossed from the previous node.
    pub via: Option<usize>,
}

/// Told of each node a search settles: (node, key, distances, settled); `true` ends the search
/// ([`Stop::When`]).
pub type OnSettle<'a> = dyn FnMut(usize, f64, &[f64], &[bool]) -> bool + 'a;

/// When a shortest-path search may end before it has settled every node it can reach.
pub enum Stop<'a> {
    /// Settle every reachable node.
    Never,
    /// Once this node is settled.
    At(usize),
    /// Asked at every node the search settles, before it is expanded: `f(node, key, dist,
    /// settled)`, with `key` the node's distance plus its heuristic (the distance without one:
    /// no later node has a smaller key), `dist` the distances so far (exact for the settled
    /// nodes, upper bounds or ∞ for the others) and `settled` which nodes are; `true` ends the
    /// search.
    When(&'a mut OnSettle<'a>),
}

/// Weighted shortest paths from `source` (Dijkstra). Edge cost = w(u) + w(v) + the edge's base
/// cost (an intersection's with its [charged](NodeWeights::crossing) extra), the same in both
/// directions, so the distances from a goal are the distances to it.
/// Nodes with `allowed(n) == false` are skipped; the search may stop early ([`Stop`]).
#[derive(Debug, Clone)]
pub struct ShortestPaths {
    /// Distance of every node (∞ where not reached).
    pub dist: Vec<f64>,
    /// Per node: (previous node, intersection crossed or `u32::MAX`).
    prev: Vec<(u32, u32)>,
    source: usize,
}

impl ShortestPaths {
    /// Runs the search.
    ///
    /// # Complexity
    /// O((|V| + |E|) log |V|) with |V| = manifolds × components; no weights are copied.
    pub fn new(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: usize,
        allowed: &dyn Fn(usize) -> bool,
        stop: Option<usize>,
    ) -> ShortestPaths {
        let stop = stop.map_or(Stop::Never, Stop::At);
        ShortestPaths::crossing(g, w, p, source, allowed, &|_| true, stop)
    }

    /// [`ShortestPaths::new`] crossing only the intersections `x` with `crossable(x)`.
    pub fn crossing(
        g: &TaskGraph,
        w: &NodeWeights,
        p: &RepMapParams,
        source: usize,
        allowed: &dyn Fn(usize) -> bool,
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
        source: usize,
        allowed: &dyn Fn(usize) -> bool,
        crossable: &dyn Fn(usize) -> bool,
        h: &[f64],
        stop: Stop<'_>,
    ) -> ShortestPaths {
        let n = g.len();
        let k = g.k.max(1);
        let h = |v: usize| h.get(v / k).copied().unwrap_or(0.0);
        let mut dist = vec![f64::INFINITY; n];
        let mut prev: Vec<(u32, u32)> = vec![(u32::MAX, u32::MAX); n];
        let mut settled = vec![false; n];
        let mut heap = BinaryHeap::new();
        let mut stop = stop;
        dist[source] = 0.0;
        heap.push(Item(h(source), source));
        while let Some(Item(key, u)) = heap.pop() {
            if settled[u] {
                continue;
            }
            settled[u] = true;
            let done = match &mut stop {
                Stop::Never => false,
                Stop::At(x) => *x == u,
                Stop::When(f) => f(u, key, &dist, &settled),
            };
            if done {
                break;
            }
            let d = dist[u];
            let wu = w.get(u);
            g.for_each_neighbour(u, |v, e| {
                if !allowed(v) {
                    return;
                }
                let (base, via) = match e {
                    Edge::Component { .. } => (p.within_cost, u32::MAX),
                    Edge::Branch => (p.branch_cost, u32::MAX),
                    Edge::Intersection { index } if crossable(index) => {
                        (p.intersection_cost + w.crossing(index), index as u32)
                    }
                    Edge::Intersection { .. } => return,
                };
                let nd = d + wu + w.get(v) + base;
                let hv = h(v);
                if nd < dist[v] && hv.is_finite() {
                    dist[v] = nd;
                    prev[v] = (u as u32, via);
                    heap.push(Item(nd + hv, v));
                }
            });
        }
        ShortestPaths { dist, prev, source }
    }

    /// The steps from the source to `target` (source first), or `None` when not reached.
    pub fn steps_to(&self, target: usize) -> Option<Vec<LeadStep>> {
        if !self.dist[target].is_finite() {
            return None;
        }
        let mut steps = Vec::new();
        let mut v = target;
        loop {
            let (u, via) = self.prev[v];
            steps.push(LeadStep {
                node: v,
                via: (via != u32::MAX).then_some(via as usize),
            });
            if v == self.source {
                break;
            }
            v = u as usize;
        }
        steps.reverse();
        Some(steps)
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
    start: usize,
    goal: usize,
    allowed: &dyn Fn(usize) -> bool,
) -> Option<(f64, Vec<LeadStep>)> {
    let paths = ShortestPaths::new(g, w, p, start, allowed, Some(goal));
    let steps = paths.steps_to(goal)?;
    Some((paths.dist[goal], steps))
}

/// Shortest distances from `source` over the graph with edge length ‖μ_i − μ_j‖ (0 across
/// intersections): the Distance() of the dynamic roadmap's heuristic (Sec. V-C).
pub fn distances(g: &TaskGraph, source: usize) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; g.len()];
    let mut heap = BinaryHeap::new();
    dist[source] = 0.0;
    heap.push(Item(0.0, source));
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        g.for_each_neighbour(u, |v, e| {
            let len = match e {
                Edge::Component { distance } => distance,
                Edge::Branch | Edge::Intersection { .. } => 0.0,
            };
            if d + len < dist[v] {
                dist[v] = d + len;
                heap.push(Item(d + len, v));
            }
        });
    }
    dist
}
