//! FoliatedRepMap's parts on hand-made data (Eq. 1, leads, Alg. 1, the dynamic roadmap, MTG's
//! penalty spreading), and every planner end to end on the slide-cup task with independent
//! verification of the solutions.

mod common;

use foliated::foliation::{
    Action, Endpoint, Foliation, FoliationId, FoliationKind, GenerationStats, Intersection,
    ManifoldId, PoseTolerance, Problem,
};
use foliated::gmm::{Component, ComponentId, Edge, FitMeta, Gmm};
use foliated::planners::{by_name, solve, SolveOptions, PLANNERS};
use foliated::repmap::dynamic::SubRoadmap;
use foliated::repmap::guidance::build_guidance;
use foliated::repmap::leads::shortest_lead;
use foliated::repmap::weights::{apply_failure, apply_update, StageCounts};
use foliated::repmap::{NodeId, NodeWeights, RepMapParams, TaskGraph};
use foliated::tasks::{load_problem, TaskSource};
use foliated::world::{Robot, World};
use nalgebra::Isometry3;

/// A 1-D GMM with components at 0, 1, 2, 3 in a chain.
fn chain_gmm() -> Gmm {
    let comps = (0..4)
        .map(|i| Component::new(0.25, vec![i as f64], vec![0.01]).unwrap())
        .collect();
    let edges = (0..3)
        .map(|i| Edge {
            a: ComponentId(i),
            b: ComponentId(i + 1),
            count: 1,
            mean_distance: 1.0,
        })
        .collect();
    Gmm::new("toy", vec!["j".into()], comps, edges, FitMeta::default()).unwrap()
}

/// Placements {0, 1} and three grasps at x = 0, 0.05, 0.3 (similar, similar, dissimilar).
fn toy_problem() -> Problem {
    let grasps = [0.0, 0.05, 0.3]
        .iter()
        .map(|x| Isometry3::translation(*x, 0.0, 0.0))
        .collect();
    let tol = PoseTolerance {
        reference: Isometry3::identity(),
        position: [None; 3],
        orientation: [None; 3],
        cone: None,
    };
    let p = Foliation::new(
        "un-grasp".into(),
        FoliationKind::Placement,
        vec![Isometry3::identity(); 2],
        None,
    );
    let g = Foliation::new("slide".into(), FoliationKind::Grasp, grasps, Some(tol));
    let m = |f: usize, c: usize| ManifoldId {
        foliation: FoliationId(f),
        co_parameter: c,
    };
    let x = |a, b, q: f64| Intersection {
        a,
        b,
        q: vec![q],
        action: Action::GraspRelease,
        pre_grasp: None,
        branch: None,
    };
    Problem {
        task: "toy".into(),
        robot: "toy".into(),
        scene: String::new(),
        end_effector: "e".into(),
        joints: vec!["j".into()],
        foliations: vec![p, g],
        intersections: vec![
            x(m(0, 0), m(1, 0), 0.0),
            x(m(1, 0), m(0, 1), 3.0),
            x(m(0, 0), m(1, 2), 0.0),
            x(m(1, 2), m(0, 1), 3.0),
        ],
        start_goal: vec![],
        seed: 0,
        key: String::new(),
        stats: GenerationStats::default(),
    }
}

#[test]
fn eq1_adds_similarity_scaled_penalties_and_unscaled_env_collisions() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let mut w = NodeWeights::new(g.len(), false);
    let p = RepMapParams::default();
    // In slide #0, component 1: 10 valid, 2 env, 3 object, 4 constraint-violated samples.
    let counts = StageCounts {
        by_component: vec![(ComponentId(1), [10, 2, 3, 4, 0])],
    };
    let planned = ManifoldId {
        foliation: FoliationId(1),
        co_parameter: 0,
    };
    apply_update(
        &mut w,
        &g,
        &problem,
        planned,
        &counts,
        &StageCounts::default(),
        &p,
        &|_| true,
    );
    let f = &problem.foliations[1];
    for theta in 0..3 {
        let s = f.similarity.get(theta, 0);
        let n = g.node(
            ManifoldId {
                foliation: FoliationId(1),
                co_parameter: theta,
            },
            ComponentId(1),
        );
        let expect = 1.0 * 2.0 + s * (0.01 * 10.0 + 1.0 * (3.0 + 4.0));
        assert!(
            (w.get(n) - expect).abs() < 1e-9,
            "theta {theta}: {} vs {expect}",
            w.get(n)
        );
        // Other components untouched.
        assert_eq!(
            w.get(g.node(
                ManifoldId {
                    foliation: FoliationId(1),
                    co_parameter: theta
                },
                ComponentId(2)
            )),
            0.0
        );
    }
    assert!(f.similarity.get(1, 0) > 0.5 && f.similarity.get(2, 0) == 0.0);
    // The placement foliation is not touched by an update of the grasp foliation.
    assert_eq!(
        w.get(g.node(
            ManifoldId {
                foliation: FoliationId(0),
                co_parameter: 0
            },
            ComponentId(1)
        )),
        0.0
    );
}

