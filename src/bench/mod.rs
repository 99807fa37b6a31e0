//! The Table I harness (paper Sec. VII): runs every (robot, task, planner, trial) once, writes one
//! JSON line per trial as it goes, then the reports.
//!
//! Entry points: [`run_trial`] (one row, what `foliated plan` does), [`run_bench`] (the grid or a
//! [`Shard`] of it, resumable, what `foliated bench` does), [`run_merge`] (shards into one run,
//! `foliated bench merge`), [`summarize`] and [`median`] (the Table I figures), and the writers in
//! `report`: [`table_markdown`], [`ompl_log`] (OMPL's benchmark log grammar, read by
//! `ompl_benchmark_statistics`) and [`bar_chart_svg`].
//!
//! Outputs of [`run_bench`] in its directory: `bench.json` (the settings, [`RunRecord`]),
//! `results.jsonl`, `table.md`, `benchmark.log` (all experiments, one after another),
//! `benchmark-<robot>-<task>.log` (one experiment each: the OMPL script reads only the first
//! experiment of a file), `success.svg`, `time.svg`.

mod metrics;
mod report;
mod runner;
mod shard;

pub use metrics::{mean, mean_ci95, median, summarize, wilson95, Summary};
pub use report::{
    bar_chart_svg, ompl_log, paper_table, table_markdown, ExperimentInfo, PaperCell,
    PAPER_TABLE1_CSV, RUN_PROPERTIES,
};
pub use runner::{
    oracle_time, run_prepared, run_trial, Prepared, TrialExtras, TrialRecord, DEFAULT_QUERY_TIME,
    ORACLE_TRIES,
};
pub use shard::{
    merge, read_run, Cell, Merged, RunRecord, Shard, MAX_RUN_FILE, MAX_SHARDS, RUN_FORMAT,
};

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::gmm::Gmm;
use crate::planners::{SolveOptions, PLANNERS};
use crate::world::Robot;

/// Errors of a bench run. Trials never fail the run (they become error rows); only files do.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// An output file could not be written. Fix: check `--out` is a writable directory.
    #[error("{path}: cannot write ({message})")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// A run directory's `bench.json` or `results.jsonl` is unreadable, or `--resume` found a
    /// run of other settings there. Fix: what the message says, or use another `--out`.
    #[error("{path}: {message}")]
    Run {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Shards that cannot be merged (settings differ, a shard missing, twice or unfinished).
    #[error("bench merge: {0}")]
    Merge(String),
    /// A configuration out of its limits ([`BenchConfig::check`]).
    #[error("bench: {0}")]
    Config(String),
    /// A run file that cannot be read or is beyond [`MAX_RUN_FILE`].
    #[error(transparent)]
    Read(crate::limits::ReadError),
}

/// What to run: the grid of robots × tasks × planners × trials, the limits of each query, and
/// which shard of the grid this run is. Written to and read from `bench.json` ([`RunRecord`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchConfig {
    /// Robots (`fetch`, `ur5`).
    pub robots: Vec<String>,
    /// Tasks as given: shipped task names (`slide_cup`, `hard/pour_water`) or task-file paths.
    pub tasks: Vec<String>,
    /// The name of each task of `tasks`, as rows, logs and tables call it: the task file's `name`
    /// (its stem when it has none); a shipped task's name is its own. Empty: the entries of
    /// `tasks` themselves (runs recorded before the field existed). Filled by
    /// [`BenchConfig::name_tasks`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub task_names: Vec<String>,
    /// Planner names, in the order they are reported.
    pub planners: Vec<String>,
    /// Trials (start/goal pairs 0..trials) per planner.
    pub trials: usize,
    /// Seed of the problem generation (the query seed is `seed ^ trial`).
    pub seed: u64,
    /// Limits of one query. The bench sets `query_time` to [`DEFAULT_QUERY_TIME`] by default.
    pub solve: SolveOptions,
    /// Oracle timing and the paper-exact FoliatedRepMap ([`TrialExtras`]).
    pub extras: TrialExtras,
    /// The FoliatedRepMap planners' GMM: a shipped name or a file (`None`: each robot's Table I
    /// model, [`crate::data::default_gmm`]). A GMM belongs to one robot: with one, `robots` has
    /// one entry.
    #[serde(default)]
    pub gmm: Option<String>,
    /// Every grasp set of every task with this many grasps ([`TaskSource::with_grasps`];
    /// `None`: the tasks' own counts), for sweeps over the grasp count.
    ///
    /// [`TaskSource::with_grasps`]: crate::tasks::TaskSource::with_grasps
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasps: Option<usize>,
    /// The part of the grid this run does ([`Shard`]; the whole grid by default).
    #[serde(default)]
    pub shard: Shard,
}

