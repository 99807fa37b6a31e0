//! Shared arguments and helpers of the subcommands.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use nalgebra::Isometry3;
use serde_json::{json, Value};

use foliated::world::{Robot, World};

/// The limits of a query and its attempt loop, shared by `plan` and `bench`.
#[derive(Args, Debug, Clone)]
pub(crate) struct LimitArgs {
    /// Attempts per query: motion tasks with `--loop authors`, leads with `--loop lead`.
    #[arg(long, default_value_t = 50)]
    pub(crate) attempts: usize,
    /// Time limit of one motion task (s), > 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    pub(crate) motion_time: f64,
    /// Time limit of one query (s); it also bounds each motion task, so a query returns within it
    /// plus about 50 ms. The paper had none; 30 s keeps MTG/ALEF failures (50+ s otherwise) from
    /// dominating a run. 0 = none.
    #[arg(long, allow_hyphen_values = true, default_value_t = foliated::bench::DEFAULT_QUERY_TIME)]
    pub(crate) query_time: f64,
    /// The attempt loop: `authors` (one multi-goal motion task per attempt, the lead regenerated
    /// from the manifold reached) or `lead` (one whole lead of single-goal motion tasks per attempt).
    #[arg(long = "loop", default_value = "authors")]
    pub(crate) loop_kind: String,
    /// `on`: after a restart, a motion task from an entry the query has already left through one
    /// of the task's goals takes that solved path again, without planning or counting as an
    /// attempt; `off`: every motion task is planned, as in the authors' loop.
    #[arg(long, default_value = "off")]
    pub(crate) reuse_motions: String,
}

impl LimitArgs {
    /// The checked options (seed 0).
    pub(crate) fn options(&self) -> Result<foliated::planners::SolveOptions> {
        use foliated::planners::{LoopKind, SolveOptions};
        if self.attempts == 0 {
            bail!("--attempts: 0, expected at least 1");
        }
        if self.attempts > foliated::limits::MAX_ATTEMPTS {
            bail!(
                "--attempts: {} is beyond the limit (at most {})",
                self.attempts,
                foliated::limits::MAX_ATTEMPTS
            );
        }
        if !(self.motion_time.is_finite() && self.motion_time > 0.0) {
            bail!(
                "--motion-time: {}, expected a finite number of seconds > 0",
                self.motion_time
            );
        }
        if !(self.query_time.is_finite() && self.query_time >= 0.0) {
            bail!(
                "--query-time: {}, expected a finite number of seconds > 0, or 0 for none",
                self.query_time
            );
        }
        let Some(loop_kind) = LoopKind::parse(&self.loop_kind) else {
            bail!("--loop: `{}`, expected authors or lead", self.loop_kind);
        };
        let reuse_motions = match self.reuse_motions.as_str() {
            "on" => true,
            "off" => false,
            other => bail!("--reuse-motions: `{other}`, expected on or off"),
        };
        Ok(SolveOptions {
            max_attempts: self.attempts,
            reuse_motions,
            motion_time: self.motion_time,
            query_time: (self.query_time > 0.0).then_some(self.query_time),
            loop_kind,
            ..SolveOptions::default()
        })
    }
}

/// `--gmm`: the GMM's joints must be `joints`, in that order (`whose` names them in the message).
pub(crate) fn gmm_fits(gmm: &foliated::gmm::Gmm, joints: &[String], whose: &str) -> Result<()> {
    if gmm.joints != joints {
        bail!(
            "--gmm: the GMM is for `{}` with joints {:?}, {whose} {:?}",
            gmm.robot,
            gmm.joints,
            joints
        );
    }
    Ok(())
}

/// `--param NAME=VALUE`: the name and a number (checked against the tunables by [`repmap_params`]).
pub(crate) fn parse_param(s: &str) -> std::result::Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected NAME=VALUE"))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: the value `{value}` is not a number"))?;
    Ok((name.trim().to_owned(), v))
}

/// The robot's FoliatedRepMap tunables, paper-exact if asked, with the `--param` settings.
pub(crate) fn repmap_params(
    robot: &str,
    paper_exact: bool,
    set: &[(String, f64)],
) -> Result<foliated::repmap::RepMapParams> {
    let mut params = foliated::repmap::RepMapParams::for_robot(robot);
    if paper_exact {
        params = params.paper_exact();
    }
    for (name, value) in set {
        params.set(name, *value).context("--param")?;
    }
    Ok(params)
}

#[derive(Args, Clone)]
pub(crate) struct RobotArg {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml), or a URDF (SRDF beside it or
    /// via --srdf).
    #[arg(long)]
    pub(crate) robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    pub(crate) srdf: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn parse_numbers(what: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| {
                    format!(
                        "--{what}: `{s}` is not a finite number (expected comma-separated numbers)"
                    )
                })
        })
        .collect()
}

