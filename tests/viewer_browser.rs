//! `foliated view` in a real browser: a small fixed-seed plan (Fetch slide_cup, MTG, seed 0) is
//! written as a page, headless Chromium (the Debian package `chromium`, which `./run test`
//! installs) loads it from disk, a script advances the animation, and the test checks that the
//! page reports no error and that the first and last frames differ in the 3-D view where the
//! robot is. A tampered page must report its error (so the status line can fail the test).
//! Bad solution files exit with status 2 and name the field.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CHROMIUM: &str = "/usr/bin/chromium";
/// The window of the screenshots, and the 3-D view inside it (viewer.html: a 260 px side panel
/// on the right, a 44 px bar at the bottom).
const WIDTH: usize = 800;
const HEIGHT: usize = 600;
const VIEW_W: usize = WIDTH - 260;
const VIEW_H: usize = HEIGHT - 44;

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-view-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn foliated(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Runs headless Chromium on `url` with a fresh profile; `what` is `--screenshot=FILE` or
/// `--dump-dom`.
fn chromium(dir: &Path, run: &str, what: &str, url: &str) -> Output {
    assert!(
        Path::new(CHROMIUM).exists(),
        "{CHROMIUM} is missing: install the Debian package `chromium` (`./run test` installs it)"
    );
    let profile = dir.join(format!("profile-{run}"));
    let out = Command::new("timeout")
        .arg("90")
        .arg(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--virtual-time-budget=4000",
        ])
        .arg(format!("--window-size={WIDTH},{HEIGHT}"))
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(what)
        .arg(url)
        .output()
        .expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium failed on {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The text of `<pre id="status">` in a dumped DOM.
fn status(dom: &[u8]) -> String {
    let dom = String::from_utf8_lossy(dom);
    let start = dom
        .find("<pre id=\"status\"")
        .unwrap_or_else(|| panic!("no status element in the page:\n{dom}"));
    let rest = &dom[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</pre>").unwrap();
    rest[open..close].to_owned()
}

/// RGB pixels of a PNG screenshot, row by row.
fn pixels(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).expect("the screenshot exists"));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "colour screenshot expected, got {:?}",
        info.color_type
    );
    let px = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

fn file_url(path: &Path) -> String {
    format!("file://{}", path.display())
}

/// Plans the fixed-seed query and writes its page; returns (plan.json, view.html, segments).
fn make_view(dir: &Path) -> (PathBuf, PathBuf, u64) {
    let plan = foliated(
        &[
            "plan",
            "--robot",
            "fetch",
            "--task",
            "slide_cup",
            "--planner",
            "mtg",
            "--seed",
            "0",
            "--out",
            "plan.json",
        ],
        dir,
    );
    assert!(
        plan.status.success(),
        "plan failed: {}",
        String::from_utf8_lossy(&plan.stderr)
    );
    let view = foliated(
        &[
            "view",
            "--solution",
            "plan.json",
            "--out",
            "view.html",
            "--json",
        ],
        dir,
    );
    assert!(
        view.status.success(),
        "view failed: {}",
        String::from_utf8_lossy(&view.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&view.stdout).expect("JSON on stdout");
    let segments = v["segments"].as_u64().expect("the segment count");
    assert!(segments >= 2, "slide_cup takes a slide and a release: {v}");
    (dir.join("plan.json"), dir.join("view.html"), segments)
}

#[test]
fn the_page_animates_the_solution_in_headless_chromium_without_errors() {
    let dir = out_dir("browser");
    let (_, page, segments) = make_view(&dir);
    let html = std::fs::read_to_string(&page).unwrap();
    for external in ["<script src", "<link", "type=\"module\"", "<iframe"] {
        assert!(
            !html.contains(external),
            "the page loads nothing from elsewhere: {external}"
        );
    }

    // A script advances the animation: 12 frames from frame 0, then the page pauses.
    let dom = chromium(
        &dir,
        "steps",
        "--dump-dom",
        &format!("{}#frame=0&steps=12", file_url(&page)),
    );
    let s = status(&dom.stdout);
    assert!(s.starts_with("ok frame=12/"), "after 12 steps: `{s}`");
    assert!(
        s.ends_with("paused"),
        "the scripted steps end paused: `{s}`"
    );
    let last: usize = s["ok frame=12/".len()..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("frame count in `{s}`"));
    assert!(last > 50, "the solution is animated over {last} frames");
    let end = chromium(
        &dir,
        "last-dom",
        "--dump-dom",
        &format!("{}#frame=last", file_url(&page)),
    );
    let s = status(&end.stdout);
    assert_eq!(
        s,
        format!("ok frame={last}/{last} segment={} paused", segments - 1),
        "the last frame"
    );

    // Screenshots of the first, a middle and the last frame. The query starts and ends at the
    // robot's initial configuration, the cup moved: the middle frame is where the robot has moved.
    let mid = last / 2;
    let shots: Vec<PathBuf> = [
        "frame=0".to_owned(),
        format!("frame={mid}"),
        "frame=last".into(),
    ]
    .iter()
    .enumerate()
    .map(|(k, hash)| {
        let png = dir.join(format!("shot-{k}.png"));
        chromium(
            &dir,
            &format!("shot-{k}"),
            &format!("--screenshot={}", png.display()),
            &format!("{}#{hash}", file_url(&page)),
        );
        png
    })
    .collect();
    let (w, h, first) = pixels(&shots[0]);
    assert!(w >= VIEW_W && h >= VIEW_H, "screenshot {w}x{h}");
    let in_view = |i: usize| i % w < VIEW_W && i / w < VIEW_H;
    let background = [0xf4, 0xf4, 0xf4];
    let drawn = first
        .iter()
        .enumerate()
        .filter(|(i, p)| in_view(*i) && **p != background)
        .count();
    assert!(
        drawn > VIEW_W * VIEW_H / 10,
        "the 3-D view is drawn (WebGL works): {drawn} non-background pixels"
    );
    // The robot's links are slate blue under the lights: blue well above red.
    let robot = |p: &[u8; 3]| i32::from(p[2]) > i32::from(p[0]) + 25 && p[2] > 60;
    let differ = |other: &Path| {
        let (w2, h2, b) = pixels(other);
        assert_eq!((w, h), (w2, h2), "{}", other.display());
        let differing: Vec<usize> = (0..first.len())
            .filter(|&i| in_view(i) && first[i] != b[i])
            .collect();
        let on_robot = differing
            .iter()
            .filter(|&&i| robot(&first[i]) || robot(&b[i]))
            .count();
        (differing.len(), on_robot)
    };
    let (moved, on_robot) = differ(&shots[1]);
    assert!(
        moved > 5_000 && on_robot > 3_000,
        "frames 0 and {mid} differ where the robot is: {moved} pixels differ, {on_robot} of them \
         robot-coloured"
    );
    let (moved, _) = differ(&shots[2]);
    assert!(
        moved > 300,
        "the first and last frames differ (the cup moved): {moved} pixels"
    );

    // The status line can fail: a page whose script breaks reports the error.
    let broken = dir.join("broken.html");
    std::fs::write(
        &broken,
        html.replacen("new THREE.WebGLRenderer(", "new THREE.NoSuchRenderer(", 1),
    )
    .unwrap();
    let dom = chromium(
        &dir,
        "broken",
        "--dump-dom",
        &format!("{}#frame=0", file_url(&broken)),
    );
    let s = status(&dom.stdout);
    assert!(s.starts_with("error:"), "a broken page reports it: `{s}`");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_solution_files_exit_2_naming_the_field_and_write_nothing() {
    let dir = out_dir("hostile");
    let (plan, _, _) = make_view(&dir);
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let cases: Vec<(&str, serde_json::Value, &str)> = vec![
        (
            "short",
            {
                let mut v = good.clone();
                v["segments"][1]["waypoints"][0] = serde_json::json!([0.1, 0.2]);
                v
            },
            "`segments[1].waypoints[0]`: expected 7 joint values",
        ),
        (
            "foliation",
            {
                let mut v = good.clone();
                v["segments"][0]["manifold"]["foliation"] = serde_json::json!("nowhere");
                v
            },
            "`segments[0].manifold.foliation`: expected a foliation of task `slide_cup`",
        ),
        (
            "co_parameter",
            {
                let mut v = good.clone();
                v["segments"][0]["manifold"]["co_parameter"] = serde_json::json!(99_999);
                v
            },
            "`segments[0].manifold.co_parameter`: expected an index below",
        ),
        (
            "joints",
            {
                let mut v = good.clone();
                v["joints"][0] = serde_json::json!("elbow");
                v
            },
            "`joints`: expected the joints of the fetch problem",
        ),
    ];
    for (name, v, expected) in cases {
        let file = format!("{name}.json");
        std::fs::write(dir.join(&file), serde_json::to_string(&v).unwrap()).unwrap();
        let out_page = format!("{name}.html");
        let out = foliated(&["view", "--solution", &file, "--out", &out_page], &dir);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(&format!("{file}: ")) && err.contains(expected),
            "{name}: {err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
        assert!(!dir.join(&out_page).exists(), "{name}: nothing written");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// What the page draws of a robot is what the checker loaded: the capsule convention applied,
/// origins kept, mesh files resolved beside the URDF and read by the shim's STL reader.
#[test]
fn link_shapes_are_the_checkers_shapes_and_meshes_are_read() {
    use foliated::world::{mesh_triangles, Robot, Shape, World};
    let dir = out_dir("shapes");
    // A tetrahedron as a binary STL (80-byte header, count, 50 bytes per facet).
    let v = [
        [0.0f32, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for f in faces {
        stl.extend_from_slice(&[0u8; 12]);
        for k in f {
            for c in v[k] {
                stl.extend_from_slice(&c.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0u8; 2]);
    }
    std::fs::write(dir.join("tet.stl"), &stl).unwrap();
    let urdf = r#"<robot name="tiny">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><mesh filename="tet.stl" scale="2 2 2"/></geometry></collision></link>
  <link name="arm"><collision name="capsule"><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision>
    <collision><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;
    let srdf = r#"<robot name="tiny">
  <group name="arm"><chain base_link="base" tip_link="tip"/></group>
  <end_effector name="tip" parent_link="tip" group="arm"/>
</robot>"#;
    std::fs::write(dir.join("tiny.urdf"), urdf).unwrap();
    std::fs::write(dir.join("tiny.srdf"), srdf).unwrap();
    let robot = Robot::resolve(dir.join("tiny.urdf").to_str().unwrap(), None).unwrap();
    let world = World::new(&robot).unwrap();
    let shapes = world.link_shapes();
    let names = world.link_names();
    let of = |l: &str| -> Vec<&Shape> {
        shapes
            .iter()
            .filter(|(i, _)| names[*i] == l)
            .map(|(_, s)| &s.shape)
            .collect()
    };
    let base = of("base");
    let Shape::Mesh { file, scale } = base[0] else {
        panic!("base: {base:?}")
    };
    assert_eq!(*scale, [2.0, 2.0, 2.0]);
    assert_eq!(
        file.canonicalize().unwrap(),
        dir.join("tet.stl").canonicalize().unwrap()
    );
    assert_eq!(
        of("arm"),
        [
            &Shape::Capsule {
                radius: 0.03,
                length: 0.4
            },
            &Shape::Cylinder {
                radius: 0.02,
                length: 0.1
            }
        ]
    );
    let arm_capsule = shapes.iter().find(|(i, _)| names[*i] == "arm").unwrap();
    assert!((arm_capsule.1.pose.translation.x - 0.25).abs() < 1e-12);
    assert!(of("tip").is_empty());
    let t = mesh_triangles(file, *scale).unwrap();
    assert_eq!(t.len(), 4 * 9, "four triangles, three vertices each");
    let max = t.iter().copied().fold(0.0, f64::max);
    assert!((max - 0.2).abs() < 1e-6, "scaled by 2: {max}");
    let e = mesh_triangles(&dir.join("missing.stl"), [1.0; 3]).expect_err("no file");
    assert!(e.to_string().contains("missing.stl"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
