//! A grid split across machines: shards, the record of a run's settings, resuming, merging.
//!
//! The cells of a grid are its (robot, task, planner, trial) tuples in the order `bench` runs
//! them (robots, then tasks, planners, trials). Shard `I/N` runs the cells whose index `k` has
//! `k % N == I`: interleaved rather than in blocks, so every shard gets a share of the slow
//! planners and tasks and the shards finish at about the same time.
//!
//! Every run writes `bench.json` beside `results.jsonl`: its [`BenchConfig`] (shard included),
//! the version and the start date. [`read_run`] reads both back; `--resume` continues a run only
//! with the same settings, and [`merge`] combines the shards of one grid, refusing shards whose
//! settings differ (naming the setting) or that overlap, miss or lack trials.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{BenchConfig, BenchError, TrialRecord};

/// Largest number of shards (`--shard I/N` checks `N` against it).
pub const MAX_SHARDS: usize = 100_000;

/// One share of a grid: the cells `k` with `k % count == index` (the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards, `1..=MAX_SHARDS`.
    pub count: usize,
}

impl Default for Shard {
    /// The whole grid (`0/1`).
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Parses `I/N` with `0 <= I < N <= MAX_SHARDS` (`I` as a Slurm array index `0..N-1`).
    ///
    /// # Errors
    /// A message naming what is wrong with the text.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected I/N (e.g. 0/4)"))?;
        let number = |t: &str, what: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("`{s}`: {what} `{t}` is not a whole number"))
        };
        let (index, count) = (number(i, "I")?, number(n, "N")?);
        if count == 0 || count > MAX_SHARDS {
            return Err(format!("`{s}`: N must be 1..={MAX_SHARDS}"));
        }
        if index >= count {
            return Err(format!("`{s}`: I must be 0..{} (0-based)", count - 1));
        }
        Ok(Shard { index, count })
    }

    /// Whether cell `k` (grid order) belongs to this shard.
    pub fn holds(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

/// One cell of a grid: indices into [`BenchConfig`]'s robots, tasks and planners, and a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Cell {
    /// Index into `robots`.
    pub robot: usize,
    /// Index into `tasks`.
    pub task: usize,
    /// Index into `planners`.
    pub planner: usize,
    /// Start/goal pair.
    pub trial: usize,
}

impl BenchConfig {
    /// Every cell of the grid in run order, shard or not.
    pub fn all_cells(&self) -> impl Iterator<Item = Cell> + '_ {
        let (nt, np, n) = (self.tasks.len(), self.planners.len(), self.trials);
        (0..self.total()).map(move |k| Cell {
            robot: k / (nt * np * n),
            task: k / (np * n) % nt,
            planner: k / n % np,
            trial: k % n,
        })
    }

    /// The cells of this run's shard, in run order.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.all_cells()
            .enumerate()
            .filter(|(k, _)| self.shard.holds(*k))
            .map(|(_, c)| c)
    }

    /// The cell of a row, if the row belongs to this grid.
    pub fn cell_of(&self, row: &TrialRecord) -> Option<Cell> {
        let find = |v: &[String], x: &str| v.iter().position(|s| s == x);
        Some(Cell {
            robot: find(&self.robots, &row.robot)?,
            task: (0..self.tasks.len()).find(|&i| self.task_name(i) == row.task)?,
            planner: find(&self.planners, &row.planner)?,
            trial: (row.trial < self.trials && row.seed == self.seed).then_some(row.trial)?,
        })
    }

    /// The index of a cell in the grid's run order.
    pub fn index_of(&self, c: Cell) -> usize {
        ((c.robot * self.tasks.len() + c.task) * self.planners.len() + c.planner) * self.trials
            + c.trial
    }

    /// Whether a cell belongs to this run's shard.
    pub fn holds(&self, c: Cell) -> bool {
        self.shard.holds(self.index_of(c))
    }

    /// Number of cells in this run's shard.
    pub fn shard_total(&self) -> usize {
        let (t, n) = (self.total(), self.shard.count);
        t / n + usize::from(self.shard.index < t % n)
    }

    /// The first setting (`solve.motion_time`, `tasks`, ...) in which `other` differs from this
    /// configuration, the shard aside, with both values; `None` when they agree.
    pub fn differing_setting(&self, other: &BenchConfig) -> Option<(String, String, String)> {
        let value = |c: &BenchConfig| {
            let mut v = serde_json::to_value(c).unwrap_or_default();
            if let Some(m) = v.as_object_mut() {
                m.remove("shard");
            }
            v
        };
        first_difference("", &value(self), &value(other))
    }
}