/// Largest number of robots, tasks or planners of one bench grid.
pub const MAX_GRID_ENTRIES: usize = 64;
/// Largest number of cells (trials) of one bench grid (hundreds of hours at a second each).
pub const MAX_GRID_CELLS: usize = 1_000_000;

impl BenchConfig {
    /// Number of cells (trials) in the whole grid, every shard together (saturating; at most
    /// [`MAX_GRID_CELLS`] once [`BenchConfig::check`] passes).
    pub fn total(&self) -> usize {
        self.robots
            .len()
            .saturating_mul(self.tasks.len())
            .saturating_mul(self.planners.len())
            .saturating_mul(self.trials)
    }

    /// The name of task `i` of the grid ([`BenchConfig::task_names`], else the task as given).
    pub fn task_name(&self, i: usize) -> &str {
        self.task_names
            .get(i)
            .or_else(|| self.tasks.get(i))
            .map_or("", String::as_str)
    }

    /// Fills [`BenchConfig::task_names`]: each task resolved for the first robot and parsed, its
    /// name taken from the file.
    ///
    /// # Errors
    /// [`crate::Error::Task`] when a task cannot be resolved or parsed.
    pub fn name_tasks(&mut self) -> Result<(), crate::Error> {
        let robot = self.robots.first().map_or("fetch", String::as_str);
        self.task_names = self
            .tasks
            .iter()
            .map(|t| {
                Ok(
                    crate::tasks::TaskSource::resolve_with(robot, t, self.grasps)?
                        .spec()?
                        .name,
                )
            })
            .collect::<Result<_, crate::Error>>()?;
        Ok(())
    }