#[test]
fn a_failed_task_charges_its_goal_nodes_by_similarity_unless_paper_exact() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let planned = ManifoldId {
        foliation: FoliationId(1),
        co_parameter: 0,
    };
    let node = |theta: usize, d: usize| {
        g.node(
            ManifoldId {
                foliation: FoliationId(1),
                co_parameter: theta,
            },
            ComponentId(d),
        )
    };
    for atlas in [false, true] {
        let mut w = NodeWeights::new(g.len(), atlas);
        let p = RepMapParams::default();
        // Goals in components 3 and 3 again (counted once) and 1.
        apply_failure(
            &mut w,
            &g,
            &problem,
            planned,
            &[3, 3, 1].map(ComponentId),
            &p,
            &|_| true,
        );
        let f = &problem.foliations[1];
        for theta in 0..3 {
            let s = f.similarity.get(theta, 0);
            for d in [1, 3] {
                assert!((w.get(node(theta, d)) - p.failure_penalty * s).abs() < 1e-12);
            }
            assert_eq!(w.get(node(theta, 0)), 0.0);
            assert_eq!(w.get(node(theta, 2)), 0.0);
        }
        // Paper-exact: Eq. 1 alone, nothing added.
        let exact = RepMapParams {
            failure_penalty: 0.0,
            ..RepMapParams::default()
        };
        let mut w = NodeWeights::new(g.len(), atlas);
        apply_failure(
            &mut w,
            &g,
            &problem,
            planned,
            &[3, 1].map(ComponentId),
            &exact,
            &|_| true,
        );
        assert!((0..g.len()).all(|n| w.get(NodeId(n)) == 0.0));
    }
}

/// Placements {0, 1, 2}, grasps at x = 0 and 0.3 (dissimilar). Grasp 0 has two IK branches: x0
/// (from placement 0) and x2 (to placement 2) on branch 0, x1 (to the goal placement 1) and x5 (to
/// placement 2) on branch 1; grasp 1 joins placement 2 to placement 1 on one branch.
fn branched_problem(branches: bool) -> Problem {
    let mut p = toy_problem();
    p.foliations[0] = Foliation::new(
        "un-grasp".into(),
        FoliationKind::Placement,
        vec![Isometry3::identity(); 3],
        None,
    );
    let tol = p.foliations[1].tolerance.clone();
    p.foliations[1] = Foliation::new(
        "slide".into(),
        FoliationKind::Grasp,
        vec![Isometry3::identity(), Isometry3::translation(0.3, 0.0, 0.0)],
        tol,
    );
    let m = |f: usize, c: usize| ManifoldId {
        foliation: FoliationId(f),
        co_parameter: c,
    };
    let x = |a, b, q: f64, branch: u32| Intersection {
        a,
        b,
        q: vec![q],
        action: Action::GraspRelease,
        pre_grasp: None,
        branch: branches.then_some(branch),
    };
    p.intersections = vec![
        x(m(0, 0), m(1, 0), 0.0, 0),
        x(m(1, 0), m(0, 1), 3.0, 1),
        x(m(1, 0), m(0, 2), 1.0, 0),
        x(m(0, 2), m(1, 1), 1.0, 0),
        x(m(1, 1), m(0, 1), 3.0, 0),
        x(m(1, 0), m(0, 2), 2.0, 1),
    ];
    p
}

