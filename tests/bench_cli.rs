//! `foliated bench`: the outputs of a small run (results.jsonl, table.md, OMPL logs, plots), the
//! OMPL tool accepting the log, error rows, and bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

use foliated::bench::{run_prepared, Prepared};
use foliated::planners::SolveOptions;
use foliated::world::Robot;

const OMPL_STATS: &str = "/usr/bin/ompl_benchmark_statistics";

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run_small_bench(dir: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args([
            "bench",
            "--robot",
            "fetch",
            "--tasks",
            "slide_cup",
            "--planners",
            "repmap,alef",
            "--trials",
            "2",
        ])
        .args([
            "--seed",
            "0",
            "--query-time",
            "20",
            "--oracle",
            "--json",
            "--out",
        ])
        .arg(dir)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "bench failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(v["trials"], 4);
    assert_eq!(v["summaries"].as_array().map(Vec::len), Some(2));
    // stderr is a pipe here, not a terminal: the progress comes as plain lines (the first at once,
    // then one every 30 s), no bar redrawn in place.
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err.lines().find(|l| l.contains("/4 eta"));
    assert!(line.is_some(), "no progress line in: {err}");
    assert!(
        !err.contains('\r') && !err.contains("\x1b["),
        "terminal codes in: {err}"
    );
}