    /// Checks the limits before anything runs or is allocated: 1..=[`MAX_GRID_ENTRIES`] robots,
    /// tasks and planners (no repeats; no two tasks of one name, since a task's rows and log
    /// file are named by it; robots `fetch` or `ur5`, known planner names),
    /// 1..=[`crate::limits::MAX_PAIRS`] trials, at most [`MAX_GRID_CELLS`] cells, a valid shard,
    /// one robot when `gmm` is given.
    ///
    /// # Errors
    /// A message naming the field and what was expected.
    pub fn check(&self) -> Result<(), String> {
        for (what, list) in [
            ("robots", &self.robots),
            ("tasks", &self.tasks),
            ("planners", &self.planners),
        ] {
            if list.is_empty() || list.len() > MAX_GRID_ENTRIES {
                return Err(format!(
                    "{what}: {} entries (expected 1..={MAX_GRID_ENTRIES})",
                    list.len()
                ));
            }
            if let Some(d) = list
                .iter()
                .enumerate()
                .find(|(i, x)| list[..*i].contains(x))
            {
                return Err(format!("{what}: `{}` is given twice", d.1));
            }
        }
        if !self.task_names.is_empty() && self.task_names.len() != self.tasks.len() {
            return Err(format!(
                "task_names: {} names for {} tasks (expected one per task)",
                self.task_names.len(),
                self.tasks.len()
            ));
        }
        for i in 0..self.tasks.len() {
            if let Some(j) = (0..i).find(|&j| self.task_name(j) == self.task_name(i)) {
                return Err(format!(
                    "tasks: `{}` and `{}` are both named `{}` (a task's rows and log file are \
                     named by it); give one of them another `name`",
                    self.tasks[j],
                    self.tasks[i],
                    self.task_name(i)
                ));
            }
        }
        if let Some(r) = self
            .robots
            .iter()
            .find(|r| !["fetch", "ur5"].contains(&r.as_str()))
        {
            return Err(format!(
                "robots: `{r}` is not a robot (expected fetch or ur5)"
            ));
        }
        if let Some(p) = self
            .planners
            .iter()
            .find(|p| !PLANNERS.contains(&p.as_str()))
        {
            return Err(format!(
                "planners: `{p}` is not a planner (expected some of {})",
                PLANNERS.join(", ")
            ));
        }
        if self.trials == 0 || self.trials > crate::limits::MAX_PAIRS {
            return Err(format!(
                "trials: {} (expected 1..={})",
                self.trials,
                crate::limits::MAX_PAIRS
            ));
        }
        if self.total() > MAX_GRID_CELLS {
            return Err(format!(
                "{} robot(s) x {} task(s) x {} planner(s) x {} trial(s) is beyond the limit (at \
                 most {MAX_GRID_CELLS} trials in one grid)",
                self.robots.len(),
                self.tasks.len(),
                self.planners.len(),
                self.trials
            ));
        }
        if self.shard.count == 0
            || self.shard.count > MAX_SHARDS
            || self.shard.index >= self.shard.count
        {
            return Err(format!(
                "shard: {} (expected I/N with 0 <= I < N <= {MAX_SHARDS})",
                self.shard
            ));
        }
        if self.gmm.is_some() && self.robots.len() != 1 {
            return Err(format!(
                "gmm: a GMM belongs to one robot, but the grid has {} ({}); give one robot",
                self.robots.len(),
                self.robots.join(", ")
            ));
        }
        Ok(())
    }

    /// The GMM as reports write it: its name, or `default (fetch-k91, ur5-k127)`.
    pub fn gmm_text(&self) -> String {
        match &self.gmm {
            Some(g) => g.clone(),
            None => {
                let names: Vec<String> = self
                    .robots
                    .iter()
                    .map(|r| crate::data::default_gmm(r).unwrap_or("none").to_owned())
                    .collect();
                format!("default ({})", names.join(", "))
            }
        }
    }
}

