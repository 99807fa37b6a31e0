//! The independent verifier (`foliated::verify`): its own kinematics agree with the C++ world's,
//! it accepts the planners' solutions on every task and robot, and it rejects solutions moved into
//! an obstacle, off their constraint between waypoints, or out of the joint limits.

mod common;

use foliated::foliation::{FoliationKind, Problem};
use foliated::planners::{PlannerKind, Segment};
use foliated::tasks::{load_problem, TaskSource};
use foliated::verify::{Failure, Place, Verifier, VerifyOptions};
use foliated::world::{Robot, Scene, Validity, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TASKS: [&str; 7] = [
    "slide_cup",
    "pour_water",
    "open_door",
    "open_drawer",
    "open_bottle",
    "rearrange_shelf",
    "navigate_maze",
];

fn setup(robot: &str, task: &str) -> (Robot, Scene, Problem, World) {
    let robot = Robot::resolve(robot, None).unwrap();
    let source = TaskSource::resolve(&robot.name, task).unwrap();
    let (problem, _) = load_problem(&robot, &source, 0, true).unwrap();
    let scene = source.scene(&source.spec().unwrap()).unwrap();
    let mut world = World::new(&robot).unwrap();
    world.set_scene(&scene).unwrap();
    (robot, scene, problem, world)
}

fn random_q(world: &World, rng: &mut ChaCha8Rng) -> Vec<f64> {
    world
        .bounds()
        .iter()
        .map(|&(lo, hi)| rng.gen_range(lo..=hi))
        .collect()
}

#[test]
fn the_verifiers_kinematics_agree_with_the_cpp_world() {
    for name in ["fetch", "ur5"] {
        let (robot, scene, _, mut world) = setup(name, "slide_cup");
        let mut verifier = Verifier::new(&robot, &scene).unwrap();
        assert_eq!(verifier.joints(), world.joint_names());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let links = world.link_names().to_vec();
        for _ in 0..50 {
            let q = random_q(&world, &mut rng);
            let poses = world.fk(&q).unwrap();
            for (l, link) in links.iter().enumerate() {
                let ours = verifier.link_pose(&q, link).unwrap();
                let d = (ours.translation.vector - poses[l].translation.vector).norm();
                let a = ours.rotation.angle_to(&poses[l].rotation);
                assert!(
                    d < 1e-9 && a < 1e-9,
                    "{name} {link}: {d:.2e} m, {a:.2e} rad"
                );
            }
        }
    }
}

#[test]
fn parry_and_fcl_agree_on_random_configurations() {
    // Each robot in a cluttered scene, its object placed: the two engines' verdicts agree on every
    // configuration, except where the contact is a graze (within 1e-4 m either way).
    for (name, task) in [("fetch", "rearrange_shelf"), ("ur5", "navigate_maze")] {
        let (robot, scene, problem, mut world) = setup(name, task);
        let mut verifier = Verifier::new(&robot, &scene).unwrap();
        let (start, _) = problem.start_goal[0].clone();
        problem.prepare_world(&mut world, start.manifold).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut valid, mut colliding, mut disagree) = (0, 0, Vec::new());
        for _ in 0..300 {
            let q = random_q(&world, &mut rng);
            let verdict = verifier.check_state(&problem, start.manifold, &q).unwrap();
            match verdict.status {
                Validity::Valid => valid += 1,
                _ => colliding += 1,
            }
            if let Some(d) = verifier
                .disagreement(&mut world, &q, Place::Solution, &verdict)
                .unwrap()
            {
                eprintln!("{name}: {d:?}");
                if d.magnitude_m > 1e-4 {
                    disagree.push(d);
                }
            }
        }
        assert!(
            valid > 10 && colliding > 10,
            "{name}: {valid} valid, {colliding} colliding"
        );
        assert!(disagree.is_empty(), "{name}: {disagree:?}");
    }
}

fn solved(
    robot: &str,
    task: &str,
    planner: PlannerKind,
    trial: usize,
) -> (Robot, Scene, Problem, World, Vec<Segment>) {
    let (robot, scene, problem, mut world) = setup(robot, task);
    let record = common::verified_query(&robot, &scene, &problem, planner, (trial, 5), &mut world);
    let report = record.report.unwrap();
    assert!(report.states_checked > 0);
    assert!(report.min_clearance.is_some_and(|c| c >= 0.0));
    eprintln!(
        "{} {task}: {} states, worst excess {:.1e}, min clearance {:?}, {} disagreement(s)",
        robot.name,
        report.states_checked,
        report.worst_constraint_excess,
        report.min_clearance,
        report.disagreements.len()
    );
    let segments = record.result.segments;
    (robot, scene, problem, world, segments)
}