fn first_difference(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
) -> Option<(String, String, String)> {
    use serde_json::Value;
    if let (Value::Object(x), Value::Object(y)) = (a, b) {
        let keys: BTreeSet<&String> = x.keys().chain(y.keys()).collect();
        return keys.into_iter().find_map(|k| {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            first_difference(
                &p,
                x.get(k).unwrap_or(&Value::Null),
                y.get(k).unwrap_or(&Value::Null),
            )
        });
    }
    (a != b).then(|| (path.to_owned(), a.to_string(), b.to_string()))
}

/// `bench.json`: what a run was asked to do.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    /// Format of this file (1).
    pub format: u32,
    /// The foliated version that ran it.
    pub version: String,
    /// When the run started (`YYYY-MM-DD HH:MM:SS UTC`).
    pub started: String,
    /// The grid, its limits and its shard.
    pub config: BenchConfig,
}

/// Format of `bench.json` this version writes and reads.
pub const RUN_FORMAT: u32 = 1;

impl RunRecord {
    /// The record of a run of `config` by this version, started at `started`.
    pub fn new(started: &str, config: &BenchConfig) -> RunRecord {
        RunRecord {
            format: RUN_FORMAT,
            version: env!("CARGO_PKG_VERSION").to_owned(),
            started: started.to_owned(),
            config: config.clone(),
        }
    }
}

/// Largest `bench.json` or `results.jsonl` read back (bytes); 4,200 paper-scale rows are ~3 MB.
pub const MAX_RUN_FILE: u64 = 512 << 20;

fn read_capped(path: &Path) -> Result<String, BenchError> {
    crate::limits::read_text_capped(path, MAX_RUN_FILE).map_err(BenchError::Read)
}

/// Reads a run directory: its `bench.json` and the rows of its `results.jsonl` (a final line cut
/// short by an interrupted run is dropped; any other unreadable line is an error).
/// Rows must belong to the run's shard, once each.
///
/// # Errors
/// [`BenchError::Run`] naming the file, the line and what was expected; [`BenchError::Read`]
/// when a file is missing or beyond [`MAX_RUN_FILE`].
pub fn read_run(dir: &Path) -> Result<(RunRecord, Vec<TrialRecord>), BenchError> {
    let path = dir.join("bench.json");
    let text = read_capped(&path)?;
    let bad = |path: &Path, message: String| BenchError::Run {
        path: path.display().to_string(),
        message,
    };
    let run: RunRecord = serde_json::from_str(&text).map_err(|e| {
        bad(
            &path,
            format!(
                "not a bench run record ({e}); expected the bench.json `foliated bench` writes"
            ),
        )
    })?;
    if run.format != RUN_FORMAT {
        return Err(bad(
            &path,
            format!("format {} (this version reads {RUN_FORMAT})", run.format),
        ));
    }
    if let Err(e) = run.config.check() {
        return Err(bad(&path, e));
    }
    let path = dir.join("results.jsonl");
    let text = if path.exists() {
        read_capped(&path)?
    } else {
        String::new()
    };
    let lines: Vec<&str> = text.lines().collect();
    let mut rows = Vec::new();
    let mut seen = BTreeSet::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row: TrialRecord = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => continue,
            Err(e) => return Err(bad(&path, format!("line {}: not a trial row ({e})", i + 1))),
        };
        let cell = run.config.cell_of(&row).filter(|c| run.config.holds(*c));
        let Some(cell) = cell else {
            return Err(bad(
                &path,
                format!(
                    "line {}: {}/{}/{} trial {} (seed {}) is not a cell of shard {} of this run",
                    i + 1,
                    row.robot,
                    row.task,
                    row.planner,
                    row.trial,
                    row.seed,
                    run.config.shard
                ),
            ));
        };
        if !seen.insert(cell) {
            return Err(bad(
                &path,
                format!(
                    "line {}: {}/{}/{} trial {} appears twice",
                    i + 1,
                    row.robot,
                    row.task,
                    row.planner,
                    row.trial
                ),
            ));
        }
        rows.push(row);
    }
    Ok((run, rows))
}