pub(crate) fn pose_json(p: &Isometry3<f64>) -> Value {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    json!({
        "translation": [p.translation.x, p.translation.y, p.translation.z],
        "rotation": (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    })
}

pub(crate) fn load(robot: &RobotArg) -> Result<(Robot, World)> {
    let r = Robot::resolve(&robot.robot, robot.srdf.as_deref())?;
    let w = World::new(&r)?;
    Ok((r, w))
}

pub(crate) fn print(json_out: bool, value: &Value, text: impl FnOnce() -> String) {
    use std::io::Write;
    // A closed pipe (`foliated ... | head`) is not an error of ours.
    let out = if json_out {
        serde_json::to_string_pretty(value).unwrap_or_default()
    } else {
        text()
    };
    let _ = writeln!(std::io::stdout(), "{out}");
}

/// How many indices a dropped or unreached report lists before "...".
const FIRST_INDICES: usize = 8;

fn first_indices(v: &[usize]) -> String {
    let mut s = v
        .iter()
        .take(FIRST_INDICES)
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if v.len() > FIRST_INDICES {
        s += ", ...";
    }
    s
}

/// Per foliation and reason: the co-parameters generation dropped, as JSON (`task show --json`):
/// `{"foliation", "kind", "reason", "count", "first": [indices]}`.
pub(crate) fn dropped_json(problem: &foliated::foliation::Problem) -> Vec<Value> {
    dropped_groups(problem)
        .into_iter()
        .map(|(f, reason, idx)| {
            json!({
                "foliation": f.name,
                "kind": f.kind,
                "reason": reason,
                "count": idx.len(),
                "first": idx.iter().take(FIRST_INDICES).collect::<Vec<_>>(),
            })
        })
        .collect()
}

fn dropped_groups(
    problem: &foliated::foliation::Problem,
) -> Vec<(&foliated::foliation::Foliation, String, Vec<usize>)> {
    let mut out = Vec::new();
    for f in &problem.foliations {
        let mut by_reason: std::collections::BTreeMap<&str, Vec<usize>> = Default::default();
        for d in &f.dropped {
            by_reason.entry(&d.reason).or_default().push(d.index);
        }
        for (reason, idx) in by_reason {
            out.push((f, reason.to_owned(), idx));
        }
    }
    out
}

/// The placements no intersection reaches, as JSON (`task show --json`):
/// `{"foliation", "co_parameter", "starts", "goals"}`.
pub(crate) fn unreached_json(problem: &foliated::foliation::Problem) -> Vec<Value> {
    problem
        .unreached()
        .iter()
        .map(|u| {
            json!({
                "foliation": problem.foliation(u.manifold.foliation).name,
                "co_parameter": u.manifold.co_parameter,
                "starts": u.starts,
                "goals": u.goals,
            })
        })
        .collect()
}

/// Warning lines of generation, for stderr: the co-parameters dropped (count and first indices
/// per foliation and reason; they keep their indices) and the placements no intersection reaches
/// (naming each, and whether it is a start or a goal).
pub(crate) fn generation_warnings(problem: &foliated::foliation::Problem) -> Vec<String> {
    let mut out = Vec::new();
    for (f, reason, idx) in dropped_groups(problem) {
        let what = match f.kind {
            foliated::foliation::FoliationKind::Grasp => "grasp",
            _ => "placement",
        };
        out.push(format!(
            "warning: foliation `{}`: {} {what}(s) dropped ({reason}): {}; every index stays the \
             task file's",
            f.name,
            idx.len(),
            first_indices(&idx)
        ));
    }
    for u in problem.unreached() {
        let role = match (u.starts > 0, u.goals > 0) {
            (true, true) => format!(
                ", the start of {} and the goal of {} pair(s)",
                u.starts, u.goals
            ),
            (true, false) => format!(", the start of {} pair(s)", u.starts),
            (false, true) => format!(", the goal of {} pair(s)", u.goals),
            (false, false) => String::new(),
        };
        out.push(format!(
            "warning: placement `{}` #{}{role}: no intersection reaches it (no grasp could be \
             made there inside a grasp foliation's constraint)",
            problem.foliation(u.manifold.foliation).name,
            u.manifold.co_parameter,
        ));
    }
    out
}

/// One warning line per start or goal manifold no way leaves (`Problem::stranded_endpoints`).
pub(crate) fn stranded_warnings(problem: &foliated::foliation::Problem) -> Vec<String> {
    problem
        .stranded_endpoints()
        .into_iter()
        .map(|(m, pairs)| {
            let count = problem.intersections_of(m).count();
            format!(
                "warning: {} (a start or goal of {pairs} of the {} start/goal pairs) cannot be \
                 left: {}; those queries most likely have no solution",
                problem.manifold_name(m),
                problem.start_goal.len(),
                if count == 0 {
                    "no intersection touches it".to_owned()
                } else {
                    format!(
                        "each of its {count} intersection(s) leads into a grasp manifold where no \
                         other intersection is on its IK branch"
                    )
                }
            )
        })
        .collect()
}

/// The segments of a solution in the `plan --json` shape (what `verify --solution` reads).
pub(crate) fn segments_json(
    problem: &foliated::foliation::Problem,
    segments: &[foliated::planners::Segment],
) -> Vec<Value> {
    segments
        .iter()
        .map(|s| {
            json!({
                "manifold": {
                    "foliation": problem.foliation(s.manifold.foliation).name,
                    "co_parameter": s.manifold.co_parameter,
                },
                "constraint": s.constraint,
                "waypoints": s.waypoints,
            })
        })
        .collect()
}

/// One line on what the independent check found.
pub(crate) fn verification_line(r: &foliated::verify::Report) -> String {
    let clearance = r
        .min_clearance
        .map_or("none".to_owned(), |c| format!("{c:.4} m"));
    let mut s = format!(
        "check ({}): {}, {} states (every {} rad along the chords), worst constraint excess {:.2e}, min clearance {clearance}",
        r.collision_engine,
        if r.valid { "valid" } else { "INVALID" },
        r.states_checked,
        r.step,
        r.worst_constraint_excess,
    );
    if r.fcl_compared {
        s += &format!("; FCL disagrees at {} state(s)", r.disagreements.len());
    }
    s
}

/// Writes `text` to `path`, creating its folder.
pub(crate) fn write_beside(path: &std::path::Path, text: &str) -> Result<()> {
    std::fs::create_dir_all(
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new(".")),
    )
    .with_context(|| format!("{}: cannot create its folder", path.display()))?;
    std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))
}