#[test]
fn every_task_on_both_robots_plans_to_a_verified_solution() {
    for robot in ["fetch", "ur5"] {
        for task in TASKS {
            solved(robot, task, PlannerKind::RepMap, 0);
        }
    }
}

/// The verdict on a tampered solution of Fetch slide_cup.
fn check(
    robot: &Robot,
    scene: &Scene,
    problem: &Problem,
    segments: &[Segment],
) -> foliated::verify::Report {
    let (start, goal) = problem.start_goal[0].clone();
    Verifier::new(robot, scene)
        .unwrap()
        .verify(
            problem,
            &start,
            &goal,
            segments,
            &VerifyOptions::default(),
            None,
        )
        .unwrap()
}

/// A free (placement) segment of the solution with at least two waypoints.
fn free_segment(problem: &Problem, segments: &[Segment]) -> usize {
    segments
        .iter()
        .position(|s| {
            problem.foliation(s.manifold.foliation).kind == FoliationKind::Placement
                && s.waypoints.len() >= 2
        })
        .expect("a free segment")
}

#[test]
fn a_waypoint_moved_into_an_obstacle_is_rejected() {
    let (robot, scene, problem, mut world, segments) =
        solved("fetch", "slide_cup", PlannerKind::Mtg, 0);
    assert!(check(&robot, &scene, &problem, &segments).valid);
    let i = free_segment(&problem, &segments);
    problem
        .prepare_world(&mut world, segments[i].manifold)
        .unwrap();
    // Walk from a waypoint in random directions until the robot hits an obstacle (FCL says so);
    // insert that configuration as a waypoint (going there and back).
    let w = segments[i].waypoints[0].clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let hit = (0..200)
        .find_map(|_| {
            let d: Vec<f64> = (0..w.len()).map(|_| rng.gen_range(-1.0..1.0)).collect();
            (1..300).find_map(|k| {
                let q: Vec<f64> = w
                    .iter()
                    .zip(&d)
                    .map(|(a, b)| a + b * k as f64 * 0.005)
                    .collect();
                match world.check(&q).unwrap() {
                    Validity::EnvCollision => Some(Some(q)),
                    Validity::Valid => None,
                    _ => Some(None),
                }
            })?
        })
        .expect("a colliding configuration near the path");
    let mut bad = segments.clone();
    bad[i].waypoints.splice(1..1, [hit, w.clone()]);
    let r = check(&robot, &scene, &problem, &bad);
    let v = r.violation.expect("rejected");
    assert!(
        matches!(
            v.failure,
            Failure::EnvCollision | Failure::SelfCollision | Failure::ObjectCollision
        ),
        "{v:?}"
    );
    assert!(
        matches!(v.place, Place::Waypoint { segment, waypoint } if segment == i && waypoint == 1)
            || matches!(v.place, Place::Chord { segment, from, .. } if segment == i && from == 0),
        "{v:?}"
    );
    assert!(v.amount.is_some_and(|d| d >= 0.0));
}

#[test]
fn a_chord_through_an_obstacle_is_rejected_though_its_waypoints_are_free() {
    let (robot, scene, problem, mut world, segments) =
        solved("fetch", "slide_cup", PlannerKind::Mtg, 0);
    let i = free_segment(&problem, &segments);
    problem
        .prepare_world(&mut world, segments[i].manifold)
        .unwrap();
    let w = segments[i].waypoints[0].clone();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    // A direction in which the straight line from w enters an obstacle and comes out again.
    let far = (0..500)
        .find_map(|_| {
            let d: Vec<f64> = (0..w.len()).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let at = |k: usize| -> Vec<f64> {
                w.iter()
                    .zip(&d)
                    .map(|(a, b)| a + b * k as f64 * 0.005)
                    .collect()
            };
            let enter = (1..400).find(|&k| world.check(&at(k)).unwrap() != Validity::Valid)?;
            if world.check(&at(enter)).unwrap() == Validity::JointLimits {
                return None;
            }
            let leave = (enter..400).find(|&k| world.check(&at(k)).unwrap() == Validity::Valid)?;
            Some(at(leave + 2)).filter(|q| world.check(q).unwrap() == Validity::Valid)
        })
        .expect("a chord through an obstacle");
    let mut bad = segments.clone();
    bad[i].waypoints.splice(1..1, [far, w.clone()]);
    // Both new waypoints are collision-free; the chord between them is not.
    let r = check(&robot, &scene, &problem, &bad);
    let v = r.violation.expect("rejected");
    assert!(
        matches!(v.place, Place::Chord { segment, from: 0, .. } if segment == i),
        "{v:?}"
    );
    assert_ne!(v.failure, Failure::Constraint);
}

