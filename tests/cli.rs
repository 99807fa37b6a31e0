//! The command-line contract: JSON shapes, and status 2 with one clear line on bad input.

mod common;

use common::{foliated, rejects};
use std::path::PathBuf;

fn json(args: &[&str]) -> serde_json::Value {
    let out = foliated(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn scratch(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    path
}

const TINY_URDF: &str = r#"<robot name="tiny">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="arm"><collision name="capsule"><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;

const TINY_SRDF: &str = r#"<robot name="tiny">
  <group name="arm"><chain base_link="base" tip_link="tip"/></group>
  <end_effector name="tip" parent_link="tip" group="arm"/>
</robot>"#;

#[test]
fn fk_json_shape_for_a_urdf_given_by_path() {
    let urdf = scratch("tiny.urdf", TINY_URDF);
    scratch("tiny.srdf", TINY_SRDF);
    let v = json(&[
        "robot",
        "fk",
        "--robot",
        urdf.to_str().unwrap(),
        "--joints",
        "1.5707963267948966",
        "--link",
        "tip",
        "--json",
    ]);
    assert_eq!(v["robot"], "tiny");
    let t = &v["links"]["tip"]["translation"];
    assert!((t[0].as_f64().unwrap()).abs() < 1e-12 && (t[1].as_f64().unwrap() - 0.5).abs() < 1e-12);
    assert!((t[2].as_f64().unwrap() - 0.2).abs() < 1e-12);
    assert_eq!(v["links"]["tip"]["rotation"].as_array().unwrap().len(), 3);
}

#[test]
fn check_json_shape() {
    let v = json(&[
        "robot",
        "check",
        "--robot",
        "fetch",
        "--joints",
        "0,0,0,0,0,0,0",
        "--json",
    ]);
    assert!(v["valid"].is_boolean());
    assert!(v["status"].is_string());
    assert!(v["pairs"].is_array());
}

#[test]
fn ik_json_shape() {
    let v = json(&[
        "robot",
        "ik",
        "--robot",
        "fetch",
        "--pose",
        "0.8,0,1.0,1,0,0,0",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(v["found"], true);
    assert_eq!(v["joints"].as_array().unwrap().len(), 7);
}

#[test]
fn unknown_robot() {
    rejects(
        &["robot", "fk", "--robot", "nao", "--joints", "0"],
        "unknown robot `nao`",
    );
}

#[test]
fn wrong_joint_count() {
    rejects(
        &["robot", "fk", "--robot", "fetch", "--joints", "0,0,0"],
        "3 values, expected 7",
    );
}

#[test]
fn joints_not_numbers() {
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "ur5",
            "--joints",
            "0,a,0,0,0,0",
        ],
        "`a` is not a finite number",
    );
}

#[test]
fn unknown_link() {
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            "fetch",
            "--joints",
            "0,0,0,0,0,0,0",
            "--link",
            "hand",
        ],
        "unknown link `hand`",
    );
}

#[test]
fn bad_pose_length() {
    rejects(
        &["robot", "ik", "--robot", "fetch", "--pose", "1,2,3"],
        "expected 7 numbers",
    );
}

#[test]
fn malformed_urdf() {
    let urdf = scratch("broken.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
    scratch("broken.srdf", TINY_SRDF);
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            urdf.to_str().unwrap(),
            "--joints",
            "0",
        ],
        "broken.urdf",
    );
}

#[test]
fn urdf_with_missing_mesh() {
    let text = TINY_URDF.replace(
        r#"<box size="0.2 0.2 0.1"/>"#,
        r#"<mesh filename="package://tiny/meshes/base.stl"/>"#,
    );
    let urdf = scratch("mesh.urdf", &text);
    scratch("mesh.srdf", TINY_SRDF);
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            urdf.to_str().unwrap(),
            "--joints",
            "0",
        ],
        "collision mesh `package://tiny/meshes/base.stl` not found",
    );
}

