//! Robot description files (`NAME.toml`) and the third robot, the Panda: its kinematics against
//! the published DH table, the mount (FK, Jacobian, IK and collision all in the world frame), the
//! description's parse errors, grasps mapped onto a z-approach tool frame, and the shipped
//! slide_cup, open_drawer and navigate_maze planned and verified on it.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::path::{Path, PathBuf};

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use foliated::planners::{by_name, solve, SolveOptions};
use foliated::repmap::RepMapParams;
use foliated::tasks::{load_problem, TaskSource};
use foliated::world::{IkOptions, Robot, Scene, Validity, World, WorldError};

/// The Panda's modified (Craig) DH table (a, d, alpha), Franka Control Interface documentation
/// ("Robot and interface specifications"), written here independently of the URDF and its script.
const DH: [(f64, f64, f64); 7] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -FRAC_PI_2),
    (0.0, 0.316, FRAC_PI_2),
    (0.0825, 0.0, FRAC_PI_2),
    (-0.0825, 0.384, -FRAC_PI_2),
    (0.0, 0.0, FRAC_PI_2),
    (0.088, 0.0, FRAC_PI_2),
];

/// The flange (panda_link8) pose in panda_link0 by the DH chain: Rx(α) Tx(a) Rz(θ) Tz(d) per joint.
fn dh_flange(q: &[f64]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    for (&(a, d, alpha), &theta) in DH.iter().zip(q) {
        t = t
            * Isometry3::rotation(Vector3::x() * alpha)
            * Isometry3::translation(a, 0.0, 0.0)
            * Isometry3::rotation(Vector3::z() * theta)
            * Isometry3::translation(0.0, 0.0, d);
    }
    t * Isometry3::translation(0.0, 0.0, 0.107)
}

