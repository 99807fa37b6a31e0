//! Hostile input at the parsers (issue 14): counts beyond the documented limits (`src/limits.rs`,
//! `docs/limits.md`), arrays of the wrong length, non-finite numbers, malformed robot trees, endless
//! files. Each must fail fast with a typed error naming the file and the field, never allocate for
//! the count, never load as if it were fine.

mod common;

use std::path::Path;
use std::time::Instant;

use common::rejects;
use foliated::gmm::GmmError;
use foliated::limits;
use foliated::tasks::{TaskError, TaskSpec};
use foliated::world::{Robot, Scene, WorldError};

fn slide_cup() -> String {
    foliated::data::task("slide_cup")
        .expect("shipped")
        .to_owned()
}

/// `slide_cup` with `from` replaced by `to` (which must occur).
fn task_with(from: &str, to: &str) -> String {
    let t = slide_cup();
    assert!(t.contains(from), "`{from}` is not in slide_cup.toml");
    t.replacen(from, to, 1)
}

fn parse_task(text: &str) -> Result<TaskSpec, TaskError> {
    TaskSpec::parse("t.toml", "t", text)
}

#[test]
fn the_shipped_tasks_scenes_and_robots_are_within_the_limits() {
    for robot in foliated::data::robot_names() {
        let r = Robot::resolve(robot, None).expect(robot);
        for task in foliated::data::task_names() {
            let text = foliated::data::task(task).unwrap();
            TaskSpec::parse_for(task, task, text, Some(robot))
                .unwrap_or_else(|e| panic!("{robot}/{task}: {e}"));
        }
        assert!(!r.srdf.group_joints.is_empty());
    }
    for scene in foliated::data::scene_names() {
        Scene::resolve(scene).unwrap_or_else(|e| panic!("{scene}: {e}"));
    }
}