#[test]
fn urdf_with_real_stl_meshes() {
    // A binary and an ASCII STL of a unit-ish tetrahedron load and collide.
    let dir = scratch("placeholder", "").parent().unwrap().to_path_buf();
    let tri = [
        [0.0f32, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut bin = vec![0u8; 80];
    bin.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    let mut ascii = String::from("solid t\n");
    for f in faces {
        bin.extend_from_slice(&[0u8; 12]);
        ascii += "facet normal 0 0 0\nouter loop\n";
        for v in f {
            for c in tri[v] {
                bin.extend_from_slice(&c.to_le_bytes());
            }
            ascii += &format!("vertex {} {} {}\n", tri[v][0], tri[v][1], tri[v][2]);
        }
        ascii += "endloop\nendfacet\n";
        bin.extend_from_slice(&[0u8; 2]);
    }
    ascii += "endsolid t\n";
    std::fs::write(dir.join("tet_bin.stl"), bin).unwrap();
    std::fs::write(dir.join("tet_ascii.stl"), ascii).unwrap();
    let text = TINY_URDF
        .replace(r#"<box size="0.2 0.2 0.1"/>"#, r#"<mesh filename="tet_bin.stl" scale="2 2 2"/>"#)
        .replace("<link name=\"tip\"/>", r#"<link name="tip"><collision><geometry><mesh filename="tet_ascii.stl"/></geometry></collision></link>"#);
    let urdf = scratch("meshes.urdf", &text);
    scratch("meshes.srdf", TINY_SRDF);
    let v = json(&[
        "robot",
        "check",
        "--robot",
        urdf.to_str().unwrap(),
        "--joints",
        "0",
        "--json",
    ]);
    assert_eq!(v["status"], "valid");
}

#[test]
fn srdf_missing_beside_urdf() {
    let urdf = scratch("lonely.urdf", TINY_URDF);
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            urdf.to_str().unwrap(),
            "--joints",
            "0",
        ],
        "no SRDF beside the URDF",
    );
}

#[test]
fn srdf_naming_unknown_link() {
    let urdf = scratch("badsrdf.urdf", TINY_URDF);
    scratch(
        "badsrdf.srdf",
        &TINY_SRDF.replace(
            "</robot>",
            "<disable_collisions link1=\"base\" link2=\"ghost\"/></robot>",
        ),
    );
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            urdf.to_str().unwrap(),
            "--joints",
            "0",
        ],
        "`ghost` is not a URDF link",
    );
}

#[test]
fn srdf_without_arm_group() {
    let urdf = scratch("nogroup.urdf", TINY_URDF);
    scratch(
        "nogroup.srdf",
        "<robot name=\"tiny\"><end_effector name=\"t\" parent_link=\"tip\"/></robot>",
    );
    rejects(
        &[
            "robot",
            "fk",
            "--robot",
            urdf.to_str().unwrap(),
            "--joints",
            "0",
        ],
        "no <group name=\"arm\">",
    );
}

#[test]
fn scene_with_bad_field() {
    let scene = scratch(
        "bad_scene.toml",
        "[[obstacle]]\nname = \"t\"\nshape = \"box\"\nsize = [1, -2, 3]\n",
    );
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            scene.to_str().unwrap(),
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "`obstacle[0].size`",
    );
}

#[test]
fn scene_with_unknown_shape() {
    let scene = scratch(
        "bad_shape.toml",
        "[[obstacle]]\nname = \"t\"\nshape = \"cone\"\n",
    );
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            scene.to_str().unwrap(),
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "`cone` is not a shape",
    );
}

#[test]
fn scene_with_unknown_key() {
    let scene = scratch("bad_key.toml", "colour = \"red\"\n");
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            scene.to_str().unwrap(),
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "colour",
    );
}

#[test]
fn scene_object_touching_unknown_obstacle() {
    let scene = scratch(
        "bad_contact.toml",
        "[object]\nname = \"cup\"\nallowed_contacts = [\"tabel\"]\n[[object.shape]]\nshape = \"sphere\"\nradius = 0.1\n",
    );
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            scene.to_str().unwrap(),
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "`tabel` is not an obstacle",
    );
}

#[test]
fn unknown_scene() {
    rejects(
        &[
            "robot",
            "check",
            "--robot",
            "fetch",
            "--scene",
            "moon",
            "--joints",
            "0,0,0,0,0,0,0",
        ],
        "unknown scene `moon`",
    );
}

#[test]
fn plan_and_bench_limits_are_checked_naming_the_option() {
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
        ("--attempts", "0", "--attempts: 0"),
        ("--motion-time", "0", "--motion-time: 0"),
        ("--motion-time", "-1", "--motion-time: -1"),
        ("--motion-time", "nan", "--motion-time: NaN"),
        ("--motion-time", "inf", "--motion-time: inf"),
        ("--query-time", "-1", "--query-time: -1"),
        ("--query-time", "inf", "--query-time: inf"),
        ("--loop", "whole", "--loop: `whole`"),
        (
            "--param",
            "max_goalz=1",
            "`max_goalz` is not a FoliatedRepMap parameter",
        ),
        (
            "--param",
            "max_goals=2.5",
            "`max_goals` = 2.5: expected a whole number",
        ),
        (
            "--param",
            "sample_ratio=1.5",
            "`sample_ratio` = 1.5: expected a probability",
        ),
        (
            "--param",
            "branch_aware=2",
            "`branch_aware` = 2: expected 0 or 1",
        ),
        (
            "--param",
            "budget_start=0",
            "`budget_start` = 0: expected a share of the motion-time limit in (0, 1]",
        ),
        ("--param", "p_small", "`p_small`: expected NAME=VALUE"),
    ] {
        let mut args = plan.to_vec();
        let arg = format!("{flag}={value}");
        args.push(&arg);
        rejects(&args, needle);
    }
    let dir = std::env::temp_dir().join(format!("foliated-limits-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let bench = [
        "bench",
        "--robot",
        "fetch",
        "--tasks",
        "slide_cup",
        "--trials",
        "1",
        "--out",
        out,
    ];
    let mut args = bench.to_vec();
    args.extend(["--motion-time", "nan"]);
    rejects(&args, "--motion-time: NaN");
    let mut args = bench.to_vec();
    args.extend(["--motion-times", "0.1,0"]);
    rejects(&args, "--motion-times: `0`");
    let mut args = bench.to_vec();
    args.extend(["--param", "failure_penalty=-1"]);
    rejects(
        &args,
        "`failure_penalty` = -1: expected a finite number >= 0",
    );
    assert!(!dir.exists(), "a rejected bench wrote {out}");
}

