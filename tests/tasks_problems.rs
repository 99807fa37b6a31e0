//! The seven paper tasks on both robots: every generated intersection re-checked independently,
//! start → goal reachable through intersections, determinism, the problem file round trip, and
//! malformed task files rejected with the field named.

mod common;

use std::collections::{HashSet, VecDeque};

use foliated::foliation::{FoliationKind, ManifoldId, Problem};
use foliated::tasks::{generate, load_problem, segment_valid, TaskSource, TaskSpec, PAPER_TASKS};
use foliated::world::{Robot, Validity, World};

fn problem(robot: &Robot, task: &str, seed: u64) -> Problem {
    let source = TaskSource::resolve(&robot.name, task).unwrap();
    load_problem(robot, &source, seed, false).unwrap().0
}

/// Re-checks every intersection: valid in both manifolds' worlds, the gripper where the grasp
/// puts it, the object inside every grasp manifold's tolerance, the approach segment free.
fn recheck(robot: &Robot, p: &Problem) {
    let source = TaskSource::resolve(&robot.name, &p.task).unwrap();
    let spec = source.spec().unwrap();
    let mut w = World::new(robot).unwrap();
    w.set_scene(&source.scene(&spec).unwrap()).unwrap();
    let ee = w.link_index(&p.end_effector).unwrap();
    // Every configuration the generator writes lies within the joint bounds (the C ABI and the
    // planners' state spaces refuse any other).
    let bounds = w.bounds().to_vec();
    let within = |q: &[f64]| {
        q.len() == bounds.len()
            && q.iter()
                .zip(&bounds)
                .all(|(x, (lo, hi))| lo <= x && x <= hi)
    };
    for (k, (s, g)) in p.start_goal.iter().enumerate() {
        assert!(
            within(&s.q) && within(&g.q),
            "{} pair {k}: start or goal outside the joint bounds",
            p.task
        );
    }
    for (i, x) in p.intersections.iter().enumerate() {
        assert!(
            within(&x.q),
            "{} intersection {i} outside the joint bounds: {:?}",
            p.task,
            x.q
        );
        let gripper = w.link_pose(&x.q, ee).unwrap();
        for m in [x.a, x.b] {
            p.prepare_world(&mut w, m).unwrap();
            let report = w.check_report(&x.q).unwrap();
            assert_eq!(
                report.status,
                Validity::Valid,
                "{} intersection {i} invalid in {m:?}: {:?}",
                p.task,
                report.pairs
            );
            let f = p.foliation(m.foliation);
            if f.kind == FoliationKind::Grasp {
                let object = gripper * f.co_parameters[m.co_parameter].inverse();
                let v = f.tolerance.as_ref().unwrap().excess(&object);
                assert!(
                    v < 1e-4,
                    "{} intersection {i}: object outside `{}` by {v}",
                    p.task,
                    f.name
                );
            }
        }
        let (pl, gr) = if p.foliation(x.a.foliation).kind == FoliationKind::Placement {
            (x.a, x.b)
        } else {
            (x.b, x.a)
        };
        if p.foliation(pl.foliation).kind == FoliationKind::Placement {
            // The gripper is at placement * grasp.
            let target = p.foliation(pl.foliation).co_parameters[pl.co_parameter]
                * p.foliation(gr.foliation).co_parameters[gr.co_parameter];
            assert!(
                common::pose_distance(&gripper, &target) < 1e-4,
                "{} intersection {i}: gripper not at the grasp",
                p.task
            );
            let pre = x
                .pre_grasp
                .as_ref()
                .expect("grasp/release intersections carry their approach");
            p.prepare_world(&mut w, pl).unwrap();
            assert!(
                segment_valid(&mut w, pre, &x.q),
                "{} intersection {i}: approach collides",
                p.task
            );
            let back = (w.link_pose(pre, ee).unwrap().translation.vector
                - gripper.translation.vector)
                .norm();
            assert!(
                (back - 0.05).abs() < 1e-4,
                "{} intersection {i}: approach is {back} m",
                p.task
            );
        }
    }
}