/// panda.toml's mount: panda_link0 at (0.15, -0.1, 0.6), not rotated.
fn panda_mount() -> Isometry3<f64> {
    Isometry3::translation(0.15, -0.1, 0.6)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-robot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A directory holding copies of the Panda's URDF and SRDF as `arm.urdf`/`arm.srdf` and a
/// description `arm.toml` with `body` (its urdf/srdf keys added).
fn byo_robot(name: &str, body: &str) -> PathBuf {
    let dir = scratch(name);
    let panda = common::repo().join("data/robots/panda");
    std::fs::copy(panda.join("panda.urdf"), dir.join("arm.urdf")).unwrap();
    std::fs::copy(panda.join("panda.srdf"), dir.join("arm.srdf")).unwrap();
    std::fs::write(
        dir.join("arm.toml"),
        format!("urdf = \"arm.urdf\"\nsrdf = \"arm.srdf\"\n{body}"),
    )
    .unwrap();
    dir.join("arm.toml")
}

#[test]
fn the_all_zero_flange_is_where_the_dh_table_puts_it_by_hand() {
    // By hand from the table: the joints' z offsets 0.333 + 0.316 + 0.384 = 1.033 up, joint 4 and
    // 5's a = ±0.0825 cancel, joint 7's a = 0.088 along x, and the flange 0.107 down (z7 points
    // down: Rx(π/2) from joint 6 and 7 each): (0.088, 0, 0.926), rotation diag(1, -1, -1).
    let by_hand = Isometry3::from_parts(
        Translation3::new(0.088, 0.0, 0.926),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    );
    assert!(common::pose_distance(&dh_flange(&[0.0; 7]), &by_hand) < 1e-12);
    let robot = Robot::resolve("panda", None).unwrap();
    let mut w = World::new(&robot).unwrap();
    let i = w.link_index("panda_link8").unwrap();
    let got = w.fk(&[0.0; 7]).unwrap()[i];
    assert!(
        common::pose_distance(&got, &(panda_mount() * by_hand)) < 1e-9,
        "{got:?}"
    );
    // The tool centre point: the hand turned by -π/4 on the flange, 0.1034 m out along z.
    let tcp = w.link_index("panda_hand_tcp").unwrap();
    let p = w.fk(&[0.0; 7]).unwrap()[tcp].translation.vector;
    assert!(
        (p - Vector3::new(0.238, -0.1, 0.6 + 0.926 - 0.1034)).norm() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn fk_agrees_with_the_dh_chain_everywhere_and_ready_is_free() {
    let robot = Robot::resolve("panda", None).unwrap();
    assert_eq!(robot.srdf.group_joints.len(), 7);
    assert_eq!(robot.srdf.end_effector, "panda_hand_tcp");
    let mut w = World::new(&robot).unwrap();
    let flange = w.link_index("panda_link8").unwrap();
    let tcp = w.link_index("panda_hand_tcp").unwrap();
    let mut rng = common::TestRng(17);
    let hand =
        Isometry3::rotation(Vector3::z() * -FRAC_PI_4) * Isometry3::translation(0.0, 0.0, 0.1034);
    for _ in 0..50 {
        let q = rng.config(w.bounds());
        let poses = w.fk(&q).unwrap();
        let want = panda_mount() * dh_flange(&q);
        assert!(common::pose_distance(&poses[flange], &want) < 1e-9, "{q:?}");
        assert!(
            common::pose_distance(&poses[tcp], &(want * hand)) < 1e-9,
            "{q:?}"
        );
    }
    // The published limits (Franka documentation), in group order.
    let want = [
        (-2.8973, 2.8973),
        (-1.7628, 1.7628),
        (-2.8973, 2.8973),
        (-3.0718, -0.0698),
        (-2.8973, 2.8973),
        (-0.0175, 3.7525),
        (-2.8973, 2.8973),
    ];
    assert_eq!(w.bounds(), &want[..]);
    // `ready` (MoveIt's name), the start of every task: free of self-collision, the hand pointing down.
    let ready = robot.srdf.initial.clone();
    assert_eq!(ready.len(), 7);
    assert!((ready[3] + 3.0 * FRAC_PI_4).abs() < 1e-12);
    assert_eq!(w.check(&ready).unwrap(), Validity::Valid);
    let z = w.fk(&ready).unwrap()[tcp].rotation * Vector3::z();
    assert!((z + Vector3::z()).norm() < 1e-9, "{z:?}");
    // The finger joints stay outside the group, held open by the `open` state.
    assert_eq!(
        robot.srdf.fixed_joints,
        vec![
            ("panda_finger_joint1".to_owned(), 0.04),
            ("panda_finger_joint2".to_owned(), 0.04)
        ]
    );
}

#[test]
fn a_mount_moves_fk_jacobian_ik_and_collision_into_the_world_frame() {
    let mount = Isometry3::from_parts(
        Translation3::new(0.3, -0.2, 0.5),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7),
    );
    let file = byo_robot(
        "mount",
        "end_effector = \"panda_hand_tcp\"\napproach_axis = \"z\"\ninitial_state = \"ready\"\nfixed_state = \"open\"\nmount = { position = [0.3, -0.2, 0.5], rpy = [0.1, -0.2, 0.7] }\n",
    );
    let mounted = Robot::resolve(file.to_str().unwrap(), None).unwrap();
    assert_eq!(mounted.name, "arm");
    // The same robot at the origin (the finger joints held open in both).
    let origin = byo_robot("unmounted", "fixed_state = \"open\"\n");
    let bare = Robot::resolve(origin.to_str().unwrap(), None).unwrap();
    let (mut wm, mut wb) = (World::new(&mounted).unwrap(), World::new(&bare).unwrap());
    assert_eq!(wm.joint_names(), wb.joint_names());
    let tcp_m = wm.link_index("panda_hand_tcp").unwrap();
    let tcp_b = wb.link_index("panda_hand_tcp").unwrap();
    let mut rng = common::TestRng(5);
    let r = mount.rotation.to_rotation_matrix();
    for _ in 0..20 {
        let q = rng.config(wb.bounds());
        let (pm, pb) = (wm.fk(&q).unwrap(), wb.fk(&q).unwrap());
        for (name, p) in wb.link_names().iter().zip(&pb) {
            let i = wm.link_index(name).unwrap();
            assert!(common::pose_distance(&pm[i], &(mount * p)) < 1e-9, "{name}");
        }
        let (jm, jb) = (
            wm.jacobian(&q, tcp_m).unwrap(),
            wb.jacobian(&q, tcp_b).unwrap(),
        );
        for c in 0..7 {
            let lin = r * Vector3::new(jb[(0, c)], jb[(1, c)], jb[(2, c)]);
            let ang = r * Vector3::new(jb[(3, c)], jb[(4, c)], jb[(5, c)]);
            for k in 0..3 {
                assert!((jm[(k, c)] - lin[k]).abs() < 1e-9);
                assert!((jm[(3 + k, c)] - ang[k]).abs() < 1e-9);
            }
        }
    }
    // IK: a world-frame target is reached in the world frame.
    let q = mounted.srdf.initial.clone();
    let target = wm.fk(&q).unwrap()[tcp_m] * Isometry3::translation(0.05, 0.0, 0.03);
    let opts = IkOptions {
        seed: 3,
        initial: Some(q.clone()),
        ..Default::default()
    };
    let sol = wm
        .ik(tcp_m, &target, &opts)
        .unwrap()
        .expect("IK reaches a nearby pose");
    assert!(common::pose_distance(&wm.fk(&sol).unwrap()[tcp_m], &target) < 1e-5);
    // Collision: a box at the mounted hand collides; the same box where the unmounted hand is does not.
    let scene_at = |p: Vector3<f64>| {
        let dir = scratch("mount-scene");
        let path = dir.join("s.toml");
        std::fs::write(
            &path,
            format!(
                "name = \"s\"\n[[obstacle]]\nname = \"b\"\nshape = \"box\"\nsize = [0.03, 0.03, 0.03]\nposition = [{}, {}, {}]\n",
                p.x, p.y, p.z
            ),
        )
        .unwrap();
        Scene::resolve(path.to_str().unwrap()).unwrap()
    };
    let hand_m = wm.fk(&q).unwrap()[wm.link_index("panda_hand").unwrap()]
        .translation
        .vector;
    let hand_b = wb.fk(&q).unwrap()[wb.link_index("panda_hand").unwrap()]
        .translation
        .vector;
    wm.set_scene(&scene_at(hand_m)).unwrap();
    assert_eq!(wm.check(&q).unwrap(), Validity::EnvCollision);
    wm.set_scene(&scene_at(hand_b)).unwrap();
    assert_eq!(wm.check(&q).unwrap(), Validity::Valid);
}

#[test]
fn description_errors_name_the_file_the_field_and_what_was_expected() {
    let expect = |name: &str, body: &str, needles: &[&str]| {
        let file = byo_robot(name, body);
        let e = Robot::resolve(file.to_str().unwrap(), None).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("arm.toml") || text.contains("arm."), "{text}");
        for n in needles {
            assert!(text.contains(n), "{body:?}: `{text}` lacks `{n}`");
        }
        e
    };
    expect(
        "unknown",
        "colour = \"red\"\n",
        &["arm.toml", "unknown field `colour`"],
    );
    expect(
        "axis",
        "approach_axis = \"up\"\n",
        &["arm.toml", "`approach_axis`", "x, y, z, -x, -y or -z"],
    );
    expect(
        "parallel",
        "approach_axis = \"z\"\nclosing_axis = \"-z\"\n",
        &["`closing_axis`", "perpendicular"],
    );
    expect(
        "mount",
        "mount = { position = [0.0, 1.0] }\n",
        &["`mount.position`", "exactly 3"],
    );
    expect(
        "mount-inf",
        "mount = { rpy = [0.0, inf, 0.0] }\n",
        &["`mount.rpy`", "finite"],
    );
    expect(
        "ee",
        "end_effector = \"panda_hand_tool\"\n",
        &["`end_effector`", "panda_hand_tool", "not a link"],
    );
    let e = expect("state", "initial_state = \"home\"\n", &["arm.srdf", "home"]);
    assert!(matches!(e, WorldError::Robot { .. }));
    // A path that does not exist.
    let file = byo_robot("nofile", "");
    std::fs::remove_file(file.with_file_name("arm.urdf")).unwrap();
    let e = Robot::resolve(file.to_str().unwrap(), None).unwrap_err();
    assert!(
        matches!(e, WorldError::Io { .. }) && e.to_string().contains("arm.urdf"),
        "{e}"
    );
    // Without initial_state the SRDF must have `initial` for a task; `ready` is there.
    let file = byo_robot("noinitial", "");
    let r = Robot::resolve(file.to_str().unwrap(), None).unwrap();
    assert!(r.srdf.initial.is_empty());
    assert_eq!(
        r.srdf.group_joints.len(),
        7,
        "the group is the end effector's parent_group"
    );
}

#[test]
fn the_shipped_descriptions_keep_fetch_and_ur5_as_they_were() {
    for name in ["fetch", "ur5"] {
        let r = Robot::resolve(name, None).unwrap();
        let (urdf, srdf) = foliated::data::robot(name).unwrap();
        assert_eq!(
            r.urdf, urdf,
            "{name}: an identity mount leaves the URDF as written"
        );
        let plain = Robot::from_text(name, "u", urdf, "s", srdf, PathBuf::new()).unwrap();
        assert_eq!(r.srdf, plain.srdf);
        assert_eq!(r.tool, foliated::world::ToolFrame::default());
        assert_eq!(
            r.gmm.as_deref(),
            Some(Path::new(&format!(
                "data/gmm/{}.json",
                foliated::data::default_gmm(name).unwrap()
            )))
        );
        // The description file by path is the same robot.
        let path = common::repo().join(format!("data/robots/{name}/{name}.toml"));
        let by_path = Robot::resolve(path.to_str().unwrap(), None).unwrap();
        assert_eq!((by_path.urdf, by_path.srdf), (r.urdf, r.srdf));
    }
}

#[test]
fn grasps_are_mapped_onto_the_tool_frame_of_each_robot() {
    // slide_cup's side grasps: the approach axis (Panda tool z, Fetch gripper x) is horizontal
    // and points at the cup's axis; the closing axis (y on both) is horizontal too.
    for (name, approach) in [("panda", Vector3::z()), ("fetch", Vector3::x())] {
        let robot = Robot::resolve(name, None).unwrap();
        let source = TaskSource::resolve(&robot.name, "slide_cup").unwrap();
        let (problem, _) = load_problem(&robot, &source, 0, true).unwrap();
        let slide = problem
            .foliations
            .iter()
            .find(|f| f.name == "slide")
            .unwrap();
        assert_eq!(slide.co_parameters.len(), 150);
        // The per-robot override: the Panda holds the cup 1 cm further out, the Fetch on its axis.
        let depth = if name == "panda" { 0.01 } else { 0.0 };
        for g in &slide.co_parameters {
            let a = g.rotation * approach;
            let c = g.rotation * Vector3::y();
            assert!(a.z.abs() < 1e-9 && c.z.abs() < 1e-9, "{name}: {a:?} {c:?}");
            // The grasp point sits `depth` back from the axis along the approach: p + depth·a is on it.
            let on_axis = g.translation.vector + a * depth;
            assert!(on_axis.xy().norm() < 1e-9, "{name}: {on_axis:?}");
            let off_axis = g.translation.vector.xy().norm();
            assert!((off_axis - depth).abs() < 1e-9, "{name}: {off_axis}");
        }
    }
}

/// Plans trial `trial` of a shipped task on `robot` with `planner` and checks the solution
/// independently.
fn plans(robot: &Robot, task: &str, planner: &str, trial: usize) -> f64 {
    let source = TaskSource::resolve(&robot.name, task).unwrap();
    let (problem, _) = load_problem(robot, &source, 0, true).unwrap();
    let gmm = planner
        .starts_with("repmap")
        .then(|| foliated::data::load_robot_gmm(robot, None).unwrap());
    let params = RepMapParams::for_robot(&robot.name);
    let mut p = by_name(planner, &problem, gmm.as_ref(), &params).unwrap();
    let mut world = World::new(robot).unwrap();
    world
        .set_scene(&source.scene(&source.spec().unwrap()).unwrap())
        .unwrap();
    let (start, goal) = problem.start_goal[trial].clone();
    let opts = SolveOptions {
        seed: trial as u64,
        query_time: Some(20.0),
        ..Default::default()
    };
    let r = solve(
        &mut world,
        &problem,
        p.as_mut(),
        &start,
        &goal,
        &opts,
        false,
    );
    assert!(
        r.success,
        "{} {task} {planner}: {:?}",
        robot.name, r.failure
    );
    // The independent check (its own kinematics and parry, FCL compared).
    common::verify_segments(
        robot,
        task,
        &problem,
        (&start, &goal),
        &r.segments,
        &mut world,
    )
    .unwrap_or_else(|e| panic!("{} {task} {planner}: {e}", robot.name));
    r.planning_time_s
}

#[test]
fn the_panda_plans_slide_cup_open_drawer_and_navigate_maze() {
    let robot = Robot::resolve("panda", None).unwrap();
    for (task, trial) in [("slide_cup", 1), ("open_drawer", 1), ("navigate_maze", 2)] {
        for planner in ["mtg", "repmap"] {
            let t = plans(&robot, task, planner, trial);
            eprintln!("panda {task} trial {trial} {planner}: {t:.3} s");
        }
    }
}

#[test]
fn a_robot_given_as_urdf_srdf_and_description_plans_slide_cup_from_the_command_line() {
    // The Panda's URDF and SRDF unedited, under other names, with a description of its own: the
    // name `arm` has no section in the task files, so the shipped slide_cup is read as written.
    let file = byo_robot(
        "byo",
        "end_effector = \"panda_hand_tcp\"\napproach_axis = \"z\"\nclosing_axis = \"y\"\ninitial_state = \"ready\"\nfixed_state = \"open\"\ngmm = \"arm-k8.json\"\nmount = { position = [0.15, -0.1, 0.6], rpy = [0.0, 0.0, 0.0] }\n",
    );
    let f = file.to_str().unwrap();
    let cache = file.with_file_name("cache");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_foliated"))
            .args(args)
            .env("FOLIATED_CACHE", &cache)
            .output()
            .unwrap()
    };
    // No GMM yet: the error names the command that makes one.
    let out = run(&[
        "plan",
        "--robot",
        f,
        "--task",
        "slide_cup",
        "--planner",
        "repmap",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("foliated gmm fit --robot {f}")),
        "{err}"
    );
    // `gmm fit` writes where the description points.
    let out = run(&[
        "gmm",
        "fit",
        "--robot",
        f,
        "--paths",
        "60",
        "--components",
        "8",
        "--seed",
        "2",
        "--threads",
        "1",
        "--time",
        "0.5",
        "--restarts",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(file.with_file_name("arm-k8.json").is_file());
    for planner in ["mtg", "repmap"] {
        let out = run(&[
            "plan",
            "--robot",
            f,
            "--task",
            "slide_cup",
            "--planner",
            planner,
            "--trial",
            "1",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{planner}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["robot"], "arm");
        assert_eq!(v["verified"], true, "{planner}: {v}");
    }
    // --srdf instead of the description's SRDF, on `task show`; and beside a bare URDF.
    let moved = file.with_file_name("semantic.srdf");
    std::fs::rename(file.with_file_name("arm.srdf"), &moved).unwrap();
    let m = moved.to_str().unwrap();
    let out = run(&[
        "task",
        "show",
        "--robot",
        f,
        "--task",
        "slide_cup",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2), "the description's SRDF is gone");
    let out = run(&[
        "task",
        "show",
        "--robot",
        f,
        "--srdf",
        m,
        "--task",
        "slide_cup",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["intersections"].as_u64().unwrap() > 0, "{v}");
    let urdf = file.with_file_name("arm.urdf");
    let u = urdf.to_str().unwrap();
    let out = run(&[
        "task",
        "show",
        "--robot",
        u,
        "--srdf",
        m,
        "--task",
        "slide_cup",
    ]);
    // The bare URDF + SRDF has no `initial` state: the generator says how to name one.
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("initial_state"), "{err}");
    let out = run(&[
        "robot",
        "fk",
        "--robot",
        u,
        "--srdf",
        m,
        "--joints",
        "0,0,0,0,0,0,0",
        "--link",
        "panda_link8",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let t = &v["links"]["panda_link8"]["translation"];
    assert!(
        (t[0].as_f64().unwrap() - 0.088).abs() < 1e-9,
        "unmounted: {t}"
    );
    assert!(
        (t[2].as_f64().unwrap() - 0.926).abs() < 1e-9,
        "unmounted: {t}"
    );
}