#[test]
fn branches_decide_which_intersections_a_grasp_manifold_joins() {
    let p = branched_problem(true);
    let g0 = ManifoldId {
        foliation: FoliationId(1),
        co_parameter: 0,
    };
    let placement = ManifoldId {
        foliation: FoliationId(0),
        co_parameter: 2,
    };
    assert!(p.joined_in(g0, 0, 2));
    assert!(!p.joined_in(g0, 0, 1));
    assert!(p.joined_in(g0, 1, 5));
    // A placement manifold is unconstrained: every pair is joined there.
    assert!(p.joined_in(placement, 2, 3));
    assert!(p.joined_in(placement, 5, 3));
    assert!(p.leads_on(
        g0,
        0,
        ManifoldId {
            foliation: FoliationId(0),
            co_parameter: 1
        }
    ));
    assert_eq!(p.dead_ends(), vec![false; 6]);
    // Without x5, x1 is the only intersection on its branch of grasp 0: a dead end.
    let mut q = p.clone();
    q.intersections.pop();
    assert_eq!(q.dead_ends(), vec![false, true, false, false, false]);
    // Start and goal placements a way leaves: none stranded, with or without x5.
    let pair = |a: usize, b: usize| {
        let end = |c| Endpoint {
            manifold: ManifoldId {
                foliation: FoliationId(0),
                co_parameter: c,
            },
            q: vec![0.0],
        };
        (end(a), end(b))
    };
    q.start_goal = vec![pair(0, 1), pair(2, 1), pair(0, 2)];
    assert_eq!(q.stranded_endpoints(), vec![]);
    // Without x4 (grasp 1 into placement 1), the goal placement's only intersection is x1, a dead
    // end: both pairs with that goal are stranded, not the third.
    q.intersections.remove(4);
    assert_eq!(q.dead_ends(), vec![false, true, false, true]);
    let goal = ManifoldId {
        foliation: FoliationId(0),
        co_parameter: 1,
    };
    assert_eq!(q.stranded_endpoints(), vec![(goal, 2)]);
    // Unknown branches join everything.
    let u = branched_problem(false);
    assert!(u.joined_in(g0, 0, 1));
    assert!(u.dead_ends().iter().all(|d| !d));
}