/// Whether the goal manifold can be reached from the start manifold through intersections.
fn reachable(p: &Problem, start: ManifoldId, goal: ManifoldId) -> bool {
    let mut seen = HashSet::from([start]);
    let mut queue = VecDeque::from([start]);
    while let Some(m) = queue.pop_front() {
        if m == goal {
            return true;
        }
        for (_, n) in p.intersections_of(m) {
            if seen.insert(n) {
                queue.push_back(n);
            }
        }
    }
    false
}

/// Intersections of one grasp manifold whose gripper poses are equal (a handover at a pose another
/// intersection of the grasp already holds, as pour → pour-done and pour-done → place) must be one
/// configuration: on different IK branches a motion between them is a self-motion across the arm's
/// branches, which the motion planner rarely finds. Returns the number of such pairs checked.
fn same_pose_pairs_share_a_branch(robot: &Robot, p: &Problem) -> usize {
    let mut w = World::new(robot).unwrap();
    let ee = w.link_index(&p.end_effector).unwrap();
    let poses: Vec<_> = p
        .intersections
        .iter()
        .map(|x| w.link_pose(&x.q, ee).unwrap())
        .collect();
    let mut checked = 0;
    for (i, x) in p.intersections.iter().enumerate() {
        for (j, y) in p.intersections.iter().enumerate().skip(i + 1) {
            let shared = [x.a, x.b].into_iter().find(|m| {
                (*m == y.a || *m == y.b) && p.foliation(m.foliation).kind == FoliationKind::Grasp
            });
            let Some(m) = shared else { continue };
            if common::pose_distance(&poses[i], &poses[j]) > 1e-4 {
                continue;
            }
            checked += 1;
            let gap =
                x.q.iter()
                    .zip(&y.q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
            assert!(
                gap < 1e-2,
                "{} {}: intersections {i} and {j} of {m:?} hold the same gripper pose on different IK \
                 branches ({gap:.3} rad apart)",
                robot.name,
                p.task
            );
            // One configuration, so one branch label (`Intersection::branch`).
            assert_eq!(
                x.branch, y.branch,
                "{} {}: intersections {i} and {j} of {m:?} are one configuration with two branch labels",
                robot.name, p.task
            );
        }
    }
    checked
}

fn check_all(robot_name: &str) {
    let robot = Robot::resolve(robot_name, None).unwrap();
    let mut handovers = 0;
    for task in PAPER_TASKS {
        let p = problem(&robot, task, 0);
        handovers += same_pose_pairs_share_a_branch(&robot, &p);
        assert!(
            !p.intersections.is_empty(),
            "{robot_name} {task}: no intersections"
        );
        assert_eq!(p.start_goal.len(), 50);
        // Every generated intersection knows its IK branch, so planners can tell which
        // intersections a grasp manifold joins (`Problem::joined_in`).
        assert!(
            p.intersections.iter().all(|x| x.branch.is_some()),
            "{robot_name} {task}: an intersection without a branch"
        );
        recheck(&robot, &p);
        let reach = p
            .start_goal
            .iter()
            .filter(|(s, g)| reachable(&p, s.manifold, g.manifold))
            .count();
        assert!(
            reach > 0,
            "{robot_name} {task}: no start/goal pair is connected through intersections"
        );
        // Every query can leave its start and reach its goal on an IK branch its grasps share:
        // with 600 of its 900 (placement, grasp) pairs tried, UR5 rearrange_shelf's goal
        // placement 11 had one intersection, on a branch of its own.
        assert_eq!(
            p.stranded_endpoints(),
            vec![],
            "{robot_name} {task}: start or goal manifolds no way leaves"
        );
        for f in &p.foliations {
            let s = &f.similarity;
            for i in 0..f.len() {
                assert_eq!(s.get(i, i), 1.0);
                for j in 0..f.len() {
                    assert_eq!(s.get(i, j), s.get(j, i));
                    assert!((0.0..=1.0).contains(&s.get(i, j)));
                }
            }
        }
    }
    // pour_water's pour → pour-done → place handovers hold one pose: the check above saw them.
    assert!(
        handovers > 10,
        "{robot_name}: only {handovers} same-pose handover pairs"
    );
}

#[test]
fn fetch_tasks_generate_with_checked_intersections_and_connected_goals() {
    check_all("fetch");
}

#[test]
fn ur5_tasks_generate_with_checked_intersections_and_connected_goals() {
    check_all("ur5");
}

/// A grasp's intersections are carried along its manifolds, each from one in a manifold they
/// share: on Fetch pour_water a transport's exit into the pour is carried from the transport's
/// entries (the cup moved upright along the transport line), so where the arm can follow, entry
/// and exit share a branch and the roadmap joins them without a crossing. Carried from the
/// nearest intersection of any manifold instead (the goal placement's release, 14 cm from the pour
/// pose), no grasp with a whole chain (entry, pour, ..., release at the goal) had its transport's
/// entry on its exit's branch, and every lead crossed branches.
#[test]
fn a_grasps_intersections_are_carried_inside_the_manifolds_they_share() {
    let robot = Robot::resolve("fetch", None).unwrap();
    let p = problem(&robot, "pour_water", 0);
    let transport = p
        .foliations
        .iter()
        .position(|f| f.name == "transport")
        .unwrap();
    let in_transport = |x: &foliated::foliation::Intersection| {
        [x.a, x.b].into_iter().find(|m| m.foliation.0 == transport)
    };
    // Transports with an entry and an exit, and those with an entry on the exit's branch.
    let (mut both, mut joined) = (HashSet::new(), HashSet::new());
    for exit in p
        .intersections
        .iter()
        .filter(|x| x.a.foliation.0 == transport)
    {
        let entries: Vec<_> = p
            .intersections
            .iter()
            .filter(|x| in_transport(x) == Some(exit.a) && x.a.foliation.0 != transport)
            .collect();
        if !entries.is_empty() {
            both.insert(exit.a.co_parameter);
        }
        if entries.iter().any(|x| x.branch == exit.branch) {
            joined.insert(exit.a.co_parameter);
        }
    }
    // 21 of 25 (seed 0); carried from the nearest intersection of any manifold, 14 of 25.
    assert!(
        both.len() >= 10 && joined.len() * 4 >= both.len() * 3,
        "{} of {} transports have an entry on their exit's branch",
        joined.len(),
        both.len()
    );
}

#[test]
fn generation_is_deterministic_and_the_problem_file_round_trips() {
    let robot = Robot::resolve("fetch", None).unwrap();
    // Everything but the wall-clock time must be equal.
    let timeless = |mut p: Problem| {
        p.stats.time_s = 0.0;
        p
    };
    let a = timeless(problem(&robot, "open_drawer", 5));
    let b = timeless(problem(&robot, "open_drawer", 5));
    assert_eq!(a.to_json(), b.to_json());
    let c = timeless(problem(&robot, "open_drawer", 6));
    assert_ne!(a.key, c.key);
    assert_ne!(a.to_json(), c.to_json());
    let back = Problem::from_json("drawer.json", &a.to_json()).unwrap();
    assert_eq!(back, a);
}

#[test]
fn cached_problem_equals_generated_one() {
    let dir = std::env::temp_dir().join(format!("foliated-cache-{}", std::process::id()));
    std::env::set_var("FOLIATED_CACHE", &dir);
    let robot = Robot::resolve("fetch", None).unwrap();
    let source = TaskSource::resolve("fetch", "slide_cup").unwrap();
    let (first, cached1) = load_problem(&robot, &source, 3, true).unwrap();
    let (second, cached2) = load_problem(&robot, &source, 3, true).unwrap();
    assert!(!cached1 && cached2);
    assert_eq!(first, second);
    let _ = std::fs::remove_dir_all(dir);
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

const GOOD: &str = r#"
scene = "slide_cup"
[grasps.side]
generator = "around"
count = 4
[[foliation]]
name = "un-grasp"
kind = "placement"
placements = [{ position = [0.68, -0.55, 0.78] }, { position = [0.68, -0.15, 0.78] }]
[[foliation]]
name = "slide"
kind = "grasp"
grasps = "side"
reference = { position = [0.68, -0.55, 0.78] }
position_tolerance = [inf, inf, 0.0008]
orientation_tolerance = [0.01, 0.01, 0.01]
[[intersection]]
between = ["un-grasp", "slide"]
[start_goal]
foliation = "un-grasp"
"#;

#[test]
fn a_minimal_task_file_parses_and_generates() {
    let spec = TaskSpec::parse("good.toml", "good", GOOD).unwrap();
    assert_eq!(spec.foliations.len(), 2);
    let robot = Robot::resolve("fetch", None).unwrap();
    let scene = foliated::world::Scene::resolve("slide_cup").unwrap();
    let p = generate(&spec, &robot, &scene, 1, "k".into()).unwrap();
    assert_eq!(p.foliations[1].len(), 4);
}

#[test]
fn malformed_task_files_name_the_field() {
    rejected(
        &GOOD.replace(
            "between = [\"un-grasp\", \"slide\"]",
            "between = [\"un-grasp\", \"slid\"]",
        ),
        "intersection[0].between[1]",
    );
    rejected(
        &GOOD.replace("[inf, inf, 0.0008]", "[inf, inf, -0.0008]"),
        "foliation[1].position_tolerance[2]",
    );
    rejected(&GOOD.replace("scene = \"slide_cup\"", ""), "`scene`");
    rejected(
        &GOOD.replace("kind = \"grasp\"", "kind = \"hold\""),
        "foliation[1].kind",
    );
    rejected(
        &GOOD.replace("grasps = \"side\"", "grasps = \"top\""),
        "foliation[1].grasps",
    );
    rejected(
        &GOOD.replace("orientation_tolerance = [0.01, 0.01, 0.01]", ""),
        "foliation[1].orientation_tolerance",
    );
    rejected(
        &GOOD.replace("count = 4", "count = 4\ncolour = 1"),
        "colour",
    );
    rejected(&format!("{GOOD}start = [7]\n"), "start_goal.start");
}

#[test]
fn unknown_task_lists_the_shipped_ones() {
    let err = TaskSource::resolve("fetch", "juggle")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("unknown task `juggle`") && err.contains("slide_cup"),
        "{err}"
    );
}

/// `--grasps N`: every grasp set gets N grasps and every intersection entry's attempts (the
/// robot section's too) scale by N / the set's count; 0 and counts beyond the limit are refused.
#[test]
fn a_task_with_another_grasp_count_scales_its_attempts() {
    use foliated::tasks::IntersectionSpec;
    let attempts = |s: &TaskSpec| -> Vec<usize> {
        s.intersections
            .iter()
            .map(|i| match i {
                IntersectionSpec::PlacementGrasp { attempts, .. } => *attempts,
                IntersectionSpec::GraspGrasp { attempts, .. } => *attempts,
            })
            .collect()
    };
    for (robot, task, own) in [("fetch", "slide_cup", 150), ("ur5", "rearrange_shelf", 150)] {
        let base = TaskSource::resolve(robot, task).unwrap();
        let before = base.spec().unwrap();
        assert_eq!(before.grasp_sets["side"].count(), own);
        let scaled = TaskSource::resolve_with(robot, task, Some(50)).unwrap();
        assert!(scaled.file.ends_with("(grasps 50)"), "{}", scaled.file);
        let after = scaled.spec().unwrap();
        assert_eq!(after.name, before.name);
        assert_eq!(after.grasp_sets["side"].count(), 50);
        let expect: Vec<usize> = attempts(&before).iter().map(|a| a.div_ceil(3)).collect();
        assert_eq!(attempts(&after), expect, "{robot} {task}");
        assert_eq!(after.foliations.len(), before.foliations.len());
    }
    // The UR5's shelf section sets 900 attempts per foliation: scaled too.
    let ur5 = TaskSource::resolve_with("ur5", "rearrange_shelf", Some(300)).unwrap();
    assert!(attempts(&ur5.spec().unwrap()).iter().all(|&a| a == 1800));
    for bad in [0, 2001] {
        let err = TaskSource::resolve_with("fetch", "slide_cup", Some(bad))
            .unwrap_err()
            .to_string();
        assert!(err.contains("grasps") && err.contains("1..=2000"), "{err}");
    }
}