/// What a run produced: every row and the per-cell summaries.
#[derive(Debug, Clone)]
pub struct BenchOutcome {
    /// All rows, in run order.
    pub rows: Vec<TrialRecord>,
    /// Per (robot, task, planner) figures.
    pub summaries: Vec<Summary>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

fn io_err(path: &Path, e: std::io::Error) -> BenchError {
    BenchError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), BenchError> {
    std::fs::write(path, text).map_err(|e| io_err(path, e))?;
    files.push(path.to_path_buf());
    Ok(())
}

/// `YYYY-MM-DD HH:MM:SS UTC` of a time (civil-from-days; no calendar crate needed).
pub fn utc_string(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn host_name() -> String {
    std::fs::read_to_string("/etc/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .and_then(|h| h.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "localhost".to_owned())
}

fn cpu_info() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".to_owned());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model} ({cores} threads)")
}

/// Runs the grid (this configuration's shard of it) and writes every output into `out` (created
/// if needed): `bench.json` (the configuration, [`RunRecord`]), then one row per trial appended to
/// `results.jsonl` and flushed as it finishes, so an interrupted run keeps its rows; then the
/// reports ([`write_reports`]). With `resume`, a run already in `out` with the same settings and
/// shard is continued: its rows are kept (error rows are run again) and only the missing cells
/// run; without it `results.jsonl` starts empty. Problems are generated once per (robot, task);
/// each robot's GMM is loaded once (a missing one turns the FoliatedRepMap trials into error
/// rows). `progress` advances by one per cell of the shard, kept rows included.
///
/// # Errors
/// [`BenchError::Config`] for an invalid configuration, [`BenchError::Run`] when `resume` finds
/// a run of other settings or an unreadable one, [`BenchError::Io`] when a file cannot be written.
pub fn run_bench(
    cfg: &BenchConfig,
    out: &Path,
    resume: bool,
    progress: &indicatif::ProgressBar,
) -> Result<BenchOutcome, BenchError> {
    cfg.check().map_err(BenchError::Config)?;
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    let record = out.join("bench.json");
    let jsonl = out.join("results.jsonl");
    if resume && !record.exists() && std::fs::metadata(&jsonl).is_ok_and(|m| m.len() > 0) {
        return Err(BenchError::Run {
            path: jsonl.display().to_string(),
            message: "--resume: rows without the bench.json that says how they were run (a run \
                      of an earlier version?); finish it with that version or use another --out"
                .into(),
        });
    }
    let (started, kept) = if resume && record.exists() {
        let (run, rows) = read_run(out)?;
        if let Some((setting, theirs, ours)) = run.config.differing_setting(cfg) {
            return Err(BenchError::Run {
                path: record.display().to_string(),
                message: format!(
                    "--resume: this run has `{setting}` = {theirs}, the command {ours}; a run is \
                     resumed only with its own settings (or use another --out)"
                ),
            });
        }
        if run.config.shard != cfg.shard {
            return Err(BenchError::Run {
                path: record.display().to_string(),
                message: format!(
                    "--resume: this run is shard {}, the command asks for {}",
                    run.config.shard, cfg.shard
                ),
            });
        }
        let rows: Vec<TrialRecord> = rows.into_iter().filter(|r| !r.is_error()).collect();
        (run.started, rows)
    } else {
        (utc_string(SystemTime::now()), Vec::new())
    };
    let mut files = Vec::new();
    write_run_record(out, &RunRecord::new(&started, cfg), &mut files)?;
    // The kept rows go to a temporary file renamed over results.jsonl, so a run killed now
    // still has them; new rows are appended to it.
    let tmp = out.join("results.jsonl.tmp");
    std::fs::write(&tmp, jsonl_text(&kept)).map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, &jsonl).map_err(|e| io_err(&jsonl, e))?;
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(&jsonl)
        .map_err(|e| io_err(&jsonl, e))?;
    files.push(jsonl.clone());
    let mut append = |row: &TrialRecord| {
        let line = serde_json::to_string(row).unwrap_or_default();
        writeln!(file, "{line}")
            .and_then(|()| file.flush())
            .map_err(|e| io_err(&jsonl, e))
    };
    let done: std::collections::BTreeSet<Cell> =
        kept.iter().filter_map(|r| cfg.cell_of(r)).collect();
    progress.inc(kept.len() as u64);
    // The estimate of the time left counts only the trials this run does.
    progress.reset_eta();
    let mut rows = kept;
    // The robot, its GMM and the problem are made when the first cell needing them runs.
    let mut robot: Option<LoadedRobot> = None;
    let mut prep: Option<((usize, usize), Result<Prepared, String>)> = None;
    let needs_gmm = cfg.planners.iter().any(|p| {
        crate::planners::PlannerKind::parse(p).is_ok_and(crate::planners::PlannerKind::needs_gmm)
    });
    for cell in cfg.cells().filter(|c| !done.contains(c)) {
        let (robot_name, task, planner) = (
            &cfg.robots[cell.robot],
            &cfg.tasks[cell.task],
            &cfg.planners[cell.planner],
        );
        if robot.as_ref().is_none_or(|r| r.0 != cell.robot) {
            progress.set_message(format!("{robot_name}: loading the robot and its GMM"));
            let r = Robot::resolve(robot_name, None).map_err(|e| e.to_string());
            let gmm = match (&r, needs_gmm) {
                (Ok(r), true) => {
                    crate::data::load_robot_gmm(r, cfg.gmm.as_deref()).map_err(|e| e.to_string())
                }
                (Err(e), _) => Err(e.clone()),
                (_, false) => Err("not loaded".to_owned()),
            };
            robot = Some((cell.robot, r, gmm));
        }
        let Some((_, r, gmm)) = &robot else { continue };
        if prep.as_ref().is_none_or(|p| p.0 != (cell.robot, cell.task)) {
            progress.set_message(format!("{robot_name}/{task}: generating the problem"));
            let p = r.as_ref().map_err(Clone::clone).and_then(|r| {
                Prepared::with_grasps(r, task, cfg.seed, cfg.grasps).map_err(|e| e.to_string())
            });
            prep = Some(((cell.robot, cell.task), p));
        }
        let Some((_, p)) = &prep else { continue };
        progress.set_message(format!("{robot_name}/{task}/{planner} #{}", cell.trial));
        let wall = Instant::now();
        let mut row = match p {
            Ok(p) => run_prepared(
                p,
                gmm.as_ref().map_err(String::as_str),
                planner,
                cell.trial,
                &cfg.solve,
                &cfg.extras,
            ),
            Err(e) => TrialRecord::error(
                robot_name,
                cfg.task_name(cell.task),
                planner,
                cell.trial,
                cfg.seed,
                e,
            ),
        };
        row.wall_s = wall.elapsed().as_secs_f64();
        append(&row)?;
        rows.push(row);
        progress.inc(1);
    }
    rows.sort_by_key(|r| cfg.cell_of(r));
    files.extend(write_reports(cfg, &rows, &started, out)?);
    let summaries = summarize(&rows);
    Ok(BenchOutcome {
        rows,
        summaries,
        files,
    })
}