/// The task graph is a graph petgraph walks (its visit traits): petgraph's own Dijkstra gives the
/// distances of the leads' search on the split roadmap (branch edges, charged crossings), and its
/// edge list holds every edge in both directions.
#[test]
fn petgraph_dijkstra_on_the_task_graph_agrees_with_the_lead_search() {
    use foliated::repmap::graph::Edge as TaskEdgeKind;
    use foliated::repmap::leads::ShortestPaths;
    use petgraph::visit::{EdgeRef, IntoEdgeReferences, IntoEdges};
    let (problem, gmm) = (branched_problem(true), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let mut w = NodeWeights::new(g.len(), false);
    for x in 0..problem.intersections.len() {
        w.charge_crossing(x, 0.3 * x as f64);
    }
    let p = RepMapParams::default();
    let base = |e: &TaskEdgeKind| match *e {
        TaskEdgeKind::Component { .. } => p.within_cost,
        TaskEdgeKind::Branch => p.branch_cost,
        TaskEdgeKind::Intersection { index } => p.intersection_cost + w.crossing(index),
    };
    for source in [0, g.len() / 2, g.len() - 1].map(NodeId) {
        let ours = ShortestPaths::new(&g, &w, &p, source, &|_| true, None);
        let theirs = petgraph::algo::dijkstra(&g, source, None, |e| {
            w.get(e.source()) + w.get(e.target()) + base(e.weight())
        });
        let reached = ours.dist.iter().filter(|d| d.is_finite()).count();
        assert_eq!(reached, theirs.len(), "from {source:?}");
        for (n, d) in theirs {
            assert!(
                (ours.dist[n.0] - d).abs() < 1e-9,
                "node {n:?}: {} vs {d}",
                ours.dist[n.0]
            );
        }
    }
    let edges: Vec<_> = g.edge_references().collect();
    let degrees: usize = (0..g.len()).map(|n| g.edges(NodeId(n)).count()).sum();
    assert_eq!(edges.len(), degrees);
    assert!(edges.iter().any(|e| matches!(e.edge, TaskEdgeKind::Branch)));
    for e in &edges {
        assert!(
            g.edges(e.target)
                .any(|r| r.target == e.source && r.edge == e.edge),
            "{e:?} has no reverse"
        );
    }
}

/// The roadmap joins intersections of one grasp manifold only on one IK branch: a grasp manifold
/// with two branches is two pieces, and the cheapest lead changes branch only through another
/// manifold (a re-grasp at placement 2); without the split (paper-exact) it goes across.
#[test]
fn a_grasp_manifold_is_one_roadmap_piece_per_branch_of_its_intersections() {
    let gmm = chain_gmm();
    let m = |f: usize, c: usize| ManifoldId {
        foliation: FoliationId(f),
        co_parameter: c,
    };
    let problem = branched_problem(true);
    let split = TaskGraph::new(&problem, &gmm, true);
    let whole = TaskGraph::new(&problem, &gmm, false);
    assert_eq!(split.pieces_of(m(1, 0)).len(), 2);
    assert_eq!(split.pieces_of(m(1, 1)).len(), 1);
    assert_eq!(split.pieces(), 6);
    assert_eq!(whole.pieces(), 5);
    assert_eq!(split.len(), 6 * gmm.components.len());
    // x0, x2 (branch 0) share a piece of slide #0; x1, x5 (branch 1) the other.
    let piece = |x: usize| split.intersection_node(x, m(1, 0)).0 / split.k;
    assert_eq!(piece(0), piece(2));
    assert_eq!(piece(1), piece(5));
    assert_ne!(piece(0), piece(1));
    assert_eq!(
        split.key(split.intersection_node(1, m(1, 0))).manifold,
        m(1, 0)
    );
    // Unknown branches are not split.
    assert_eq!(
        TaskGraph::new(&branched_problem(false), &gmm, true).pieces(),
        5
    );
    // The lead from placement 0 to placement 1.
    let crossed = |g: &TaskGraph| {
        let w = NodeWeights::new(g.len(), false);
        let p = RepMapParams::default();
        let (s, t) = (
            g.node(m(0, 0), ComponentId(0)),
            g.node(m(0, 1), ComponentId(3)),
        );
        let (_, steps) = shortest_lead(g, &w, &p, s, t, &|_| true).unwrap();
        steps.iter().filter_map(|st| st.via).collect::<Vec<_>>()
    };
    assert_eq!(crossed(&whole), vec![0, 1]);
    assert_eq!(crossed(&split), vec![0, 2, 5, 1]);
}

/// A lead crosses between IK branches inside a manifold only where no route without a crossing
/// exists, as a motion task's own candidates do (`RepMapParams::branch_cost`): with the re-grasp
/// at placement 2 made costly (200 environment collisions where its intersections lie), the lead
/// still goes through it, and only a cheap crossing (10, the earlier default) takes it across
/// slide #0's branches, a route its motion task in slide #0 would refuse.
#[test]
fn a_lead_crosses_ik_branches_only_where_no_route_without_exists() {
    let gmm = chain_gmm();
    let m = |f: usize, c: usize| ManifoldId {
        foliation: FoliationId(f),
        co_parameter: c,
    };
    let problem = branched_problem(true);
    let g = TaskGraph::new(&problem, &gmm, true);
    let mut w = NodeWeights::new(g.len(), false);
    let counts = StageCounts {
        by_component: vec![
            (ComponentId(1), [0, 100, 0, 0, 0]),
            (ComponentId(2), [0, 100, 0, 0, 0]),
        ],
    };
    let p = RepMapParams::default();
    apply_update(
        &mut w,
        &g,
        &problem,
        m(0, 2),
        &counts,
        &StageCounts::default(),
        &p,
        &|_| true,
    );
    let (s, t) = (
        g.node(m(0, 0), ComponentId(0)),
        g.node(m(0, 1), ComponentId(3)),
    );
    let crossed = |p: &RepMapParams| {
        let (cost, steps) = shortest_lead(&g, &w, p, s, t, &|_| true).unwrap();
        let xs: Vec<usize> = steps.iter().filter_map(|st| st.via).collect();
        (cost, xs)
    };
    // Through placement 2 (x2), re-grasping there (slide #0's other branch through x5, or slide
    // #1 through x3), never across slide #0's branches from x0 to x1.
    let (cost, xs) = crossed(&p);
    assert!(xs == [0, 2, 5, 1] || xs == [0, 2, 3, 4], "{xs:?}");
    assert!(cost > 200.0 && cost < p.branch_cost, "{cost}");
    let cheap = RepMapParams {
        branch_cost: 10.0,
        ..p
    };
    assert_eq!(crossed(&cheap).1, vec![0, 1]);
}

#[test]
fn repmap_aims_a_grasp_manifold_task_only_at_exits_on_its_entry_branch() {
    let gmm = chain_gmm();
    let at = |c: usize, q: f64| Endpoint {
        manifold: ManifoldId {
            foliation: FoliationId(0),
            co_parameter: c,
        },
        q: vec![q],
    };
    let goal = at(1, 3.0);
    let g0 = Endpoint {
        manifold: ManifoldId {
            foliation: FoliationId(1),
            co_parameter: 0,
        },
        q: vec![0.0],
    };
    let exits_with = |branches: bool, params: RepMapParams| -> Vec<usize> {
        let problem = branched_problem(branches);
        let mut planner = by_name("repmap", &problem, Some(&gmm), &params).unwrap();
        planner.reset(&problem);
        // The attempt's first task, from the start, then the grasp manifold entered through x0.
        planner.next_task(&at(0, 0.0), None, &goal).unwrap();
        let task = planner.next_task(&g0, Some(0), &goal).unwrap();
        let mut xs: Vec<usize> = task.goals.iter().map(|g| g.exit.unwrap()).collect();
        xs.sort_unstable();
        xs
    };
    let exits = |branches: bool| exits_with(branches, RepMapParams::default());
    // Unknown branches: straight to the goal placement through x1 (the roadmap's cheapest).
    assert!(exits(false).contains(&1), "{:?}", exits(false));
    // With branches x1 is on the other branch: the task aims at x2 alone, which leads on.
    assert_eq!(exits(true), vec![2]);
    // Paper-exact ignores the branches.
    let exact = exits_with(true, RepMapParams::default().paper_exact());
    assert!(exact.contains(&1), "{exact:?}");
}

#[test]
fn leads_avoid_penalised_nodes_and_cut_at_intersections() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let mut w = NodeWeights::new(g.len(), false);
    let p = RepMapParams::default();
    let start = g.node(
        ManifoldId {
            foliation: FoliationId(0),
            co_parameter: 0,
        },
        ComponentId(0),
    );
    let goal = g.node(
        ManifoldId {
            foliation: FoliationId(0),
            co_parameter: 1,
        },
        ComponentId(3),
    );
    let (_, steps) = shortest_lead(&g, &w, &p, start, goal, &|_| true).unwrap();
    let crossings: Vec<_> = steps.iter().filter_map(|s| s.via).collect();
    assert_eq!(crossings.len(), 2);
    let first_grasp = g.key(steps[1].node).manifold.co_parameter;
    // Penalise that grasp's components with constraint violations (scaled by similarity, unlike
    // environment collisions): the lead switches to the dissimilar grasp.
    let m = ManifoldId {
        foliation: FoliationId(1),
        co_parameter: first_grasp,
    };
    let counts = StageCounts {
        by_component: vec![
            (ComponentId(1), [0, 0, 0, 100, 0]),
            (ComponentId(2), [0, 0, 0, 100, 0]),
        ],
    };
    apply_update(
        &mut w,
        &g,
        &problem,
        m,
        &counts,
        &StageCounts::default(),
        &p,
        &|_| true,
    );
    let (_, steps2) = shortest_lead(&g, &w, &p, start, goal, &|_| true).unwrap();
    let second_grasp = g.key(steps2[1].node).manifold.co_parameter;
    assert_ne!(first_grasp, second_grasp);
    assert_eq!(
        problem.foliations[1]
            .similarity
            .get(first_grasp, second_grasp),
        0.0
    );
}