/// A solution file with the robot, task and problem it was made for: the flags where given, else
/// what the file says (`view` and `verify`).
pub(crate) struct SolutionInput {
    /// The file, for messages.
    pub(crate) file: String,
    /// What the file holds (shape checked).
    pub(crate) sol: foliated::solution_file::SolutionFile,
    /// The robot.
    pub(crate) robot: Robot,
    /// The task.
    pub(crate) source: foliated::tasks::TaskSource,
    /// The problem, regenerated or read from the cache.
    pub(crate) problem: foliated::foliation::Problem,
    /// The seed it was generated with.
    pub(crate) seed: u64,
}

/// Reads a solution file and resolves its robot, task and problem (`--robot`, `--srdf`,
/// `--task`, `--seed` override the file's `robot`, `task`, `seed`).
pub(crate) fn read_solution_input(
    path: &std::path::Path,
    robot: Option<&str>,
    srdf: Option<&std::path::Path>,
    task: Option<&str>,
    seed: Option<u64>,
) -> Result<SolutionInput> {
    let file = path.display().to_string();
    let sol = foliated::solution_file::read_solution(path)?;
    let robot_arg = robot
        .map(str::to_owned)
        .or(sol.robot.clone())
        .with_context(|| format!("--robot: needed ({file} names no `robot`)"))?;
    let task_arg = task
        .map(str::to_owned)
        .or(sol.task.clone())
        .with_context(|| format!("--task: needed ({file} names no `task`)"))?;
    let robot = Robot::resolve(&robot_arg, srdf).context("--robot")?;
    let source =
        foliated::tasks::TaskSource::resolve(&robot.name, &task_arg).with_context(|| {
            if task.is_some() {
                "--task".to_owned()
            } else {
                format!("{file}: `task` (a task file is given with --task)")
            }
        })?;
    let seed = seed.or(sol.seed).unwrap_or(0);
    let (problem, _) = foliated::tasks::load_problem(&robot, &source, seed, true)?;
    Ok(SolutionInput {
        file,
        sol,
        robot,
        source,
        problem,
        seed,
    })
}

/// Seconds between two progress lines when stderr is not a terminal ([`progress_bar`]).
pub(crate) const PROGRESS_LINE_EVERY_S: u64 = 30;

/// A progress bar on stderr with `template` (indicatif's): drawn in place on a terminal; when
/// stderr is a file or a pipe (a batch job's log: Slurm, GNU parallel) one plain line every
/// [`PROGRESS_LINE_EVERY_S`] seconds instead, so a long run's log shows how far it is and its
/// estimate of the time left.
pub(crate) fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let target = if std::io::stderr().is_terminal() {
        indicatif::ProgressDrawTarget::stderr()
    } else {
        indicatif::ProgressDrawTarget::term_like_with_hz(Box::new(LogLines::default()), 1)
    };
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), target);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// indicatif's terminal for a log ([`progress_bar`]): what one draw writes is kept, and written
/// as one line when the last line is [`PROGRESS_LINE_EVERY_S`] old; cursor moves and clears do
/// nothing.
#[derive(Debug, Default)]
struct LogLines {
    state: std::sync::Mutex<(String, Option<std::time::Instant>)>,
}

impl indicatif::TermLike for LogLines {
    fn width(&self) -> u16 {
        100
    }
    fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.write_str(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        if let Ok(mut st) = self.state.lock() {
            st.0.push_str(s);
        }
        Ok(())
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        use std::io::Write;
        let Ok(mut st) = self.state.lock() else {
            return Ok(());
        };
        let line = std::mem::take(&mut st.0);
        let due =
            st.1.is_none_or(|t| t.elapsed().as_secs() >= PROGRESS_LINE_EVERY_S);
        if due && !line.trim().is_empty() {
            st.1 = Some(std::time::Instant::now());
            writeln!(std::io::stderr(), "{}", line.trim_end())?;
        }
        Ok(())
    }
}