/// `out/bench.json`: what the run in `out` was asked to do.
fn write_run_record(
    out: &Path,
    run: &RunRecord,
    files: &mut Vec<PathBuf>,
) -> Result<(), BenchError> {
    let text = serde_json::to_string_pretty(run).unwrap_or_default();
    write(&out.join("bench.json"), &text, files)
}

/// Rows as `results.jsonl` holds them: one JSON object per line.
fn jsonl_text(rows: &[TrialRecord]) -> String {
    let mut text = String::new();
    for row in rows {
        text.push_str(&serde_json::to_string(row).unwrap_or_default());
        text.push('\n');
    }
    text
}

/// A task name as part of a file name: anything but letters, digits, `_` and `.` becomes `-`
/// (`hard/pour_water` → `hard-pour_water`; a task file's path cannot leave the directory).
fn file_name_part(task: &str) -> String {
    task.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// A robot of the grid (by index) and its GMM, or why either could not be loaded.
type LoadedRobot = (usize, Result<Robot, String>, Result<Gmm, String>);

/// `bench merge`: combines the shards in `dirs` ([`merge`]) and writes the whole grid into `out`
/// as one run would have: `bench.json` (shard 0/1), `results.jsonl` in grid order, the reports.
///
/// # Errors
/// [`BenchError::Merge`] as [`merge`], or when `out` is one of `dirs`; [`BenchError::Io`].
pub fn run_merge(dirs: &[PathBuf], out: &Path) -> Result<BenchOutcome, BenchError> {
    let same = |a: &Path| {
        let c = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        c(a) == c(out)
    };
    if let Some(d) = dirs.iter().find(|d| same(d)) {
        return Err(BenchError::Merge(format!(
            "--out {} is one of the shards; write the merged run elsewhere",
            d.display()
        )));
    }
    let merged = merge(dirs)?;
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    let mut files = Vec::new();
    write_run_record(
        out,
        &RunRecord::new(&merged.started, &merged.config),
        &mut files,
    )?;
    write(
        &out.join("results.jsonl"),
        &jsonl_text(&merged.rows),
        &mut files,
    )?;
    files.extend(write_reports(
        &merged.config,
        &merged.rows,
        &merged.started,
        out,
    )?);
    Ok(BenchOutcome {
        summaries: summarize(&merged.rows),
        rows: merged.rows,
        files,
    })
}

/// The reports of a run's rows into `out`: `benchmark-<robot>-<task>.log` per experiment and
/// `benchmark.log` (OMPL's grammar; an experiment's total time is the sum of its trials' wall
/// clock), `table.md`, `success.svg` and `time.svg`. Returns the files written.
///
/// # Errors
/// [`BenchError::Io`] when a file cannot be written.
pub fn write_reports(
    cfg: &BenchConfig,
    rows: &[TrialRecord],
    started: &str,
    out: &Path,
) -> Result<Vec<PathBuf>, BenchError> {
    let mut files = Vec::new();
    let mut logs = String::new();
    let (host, cpu) = (host_name(), cpu_info());
    let gmm_text = cfg.gmm_text();
    for robot_name in &cfg.robots {
        for task in (0..cfg.tasks.len()).map(|i| cfg.task_name(i)) {
            let mine: Vec<TrialRecord> = rows
                .iter()
                .filter(|r| &r.robot == robot_name && r.task == task)
                .cloned()
                .collect();
            let info = ExperimentInfo {
                name: format!("{robot_name}-{task}"),
                host: host.clone(),
                date: started.to_owned(),
                setup: vec![
                    format!(
                        "foliated bench: robot {robot_name}, task {task}, problem seed {}",
                        cfg.seed
                    ),
                    format!("trials {} (start/goal pairs 0..{})", cfg.trials, cfg.trials),
                    format!("planners {}", cfg.planners.join(" ")),
                    format!(
                        "shard {} ({} of the grid's cells)",
                        cfg.shard,
                        cfg.shard_total()
                    ),
                ],
                cpuinfo: cpu.clone(),
                seed: cfg.seed,
                time_limit_s: cfg.solve.query_time.unwrap_or(f64::INFINITY),
                runs_per_planner: cfg.trials,
                total_time_s: mine.iter().map(|r| r.wall_s).sum(),
                settings: vec![
                    ("loop".into(), cfg.solve.loop_kind.as_str().to_owned()),
                    (
                        "reuse_motions".into(),
                        if cfg.solve.reuse_motions { "on" } else { "off" }.into(),
                    ),
                    (
                        "repmap_extensions".into(),
                        if cfg.extras.paper_exact {
                            "none (paper-exact)"
                        } else {
                            "failure penalty, IK branches, goals chosen by the roadmap"
                        }
                        .into(),
                    ),
                    ("repmap_params".into(), cfg.extras.params_text()),
                    ("gmm".into(), gmm_text.clone()),
                    (
                        "grasps".into(),
                        cfg.grasps
                            .map_or("the tasks' own".into(), |n| n.to_string()),
                    ),
                    ("max_attempts".into(), cfg.solve.max_attempts.to_string()),
                    ("motion_time".into(), cfg.solve.motion_time.to_string()),
                    (
                        "query_time".into(),
                        cfg.solve
                            .query_time
                            .map_or("none".into(), |q| q.to_string()),
                    ),
                ],
            };
            let log = ompl_log(&info, &cfg.planners, &mine);
            write(
                &out.join(format!(
                    "benchmark-{robot_name}-{}.log",
                    file_name_part(task)
                )),
                &log,
                &mut files,
            )?;
            logs.push_str(&log);
        }
    }
    write(&out.join("benchmark.log"), &logs, &mut files)?;
    let summaries = summarize(rows);
    let names: Vec<String> = (0..cfg.tasks.len())
        .map(|i| cfg.task_name(i).to_owned())
        .collect();
    let header = format!(
        "Robots {}; {} trial(s) per planner; problem seed {}; {} loop, reused motions {}{}; \
         FoliatedRepMap tunables set: {}; GMM {}{}; query time limit {}; motion time limit {} s; at \
         most {} attempts{}. Started {}, reported {}.",
        cfg.robots.join(", "),
        cfg.trials,
        cfg.seed,
        cfg.solve.loop_kind.as_str(),
        if cfg.solve.reuse_motions { "on" } else { "off" },
        if cfg.extras.paper_exact {
            "; FoliatedRepMap paper-exact (Eq. 1 alone)"
        } else {
            ""
        },
        cfg.extras.params_text(),
        gmm_text,
        cfg.grasps
            .map_or(String::new(), |n| format!("; every grasp set {n} grasps")),
        cfg.solve
            .query_time
            .map_or("none".to_owned(), |q| format!("{q} s")),
        cfg.solve.motion_time,
        cfg.solve.max_attempts,
        if cfg.shard.count > 1 {
            format!(
                "; shard {} of the grid ({} cells)",
                cfg.shard,
                cfg.shard_total()
            )
        } else {
            String::new()
        },
        started,
        utc_string(SystemTime::now())
    );
    write(
        &out.join("table.md"),
        &table_markdown(&summaries, &names, &cfg.planners, &header),
        &mut files,
    )?;
    let groups: Vec<(String, String)> = cfg
        .robots
        .iter()
        .flat_map(|r| names.iter().map(move |t| (r.clone(), t.clone())))
        .collect();
    let labels: Vec<String> = groups
        .iter()
        .map(|(r, t)| {
            if cfg.robots.len() > 1 {
                format!("{r}/{t}")
            } else {
                t.clone()
            }
        })
        .collect();
    let cell = |g: usize, p: usize| {
        let (r, t) = &groups[g];
        summaries
            .iter()
            .find(|s| &s.robot == r && &s.task == t && s.planner == cfg.planners[p])
    };
    let success = bar_chart_svg(
        "Success rate per planner and task",
        "success (%)",
        &labels,
        &cfg.planners,
        Some(100.0),
        |g, p| cell(g, p).map(|s| s.success_pct),
    );
    write(&out.join("success.svg"), &success, &mut files)?;
    let time = bar_chart_svg(
        "Mean planning time of the successful trials",
        "time (s)",
        &labels,
        &cfg.planners,
        None,
        |g, p| cell(g, p).and_then(|s| s.mean_time_s),
    );
    write(&out.join("time.svg"), &time, &mut files)?;
    Ok(files)
}

/// The equal-budget comparison: the grid of `cfg` run once per motion-time limit in `budgets`
/// (each into `out/motion-<t>/`, as [`run_bench`], resumed there with `resume`), then per robot
/// one SVG (`budget-<robot>.svg`: success % and mean planning time of the successful trials
/// against the budget, one bar per planner, over all of the grid's tasks) and `budget.md` with
/// the same figures.
pub fn run_budget_sweep(
    cfg: &BenchConfig,
    budgets: &[f64],
    out: &Path,
    resume: bool,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<PathBuf>, BenchError> {
    let mut runs: Vec<(f64, Vec<TrialRecord>)> = Vec::new();
    let mut files = Vec::new();
    for &b in budgets {
        let mut c = cfg.clone();
        c.solve.motion_time = b;
        let o = run_bench(&c, &out.join(format!("motion-{b}")), resume, progress)?;
        files.extend(o.files);
        runs.push((b, o.rows));
    }
    let labels: Vec<String> = budgets.iter().map(|b| format!("{b} s")).collect();
    let figures = |robot: &str, planner: &str, rows: &[TrialRecord]| {
        let mine: Vec<&TrialRecord> = rows
            .iter()
            .filter(|r| r.robot == robot && r.planner == planner)
            .collect();
        let ok: Vec<f64> = mine
            .iter()
            .filter(|r| r.success)
            .map(|r| r.planning_time_s)
            .collect();
        let pct = (!mine.is_empty()).then(|| 100.0 * ok.len() as f64 / mine.len() as f64);
        (pct, mean(&ok), mine.len())
    };
    let mut md = format!(
        "# Equal-budget comparison\n\nTasks {}; {} trial(s) per cell; success % and mean planning \
         time of the successful trials against the motion-time limit.\n\n| Robot | Planner | Motion limit (s) \
         | Success % | Mean time (s) | n |\n|---|---|---:|---:|---:|---:|\n",
        (0..cfg.tasks.len())
            .map(|i| cfg.task_name(i))
            .collect::<Vec<_>>()
            .join(", "),
        cfg.trials
    );
    for robot in &cfg.robots {
        for planner in &cfg.planners {
            for (b, rows) in &runs {
                let (pct, t, n) = figures(robot, planner, rows);
                let _ = writeln!(
                    md,
                    "| {robot} | {planner} | {b} | {} | {} | {n} |",
                    pct.map_or("–".into(), |p| format!("{p:.0}")),
                    t.map_or("–".into(), |t| format!("{t:.3}"))
                );
            }
        }
        let value = |which: usize| {
            let runs = &runs;
            move |g: usize, p: usize| {
                let (pct, t, _) = figures(robot, &cfg.planners[p], &runs[g].1);
                if which == 0 {
                    pct
                } else {
                    t
                }
            }
        };
        let success = bar_chart_svg(
            &format!("{robot}: success against the motion-time limit"),
            "success (%)",
            &labels,
            &cfg.planners,
            Some(100.0),
            value(0),
        );
        let time = bar_chart_svg(
            &format!("{robot}: mean planning time of the successes"),
            "time (s)",
            &labels,
            &cfg.planners,
            None,
            value(1),
        );
        write(
            &out.join(format!("budget-{robot}.svg")),
            &stack_svgs(&[&success, &time]),
            &mut files,
        )?;
    }
    write(&out.join("budget.md"), &md, &mut files)?;
    Ok(files)
}

/// One SVG holding `parts` (each a whole SVG document) one below the other.
fn stack_svgs(parts: &[&str]) -> String {
    let size = |svg: &str, key: &str| -> f64 {
        svg.split(&format!(" {key}=\""))
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0)
    };
    let w = parts.iter().map(|p| size(p, "width")).fold(0.0, f64::max);
    let h: f64 = parts.iter().map(|p| size(p, "height")).sum();
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">\n"
    );
    let mut y = 0.0;
    for p in parts {
        // A nested <svg> keeps each part's own coordinates; it is placed at (0, y).
        let _ = writeln!(
            s,
            "{}",
            p.trim()
                .replacen("<svg ", &format!("<svg y=\"{y:.0}\" "), 1)
        );
        y += size(p, "height");
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stacked_svgs_keep_both_parts_one_below_the_other() {
        let a = bar_chart_svg("a", "y", &["g".into()], &["p".into()], Some(1.0), |_, _| {
            Some(0.5)
        });
        let b = bar_chart_svg("b", "y", &["g".into()], &["p".into()], None, |_, _| None);
        let s = stack_svgs(&[&a, &b]);
        assert_eq!(s.matches("<svg ").count(), 3);
        assert!(s.contains("<svg y=\"0\" ") && s.contains(">a</text>") && s.contains(">b</text>"));
        let h: f64 = a
            .split(" height=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(s.contains(&format!("<svg y=\"{h:.0}\" ")), "{s}");
    }

    #[test]
    fn utc_dates() {
        assert_eq!(utc_string(UNIX_EPOCH), "1970-01-01 00:00:00 UTC");
        let t = UNIX_EPOCH + std::time::Duration::from_secs(1_797_150_896);
        assert_eq!(utc_string(t), "2026-12-13 08:34:56 UTC");
        let leap = UNIX_EPOCH + std::time::Duration::from_secs(951_782_400);
        assert_eq!(utc_string(leap), "2000-02-29 00:00:00 UTC");
    }
}