#[test]
fn task_counts_beyond_the_limits_fail_before_allocating() {
    let cases: Vec<(String, &str)> = vec![
        (
            task_with("count = 150", "count = 1000000000"),
            "grasps.side.count",
        ),
        (
            task_with("count = 150", "count = 9223372036854775807"),
            "grasps.side.count",
        ),
        (
            task_with("pairs = 50", "pairs = 1000000000000"),
            "start_goal.pairs",
        ),
        (
            task_with("attempts = 300", "attempts = 1000000000"),
            "intersection[0].attempts",
        ),
        (
            task_with(
                "pairs = 50",
                "pairs = 50\n\n[generation]\nik_restarts = 4000000000",
            ),
            "generation.ik_restarts",
        ),
        (
            task_with(
                "{ position = [0.68, -0.15, 0.78] },",
                "{ grid = { x = [0, 1, 10000], y = [0, 1, 10000], z = [0, 0, 1] } },",
            ),
            "foliation[0].placements[1].grid",
        ),
        (
            task_with(
                "{ position = [0.68, -0.15, 0.78] },",
                "{ position = [0.68, -0.15, 0.78], yaw_range = [0, 1, 1e9] },",
            ),
            "foliation[0].placements[1].yaw_range",
        ),
        (
            task_with(
                "{ position = [0.68, -0.15, 0.78] },",
                "{ line = { from = [0, 0, 0], to = [1, 1, 1], count = 100000000 } },",
            ),
            "foliation[0].placements[1].line.count",
        ),
        (
            task_with("height = [-0.03, 0.03]", "height = [-1e308, 1e308]"),
            "grasps.side.height",
        ),
    ];
    for (text, field) in cases {
        let t = Instant::now();
        let e = parse_task(&text).expect_err(field);
        let msg = e.to_string();
        assert!(
            matches!(e, TaskError::Limit(_)),
            "{field}: expected a limit error, got {msg}"
        );
        assert!(msg.contains(field) && msg.starts_with("t.toml: "), "{msg}");
        assert!(msg.contains("limit"), "{msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
        // Numbers are written short (-1e308, not 309 digits).
        assert!(msg.len() < 200, "{} characters: {msg}", msg.len());
        assert!(
            t.elapsed().as_secs_f64() < 1.0,
            "{field} took {:?}",
            t.elapsed()
        );
    }
}

#[test]
fn task_arrays_of_the_wrong_length_and_non_finite_numbers_are_errors() {
    for (from, to) in [
        (
            "{ position = [0.68, -0.55, 0.78] }",
            "{ position = [0.68, -0.55, 0.78, 5] }",
        ),
        (
            "orientation_tolerance = [0.01, 0.01, 0.01]",
            "orientation_tolerance = [0.01, 0.01, 0.01, 0.01]",
        ),
        ("rpy = [0.0, 0.0, 0.0]", "rpy = [0.0, 0.0, 0.0, 0.0, 0.0]"),
        (
            "between = [\"un-grasp\", \"slide\"]",
            "between = [\"un-grasp\", \"slide\", \"slide\"]",
        ),
        ("height = [-0.03, 0.03]", "height = [-0.03]"),
        (
            "position_tolerance = [inf, inf, 0.0008]",
            "position_tolerance = [inf, 0.0008]",
        ),
    ] {
        let e = parse_task(&task_with(from, to)).expect_err(to);
        let msg = e.to_string();
        assert!(matches!(e, TaskError::Toml { .. }), "{to}: {msg}");
        assert!(msg.contains("line ") && msg.contains("column "), "{msg}");
        assert!(msg.contains("exactly"), "{msg}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
    for (from, to, field) in [
        (
            "{ position = [0.68, -0.55, 0.78] }",
            "{ position = [nan, -0.55, 0.78] }",
            "placements[0]",
        ),
        (
            "{ position = [0.68, -0.55, 0.78] }",
            "{ position = [inf, -0.55, 0.78] }",
            "placements[0]",
        ),
        (
            "rpy = [0.0, 0.0, 0.0]",
            "rpy = [0.0, nan, 0.0]",
            "reference",
        ),
        (
            "orientation_tolerance = [0.01, 0.01, 0.01]",
            "orientation_tolerance = [0.01, nan, 0.01]",
            "orientation_tolerance[1]",
        ),
        (
            "orientation_tolerance = [0.01, 0.01, 0.01]",
            "orientation_tolerance = [0.01, -1, 0.01]",
            "orientation_tolerance[1]",
        ),
    ] {
        let msg = parse_task(&task_with(from, to)).expect_err(to).to_string();
        assert!(msg.contains(field), "{to}: {msg}");
    }
    // `inf` is documented for tolerances (a free axis) and still loads.
    parse_task(&task_with(
        "orientation_tolerance = [0.01, 0.01, 0.01]",
        "orientation_tolerance = [0.01, 0.01, inf]",
    ))
    .expect("inf tolerance = free axis");
}

const SCENE: &str = r#"
[[obstacle]]
name = "table"
shape = "box"
size = [1.0, 1.6, 0.04]
position = [0.95, 0.0, 0.76]
"#;

fn scene(text: &str) -> Result<Scene, WorldError> {
    Scene::parse("s.toml", "s", text, Path::new("."))
}

#[test]
fn scenes_reject_bad_sizes_and_lengths() {
    scene(SCENE).expect("the base scene loads");
    for (from, to, field) in [
        (
            "size = [1.0, 1.6, 0.04]",
            "size = [1.0, -1.6, 0.04]",
            "obstacle[0].size",
        ),
        (
            "size = [1.0, 1.6, 0.04]",
            "size = [1.0, 0.0, 0.04]",
            "obstacle[0].size",
        ),
        (
            "size = [1.0, 1.6, 0.04]",
            "size = [1.0, nan, 0.04]",
            "obstacle[0].size",
        ),
        (
            "size = [1.0, 1.6, 0.04]",
            "size = [1.0, inf, 0.04]",
            "obstacle[0].size",
        ),
        (
            "size = [1.0, 1.6, 0.04]",
            "size = [1.0, 1.6, 0.04, 1.0]",
            "obstacle[0].size",
        ),
        (
            "position = [0.95, 0.0, 0.76]",
            "position = [0.95, 0.0, 1e300]",
            "obstacle[0].position",
        ),
        (
            "shape = \"box\"\nsize = [1.0, 1.6, 0.04]",
            "shape = \"sphere\"\nradius = -0.1",
            "obstacle[0].radius",
        ),
        (
            "shape = \"box\"\nsize = [1.0, 1.6, 0.04]",
            "shape = \"capsule\"\nradius = 0.1\nlength = nan",
            "obstacle[0].length",
        ),
        (
            "shape = \"box\"\nsize = [1.0, 1.6, 0.04]",
            "shape = \"mesh\"\nfile = \"/dev/zero\"",
            "obstacle[0].file",
        ),
    ] {
        assert!(SCENE.contains(from));
        let e = scene(&SCENE.replacen(from, to, 1)).expect_err(to);
        let msg = e.to_string();
        assert!(matches!(e, WorldError::Scene { .. }), "{msg}");
        assert!(
            msg.contains(field) && msg.starts_with("s.toml"),
            "{to}: {msg}"
        );
    }
    // A TOML error gives a line and a column, on one line.
    let msg = scene("[[obstacle]\nname = 1").unwrap_err().to_string();
    assert!(msg.contains("line 1, column"), "{msg}");
    assert_eq!(msg.lines().count(), 1, "{msg}");
}

#[test]
fn endless_files_fail_fast_with_the_limit() {
    let t = Instant::now();
    let e = Scene::from_file(Path::new("/dev/zero")).unwrap_err();
    assert!(matches!(e, WorldError::Limit(_)), "{e}");
    let e = foliated::gmm::load("/dev/zero").unwrap_err();
    assert!(matches!(e, GmmError::Limit(_)), "{e}");
    assert!(e.to_string().contains("/dev/zero"), "{e}");
    let e = foliated::tasks::TaskSource::resolve("fetch", "/dev/zero").unwrap_err();
    // /dev/zero is not a regular file, so it is not taken for a task file.
    assert!(matches!(e, TaskError::Unknown { .. }), "{e}");
    assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
}

const URDF: &str = r#"<robot name="tiny">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;

const SRDF: &str = r#"<robot name="tiny">
  <group name="arm"><chain base_link="base" tip_link="tip"/></group>
  <end_effector name="tip" parent_link="tip" group="arm"/>
  <group_state name="fixed" group="arm"></group_state>
</robot>"#;

fn robot(urdf: &str, srdf: &str) -> Result<Robot, WorldError> {
    Robot::from_text("", "r.urdf", urdf, "r.srdf", srdf, ".".into())
}

#[test]
fn urdf_trees_and_numbers_are_checked() {
    robot(URDF, SRDF).expect("the base robot loads");
    let two_parents = URDF.replace(
        "</robot>",
        r#"<joint name="j3" type="fixed"><parent link="base"/><child link="tip"/></joint></robot>"#,
    );
    let cycle = URDF.replace(
        "</robot>",
        r#"<joint name="j3" type="fixed"><parent link="tip"/><child link="base"/></joint></robot>"#,
    );
    let two_roots = URDF.replace("</robot>", r#"<link name="lost"/></robot>"#);
    for (urdf, needle) in [
        (two_parents, "two parents"),
        (cycle, "cycle"),
        (two_roots, "root links"),
        (URDF.replace("0.2 0.2 0.1", "0.2 -0.2 0.1"), "positive"),
        (URDF.replace("0.2 0.2 0.1", "0.2 0.2"), "3 number"),
        (URDF.replace("radius=\"0.03\"", "radius=\"nan\""), "finite"),
        (URDF.replace("lower=\"-3\"", "lower=\"-inf\""), "finite"),
        (
            URDF.replace("<origin xyz=\"0 0 0.2\"/>", "<origin xyz=\"0 0 1e400\"/>"),
            "finite",
        ),
        (
            URDF.replace(
                "<origin xyz=\"0.5 0 0\"/>",
                "<origin xyz=\"0.5 0 0\" rpy=\"0 nan 0\"/>",
            ),
            "finite",
        ),
    ] {
        let e = robot(&urdf, SRDF).expect_err(needle);
        let msg = e.to_string();
        assert!(matches!(e, WorldError::Robot { .. }), "{msg}");
        assert!(
            msg.starts_with("r.urdf: ") && msg.contains(needle),
            "{needle}: {msg}"
        );
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
}

#[test]
fn srdf_fixed_values_must_be_finite_and_chains_must_exist() {
    let with_fixed = |v: &str| {
        SRDF.replace(
            "<group_state name=\"fixed\" group=\"arm\"></group_state>",
            &format!("<group_state name=\"fixed\" group=\"arm\"><joint name=\"j2\" value=\"{v}\"/></group_state>"),
        )
    };
    robot(URDF, &with_fixed("0.5")).expect("a finite fixed value");
    for v in ["nan", "inf", "-inf", "NaN"] {
        let msg = robot(URDF, &with_fixed(v)).unwrap_err().to_string();
        assert!(
            msg.starts_with("r.srdf: ") && msg.contains("finite"),
            "{v}: {msg}"
        );
    }
    let msg = robot(
        URDF,
        &SRDF.replace("tip_link=\"tip\"", "tip_link=\"nowhere\""),
    )
    .unwrap_err()
    .to_string();
    assert!(msg.contains("not an ancestor"), "{msg}");
}

#[test]
fn gmm_files_beyond_the_limits_are_refused() {
    let comps: Vec<String> = (0..limits::MAX_GMM_COMPONENTS + 1)
        .map(|_| r#"{"weight":0.0,"mean":[0.0],"covariance":[[1.0]]}"#.to_owned())
        .collect();
    let text = format!(
        r#"{{"format":"foliated-gmm","version":1,"robot":"r","joints":["q0"],"components":[{}],"edges":[]}}"#,
        comps.join(",")
    );
    match foliated::gmm::from_str(&text, "g.json") {
        Err(GmmError::Limit(l)) => assert_eq!(l.field, "components"),
        Err(e) if e.to_string().contains("version") => {
            panic!("the test's GMM header is out of date: {e}")
        }
        other => panic!("expected a limit error, got {other:?}"),
    }
}

#[test]
fn cli_numbers_beyond_the_limits_exit_2_with_one_line() {
    let out = std::env::temp_dir().join(format!("foliated-hostile-{}.json", std::process::id()));
    let out = out.to_str().unwrap();
    let fit = ["gmm", "fit", "--robot", "fetch", "--out", out];
    for (extra, needle) in [
        (
            vec!["--resolution", "1e-7"],
            "--resolution: 1e-7 is beyond the limit",
        ),
        (
            vec!["--threads", "100000"],
            "--threads: 100000 is beyond the limit",
        ),
        (
            vec!["--components", "100000"],
            "--components: 100000 is beyond the limit",
        ),
        (vec!["--components", "0"], "--components: 0"),
        (
            vec!["--paths", "100000000"],
            "--paths: 100000000 is beyond the limit",
        ),
        (vec!["--time", "nan"], "--time: NaN"),
    ] {
        let mut args = fit.to_vec();
        args.extend(extra);
        rejects(&args, needle);
    }
    assert!(!Path::new(out).exists(), "a rejected fit wrote {out}");
    rejects(
        &["gmm", "fit", "--recipe", "fetch-k5", "--out", out],
        "--recipe: `fetch-k5` is not a recipe (expected one of fetch-k91-refit,",
    );
    rejects(
        &["gmm", "fit", "--recipe", "fetch-k112", "--components", "3"],
        "'--recipe <RECIPE>' cannot be used with '--components <COMPONENTS>'",
    );
    assert!(!Path::new(out).exists(), "a rejected fit wrote {out}");
    for n in ["0", "2001"] {
        rejects(
            &[
                "bench",
                "--robot",
                "fetch",
                "--tasks",
                "slide_cup",
                "--planners",
                "mtg",
                "--trials",
                "1",
                "--grasps",
                n,
                "--out",
                out,
            ],
            &format!("--grasps: {n}, expected 1..=2000"),
        );
    }
    assert!(!Path::new(out).exists(), "a rejected bench wrote {out}");
    let plan = [
        "plan",
        "--robot",
        "fetch",
        "--task",
        "slide_cup",
        "--planner",
        "mtg",
    ];
    for (flag, value, needle) in [
        ("--motion-time", "-1", "--motion-time: -1"),
        ("--query-time", "-1", "--query-time: -1"),
        (
            "--attempts",
            "100000000",
            "--attempts: 100000000 is beyond the limit",
        ),
    ] {
        let mut args = plan.to_vec();
        args.extend([flag, value]);
        rejects(&args, needle);
    }
    // A scene or mesh that is an endless device.
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            "/dev/zero",
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "/dev/zero",
    );
}

#[test]
fn a_rejected_task_file_writes_nothing_not_even_a_cache_entry() {
    let dir = std::env::temp_dir().join(format!("foliated-nothing-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, task_with("count = 150", "count = 1000000000")).unwrap();
    let cache = dir.join("cache");
    let bad_s = bad.to_str().unwrap();
    let (p, b) = (dir.join("p.json"), dir.join("bench"));
    let needle = "`grasps.side.count`: 1000000000 is beyond the limit";
    let runs: [Vec<&str>; 3] = [
        vec![
            "task",
            "generate",
            "--robot",
            "fetch",
            "--task",
            bad_s,
            "--out",
            p.to_str().unwrap(),
        ],
        vec![
            "plan",
            "--robot",
            "fetch",
            "--task",
            bad_s,
            "--planner",
            "mtg",
        ],
        vec![
            "bench",
            "--robot",
            "fetch",
            "--tasks",
            bad_s,
            "--planners",
            "mtg",
            "--trials",
            "1",
            "--out",
            b.to_str().unwrap(),
        ],
    ];
    for args in runs {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_foliated"))
            .args(&args)
            .env("FOLIATED_CACHE", &cache)
            .output()
            .expect("the binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle) && err.trim_end().lines().count() == 1,
            "{args:?}: {err}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        [std::ffi::OsString::from("bad.toml")],
        "written: {left:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