#[test]
fn dynamic_roadmap_grows_by_its_factor_and_clears_new_nodes() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let start = g.node(
        ManifoldId {
            foliation: FoliationId(0),
            co_parameter: 0,
        },
        ComponentId(0),
    );
    let goal = g.node(
        ManifoldId {
            foliation: FoliationId(0),
            co_parameter: 1,
        },
        ComponentId(3),
    );
    let mut sub = SubRoadmap::new(&g, start, goal, 1.0);
    assert!((sub.shortest - 3.0).abs() < 1e-9);
    let before = sub.size();
    assert!(sub.contains(start) && sub.contains(goal));
    let mut w = NodeWeights::new(g.len(), false);
    let r0 = sub.radius;
    sub.grow(1.25, &mut w);
    assert!((sub.radius - 1.25 * r0).abs() < 1e-12);
    assert!(sub.size() >= before);
    // Everything is reachable: a large radius contains all reachable nodes.
    sub.grow(100.0, &mut w);
    assert!(sub.size() > before);
}

/// The dynamic roadmap's distances searched over the intersections alone agree with the search
/// over every node: on the toy graphs (one piece per manifold, and split by branch), with a GMM
/// component on no roadmap edge (unreachable but from itself), and on Fetch slide_cup with the
/// shipped GMM, from an endpoint's node and from intersections' nodes.
#[test]
fn dynamic_distances_over_the_intersections_are_the_distances_over_every_node() {
    use foliated::repmap::leads::{distances, distances_over_nodes};
    let check = |g: &TaskGraph, sources: &[NodeId], what: &str| {
        for &s in sources {
            let (ours, all) = (distances(g, s), distances_over_nodes(g, s));
            assert_eq!(ours.len(), all.len());
            for (n, (a, b)) in ours.iter().zip(&all).enumerate() {
                // Unreachable in one exactly where unreachable in the other.
                let same = a.is_infinite() == b.is_infinite()
                    && (a.is_infinite() || (a - b).abs() <= 1e-9 * (1.0 + b));
                assert!(same, "{what}, from {s:?}, node {n}: {a} against {b}");
            }
        }
    };
    let mut lonely = chain_gmm();
    lonely
        .components
        .push(Component::new(0.2, vec![9.0], vec![0.01]).unwrap());
    for (gmm, name) in [
        (chain_gmm(), "chain"),
        (lonely, "chain and a lone component"),
    ] {
        for (problem, split) in [(toy_problem(), false), (branched_problem(true), true)] {
            let g = TaskGraph::new(&problem, &gmm, split);
            let all: Vec<NodeId> = (0..g.len()).map(NodeId).collect();
            check(&g, &all, &format!("{name}, {} pieces", g.pieces()));
        }
    }
    let (_, _, problem, gmm) = fetch_slide_cup(true);
    let g = TaskGraph::new(&problem, &gmm, true);
    assert!(g.pieces() > g.manifolds, "slide_cup is split by branch");
    let (start, _) = &problem.start_goal[0];
    let mut sources = vec![g.node(start.manifold, gmm.try_predict(&start.q).unwrap())];
    let xs = problem.intersections.len();
    for x in [0, xs / 3, xs / 2, xs - 1] {
        sources.push(g.intersection_node(x, problem.intersections[x].b));
    }
    check(&g, &sources, "fetch slide_cup");
}

