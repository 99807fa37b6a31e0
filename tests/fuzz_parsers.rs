//! Mutation fuzzing of every parser (issue 14), inside the suite with fixed seeds and a fixed
//! budget: the shipped task, scene, URDF, SRDF and GMM files and a constraint file are mutated
//! (byte flips, numbers replaced by huge, negative, NaN and infinite values, truncation, line
//! duplication and deletion) and fed to the library's loaders. Each input must give `Ok` or a
//! typed error of one line naming the file; a panic fails the test (and a crash or an abort in the
//! C++ shim kills it). The command line is fuzzed the same way through the binary under
//! `ulimit -v`, expecting status 2 and one line on stderr.
//!
//! `FOLIATED_FUZZ_SCALE` multiplies the iterations (default 1, about a minute in all on a loaded
//! 2-core machine); e.g. `FOLIATED_FUZZ_SCALE=100 cargo test --release --test fuzz_parsers` for a
//! longer run outside CI. `FOLIATED_FUZZ_SEED` changes the seed (default 14).

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use common::TestRng;
use foliated::world::{Robot, Scene, World};

fn scale() -> usize {
    std::env::var("FOLIATED_FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

fn seed() -> u64 {
    std::env::var("FOLIATED_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(14)
}

const HOSTILE_NUMBERS: [&str; 16] = [
    "1e308",
    "-1e308",
    "1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0",
    "1e9",
    "1e12",
    "4000000000",
    "9223372036854775807",
    "18446744073709551616",
    "1e-320",
];

struct Mutator(TestRng);

impl Mutator {
    fn below(&mut self, n: usize) -> usize {
        ((self.0.next_f64() * n as f64) as usize).min(n.saturating_sub(1))
    }

    /// Byte ranges of the numbers in `text`.
    fn numbers(text: &str) -> Vec<(usize, usize)> {
        let b = text.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            if b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
                let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                let mut j = i;
                while j < b.len() && (b[j].is_ascii_digit() || b"+-.eE".contains(&b[j])) {
                    j += 1;
                }
                out.push((start, j));
                i = j;
            } else {
                i += 1;
            }
        }
        out
    }

    /// One to three mutations of `text`.
    fn mutate(&mut self, text: &str) -> Vec<u8> {
        let mut bytes = text.as_bytes().to_vec();
        for _ in 0..1 + self.below(3) {
            if bytes.is_empty() {
                break;
            }
            match self.below(6) {
                0 => {
                    let i = self.below(bytes.len());
                    bytes[i] = (self.0.next_f64() * 256.0) as u8;
                }
                1 | 2 => {
                    let s = String::from_utf8_lossy(&bytes).into_owned();
                    let nums = Self::numbers(&s);
                    if nums.is_empty() {
                        continue;
                    }
                    let (a, b) = nums[self.below(nums.len())];
                    let with = HOSTILE_NUMBERS[self.below(HOSTILE_NUMBERS.len())];
                    bytes = format!("{}{with}{}", &s[..a], &s[b..]).into_bytes();
                }
                3 => bytes.truncate(self.below(bytes.len())),
                4 | 5 => {
                    let s = String::from_utf8_lossy(&bytes).into_owned();
                    let mut lines: Vec<&str> = s.lines().collect();
                    if lines.is_empty() {
                        continue;
                    }
                    let i = self.below(lines.len());
                    if self.below(2) == 0 {
                        lines.remove(i);
                    } else {
                        for _ in 0..1 + self.below(3) {
                            lines.insert(i, lines[i]);
                        }
                    }
                    bytes = lines.join("\n").into_bytes();
                }
                _ => unreachable!(),
            }
        }
        bytes
    }
}

/// Feeds `iterations` mutations of `text` to `parse`, which returns the error message (or
/// `None` when the input loads); every error must be one line naming `file`.
fn fuzz(
    what: &str,
    file: &str,
    text: &str,
    iterations: usize,
    rng: &mut Mutator,
    parse: &dyn Fn(&str) -> Option<String>,
) -> (usize, usize) {
    let (mut ok, mut err) = (0, 0);
    for k in 0..iterations {
        let bytes = rng.mutate(text);
        let Ok(input) = String::from_utf8(bytes) else {
            continue; // every reader takes UTF-8 text; a non-UTF-8 file fails before parsing
        };
        match catch_unwind(AssertUnwindSafe(|| parse(&input))) {
            Ok(None) => ok += 1,
            Ok(Some(msg)) => {
                err += 1;
                assert_eq!(
                    msg.lines().count(),
                    1,
                    "{what} mutation {k}: a message of several lines: {msg}\n--- input\n{input}"
                );
                assert!(
                    msg.contains(file),
                    "{what} mutation {k}: the message does not name `{file}`: {msg}\n--- input\n{input}"
                );
            }
            Err(_) => panic!("{what} mutation {k} panicked; input:\n{input}"),
        }
    }
    (ok, err)
}

#[test]
fn mutated_task_files_never_panic() {
    let mut rng = Mutator(TestRng(seed()));
    let mut total = (0, 0);
    for robot in foliated::data::robot_names() {
        for task in foliated::data::task_names() {
            let text = foliated::data::task(task).unwrap();
            let (o, e) = fuzz(task, "t.toml", text, 150 * scale(), &mut rng, &|t| {
                foliated::tasks::TaskSpec::parse_for("t.toml", "t", t, Some(robot))
                    .err()
                    .map(|e| e.to_string())
            });
            total = (total.0 + o, total.1 + e);
        }
    }
    assert!(
        total.0 > 0 && total.1 > 0,
        "{total:?}: the mutations should do both"
    );
}

#[test]
fn mutated_scene_files_never_panic() {
    let mut rng = Mutator(TestRng(seed() + 1));
    for scene in foliated::data::scene_names() {
        let text = foliated::data::scene(scene).unwrap();
        fuzz(scene, "s.toml", text, 300 * scale(), &mut rng, &|t| {
            Scene::parse("s.toml", "s", t, Path::new("data/scenes"))
                .err()
                .map(|e| e.to_string())
        });
    }
}

#[test]
fn mutated_robots_never_panic_or_crash_the_shim() {
    let mut rng = Mutator(TestRng(seed() + 2));
    for robot in foliated::data::robot_names() {
        let (urdf, srdf) = foliated::data::robot(robot).unwrap();
        let base = std::path::PathBuf::from(format!("data/robots/{robot}"));
        // The URDF mutated, with its SRDF; loaded ones are also built by the C++ shim (urdfdom,
        // kinematics, FCL), whose errors must name the URDF too.
        fuzz(robot, "r.urdf", urdf, 40 * scale(), &mut rng, &|u| {
            match Robot::from_text("", "r.urdf", u, "r.srdf", srdf, base.clone()) {
                Err(e) => {
                    let msg = e.to_string();
                    // An SRDF error about what the mutated URDF lacks names the SRDF.
                    Some(msg.replacen("r.srdf", "r.srdf (r.urdf)", 1))
                }
                Ok(r) => World::new(&r).err().map(|e| e.to_string()),
            }
        });
        fuzz(
            robot,
            "r.srdf",
            srdf,
            150 * scale(),
            &mut rng,
            &|s| match Robot::from_text("", "r.urdf", urdf, "r.srdf", s, base.clone()) {
                Err(e) => Some(e.to_string()),
                Ok(r) => World::new(&r)
                    .err()
                    .map(|e| e.to_string().replacen("r.urdf", "r.urdf (r.srdf)", 1)),
            },
        );
    }
}

/// A small valid GMM file (two components over two joints, one edge).
const SMALL_GMM: &str = r#"{
  "format": "foliated-gmm",
  "version": 1,
  "robot": "custom",
  "joints": ["q0", "q1"],
  "components": [
    {"weight": 0.25, "mean": [0.5, -0.5], "covariance": [[0.2, 0.01], [0.01, 0.3]]},
    {"weight": 0.75, "mean": [-1.0, 1.0], "covariance": [[0.1, 0.0], [0.0, 0.1]]}
  ],
  "edges": [{"a": 0, "b": 1, "count": 3, "mean_distance": 0.2}]
}"#;

