//! `foliated bench --shard I/N`, `bench merge` and `--resume`: two shards merged give the
//! unsharded run's table, shards of other settings or a missing shard are refused, and an
//! interrupted run resumes without redoing its finished trials.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("foliated-shards-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn foliated(args: &[&str], out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_foliated"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the binary runs")
}

/// Fetch slide_cup, MTG and ALEF (no GMM needed), 3 trials: 6 cells.
const GRID: [&str; 11] = [
    "bench",
    "--robot",
    "fetch",
    "--tasks",
    "slide_cup",
    "--planners",
    "mtg,alef",
    "--trials",
    "3",
    "--seed",
    "0",
];

fn bench(extra: &[&str], out: &Path) -> Output {
    let args: Vec<&str> = GRID.iter().chain(extra).copied().collect();
    let o = foliated(&args, out);
    assert!(
        o.status.success(),
        "bench {extra:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The rows' deterministic fields (times aside), in file order.
fn outcomes(dir: &Path) -> Vec<(String, u64, bool, String, u64)> {
    let text = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON row");
            (
                v["planner"].as_str().unwrap().to_owned(),
                v["trial"].as_u64().unwrap(),
                v["success"].as_bool().unwrap(),
                format!("{:.9}", v["solution_length"].as_f64().unwrap()),
                v["motion_tasks"].as_u64().unwrap(),
            )
        })
        .collect()
}

/// table.md's rows with the time columns (mean, ratio, median, oracle) blanked.
fn table_without_times(dir: &Path) -> Vec<String> {
    let table = std::fs::read_to_string(dir.join("table.md")).unwrap();
    table
        .lines()
        .filter(|l| l.starts_with("| slide_cup |"))
        .map(|l| {
            let mut c: Vec<&str> = l.split('|').collect();
            for i in [4, 5, 6, 7] {
                c[i] = " t ";
            }
            c.join("|")
        })
        .collect()
}

#[test]
fn two_shards_merge_into_the_unsharded_run_and_mismatches_are_refused() {
    let (whole, s0, s1, merged) = (
        out_dir("whole"),
        out_dir("s0"),
        out_dir("s1"),
        out_dir("merged"),
    );
    bench(&[], &whole);
    bench(&["--shard", "0/2"], &s0);
    bench(&["--shard", "1/2"], &s1);
    assert_eq!(outcomes(&s0).len(), 3, "shard 0/2 of 6 cells");
    assert_eq!(outcomes(&s1).len(), 3, "shard 1/2 of 6 cells");
    let m = foliated(
        &["bench", "merge", s1.to_str().unwrap(), s0.to_str().unwrap()],
        &merged,
    );
    assert!(
        m.status.success(),
        "merge failed: {}",
        String::from_utf8_lossy(&m.stderr)
    );
    assert_eq!(outcomes(&merged), outcomes(&whole), "rows in grid order");
    let (mt, wt) = (table_without_times(&merged), table_without_times(&whole));
    assert_eq!(mt.len(), 2, "{mt:?}");
    assert_eq!(mt, wt);
    for f in [
        "benchmark.log",
        "benchmark-fetch-slide_cup.log",
        "success.svg",
        "bench.json",
    ] {
        assert!(merged.join(f).is_file(), "merge did not write {f}");
    }
    let log = std::fs::read_to_string(merged.join("benchmark.log")).unwrap();
    assert_eq!(log.matches("\n3 runs\n").count(), 2, "{log}");

    // Refused: a shard of another motion-time limit (its setting is named), a missing shard, a
    // shard given twice, the output inside a shard.
    let other = out_dir("other");
    bench(&["--shard", "1/2", "--motion-time", "0.5"], &other);
    let refused = |dirs: &[&Path], out: &Path, needle: &str| {
        let mut args = vec!["bench", "merge"];
        args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
        let o = foliated(&args, out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{dirs:?}: {err}");
        assert!(
            err.contains(needle) && err.trim_end().lines().count() == 1,
            "{dirs:?}: `{needle}` not in {err}"
        );
    };
    let out = out_dir("refused");
    refused(&[&s0, &other], &out, "`solve.motion_time`");
    refused(&[&s0], &out, "shard(s) 1/2 missing");
    refused(&[&s0, &s0], &out, "given twice");
    refused(&[&s0, &s1], &s0, "is one of the shards");
    assert!(!out.exists(), "a refused merge wrote {}", out.display());
    for d in [whole, s0, s1, merged, other] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn an_interrupted_run_resumes_without_redoing_its_finished_trials() {
    let dir = out_dir("resume");
    bench(&[], &dir);
    let full = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    assert_eq!(lines.len(), 6);
    // Killed while writing the fourth row: three rows and half a line.
    let cut = format!(
        "{}\n{}",
        lines[..3].join("\n"),
        &lines[3][..lines[3].len() / 2]
    );
    std::fs::write(dir.join("results.jsonl"), cut).unwrap();
    bench(&["--resume"], &dir);
    let again = std::fs::read_to_string(dir.join("results.jsonl")).unwrap();
    let again: Vec<&str> = again.lines().collect();
    assert_eq!(again.len(), 6, "{again:?}");
    assert_eq!(
        &again[..3],
        &lines[..3],
        "finished rows are kept as they were"
    );
    let redone: Vec<_> = outcomes(&dir);
    assert_eq!(redone.len(), 6);
    assert_eq!(
        redone
            .iter()
            .map(|r| (r.0.as_str(), r.1))
            .collect::<Vec<_>>(),
        [
            ("mtg", 0),
            ("mtg", 1),
            ("mtg", 2),
            ("alef", 0),
            ("alef", 1),
            ("alef", 2)
        ]
    );
    // Another setting: refused, naming it, and the run is left as it was.
    let args: Vec<&str> = GRID
        .iter()
        .copied()
        .chain(["--resume", "--attempts", "7"])
        .collect();
    let o = foliated(&args, &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("solve.max_attempts"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.join("results.jsonl"))
            .unwrap()
            .lines()
            .count(),
        6
    );
    // Rows without the bench.json that says how they were run: refused, and kept.
    std::fs::remove_file(dir.join("bench.json")).unwrap();
    let resumed: Vec<&str> = GRID.iter().copied().chain(["--resume"]).collect();
    let o = foliated(&resumed, &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("without the bench.json") && err.trim_end().lines().count() == 1,
        "{err}"
    );
    assert_eq!(outcomes(&dir).len(), 6, "the rows are kept");
    let _ = std::fs::remove_dir_all(dir);
}