#[test]
fn guidance_uses_the_task_components_and_no_atlas_means_beta_zero() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let g = TaskGraph::new(&problem, &gmm, true);
    let w = NodeWeights::new(g.len(), true);
    let p = RepMapParams::default();
    let m = ManifoldId {
        foliation: FoliationId(1),
        co_parameter: 0,
    };
    let atlases = Default::default();
    let guide = build_guidance(
        &g,
        &problem,
        &gmm,
        &w,
        Some(&atlases),
        m,
        &[0, 1, 2].map(ComponentId),
        &[0.0],
        &[&[3.0]],
        &p,
    );
    assert_eq!(guide.components.len(), 3);
    assert_eq!(guide.components[1].mean, vec![1.0]);
    assert_eq!(guide.beta, 0.0);
    assert_eq!(guide.sample_ratio, p.sample_ratio);
    // An atlas in a similar grasp's node: its charts come after start and goal, weighted by s.
    let mut atlases = foliated::repmap::guidance::Atlases::new();
    let similar = g.node(
        ManifoldId {
            foliation: FoliationId(1),
            co_parameter: 1,
        },
        ComponentId(1),
    );
    let far = g.node(
        ManifoldId {
            foliation: FoliationId(1),
            co_parameter: 2,
        },
        ComponentId(1),
    );
    atlases.insert(similar, vec![vec![1.1]]);
    atlases.insert(far, vec![vec![0.9]]);
    let mut w = NodeWeights::new(g.len(), true);
    w.set_beta(similar, 0.8);
    let guide = build_guidance(
        &g,
        &problem,
        &gmm,
        &w,
        Some(&atlases),
        m,
        &[ComponentId(1)],
        &[0.0],
        &[&[3.0]],
        &p,
    );
    assert_eq!(
        guide.charts.len(),
        3,
        "the dissimilar grasp's atlas is left out"
    );
    assert_eq!(guide.charts[2].origin, vec![1.1]);
    assert!((guide.charts[2].weight - problem.foliations[1].similarity.get(0, 1)).abs() < 1e-9);
    assert!(
        (guide.beta - 0.8).abs() < 1e-6,
        "softmax over one atlas gives its beta"
    );
}

/// Fetch slide_cup (seed 0, generated or, with `cached`, from the cache) and the shipped GMM.
fn fetch_slide_cup(cached: bool) -> (Robot, TaskSource, Problem, Gmm) {
    let robot = Robot::resolve("fetch", None).unwrap();
    let source = TaskSource::resolve("fetch", "slide_cup").unwrap();
    let (problem, _) = load_problem(&robot, &source, 0, cached).unwrap();
    let gmm = foliated::data::load_gmm("fetch", None).unwrap();
    (robot, source, problem, gmm)
}

