//! RRT-Connect on a constrained space where the search fails: an extension that ends no closer to
//! its target is trapped, so the trees grow by a few states per draw instead of adding the same
//! state again until the deadline (before the fix: 28 to 277 tree states per draw on Fetch
//! pour_water's failing atlas transports, 30 to 400 draws in a second instead of thousands).

use foliated::foliation::{FoliationId, ManifoldId, Problem};
use foliated::motion::{Guidance, SpaceKind};
use foliated::planners::{MotionBackend, MotionTask, SolveOptions, TaskGoal, WorldMotion};

mod common;

fn foliation(problem: &Problem, name: &str) -> FoliationId {
    FoliationId(
        problem
            .foliations
            .iter()
            .position(|f| f.name == name)
            .unwrap_or_else(|| panic!("no foliation {name}")),
    )
}

/// Transport tasks from a pick to the pour of the same grasp on another IK branch: on Fetch
/// pour_water most have no path (the wrist roll would pass its limit), and the searches time out.
#[test]
fn a_failing_constrained_search_grows_its_trees_by_a_few_states_per_draw() {
    let (_, problem, mut world) = common::task_world("fetch", "pour_water");
    let (pick, transport, pour) = (
        foliation(&problem, "un-grasp"),
        foliation(&problem, "transport"),
        foliation(&problem, "pour"),
    );
    let xs = &problem.intersections;
    let mut tasks = Vec::new();
    for (i, a) in xs.iter().enumerate() {
        if a.a.foliation != pick || a.b.foliation != transport {
            continue;
        }
        let m = a.b;
        let to_pour = xs.iter().position(|b| {
            b.a == m
                && b.b
                    == ManifoldId {
                        foliation: pour,
                        co_parameter: m.co_parameter,
                    }
                && b.branch != a.branch
        });
        if let Some(j) = to_pour {
            tasks.push((m, i, j));
        }
    }
    assert!(tasks.len() >= 4, "{} cross-branch transports", tasks.len());
    let opts = SolveOptions {
        motion_time: 0.25,
        ..Default::default()
    };
    let mut failed = 0;
    // The atlas, where the fix shows most (projection walks in steps of delta and may add a few
    // states per connect step legitimately: 5 per draw measured, 12 before).
    let space = SpaceKind::Atlas;
    for &(m, i, j) in tasks.iter().take(4) {
        let task = MotionTask {
            manifold: m,
            start: xs[i].q.clone(),
            entry: Some(i),
            goals: vec![TaskGoal {
                q: xs[j].q.clone(),
                exit: Some(j),
            }],
            guidance: Guidance::default(),
            space,
            nodes: Vec::new(),
            budget: 1.0,
        };
        let r = WorldMotion(&mut world).plan(&problem, &task, &opts, 7, 0);
        if r.solved() {
            continue;
        }
        failed += 1;
        let draws = r.draws.uniform + r.draws.gaussian + r.draws.chart;
        assert!(draws > 0, "{space:?} {m:?}: no draws");
        assert!(
            r.tree_states <= 4 * draws + 4,
            "{space:?} {m:?}: {} tree states from {draws} draws",
            r.tree_states
        );
    }
    assert!(failed >= 2, "only {failed} of the searches failed");
}
