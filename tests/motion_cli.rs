//! `foliated motion`: the JSON contract of DESIGN.md, the slide-cup motion on both robots from
//! the command line, and status 2 with one line on bad input.

mod common;
#[path = "motion_support.rs"]
mod support;

use common::{foliated, rejects};
use std::path::PathBuf;

use foliated::motion::ConstraintSpec;

fn scratch(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-motion-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    path
}

fn joined(q: &[f64]) -> String {
    q.iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes `spec` to a file of its own (tests run in parallel; each needs its own name).
fn constraint_file(name: &str, spec: &ConstraintSpec) -> PathBuf {
    scratch(name, &serde_json::to_string_pretty(spec).unwrap())
}

#[test]
fn motion_slides_the_cup_on_both_robots() {
    for (robot, space) in [
        ("fetch", "projected"),
        ("fetch", "atlas"),
        ("ur5", "projected"),
    ] {
        let mut s = support::slide(robot);
        let file = constraint_file(&format!("slide-{robot}-{space}.json"), &s.spec);
        let (start, goal) = (joined(&s.start), joined(&s.goal));
        let out = foliated(&[
            "motion",
            "--robot",
            robot,
            "--scene",
            "slide_cup",
            "--constraint",
            file.to_str().unwrap(),
            "--start",
            &start,
            "--goal",
            &goal,
            "--space",
            space,
            "--time",
            "5",
            "--seed",
            "3",
            "--hold",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["success"], true, "{robot}/{space}: {v}");
        assert_eq!(v["joints"].as_array().unwrap().len(), s.start.len());
        assert_eq!(v["object_held"], true);
        let path: Vec<Vec<f64>> = serde_json::from_value(v["waypoints"].clone()).unwrap();
        assert!((support::length(&path) - v["length"].as_f64().unwrap()).abs() < 1e-6);
        assert!(v["time_s"].as_f64().unwrap() > 0.0);
        let samples = v["samples"].as_object().unwrap();
        assert!(
            samples.values().map(|n| n.as_u64().unwrap()).sum::<u64>() > 0,
            "{v}"
        );
        // The printed path passes the independent re-check (JSON round-trips the numbers exactly).
        support::verify_path(&mut s.world, Some(&s.spec), &path, 4, 0.02 + 1e-9).unwrap();
    }
}

#[test]
fn motion_without_scene_or_constraint_is_free() {
    let robot = foliated::world::Robot::resolve("fetch", None).unwrap();
    let start = joined(&robot.srdf.initial);
    let goal = [0.3, 0.2, -0.4, 1.2, 0.5, -0.8, 0.9]; // arm out in front, collision-free
    let out = foliated(&[
        "motion",
        "--robot",
        "fetch",
        "--start",
        &start,
        "--goal",
        &joined(&goal),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["success"], true);
    assert_eq!(v["object_held"], false);
    assert!(v["sample_stages"]["after_projection"]
        .as_object()
        .unwrap()
        .is_empty());
    // Human output: one summary line and the sample counts.
    let out = foliated(&[
        "motion",
        "--robot",
        "fetch",
        "--start",
        &start,
        "--goal",
        &joined(&goal),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("solved: "), "{text}");
}

#[test]
fn motion_rejects_bad_input_with_one_line() {
    let s = support::slide("fetch");
    let file = constraint_file("slide-bad-input.json", &s.spec);
    let f = file.to_str().unwrap();
    let (start, goal) = (joined(&s.start), joined(&s.goal));
    let base = [
        "motion",
        "--robot",
        "fetch",
        "--scene",
        "slide_cup",
        "--constraint",
        f,
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        base.iter().chain(extra).map(|x| x.to_string()).collect()
    };
    let run = |args: Vec<String>, needle: &str| {
        rejects(&args.iter().map(String::as_str).collect::<Vec<_>>(), needle)
    };
    run(
        with(&["--start", "1,2,3", "--goal", &goal]),
        "start has 3 values, expected 7",
    );
    run(
        with(&["--start", &start, "--goal", "1,x"]),
        "--goal: `x` is not a finite number",
    );
    run(
        with(&["--start", &start, "--goal", &goal, "--space", "tangent"]),
        "--space: `tangent`",
    );
    run(
        with(&["--start", &start, "--goal", &goal, "--time", "0"]),
        "--time: 0 is not a positive number",
    );
    let broken = scratch("broken.json", r#"{"link": "gripper_link"}"#);
    rejects(
        &[
            "motion",
            "--robot",
            "fetch",
            "--constraint",
            broken.to_str().unwrap(),
            "--start",
            &start,
            "--goal",
            &goal,
        ],
        "broken.json",
    );
    rejects(
        &[
            "motion", "--robot", "fetch", "--start", &start, "--goal", &goal, "--hold",
        ],
        "--hold",
    );
    // A goal with the cup lifted off the table is off the manifold.
    let mut lifted = s.spec.clone();
    lifted.reference.translation[2] += 0.05;
    let lifted = scratch("lifted.json", &serde_json::to_string(&lifted).unwrap());
    rejects(
        &[
            "motion",
            "--robot",
            "fetch",
            "--scene",
            "slide_cup",
            "--constraint",
            lifted.to_str().unwrap(),
            "--start",
            &start,
            "--goal",
            &goal,
        ],
        "the start is off the manifold",
    );
}