/// What [`merge`] combined.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The whole grid (shard `0/1`).
    pub config: BenchConfig,
    /// Every row, in grid order.
    pub rows: Vec<TrialRecord>,
    /// The earliest start among the shards.
    pub started: String,
}

/// Combines the shards of one grid (their run directories, any order) into the whole grid.
///
/// # Errors
/// [`BenchError::Merge`] when a directory cannot be read, the settings of two shards differ (the
/// setting is named with both values), the shard counts differ, a shard is given twice or is
/// missing, or a shard lacks trials (interrupted: finish it with `--resume`).
pub fn merge(dirs: &[PathBuf]) -> Result<Merged, BenchError> {
    let fail = |m: String| BenchError::Merge(m);
    let Some(first_dir) = dirs.first() else {
        return Err(fail("no shard directories given".into()));
    };
    let mut shards: Vec<(PathBuf, RunRecord, Vec<TrialRecord>)> = Vec::new();
    for d in dirs {
        let (run, rows) = read_run(d)?;
        shards.push((d.clone(), run, rows));
    }
    let base = shards[0].1.config.clone();
    let mut seen = vec![None::<&Path>; base.shard.count];
    for (dir, run, rows) in &shards {
        let c = &run.config;
        if let Some((setting, theirs, ours)) = base.differing_setting(c) {
            return Err(fail(format!(
                "{}: setting `{setting}` is {ours}, but {theirs} in {}; shards of one grid must \
                 share every setting",
                dir.display(),
                first_dir.display()
            )));
        }
        if c.shard.count != base.shard.count {
            return Err(fail(format!(
                "{}: shard {} of {}, but {} has shard {} of {}",
                dir.display(),
                c.shard,
                c.shard.count,
                first_dir.display(),
                base.shard,
                base.shard.count
            )));
        }
        if let Some(other) = seen[c.shard.index].replace(dir) {
            return Err(fail(format!(
                "shard {} is given twice: {} and {}",
                c.shard,
                other.display(),
                dir.display()
            )));
        }
        if rows.len() != c.shard_total() {
            return Err(fail(format!(
                "{}: shard {} has {} of its {} trials (an interrupted run: finish it with the \
                 same command and --resume)",
                dir.display(),
                c.shard,
                rows.len(),
                c.shard_total()
            )));
        }
    }
    let missing: Vec<String> = (0..base.shard.count)
        .filter(|i| seen[*i].is_none())
        .map(|i| format!("{i}/{}", base.shard.count))
        .collect();
    if !missing.is_empty() {
        return Err(fail(format!(
            "shard(s) {} missing (given {})",
            missing.join(", "),
            dirs.len()
        )));
    }
    let started = shards
        .iter()
        .map(|s| s.1.started.clone())
        .min()
        .unwrap_or_default();
    let config = BenchConfig {
        shard: Shard::default(),
        ..base
    };
    let mut rows: Vec<(Cell, TrialRecord)> = shards
        .into_iter()
        .flat_map(|s| s.2)
        .filter_map(|r| config.cell_of(&r).map(|c| (c, r)))
        .collect();
    rows.sort_by_key(|(c, _)| *c);
    Ok(Merged {
        config,
        rows: rows.into_iter().map(|(_, r)| r).collect(),
        started,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(trials: usize) -> BenchConfig {
        BenchConfig {
            robots: vec!["fetch".into(), "ur5".into()],
            tasks: vec!["slide_cup".into(), "open_door".into(), "pour_water".into()],
            task_names: Vec::new(),
            planners: vec!["mtg".into(), "alef".into()],
            trials,
            seed: 0,
            solve: Default::default(),
            extras: Default::default(),
            gmm: None,
            grasps: None,
            shard: Shard::default(),
        }
    }

    #[test]
    fn shards_partition_the_grid_in_run_order() {
        let whole = cfg(5);
        let all: Vec<Cell> = whole.all_cells().collect();
        assert_eq!(all.len(), 60);
        assert!(
            all.windows(2).all(|w| w[0] < w[1]),
            "run order is the grid order"
        );
        assert_eq!(
            all[59],
            Cell {
                robot: 1,
                task: 2,
                planner: 1,
                trial: 4
            }
        );
        for n in [1, 2, 7, 60, 61] {
            let mut union = Vec::new();
            for i in 0..n {
                let c = BenchConfig {
                    shard: Shard { index: i, count: n },
                    ..whole.clone()
                };
                let mine: Vec<Cell> = c.cells().collect();
                assert_eq!(mine.len(), c.shard_total(), "shard {i}/{n}");
                union.extend(mine);
            }
            union.sort();
            assert_eq!(union, all, "the {n} shards hold every cell once");
        }
    }

    #[test]
    fn configurations_beyond_the_limits_are_refused_before_anything_is_counted() {
        let ok = cfg(5);
        assert_eq!(ok.check(), Ok(()));
        let huge = BenchConfig {
            trials: 10_000,
            tasks: (0..64).map(|i| format!("t{i}")).collect(),
            ..ok.clone()
        };
        let e = huge.check().expect_err("2 x 64 x 2 x 10,000 cells");
        assert!(e.contains("beyond the limit"), "{e}");
        let overflow = BenchConfig {
            trials: usize::MAX,
            ..ok.clone()
        };
        assert_eq!(
            overflow.total(),
            usize::MAX,
            "saturates instead of wrapping"
        );
        assert!(overflow.check().is_err());
        let robot = BenchConfig {
            robots: vec!["../../x".into()],
            ..ok.clone()
        };
        assert!(robot
            .check()
            .expect_err("robot")
            .contains("`../../x` is not a robot"));
        let shard = BenchConfig {
            shard: Shard { index: 3, count: 2 },
            ..ok
        };
        assert!(shard.check().expect_err("shard").starts_with("shard: 3/2"));
    }

    #[test]
    fn a_cell_is_in_a_shard_by_its_index() {
        let c = BenchConfig {
            shard: Shard { index: 2, count: 7 },
            ..cfg(5)
        };
        let held: Vec<Cell> = c.cells().collect();
        for (k, cell) in c.all_cells().enumerate() {
            assert_eq!(c.index_of(cell), k);
            assert_eq!(c.holds(cell), held.contains(&cell));
        }
    }

    #[test]
    fn shard_text_is_checked() {
        assert_eq!(Shard::parse("1/4"), Ok(Shard { index: 1, count: 4 }));
        assert_eq!(Shard::parse("0/1"), Ok(Shard::default()));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/2", "0/100001", "1/ 2x"] {
            let e = Shard::parse(bad).expect_err(bad);
            assert!(e.contains(bad), "{e}");
        }
    }

    #[test]
    fn the_differing_setting_is_named() {
        let a = cfg(5);
        let mut b = a.clone();
        b.shard = Shard { index: 1, count: 2 };
        assert_eq!(a.differing_setting(&b), None, "the shard is not a setting");
        b.solve.motion_time = 0.5;
        let (name, ours, theirs) = a.differing_setting(&b).expect("differs");
        assert_eq!(name, "solve.motion_time");
        assert_eq!((ours.as_str(), theirs.as_str()), ("1.0", "0.5"));
        let mut c = a.clone();
        c.gmm = Some("fetch-k262".into());
        assert_eq!(a.differing_setting(&c).map(|d| d.0), Some("gmm".into()));
    }
}