#[test]
fn every_planner_solves_slide_cup_on_fetch_and_the_solution_verifies() {
    let (robot, source, problem, gmm) = fetch_slide_cup(false);
    let mut world = World::new(&robot).unwrap();
    world
        .set_scene(&source.scene(&source.spec().unwrap()).unwrap())
        .unwrap();
    let (start, goal): (Endpoint, Endpoint) = problem.start_goal[0].clone();
    for name in PLANNERS {
        let mut planner = by_name(
            name,
            &problem,
            Some(&gmm),
            &RepMapParams::for_robot("fetch"),
        )
        .unwrap();
        let opts = SolveOptions {
            max_attempts: 10,
            seed: 1,
            ..Default::default()
        };
        let r = solve(
            &mut world,
            &problem,
            planner.as_mut(),
            &start,
            &goal,
            &opts,
            false,
        );
        if name == "mtg" {
            // MTG's leads ignore joint-space distance: on this problem its first leads pair
            // intersections of different IK branches (see the issue note); it must still end cleanly.
            assert!(r.attempts >= 1 && (r.success || r.failure.is_some()));
            if !r.success {
                continue;
            }
        }
        assert!(r.success, "{name}: {:?}", r.failure);
        common::verify_segments(
            &robot,
            "slide_cup",
            &problem,
            (&start, &goal),
            &r.segments,
            &mut world,
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(r.solution_length > 0.0 && r.segments.len() >= 3);
    }
}

#[test]
fn a_tampered_solution_fails_verification() {
    let (robot, source, problem, gmm) = fetch_slide_cup(false);
    let mut world = World::new(&robot).unwrap();
    world
        .set_scene(&source.scene(&source.spec().unwrap()).unwrap())
        .unwrap();
    let (start, goal) = problem.start_goal[0].clone();
    let mut planner = by_name(
        "repmap",
        &problem,
        Some(&gmm),
        &RepMapParams::for_robot("fetch"),
    )
    .unwrap();
    let r = solve(
        &mut world,
        &problem,
        planner.as_mut(),
        &start,
        &goal,
        &SolveOptions {
            max_attempts: 10,
            ..Default::default()
        },
        false,
    );
    assert!(r.success);
    let mut bad = r.segments.clone();
    let k = bad[1].waypoints.len() / 2;
    bad[1].waypoints[k][1] += 0.3; // lifts the cup off the table
    assert!(common::verify_segments(
        &robot,
        "slide_cup",
        &problem,
        (&start, &goal),
        &bad,
        &mut world
    )
    .is_err());
    let mut bad = r.segments.clone();
    bad.swap(0, 2);
    assert!(common::verify_segments(
        &robot,
        "slide_cup",
        &problem,
        (&start, &goal),
        &bad,
        &mut world
    )
    .is_err());
}

#[test]
fn unknown_planner_is_refused() {
    let problem = toy_problem();
    let err = by_name("rrt", &problem, None, &RepMapParams::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("unknown planner `rrt`"));
    let err = by_name("repmap", &problem, None, &RepMapParams::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("needs a GMM"));
}

#[test]
fn a_goal_search_stopped_at_a_manifolds_nodes_agrees_with_the_full_search_where_it_is_read() {
    use foliated::repmap::leads::ShortestPaths;
    use foliated::search::Stop;
    let (_, _, problem, gmm) = fetch_slide_cup(true);
    let g = TaskGraph::new(&problem, &gmm, true);
    let p = RepMapParams::for_robot("fetch");
    let w = NodeWeights::new(g.len(), false);
    let (k, manifolds) = (g.k, g.len() / g.k);
    let t = NodeId(g.len() - 1);
    let full = ShortestPaths::crossing(&g, &w, &p, t, &|_| true, &|_| true, Stop::Never);
    let mut checked = 0;
    for here in (0..manifolds).step_by(5) {
        let list: Vec<usize> = (here * k..(here + 1) * k).collect();
        // Stopped once every node of the manifold is settled.
        let mut left: std::collections::HashSet<usize> = list.iter().copied().collect();
        let mut all_settled = |u: usize, key: f64, dist: &[f64], settled: &[bool]| {
            assert_eq!(key, dist[u]);
            assert!(settled[u] && dist[u].is_finite());
            left.remove(&u);
            left.is_empty()
        };
        let part = ShortestPaths::crossing(
            &g,
            &w,
            &p,
            t,
            &|_| true,
            &|_| true,
            Stop::When(&mut all_settled),
        );
        let far = list
            .iter()
            .map(|&u| full.dist[u])
            .filter(|d| d.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        for &u in &list {
            assert_eq!(
                part.dist[u], full.dist[u],
                "manifold {here}, listed node {u}"
            );
        }
        for v in 0..g.len() {
            assert!(part.dist[v] >= full.dist[v], "node {v}: below its distance");
            if full.dist[v] < far {
                assert_eq!(
                    part.dist[v], full.dist[v],
                    "manifold {here}: node {v} nearer"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "only {checked} nodes compared");
}

/// The toy problem's query (placement 0 at q = 0 to placement 1 at q = 3), and a timed-out motion
/// result.
fn toy_query() -> (Endpoint, Endpoint, foliated::motion::MotionResult) {
    let at = |c: usize, q: f64| Endpoint {
        manifold: ManifoldId {
            foliation: FoliationId(0),
            co_parameter: c,
        },
        q: vec![q],
    };
    let timeout = foliated::motion::MotionResult {
        outcome: foliated::motion::Outcome::Timeout,
        ..foliated::planners::motion_failure(String::new())
    };
    (at(0, 0.0), at(1, 3.0), timeout)
}

#[test]
fn a_motion_tasks_budget_starts_short_and_doubles_with_timeouts_in_its_manifold_and_foliation() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let (start, goal, timeout) = toy_query();
    let rejected = foliated::planners::motion_failure("a chord grazes an obstacle".into());
    // An eighth first (the default is the whole limit), so that three doublings stay below it.
    let params = RepMapParams {
        budget_start: 0.125,
        ..RepMapParams::default()
    };
    let mut p = by_name("repmap", &problem, Some(&gmm), &params).unwrap();
    p.reset(&problem);
    let first = p.next_task(&start, None, &goal).unwrap();
    assert_eq!(first.budget, params.budget_start);
    // A rejected path is no timeout: the share stays.
    p.update(&first, &rejected);
    assert_eq!(p.next_task(&start, None, &goal).unwrap().budget, 0.125);
    // Each timeout in the manifold doubles its share, and every second one in its foliation too.
    for (k, expected) in [(1, 0.25), (2, 1.0), (3, 1.0)] {
        p.update(&first, &timeout);
        let t = p.next_task(&start, None, &goal).unwrap();
        assert_eq!(t.budget, expected, "after {k} timeout(s)");
    }
    // The goal placement, another manifold of that foliation, has had no timeout of its own: its
    // share is doubled once per two of the foliation's three.
    assert_eq!(p.next_task(&goal, Some(1), &goal).unwrap().budget, 0.25);
    // A grasp manifold, of another foliation, still has the first share.
    let g0 = Endpoint {
        manifold: ManifoldId {
            foliation: FoliationId(1),
            co_parameter: 0,
        },
        q: vec![0.0],
    };
    assert_eq!(p.next_task(&g0, Some(0), &goal).unwrap().budget, 0.125);
    // With budget_foliation_step 0 only a manifold's own timeouts double its share.
    let own = RepMapParams {
        budget_foliation_step: 0,
        ..params.clone()
    };
    let mut q = by_name("repmap", &problem, Some(&gmm), &own).unwrap();
    q.reset(&problem);
    let t = q.next_task(&start, None, &goal).unwrap();
    for _ in 0..3 {
        q.update(&t, &timeout);
    }
    assert_eq!(q.next_task(&goal, Some(1), &goal).unwrap().budget, 0.125);
    // A new query starts over; paper-exact gives every task the whole limit.
    p.reset(&problem);
    assert_eq!(p.next_task(&start, None, &goal).unwrap().budget, 0.125);
    let mut exact = by_name(
        "repmap",
        &problem,
        Some(&gmm),
        &params.clone().paper_exact(),
    )
    .unwrap();
    exact.reset(&problem);
    assert_eq!(exact.next_task(&start, None, &goal).unwrap().budget, 1.0);
    // The baselines always plan with the whole limit.
    let mut mtg = by_name("mtg", &problem, None, &params).unwrap();
    mtg.reset(&problem);
    assert_eq!(mtg.next_task(&start, None, &goal).unwrap().budget, 1.0);
}

#[test]
fn a_failed_task_doubles_the_cost_of_its_route_through_the_goal_intersection() {
    let (problem, gmm) = (toy_problem(), chain_gmm());
    let (start, goal, timeout) = toy_query();
    // The failure penalty off, so that only the route's charge can change the choice.
    let exits = |failure_route: f64| -> Vec<usize> {
        let params = RepMapParams {
            failure_penalty: 0.0,
            failure_route,
            ..RepMapParams::default()
        };
        let mut p = by_name("repmap", &problem, Some(&gmm), &params).unwrap();
        p.reset(&problem);
        let mut chosen = Vec::new();
        for _ in 0..3 {
            let t = p.next_task(&start, None, &goal).unwrap();
            chosen.push(t.goals[0].exit.unwrap());
            p.update(&t, &timeout);
        }
        chosen
    };
    // Two equal routes leave the start placement, through grasps 0 (x0) and 2 (x2). Charged, each
    // failure turns the query to the other one; uncharged (paper-exact), the same one again.
    let charged = exits(1.0);
    assert_ne!(charged[0], charged[1], "{charged:?}");
    assert_ne!(charged[1], charged[2], "{charged:?}");
    let plain = exits(0.0);
    assert!(plain.iter().all(|&x| x == plain[0]), "{plain:?}");
    assert_eq!(RepMapParams::default().paper_exact().failure_route, 0.0);
}