#[test]
fn mutated_gmm_files_never_panic() {
    foliated::gmm::from_str(SMALL_GMM, "g.json").expect("the small GMM is valid");
    let mut rng = Mutator(TestRng(seed() + 3));
    let parse = |t: &str| {
        foliated::gmm::from_str(t, "g.json")
            .err()
            .map(|e| e.to_string())
    };
    fuzz(
        "small gmm",
        "g.json",
        SMALL_GMM,
        2000 * scale(),
        &mut rng,
        &parse,
    );
    let shipped = foliated::data::gmm("ur5-k127").expect("shipped");
    fuzz(
        "ur5-k127",
        "g.json",
        shipped,
        10 * scale(),
        &mut rng,
        &parse,
    );
}

const CONSTRAINT: &str = r#"{"link": "gripper_link",
 "object_in_link": {"translation": [0.1, 0, 0], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
 "reference":      {"translation": [0.7, -0.2, 0.8], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
 "position_tolerance":    [null, null, 0.001],
 "orientation_tolerance": [0.01, 0.01, null]}"#;

#[test]
fn mutated_constraint_files_never_panic() {
    foliated::motion::ConstraintSpec::from_json("c.json", CONSTRAINT).expect("valid");
    let mut rng = Mutator(TestRng(seed() + 4));
    fuzz(
        "constraint",
        "c.json",
        CONSTRAINT,
        2000 * scale(),
        &mut rng,
        &|t| {
            foliated::motion::ConstraintSpec::from_json("c.json", t)
                .err()
                .map(|e| e.to_string())
        },
    );
}

/// Runs the binary under a 4 GB address-space limit; returns (status, stderr).
fn run_capped(args: &[&str]) -> (Option<i32>, String) {
    let mut script = String::from("ulimit -v 4000000; exec \"$0\"");
    for i in 0..args.len() {
        script += &format!(" \"${}\"", i + 1);
    }
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(env!("CARGO_BIN_EXE_foliated"))
        .args(args)
        .output()
        .expect("sh runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn hostile_numbers_on_the_command_line_exit_2_with_one_line() {
    let bad = [
        "0", "-1", "nan", "inf", "-inf", "1e309", "", "x", "1e999999",
    ];
    let counts = [
        "-1",
        "1e9",
        "99999999999999999999",
        "nan",
        "",
        "0x10",
        "1.5",
    ];
    let plan = [
        "plan",
        "--robot",
        "fetch",
        "--task",
        "slide_cup",
        "--planner",
        "mtg",
    ];
    let fit = [
        "gmm",
        "fit",
        "--robot",
        "fetch",
        "--out",
        "/nonexistent/g.json",
    ];
    let mut cases: Vec<Vec<String>> = Vec::new();
    let with = |base: &[&str], flag: &str, value: &str| {
        let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        v.push(format!("{flag}={value}"));
        v
    };
    for v in bad {
        cases.push(with(&plan[..], "--motion-time", v));
        cases.push(with(&fit[..], "--time", v));
        cases.push(with(&fit[..], "--resolution", v));
    }
    for v in ["-1", "nan", "inf", "", "x"] {
        cases.push(with(&plan[..], "--query-time", v));
    }
    for v in counts.iter().chain(&["0"]) {
        cases.push(with(&plan[..], "--attempts", v));
        cases.push(with(&fit[..], "--components", v));
        cases.push(with(&fit[..], "--restarts", v));
    }
    for v in counts.iter().chain(&["100001", "1000000000"]) {
        cases.push(with(&fit[..], "--threads", v));
        cases.push(with(&fit[..], "--paths", v));
    }
    for v in [
        "nan,0,0,0,0,0,0",
        "inf,0,0,0,0,0,0",
        "1e309,0,0,0,0,0,0",
        "0,0",
        ",",
    ] {
        cases.push(with(
            &["robot", "fk", "--robot", "fetch"][..],
            "--joints",
            v,
        ));
    }
    for args in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (status, err) = run_capped(&args);
        assert_eq!(status, Some(2), "{args:?}: status {status:?}, stderr {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: expected one line, got `{err}`"
        );
    }
    assert!(!Path::new("/nonexistent/g.json").exists());
}
