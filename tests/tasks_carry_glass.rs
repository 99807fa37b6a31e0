//! Issue 16's task file features, on `data/tasks/carry_glass.toml` and variants of it: a cone on
//! a grasp foliation, the start and the goal in two placement foliations, a grasp set of two
//! generators with azimuth intervals and the opening and palm checks, dropped placements and
//! grasps keeping the file's indices, placements no intersection reaches. The task generates and
//! plans on the Fetch and the UR5 with solutions the independent verifier accepts, and the glass
//! never tilts beyond the cone at a waypoint or between two.

use std::path::PathBuf;

mod common;

use foliated::foliation::{FoliationKind, Problem};
use foliated::planners::PlannerKind;
use foliated::tasks::{
    load_problem, Grasp, GraspFault, GraspGenerator, Gripper, TaskSource, TaskSpec,
};
use foliated::world::{MovableObject, PosedShape, Robot, Shape, World};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

const TASK: &str = include_str!("../data/tasks/carry_glass.toml");

/// Writes a variant of the task file and resolves it for `robot`.
fn variant(robot: &Robot, name: &str, text: &str) -> TaskSource {
    let dir = std::env::temp_dir().join(format!("foliated-carry-glass-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    TaskSource::resolve(&robot.name, path.to_str().unwrap()).unwrap()
}

fn generate(robot: &Robot, source: &TaskSource) -> Problem {
    load_problem(robot, source, 0, false).unwrap().0
}

fn foliation(p: &Problem, name: &str) -> usize {
    p.foliations.iter().position(|f| f.name == name).unwrap()
}

#[test]
fn the_task_file_reads_its_new_fields() {
    let spec = TaskSpec::parse("carry_glass.toml", "carry_glass", TASK).unwrap();
    let set = &spec.grasp_sets["glass"];
    assert_eq!(set.generators.len(), 2);
    assert_eq!(set.count(), 60);
    assert!(set.check_opening && set.check_palm);
    let g0 = &set.generators[0];
    assert_eq!(g0.generator, GraspGenerator::Around);
    assert_eq!(g0.azimuth, vec![[2.4, 2.95], [3.33, 3.9]]);
    // Set-level keys are defaults of the entries; an entry's own key wins.
    assert_eq!((g0.depth, g0.height, g0.flip), (0.02, [0.0, 0.03], true));
    assert_eq!(set.generators[1].depth, 0.024);
    assert_eq!(set.generators[1].tilt, [0.05, 0.12]);
    let carry = spec.foliations.iter().find(|f| f.name == "carry").unwrap();
    let cone = carry.tolerance.as_ref().unwrap().cone.unwrap();
    assert_eq!((cone.tilt, cone.yaw), (0.1, None));
    assert_eq!(carry.tolerance.as_ref().unwrap().rows(7).rows.len(), 1);
    let sg = &spec.start_goal;
    assert_eq!(spec.foliations[sg.start.foliation].name, "counter");
    assert_eq!(spec.foliations[sg.goal.foliation].name, "hutch");
    assert_eq!(
        (sg.start.placements.clone(), sg.goal.placements.clone()),
        (vec![0, 1], vec![0])
    );
}

fn rejected(text: &str, field: &str) {
    let err = TaskSpec::parse("bad.toml", "bad", text)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.toml") && err.contains(field),
        "expected `{field}` in: {err}"
    );
}

#[test]
fn malformed_new_fields_name_the_field() {
    rejected(
        &TASK.replace("tilt_tolerance = 0.1", "tilt_tolerance = -0.1"),
        "foliation[2].tilt_tolerance",
    );
    rejected(
        &TASK.replace(
            "tilt_tolerance = 0.1",
            "tilt_tolerance = 0.1\norientation_tolerance = [0.1, 0.1, inf]",
        ),
        "foliation[2].orientation_tolerance",
    );
    rejected(
        &TASK.replace(
            "tilt_tolerance = 0.1",
            "orientation_tolerance = [inf, inf, inf]\nyaw_tolerance = 0.2",
        ),
        "foliation[2].yaw_tolerance",
    );
    rejected(
        &TASK.replace(
            "shape = \"body\"\nheight",
            "generator = \"top\"\nshape = \"body\"\nheight",
        ),
        "grasps.glass",
    );
    rejected(
        &TASK.replace(
            "azimuth = [[2.4, 2.95], [3.33, 3.9]]",
            "azimuth = [[2.4, 2.95, 3.0]]",
        ),
        "grasps.glass.generators[0].azimuth[0]",
    );
    rejected(
        &TASK.replace(
            "azimuth = [[2.4, 2.95], [3.33, 3.9]]",
            "azimuth = [[2.95, 2.4]]",
        ),
        "grasps.glass.generators[0].azimuth[0]",
    );
    rejected(
        &TASK.replace(
            "generator = \"around\"\ncount = 20",
            "generator = \"side\"\ncount = 20",
        ),
        "grasps.glass.generators[1].generator",
    );
    rejected(
        &TASK.replace(
            "foliation = \"hutch\", placements = [0]",
            "foliation = \"shelf\"",
        ),
        "start_goal.goal.foliation",
    );
    rejected(
        &TASK.replace(
            "foliation = \"hutch\", placements = [0]",
            "foliation = \"carry\"",
        ),
        "start_goal.goal.foliation",
    );
    rejected(
        &TASK.replace("placements = [0] }", "placements = [3] }"),
        "start_goal.goal.placements",
    );
    // The list form still needs `[start_goal].foliation`.
    rejected(
        &TASK.replace(
            "goal = { foliation = \"hutch\", placements = [0] }",
            "goal = [0]",
        ),
        "start_goal.foliation",
    );
}

#[test]
fn the_short_start_goal_form_still_reads() {
    let text = TASK.replace(
        "start = { foliation = \"counter\", placements = [0, 1] }\ngoal = { foliation = \"hutch\", placements = [0] }",
        "foliation = \"counter\"\nstart = [0]\ngoal = [1]",
    );
    let spec = TaskSpec::parse("short.toml", "short", &text).unwrap();
    assert_eq!(
        spec.start_goal.start.foliation,
        spec.start_goal.goal.foliation
    );
    assert_eq!(spec.start_goal.start.placements, vec![0]);
    assert_eq!(spec.start_goal.goal.placements, vec![1]);
}

#[test]
fn the_gripper_opening_and_palm_come_from_the_robot_models() {
    for (name, lo, hi) in [
        ("fetch", 0.0, 0.08385),
        ("ur5", 0.0, 0.085),
        ("panda", 0.0, 0.08),
    ] {
        let g = Gripper::new(&Robot::resolve(name, None).unwrap()).unwrap();
        let [a, b] = g
            .opening
            .unwrap_or_else(|| panic!("{name}: {}", g.opening_source));
        assert!(
            (a - lo).abs() < 1e-9 && (b - hi).abs() < 1e-6,
            "{name}: {a}..{b}"
        );
    }
    let fetch = Gripper::new(&Robot::resolve("fetch", None).unwrap()).unwrap();
    let glass = |radius: f64| MovableObject {
        name: "glass".into(),
        shapes: vec![PosedShape {
            name: "body".into(),
            shape: Shape::Cylinder {
                radius,
                length: 0.14,
            },
            pose: Isometry3::translation(0.0, 0.0, 0.07),
        }],
        placement: Isometry3::identity(),
        allowed_contacts: vec![],
    };
    // A level side grasp approaching along +x, the glass's axis `depth` ahead of the grasp point.
    let side = |depth: f64, lateral: f64| Grasp {
        pose: Isometry3::from_parts(
            Translation3::new(-depth, lateral, 0.08),
            UnitQuaternion::identity(),
        ),
        shape: 0,
    };
    let fault = |o: &MovableObject, g: &Grasp| fetch.fault(g, o, true, true).unwrap();
    assert_eq!(fault(&glass(0.03), &side(0.02, 0.0)), None);
    // The palm's face is 1.5 cm behind the grasp point: a glass of radius 3 cm held 1 cm deep
    // has it inside.
    assert_eq!(
        fault(&glass(0.03), &side(0.01, 0.0)),
        Some(GraspFault::PalmInside)
    );
    // 9 cm across at the grasp: wider than the Fetch's 8.4 cm.
    assert_eq!(
        fault(&glass(0.045), &side(0.0, 0.0)),
        Some(GraspFault::TooWide)
    );
    // The glass off-centre between the fingers: the far side is beyond half the opening.
    assert_eq!(
        fault(&glass(0.025), &side(0.02, 0.03)),
        Some(GraspFault::TooWide)
    );
    // The closing line passes beside the glass.
    assert_eq!(
        fault(&glass(0.03), &side(0.05, 0.0)),
        Some(GraspFault::Misses)
    );
    // Each check alone.
    assert_eq!(
        fetch
            .fault(&side(0.01, 0.0), &glass(0.03), true, false)
            .unwrap(),
        None
    );
    assert_eq!(
        fetch
            .fault(&side(0.0, 0.0), &glass(0.045), false, true)
            .unwrap(),
        Some(GraspFault::PalmInside)
    );
}

#[test]
fn start_and_goal_lie_in_two_placement_foliations() {
    for name in ["fetch", "ur5"] {
        let robot = Robot::resolve(name, None).unwrap();
        let source = TaskSource::resolve(&robot.name, "carry_glass").unwrap();
        let p = generate(&robot, &source);
        let (counter, hutch) = (foliation(&p, "counter"), foliation(&p, "hutch"));
        assert_eq!(p.start_goal.len(), 10);
        for (s, g) in &p.start_goal {
            assert_eq!(s.manifold.foliation.0, counter, "{name}");
            assert_eq!(g.manifold.foliation.0, hutch, "{name}");
        }
        let starts: std::collections::BTreeSet<_> = p
            .start_goal
            .iter()
            .map(|(s, _)| s.manifold.co_parameter)
            .collect();
        assert_eq!(
            starts.len(),
            2,
            "{name}: both counter placements start a pair"
        );
        assert!(p.unreached().is_empty(), "{name}: {:?}", p.unreached());
        assert!(
            p.stranded_endpoints().is_empty(),
            "{name}: {:?}",
            p.stranded_endpoints()
        );
        assert!(p.foliations.iter().all(|f| f.dropped.is_empty()), "{name}");
        // The file round-trips with the cone.
        let back = Problem::from_json("p.json", &p.to_json()).unwrap();
        assert_eq!(back, p);
        let carry = &p.foliations[foliation(&p, "carry")];
        assert_eq!(carry.tolerance.as_ref().unwrap().cone.unwrap().tilt, 0.1);
    }
}

#[test]
fn dropped_placements_and_grasps_keep_the_file_indices_and_are_reported() {
    let robot = Robot::resolve("fetch", None).unwrap();
    // Placement 1 stands in the hutch's right wall (dropped); placement 3 is tipped over by
    // 0.3 rad, outside the cone, so no grasp intersection reaches it. Generator 1's grasps are
    // held 0 cm deep: the palm is inside the glass.
    let text = TASK
        .replace(
            "  { position = [0.6, -0.15, 0.78] },\n]",
            "  { position = [0.81, -0.03, 0.78] },\n  { position = [0.6, -0.15, 0.78] },\n  { position = [0.45, -0.3, 0.78], rpy = [0.3, 0.0, 0.0] },\n]",
        )
        .replace("placements = [0, 1] }", "placements = [0, 1, 2, 3] }")
        .replace("tilt = [0.05, 0.12]\ndepth = 0.024", "tilt = [0.05, 0.12]\ndepth = 0.0");
    let p = generate(&robot, &variant(&robot, "dropped", &text));
    let counter = &p.foliations[foliation(&p, "counter")];
    assert_eq!(
        counter.len(),
        4,
        "every placement of the file keeps its place"
    );
    assert_eq!(
        counter.dropped.iter().map(|d| d.index).collect::<Vec<_>>(),
        vec![1]
    );
    assert_eq!(p.stats.placements_dropped, 1);
    let carry_id = foliation(&p, "carry");
    let carry = &p.foliations[carry_id];
    assert_eq!(carry.kind, FoliationKind::Grasp);
    assert_eq!(carry.len(), 60);
    let dropped: Vec<usize> = carry.dropped.iter().map(|d| d.index).collect();
    assert_eq!(
        dropped,
        (40..60).collect::<Vec<_>>(),
        "generator 1's grasps"
    );
    assert!(carry
        .dropped
        .iter()
        .all(|d| d.reason == GraspFault::PalmInside.reason()));
    assert_eq!(p.stats.grasps_dropped, 20);
    // Nothing uses a dropped co-parameter; the placements keep their file positions.
    let counter_id = foliation(&p, "counter");
    for x in &p.intersections {
        for m in [x.a, x.b] {
            assert!(
                !p.foliations[m.foliation.0].is_dropped(m.co_parameter),
                "{m:?}"
            );
        }
    }
    let spec_placement =
        |i: usize| TaskSpec::parse("d.toml", "d", &text).unwrap().foliations[0].placements[i];
    for (s, _) in &p.start_goal {
        assert_eq!(s.manifold.foliation.0, counter_id);
        assert_ne!(s.manifold.co_parameter, 1);
        assert_eq!(
            counter.co_parameters[s.manifold.co_parameter],
            spec_placement(s.manifold.co_parameter)
        );
    }
    // Placement 3 is reached by no intersection, and named.
    let unreached = p.unreached();
    assert_eq!(unreached.len(), 1, "{unreached:?}");
    assert_eq!(
        (
            unreached[0].manifold.foliation.0,
            unreached[0].manifold.co_parameter
        ),
        (counter_id, 3)
    );
    // A check that drops every grasp of a set fails generation, naming the set.
    let all = text.replace("depth = 0.02 ", "depth = 0.0 ");
    let source = variant(&robot, "all-dropped", &all);
    let e = load_problem(&robot, &source, 0, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("grasps.glass") && e.contains("every one of the 60"),
        "{e}"
    );
}

#[test]
fn the_glass_is_carried_upright_on_both_robots_with_verified_solutions() {
    for name in ["fetch", "ur5"] {
        let robot = Robot::resolve(name, None).unwrap();
        let source = TaskSource::resolve(&robot.name, "carry_glass").unwrap();
        let problem = generate(&robot, &source);
        let scene = source.scene(&source.spec().unwrap()).unwrap();
        let mut world = World::new(&robot).unwrap();
        world.set_scene(&scene).unwrap();
        let (counter, hutch) = (foliation(&problem, "counter"), foliation(&problem, "hutch"));
        for (planner, trial) in [(PlannerKind::Mtg, 0), (PlannerKind::RepMap, 1)] {
            let record =
                common::verified_query(&robot, &scene, &problem, planner, (trial, 7), &mut world);
            let segs = &record.result.segments;
            assert_eq!(segs.first().unwrap().manifold.foliation.0, counter);
            assert_eq!(segs.last().unwrap().manifold.foliation.0, hutch);
            // Densely, at every waypoint and along every chord: the glass's axis within the cone.
            let (mut worst, mut carried, mut yaws) = (0.0f64, 0, Vec::new());
            for s in segs {
                let Some(c) = &s.constraint else { continue };
                assert_eq!(c.tilt_tolerance, Some(0.1));
                let reference = c.reference.to_isometry();
                for w in s.waypoints.windows(2) {
                    for k in 0..=20 {
                        let t = k as f64 / 20.0;
                        let q: Vec<f64> = w[0]
                            .iter()
                            .zip(&w[1])
                            .map(|(a, b)| a + t * (b - a))
                            .collect();
                        let object = c.object_pose(&mut world, &q).unwrap();
                        worst = worst.max(common::tilt_between(&reference, &object));
                        yaws.push(c.tolerance().cone_errors(&object)[1]);
                        carried += 1;
                    }
                }
            }
            assert!(carried > 0, "{name} {planner}: the glass was never carried");
            assert!(
                worst <= 0.1 + 1e-3,
                "{name} {planner}: tilt {worst} beyond 0.1"
            );
            let spread = yaws.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - yaws.iter().cloned().fold(f64::INFINITY, f64::min);
            eprintln!(
                "{name} {planner}: {} segments, worst tilt {worst:.4} rad over {carried} states, yaw spread {spread:.2} rad",
                segs.len()
            );
        }
    }
}