#[test]
fn a_constrained_chord_off_its_manifold_is_rejected() {
    let (robot, scene, problem, _, segments) = solved("fetch", "slide_cup", PlannerKind::Mtg, 0);
    // The longest constrained segment, cut to its two ends: both are on the manifold, the straight
    // joint-space chord between them is not.
    let (i, s) = segments
        .iter()
        .enumerate()
        .filter(|(_, s)| s.constraint.is_some())
        .max_by_key(|(_, s)| s.waypoints.len())
        .expect("a constrained segment");
    let mut bad = segments.clone();
    bad[i].waypoints = vec![
        s.waypoints[0].clone(),
        s.waypoints[s.waypoints.len() - 1].clone(),
    ];
    let r = check(&robot, &scene, &problem, &bad);
    let v = r.violation.expect("rejected");
    assert_eq!(v.failure, Failure::Constraint, "{v:?}");
    assert!(
        matches!(v.place, Place::Chord { segment, from: 0, .. } if segment == i),
        "{v:?}"
    );
    assert!(v.amount.unwrap() > 1e-3);
    // Checked at the waypoints alone (a step longer than the chord), the same cut passes the
    // constraint: only the dense chord check catches it.
    let (start, goal) = problem.start_goal[0].clone();
    let coarse = Verifier::new(&robot, &scene)
        .unwrap()
        .verify(
            &problem,
            &start,
            &goal,
            &bad,
            &VerifyOptions {
                step: 100.0,
                ..Default::default()
            },
            None,
        )
        .unwrap();
    assert!(coarse
        .violation
        .is_none_or(|v| v.failure != Failure::Constraint
            || !matches!(v.place, Place::Chord { segment, .. } if segment == i)));
}

#[test]
fn a_waypoint_beyond_a_joint_limit_is_rejected() {
    let (robot, scene, problem, world, segments) =
        solved("fetch", "slide_cup", PlannerKind::Mtg, 0);
    let i = free_segment(&problem, &segments);
    // Each bounded joint in turn pushed 0.05 beyond its upper limit at an inserted waypoint:
    // always rejected, and as a joint-limit violation naming the joint unless the chord there
    // collides first.
    let mut limits = 0;
    for (j, &(lo, hi)) in world.bounds().iter().enumerate() {
        if hi - lo >= 6.0 {
            continue;
        }
        let mut bad = segments.clone();
        let w = bad[i].waypoints[0].clone();
        let mut q = w.clone();
        q[j] = hi + 0.05;
        bad[i].waypoints.splice(1..1, [q, w]);
        let v = check(&robot, &scene, &problem, &bad)
            .violation
            .expect("rejected");
        if v.failure == Failure::JointLimits {
            assert!(v.message.contains(&world.joint_names()[j]), "{}", v.message);
            assert!((v.amount.unwrap() - 0.0).abs() < 0.05 + 1e-9);
            limits += 1;
        }
    }
    assert!(limits >= 1);
}

#[test]
fn a_broken_chain_is_rejected_before_any_state_is_checked() {
    let (robot, scene, problem, _, segments) = solved("fetch", "slide_cup", PlannerKind::Mtg, 0);
    let mut bad = segments.clone();
    let n = bad.len();
    bad.swap(0, n - 1);
    let r = check(&robot, &scene, &problem, &bad);
    assert_eq!(r.states_checked, 0);
    assert!(matches!(
        r.violation.unwrap().failure,
        Failure::Start | Failure::Goal | Failure::Chain | Failure::Intersection
    ));
    let r = check(&robot, &scene, &problem, &[]);
    assert_eq!(r.violation.unwrap().failure, Failure::Empty);
}