#[test]
fn verify_accepts_a_planned_solution_and_rejects_a_tampered_one() {
    let dir = std::env::temp_dir().join(format!("foliated-cli-verify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("plan.json");
    let out = foliated(&[
        "plan",
        "--robot",
        "fetch",
        "--task",
        "slide_cup",
        "--planner",
        "mtg",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&["verify", "--solution", plan.to_str().unwrap(), "--json"]);
    let report = &v["report"];
    assert_eq!(report["valid"], true);
    assert_eq!(
        report["collision_engine"],
        foliated::verify::COLLISION_ENGINE
    );
    assert!(report["states_checked"].as_u64().unwrap() > 10);
    assert!(report["worst_constraint_excess"].as_f64().unwrap() <= 1e-3);
    assert!(report["min_clearance"].as_f64().unwrap() >= 0.0);
    assert!(report["disagreements"].as_array().is_some());

    // A constrained segment cut to its two ends: exit 1, the chord named.
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let segments = doc["segments"].as_array_mut().unwrap();
    let s = segments
        .iter_mut()
        .filter(|s| !s["constraint"].is_null())
        .max_by_key(|s| s["waypoints"].as_array().unwrap().len())
        .unwrap();
    let w = s["waypoints"].as_array().unwrap().clone();
    s["waypoints"] = serde_json::json!([w[0], w[w.len() - 1]]);
    let cut = dir.join("cut.json");
    std::fs::write(&cut, doc.to_string()).unwrap();
    let out = foliated(&["verify", "--solution", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("INVALID")
            && text.contains("between waypoints 0 and 1")
            && text.contains("constraint violated"),
        "{text}"
    );

    // Malformed files: exit 2, one line naming the file and the field.
    let joints = serde_json::to_string(&doc["joints"]).unwrap();
    let w0 = serde_json::to_string(&doc["segments"][0]["waypoints"][0]).unwrap();
    let bad = scratch(
        "bad-solution.json",
        &format!(
            r#"{{"robot": "fetch", "task": "slide_cup", "joints": {joints}, "segments": [{{"manifold": {{"foliation": "slide", "co_parameter": 100000}}, "waypoints": [{w0}]}}]}}"#
        ),
    );
    rejects(
        &["verify", "--solution", bad.to_str().unwrap()],
        "segments[0].manifold.co_parameter",
    );
    let bad = scratch(
        "bad-waypoints.json",
        &format!(
            r#"{{"robot": "fetch", "task": "slide_cup", "joints": {joints}, "segments": [{{"manifold": {{"foliation": "slide", "co_parameter": 0}}, "waypoints": [[1.0]]}}]}}"#
        ),
    );
    rejects(
        &["verify", "--solution", bad.to_str().unwrap()],
        "segments[0].waypoints[0]",
    );
    let bad = scratch(
        "no-robot.json",
        &format!(
            r#"{{"task": "slide_cup", "joints": {joints}, "segments": [{{"manifold": {{"foliation": "slide", "co_parameter": 0}}, "waypoints": [{w0}]}}]}}"#
        ),
    );
    rejects(
        &["verify", "--solution", bad.to_str().unwrap()],
        "no `robot`",
    );
    let bad = scratch("not-json.json", "{");
    rejects(&["verify", "--solution", bad.to_str().unwrap()], "(file)");
}

/// `gmm score`: every GMM scored on the same fresh paths (the same for the same seed), a GMM of
/// another robot refused.
#[test]
fn gmm_score_scores_gmms_on_one_set_of_fresh_paths() {
    let args = [
        "gmm",
        "score",
        "fetch-k91",
        "fetch-k262",
        "--robot",
        "fetch",
        "--paths",
        "40",
        "--json",
    ];
    let v = json(&args);
    let scores = v["scores"].as_array().unwrap();
    assert_eq!(scores.len(), 2);
    assert!(v["waypoints"].as_u64().unwrap() > 40, "{v}");
    for s in scores {
        let l = s["mean_log_likelihood"].as_f64().unwrap();
        assert!(l.is_finite() && l < 0.0, "{s}");
    }
    assert_eq!(scores[1]["components"], 262);
    assert_eq!(
        json(&args)["scores"],
        v["scores"],
        "the same paths for the same seed"
    );
    rejects(
        &[
            "gmm", "score", "ur5-k127", "--robot", "fetch", "--paths", "5",
        ],
        "`ur5-k127`",
    );
}