#[test]
fn bench_slide_cup_writes_every_output_and_ompl_reads_the_log() {
    let dir = out_dir("slide");
    run_small_bench(&dir);
    for f in [
        "results.jsonl",
        "table.md",
        "benchmark.log",
        "benchmark-fetch-slide_cup.log",
        "success.svg",
        "time.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} was not written");
    }

    // results.jsonl: 4 rows with the documented keys.
    let text = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    let rows: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(rows.len(), 4);
    let keys = [
        "robot",
        "task",
        "planner",
        "trial",
        "seed",
        "success",
        "verified",
        "planning_time_s",
        "roadmap_build_s",
        "solution_length",
        "attempts",
        "motion_tasks",
        "lead_s",
        "motion_s",
        "update_s",
        "roadmap_used",
        "roadmap_total",
        "samples",
        "failure",
    ];
    for r in &rows {
        for k in keys {
            assert!(r.get(k).is_some(), "row {r} lacks `{k}`");
        }
        assert_eq!(r["robot"], "fetch");
        assert_eq!(r["task"], "slide_cup");
        assert!(r["planning_time_s"].as_f64().unwrap() >= r["roadmap_build_s"].as_f64().unwrap());
        // --oracle: every verified solution's own lead was re-planned.
        if r["success"] == true {
            assert!(
                r["oracle_s"].as_f64().is_some_and(|t| t > 0.0),
                "row {r} lacks oracle_s"
            );
        }
    }
    let planners: Vec<&str> = rows
        .iter()
        .map(|r| r["planner"].as_str().unwrap())
        .collect();
    assert_eq!(planners, ["repmap", "repmap", "alef", "alef"]);

    // table.md carries the paper's figures (Fetch slide_cup: repmap 4.689 s / 18.043, alef 0.917 s / 23.232).
    let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
    for needle in [
        "| slide_cup | repmap |",
        "| slide_cup | alef |",
        "/ 4.689",
        "/ 18.043",
        "/ 0.917",
        "/ 23.232",
        "## fetch",
    ] {
        assert!(
            table.contains(needle),
            "table.md lacks `{needle}`:\n{table}"
        );
    }
    // The Oracle column holds a ratio for every cell (all four trials solved slide_cup).
    for line in table.lines().filter(|l| l.starts_with("| slide_cup |")) {
        let oracle = line.split('|').nth(7).unwrap().trim();
        assert!(oracle.parse::<f64>().is_ok_and(|x| x > 0.0), "{line}");
    }
    // Only the robot that was run has a section (UR5's slide_cup repmap mean is 12.972 s).
    assert!(
        !table.contains("## ur5") && !table.contains("/ 12.972"),
        "{table}"
    );

    let svg = std::fs::read_to_string(dir.join("success.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("slide_cup") && svg.contains("repmap"));

    let log = std::fs::read_to_string(dir.join("benchmark.log")).unwrap();
    assert!(
        log.contains("Experiment fetch-slide_cup\n")
            && log.contains("2 planners\n")
            && log.contains("time REAL\n")
    );
    if !Path::new(OMPL_STATS).is_file() {
        println!("note: {OMPL_STATS} is absent; the OMPL parser check is skipped");
        return;
    }
    let db = dir.join("x.db");
    let st = Command::new(OMPL_STATS)
        .arg(dir.join("benchmark.log"))
        .arg("-d")
        .arg(&db)
        .output()
        .expect("python runs");
    assert!(
        st.status.success(),
        "ompl_benchmark_statistics rejected the log: {}",
        String::from_utf8_lossy(&st.stderr)
    );
    let q = Command::new("sqlite3")
        .arg(&db)
        .arg("SELECT COUNT(*) FROM runs; SELECT COUNT(*) FROM plannerConfigs;")
        .output();
    match q {
        Ok(q) if q.status.success() => {
            let got = String::from_utf8_lossy(&q.stdout);
            assert_eq!(
                got.split_whitespace().collect::<Vec<_>>(),
                ["4", "2"],
                "runs / planner configs in the db"
            );
        }
        _ => println!("note: sqlite3 is absent; the run count in the db is not checked"),
    }
}

#[test]
fn a_repmap_trial_without_a_gmm_is_an_error_row_not_a_crash() {
    let robot = Robot::resolve("fetch", None).unwrap();
    let prep = Prepared::new(&robot, "slide_cup", 0).unwrap();
    let row = run_prepared(
        &prep,
        Err("data/gmm/missing.json is absent"),
        "repmap",
        0,
        &SolveOptions::default(),
        &Default::default(),
    );
    assert!(!row.success && row.is_error(), "{row:?}");
    assert!(row.failure.as_deref().unwrap().contains("missing.json"));
    let out_of_range = run_prepared(
        &prep,
        Err("none"),
        "alef",
        10_000,
        &SolveOptions::default(),
        &Default::default(),
    );
    assert!(out_of_range.is_error() && out_of_range.failure.unwrap().contains("out of range"));
}

#[test]
fn bench_rejects_unknown_planner_with_status_2_and_writes_nothing() {
    let dir = out_dir("bad");
    let out = Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args([
            "bench",
            "--robot",
            "fetch",
            "--tasks",
            "slide_cup",
            "--planners",
            "rrt",
            "--trials",
            "1",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("the binary runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--planners") && err.trim_end().lines().count() == 1,
        "{err}"
    );
    assert!(!dir.exists(), "bad input wrote {}", dir.display());
}

/// A task given by path (issue 16): its rows, log file and table row are named by the file's
/// `name` field (a file without one by its stem), and the run resumes.
#[test]
fn bench_names_a_task_file_by_its_name_and_resumes() {
    let dir = out_dir("task-path");
    let tasks = dir.join("my tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/tasks/slide_cup.toml"),
    )
    .unwrap();
    assert!(text.contains("name = \"slide_cup\""));
    let named = tasks.join("cup.toml");
    std::fs::write(
        &named,
        text.replace("name = \"slide_cup\"", "name = \"my_cup\""),
    )
    .unwrap();
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_foliated"))
            .args(["bench", "--robot", "fetch", "--tasks"])
            .arg(&named)
            .args(["--planners", "mtg", "--trials", "1", "--query-time", "20"])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("the binary runs")
    };
    let first = run(&["--json"]);
    assert!(
        first.status.success(),
        "bench with a task path failed: {}",
        String::from_utf8_lossy(&first.stderr)
    );
    let log = std::fs::read_to_string(out.join("benchmark-fetch-my_cup.log"))
        .expect("the log is named by the task's name");
    assert!(
        log.contains("\n1 planners\n"),
        "the trial is in its log:\n{log}"
    );
    let logs: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with("benchmark-"))
        .collect();
    assert_eq!(
        logs,
        ["benchmark-fetch-my_cup.log"],
        "no log named by the path"
    );
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    let row = table
        .lines()
        .find(|l| l.starts_with("| my_cup | mtg |"))
        .unwrap_or_else(|| panic!("a table row for my_cup:\n{table}"));
    assert!(
        row.trim_end().ends_with("| 1 |"),
        "one trial counted: {row}"
    );
    let again = run(&["--resume", "--json"]);
    assert!(
        again.status.success(),
        "resuming failed: {}",
        String::from_utf8_lossy(&again.stderr)
    );
    // Two tasks of one name would share their rows and log: refused before anything runs.
    let twin = tasks.join("twin.toml");
    std::fs::copy(&named, &twin).unwrap();
    let both = format!("{},{}", named.display(), twin.display());
    let clash = Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args([
            "bench",
            "--robot",
            "fetch",
            "--tasks",
            &both,
            "--planners",
            "mtg",
        ])
        .args(["--trials", "1", "--out"])
        .arg(dir.join("clash"))
        .output()
        .expect("the binary runs");
    assert_eq!(clash.status.code(), Some(2));
    let err = String::from_utf8_lossy(&clash.stderr);
    assert!(err.contains("both named `my_cup`"), "{err}");
    assert!(!dir.join("clash").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
