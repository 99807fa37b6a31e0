//! The `foliated` command line. See `DESIGN.md` ("Command-line contract"): every command prints JSON
//! with `--json` and human text otherwise; bad input exits with status 2 and one line on stderr.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_json::{json, Value};

use foliated::world::{IkOptions, Robot, Scene, World};

#[derive(Parser)]
#[command(
    name = "foliated",
    version,
    about = "Motion planning in foliated manifolds (FoliatedRepMap)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Robot queries: forward kinematics, validity checks, inverse kinematics.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// The main job on the embedded defaults.
    Demo(DemoArgs),
    /// Plans one motion inside one manifold (free, or under a pose constraint) and prints the
    /// verified path, its length, the sample counts per status and the time.
    Motion(MotionArgs),
    /// The GMM of the self-collision-free space: fit one from training paths, inspect one.
    Gmm {
        #[command(subcommand)]
        command: GmmCommand,
    },
    /// Solves one start/goal query of a task with one task planner.
    Plan(PlanArgs),
    /// Runs the Table I benchmark: robots x tasks x planners x trials; writes results.jsonl,
    /// table.md, OMPL benchmark logs and SVG plots into --out.
    Bench(BenchArgs),
    /// Task definitions: show a task's foliations, generate its problem.
    Task {
        #[command(subcommand)]
        command: TaskCommand,
    },
}

#[derive(Args, Clone)]
struct PlanArgs {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
    #[arg(long)]
    robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    srdf: Option<PathBuf>,
    /// A shipped task or a task file.
    #[arg(long)]
    task: String,
    /// mtg, alef, repmap, repmap-dynamic, repmap-atlas or repmap-atlas-dynamic.
    #[arg(long, default_value = "repmap-atlas-dynamic")]
    planner: String,
    /// Which start/goal pair of the problem (0-based).
    #[arg(long, default_value_t = 0)]
    trial: usize,
    /// Seed of the problem generation and of the planner.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A GMM file or a shipped GMM name (default: the robot's Table I model).
    #[arg(long)]
    gmm: Option<String>,
    #[command(flatten)]
    limits: LimitArgs,
    /// FoliatedRepMap exactly as the paper: Eq. 1 alone, without the extensions (failure penalties, IK branches, one goal per task, short first tries).
    #[arg(long)]
    paper_exact: bool,
    /// A FoliatedRepMap tunable NAME=VALUE (repeatable), set after --paper-exact: the fields of
    /// RepMapParams (an unknown NAME lists them), e.g. max_goals=100 or failure_penalty=0.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    /// Write the result (JSON) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// The limits of a query and its attempt loop, shared by `plan` and `bench`.
#[derive(Args, Debug, Clone)]
struct LimitArgs {
    /// Attempts per query: motion tasks with `--loop authors`, leads with `--loop lead`.
    #[arg(long, default_value_t = 50)]
    attempts: usize,
    /// Time limit of one motion task (s), > 0.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1.0)]
    motion_time: f64,
    /// Time limit of one query (s); it also bounds each motion task, so a query returns within it
    /// plus about 50 ms. The paper had none; 30 s keeps MTG/ALEF failures (50+ s otherwise) from
    /// dominating a run. 0 = none.
    #[arg(long, allow_hyphen_values = true, default_value_t = foliated::bench::DEFAULT_QUERY_TIME)]
    query_time: f64,
    /// The attempt loop: `authors` (one multi-goal motion task per attempt, the lead regenerated
    /// from the manifold reached) or `lead` (one whole lead of single-goal motion tasks per attempt).
    #[arg(long = "loop", default_value = "authors")]
    loop_kind: String,
}

impl LimitArgs {
    /// The checked options (seed 0).
    fn options(&self) -> Result<foliated::planners::SolveOptions> {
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
        Ok(SolveOptions {
            max_attempts: self.attempts,
            motion_time: self.motion_time,
            query_time: (self.query_time > 0.0).then_some(self.query_time),
            loop_kind,
            ..SolveOptions::default()
        })
    }
}

fn plan(args: PlanArgs) -> Result<()> {
    use foliated::planners::{by_name, solve, verification_error, SolveOptions};
    let robot = Robot::resolve(&args.robot, args.srdf.as_deref())?;
    let source = foliated::tasks::TaskSource::resolve(&robot.name, &args.task)?;
    let (problem, _) = foliated::tasks::load_problem(&robot, &source, args.seed, true)?;
    let (start, goal) = problem
        .start_goal
        .get(args.trial)
        .with_context(|| {
            format!(
                "--trial: {} is out of range (the problem has {} start/goal pairs)",
                args.trial,
                problem.start_goal.len()
            )
        })?
        .clone();
    for line in stranded_warnings(&problem) {
        eprintln!("{line}");
    }
    let gmm = if args.planner.starts_with("repmap") {
        Some(foliated::data::load_robot_gmm(&robot, args.gmm.as_deref())?)
    } else {
        None
    };
    if let Some(g) = &gmm {
        gmm_fits(g, &problem.joints, "the problem's joints are")?;
    }
    let params = repmap_params(&robot.name, args.paper_exact, &args.params)?;
    let built = std::time::Instant::now();
    let mut planner = by_name(&args.planner, &problem, gmm.as_ref(), &params)?;
    let build_s = built.elapsed().as_secs_f64();
    let mut world = World::new(&robot)?;
    let spec = source.spec()?;
    world.set_scene(&source.scene(&spec)?)?;
    let opts = SolveOptions {
        seed: args.seed ^ (args.trial as u64),
        ..args.limits.options()?
    };
    let result = solve(
        &mut world,
        &problem,
        planner.as_mut(),
        &start,
        &goal,
        &opts,
        false,
    );
    let verified = verification_error(&mut world, &problem, &start, &goal, &result);
    let segments: Vec<Value> = result
        .segments
        .iter()
        .map(|s| {
            json!({
                "manifold": {"foliation": problem.foliation(s.manifold.foliation).name, "co_parameter": s.manifold.co_parameter},
                "constraint": s.constraint,
                "waypoints": s.waypoints,
            })
        })
        .collect();
    let value = json!({
        "robot": robot.name,
        "task": problem.task,
        "planner": args.planner,
        "trial": args.trial,
        "seed": args.seed,
        "success": result.success,
        "verified": result.success && verified.is_none(),
        "verification_error": verified,
        "planning_time_s": result.planning_time_s + build_s,
        "roadmap_build_s": build_s,
        "solution_length": result.solution_length,
        "attempts": result.attempts,
        "motion_tasks": result.motion_tasks,
        "time": result.time,
        "roadmap_used": result.roadmap_used,
        "roadmap_total": result.roadmap_total,
        "samples": result.samples,
        "failure": result.failure,
        "joints": problem.joints,
        "segments": segments,
    });
    if let Some(path) = &args.out {
        std::fs::write(path, serde_json::to_string_pretty(&value)?)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if let Some(e) = &verified {
        bail!("the solution failed the independent check: {e}");
    }
    print(args.json, &value, || {
        let mut s = format!(
            "{} on {} with {} (trial {}): {} in {:.3} s, {} attempt(s), {} motion task(s), length {:.3}\n  time: lead {:.3} s, motion {:.3} s, update {:.3} s; roadmap {}/{} nodes",
            problem.task,
            robot.name,
            args.planner,
            args.trial,
            if result.success { "solved" } else { "failed" },
            result.planning_time_s + build_s,
            result.attempts,
            result.motion_tasks,
            result.solution_length,
            result.time.lead_s,
            result.time.motion_s,
            result.time.update_s,
            result.roadmap_used,
            result.roadmap_total
        );
        for seg in &result.segments {
            s += &format!(
                "\n  {:>20} #{:<4} {:4} waypoints{}",
                problem.foliation(seg.manifold.foliation).name,
                seg.manifold.co_parameter,
                seg.waypoints.len(),
                if seg.constraint.is_some() {
                    " (constrained)"
                } else {
                    ""
                }
            );
        }
        if let Some(f) = &result.failure {
            s += &format!("\n  failure: {f}");
        }
        s
    });
    Ok(())
}

#[derive(Args, Clone)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct BenchArgs {
    #[command(subcommand)]
    action: Option<BenchAction>,
    /// `fetch`, `ur5`, `all` (the two of Table I), another shipped robot or a robot description
    /// file.
    #[arg(long, default_value = "all")]
    robot: String,
    /// Comma-separated task names, `all` (the seven paper tasks) or `hard` (the hard set:
    /// hard/pour_water, hard/slide_cup, hard/rearrange_shelf).
    #[arg(long, default_value = "all")]
    tasks: String,
    /// Comma-separated planner names, or `all` (the six of Table I).
    #[arg(long, default_value = "all")]
    planners: String,
    /// Trials (start/goal pairs 0..N) per planner and task (the paper ran 50).
    #[arg(long, default_value_t = 50)]
    trials: usize,
    /// Seed of the problem generation (each query's seed is seed ^ trial).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    limits: LimitArgs,
    /// The FoliatedRepMap planners' GMM: a shipped name (fetch-k91, fetch-k262, ur5-k127,
    /// ur5-k275) or a GMM file; default the robot's Table I model. Needs one --robot.
    #[arg(long)]
    gmm: Option<String>,
    /// Run only shard I of N (0-based, e.g. a Slurm array index): the cells k of the grid with
    /// k % N == I; combine the shards' directories with `foliated bench merge`.
    #[arg(long, value_name = "I/N", value_parser = foliated::bench::Shard::parse)]
    shard: Option<foliated::bench::Shard>,
    /// Continue the run in --out (same settings and shard): keep its finished trials, run the rest.
    #[arg(long)]
    resume: bool,
    /// Also time the oracle lead of every verified solution: its manifolds and intersections
    /// re-planned with the same motion planner (table.md's "Oracle" column).
    #[arg(long)]
    oracle: bool,
    /// FoliatedRepMap exactly as the paper: Eq. 1 alone, without the extensions (failure penalties, IK branches, one goal per task, short first tries).
    #[arg(long)]
    paper_exact: bool,
    /// A FoliatedRepMap tunable NAME=VALUE (repeatable), set after --paper-exact: the fields of
    /// RepMapParams (an unknown NAME lists them), e.g. max_goals=100 or failure_penalty=0.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    /// The equal-budget comparison: run the grid once per motion-time limit (comma-separated
    /// seconds, e.g. 0.05,0.1,0.25,1) into OUT/motion-<t>/ and plot OUT/budget-<robot>.svg.
    #[arg(long)]
    motion_times: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand, Clone)]
enum BenchAction {
    /// Combines the shards of one grid (`bench --shard I/N` directories) into one run: the same
    /// results.jsonl, table.md, OMPL logs and plots as the unsharded run. Refuses shards of
    /// different settings (naming the setting), a missing, repeated or unfinished shard.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory of the merged run.
        #[arg(long)]
        out: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// `--gmm`: the GMM's joints must be `joints`, in that order (`whose` names them in the message).
fn gmm_fits(gmm: &foliated::gmm::Gmm, joints: &[String], whose: &str) -> Result<()> {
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
fn parse_param(s: &str) -> std::result::Result<(String, f64), String> {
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
fn repmap_params(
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

fn bench_list(arg: &str, all: &[&str], what: &str) -> Result<Vec<String>> {
    if arg.trim() == "all" {
        return Ok(all.iter().map(|s| (*s).to_owned()).collect());
    }
    let items: Vec<String> = arg
        .split(',')
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .collect();
    if items.is_empty() {
        bail!("--{what}: empty list (expected `all` or names separated by commas)");
    }
    Ok(items)
}

fn bench(args: BenchArgs) -> Result<()> {
    use foliated::bench::{run_bench, BenchConfig};
    use foliated::planners::PLANNERS;
    if let Some(BenchAction::Merge { dirs, out, json }) = &args.action {
        let outcome = foliated::bench::run_merge(dirs, out)?;
        let errors = outcome.rows.iter().filter(|r| r.is_error()).count();
        if errors > 0 {
            eprintln!(
                "warning: {errors} of {} merged trials could not be run (error rows, counted as \
                 failures); their reasons are in results.jsonl",
                outcome.rows.len()
            );
        }
        let value = json!({
            "out": out,
            "trials": outcome.rows.len(),
            "files": outcome.files,
            "summaries": outcome.summaries,
        });
        print(*json, &value, || {
            format!(
                "merged {} shard(s), {} trial(s); wrote {}",
                dirs.len(),
                outcome.rows.len(),
                out.display()
            )
        });
        return Ok(());
    }
    let Some(out) = args.out.clone() else {
        bail!("--out: the output directory is required");
    };
    let robots = bench_list(&args.robot, &["fetch", "ur5"], "robot")?;
    let tasks = if args.tasks.trim() == "hard" {
        foliated::tasks::HARD_TASKS.map(str::to_owned).to_vec()
    } else {
        bench_list(&args.tasks, &foliated::tasks::PAPER_TASKS, "tasks")?
    };
    let planners = bench_list(&args.planners, &PLANNERS, "planners")?;
    for r in &robots {
        if let Err(e) = Robot::resolve(r, None) {
            bail!("--robot: {e}");
        }
        for t in &tasks {
            // Parsed here, before anything is written: a task file beyond its limits is refused
            // with exit 2, not run as error rows.
            let context = || format!("--tasks: `{t}` for robot `{r}`");
            let source = foliated::tasks::TaskSource::resolve(r, t).with_context(context)?;
            let spec = source.spec().with_context(context)?;
            source.scene(&spec).with_context(context)?;
        }
    }
    if let Some(p) = planners.iter().find(|p| !PLANNERS.contains(&p.as_str())) {
        bail!(
            "--planners: `{p}` is not a planner (expected all or some of {})",
            PLANNERS.join(", ")
        );
    }
    if args.trials == 0 {
        bail!("--trials: must be at least 1");
    }
    let solve = args.limits.options()?;
    for r in &robots {
        repmap_params(r, args.paper_exact, &args.params)?;
    }
    if let Some(g) = &args.gmm {
        if robots.len() != 1 {
            bail!("--gmm: a GMM belongs to one robot; give --robot fetch or --robot ur5");
        }
        if planners.iter().any(|p| p.starts_with("repmap")) {
            let robot = foliated::world::Robot::resolve(&robots[0], None)?;
            let gmm = foliated::data::load_robot_gmm(&robot, Some(g)).context("--gmm")?;
            let whose = format!("robot `{}` plans", robots[0]);
            gmm_fits(&gmm, &robot.srdf.group_joints, &whose)?;
        }
    }
    let cfg = BenchConfig {
        robots,
        tasks,
        planners,
        trials: args.trials,
        seed: args.seed,
        solve,
        extras: foliated::bench::TrialExtras {
            oracle: args.oracle,
            paper_exact: args.paper_exact,
            params: args.params.clone(),
        },
        gmm: args.gmm.clone(),
        shard: args.shard.unwrap_or_default(),
    };
    if let Err(e) = cfg.check() {
        bail!("{e}");
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(cfg.shard_total() as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} eta {eta} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    if let Some(list) = &args.motion_times {
        let budgets: Vec<f64> = list
            .split(',')
            .map(|t| {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|t| t.is_finite() && *t > 0.0)
                    .with_context(|| {
                        format!("--motion-times: `{t}` is not a number of seconds > 0")
                    })
            })
            .collect::<Result<_>>()?;
        bar.set_length((cfg.shard_total() * budgets.len()) as u64);
        let files = foliated::bench::run_budget_sweep(&cfg, &budgets, &out, args.resume, &bar)?;
        bar.finish_and_clear();
        let value = json!({"out": out, "budgets": budgets, "files": files});
        print(args.json, &value, || {
            format!(
                "equal-budget sweep over {budgets:?} s; wrote {}",
                out.join("budget.md").display()
            )
        });
        return Ok(());
    }
    let outcome = run_bench(&cfg, &out, args.resume, &bar)?;
    bar.finish_and_clear();
    let value = json!({
        "out": out,
        "trials": outcome.rows.len(),
        "files": outcome.files,
        "summaries": outcome.summaries,
    });
    print(args.json, &value, || {
        let mut s = format!("{} trial(s); wrote {}", outcome.rows.len(), out.display());
        for c in &outcome.summaries {
            s += &format!(
                "\n  {:>5} {:>16} {:>21}: {:5.1}% of {}, mean time {} (median {}), mean length {}{}",
                c.robot,
                c.task,
                c.planner,
                c.success_pct,
                c.trials,
                c.mean_time_s
                    .map_or("-".to_owned(), |t| format!("{t:.3} s")),
                c.median_time_s
                    .map_or("-".to_owned(), |t| format!("{t:.3} s")),
                c.mean_length
                    .map_or("-".to_owned(), |l| format!("{l:.3}")),
                if c.errors > 0 {
                    format!(" ({} error row(s))", c.errors)
                } else {
                    String::new()
                }
            );
        }
        s
    });
    Ok(())
}

#[derive(Subcommand)]
enum GmmCommand {
    /// Plans training paths in an empty world and fits a Dirichlet-process GMM to their waypoints.
    Fit {
        /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
        #[arg(long)]
        robot: String,
        /// SRDF file for a URDF given by path (or instead of a description's).
        #[arg(long)]
        srdf: Option<PathBuf>,
        /// Number of training paths (the paper used 10,000); every 10th is held out.
        #[arg(long, default_value_t = 10_000)]
        paths: usize,
        /// Components K (the truncation level of the Dirichlet process).
        #[arg(long, default_value_t = 91)]
        components: usize,
        /// Seed of the endpoints and of the fit.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output file (default: where the robot's description points, its `gmm`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// `dp` (variational Dirichlet process) or `em` (maximum likelihood, fixed K).
        #[arg(long, default_value = "dp")]
        method: String,
        /// Joint-space spacing of the waypoints (rad).
        #[arg(long, default_value_t = 0.1)]
        resolution: f64,
        /// Restarts of the fit (the best lower bound is kept).
        #[arg(long, default_value_t = 4)]
        restarts: usize,
        /// Worker threads for the paths (0 = one per core; 1 makes the paths repeatable).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Time limit of one training query (s); a query that times out is skipped.
        #[arg(long, default_value_t = 1.0)]
        time: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Components, effective components, edges and held-out log-likelihood of a GMM file.
    Info {
        /// The GMM file.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn gmm_json(g: &foliated::gmm::Gmm) -> Value {
    json!({
        "robot": g.robot,
        "joints": g.joints,
        "components": g.components.len(),
        "effective_components": g.effective_components(1e-3),
        "edges": g.edges.len(),
        "connected_components": foliated::gmm::connected_component_count(g, 1e-3),
        "heldout_loglik": g.meta.heldout_loglik,
        "meta": g.meta,
    })
}

fn gmm_command(cmd: GmmCommand) -> Result<()> {
    use foliated::gmm::{self, FitMethod, FitOptions, PathOptions};
    match cmd {
        GmmCommand::Info {
            file,
            json: as_json,
        } => {
            let g = gmm::load(&file)?;
            let v = gmm_json(&g);
            print(as_json, &v, || {
                format!(
                    "{}: {} ({} joints), K = {}, {} effective (weight > 1e-3), {} edges, {} connected part(s), held-out log-likelihood {}",
                    file.display(),
                    g.robot,
                    g.joints.len(),
                    g.components.len(),
                    v["effective_components"],
                    g.edges.len(),
                    v["connected_components"],
                    g.meta.heldout_loglik.map_or("not measured".to_owned(), |x| format!("{x:.3}"))
                )
            });
        }
        GmmCommand::Fit {
            robot,
            srdf,
            paths,
            components,
            seed,
            out,
            method,
            resolution,
            restarts,
            threads,
            time,
            json: as_json,
        } => {
            let method = match method.as_str() {
                "dp" => FitMethod::Dp,
                "em" => FitMethod::Em,
                other => bail!("--method: `{other}` is not a method (expected dp or em)"),
            };
            if !(resolution.is_finite() && resolution > 0.0) {
                bail!("--resolution: {resolution}, expected a positive spacing in radians");
            }
            if resolution < foliated::limits::MIN_RESOLUTION {
                bail!(
                    "--resolution: {} is beyond the limit (at least {} rad)",
                    foliated::limits::number(resolution),
                    foliated::limits::MIN_RESOLUTION
                );
            }
            if paths < 10 {
                bail!("--paths: expected at least 10 (every 10th path is held out)");
            }
            for (flag, value, max) in [
                ("--paths", paths, foliated::limits::MAX_TRAINING_PATHS),
                ("--threads", threads, foliated::limits::MAX_THREADS),
                (
                    "--components",
                    components,
                    foliated::limits::MAX_GMM_COMPONENTS,
                ),
                ("--restarts", restarts, foliated::limits::MAX_GMM_RESTARTS),
            ] {
                if value > max {
                    bail!("{flag}: {value} is beyond the limit (at most {max})");
                }
            }
            if components == 0 {
                bail!("--components: 0, expected at least 1");
            }
            if restarts == 0 {
                bail!("--restarts: 0, expected at least 1");
            }
            if !(time.is_finite() && time > 0.0) {
                bail!("--time: {time}, expected a finite time limit > 0 in seconds");
            }
            let r = Robot::resolve(&robot, srdf.as_deref())?;
            let out = match out {
                Some(out) => out,
                None => match &r.gmm {
                    Some(g) if g.exists() => bail!(
                        "{}: the GMM robot `{}`'s description points to exists; pass --out to replace it",
                        g.display(),
                        r.name
                    ),
                    Some(g) => g.clone(),
                    None => bail!(
                        "--out: required (robot `{}` has no description with `gmm = ...` to write to)",
                        r.name
                    ),
                },
            };
            let started = std::time::Instant::now();
            let bar = indicatif::ProgressBar::new(paths as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "training paths {bar:40} {pos}/{len} [{elapsed_precise} < {eta}]",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            if time.is_nan() || time <= 0.0 {
                bail!("--time: expected a positive time limit in seconds");
            }
            let opts = PathOptions {
                paths,
                resolution,
                seed,
                threads,
                time_limit: time,
            };
            let (all, failed) = gmm::training_paths(&r, &opts, &|_| bar.inc(1))?;
            bar.finish_and_clear();
            let path_time = started.elapsed().as_secs_f64();
            let (train, heldout): (Vec<_>, Vec<_>) =
                all.into_iter().enumerate().partition(|(i, _)| i % 10 != 0);
            let train: Vec<Vec<Vec<f64>>> = train.into_iter().map(|(_, p)| p).collect();
            let heldout: Vec<f64> = heldout
                .into_iter()
                .flat_map(|(_, p)| p.into_iter().flatten())
                .collect();
            let data: Vec<f64> = train.iter().flatten().flatten().copied().collect();
            let dof = r.srdf.group_joints.len();
            eprintln!(
                "fitting K = {components} ({}) to {} waypoints of {} paths ({failed} queries failed; paths took {path_time:.1} s)",
                method.as_str(),
                data.len() / dof,
                train.len()
            );
            let options = FitOptions {
                components,
                method,
                seed,
                n_init: restarts,
                ..Default::default()
            };
            let result = gmm::fit(&data, dof, &options)?;
            let mut g = result.into_gmm(r.name.clone(), r.srdf.group_joints.clone())?;
            g.edges = gmm::edges_from_paths(&g, &train)?;
            g.meta.paths = train.len();
            g.meta.resolution = resolution;
            g.meta.heldout_waypoints = heldout.len() / dof;
            g.meta.heldout_loglik = Some(g.mean_log_likelihood(&heldout)?);
            g.meta.time_s = Some(started.elapsed().as_secs_f64());
            gmm::save(&g, &out)?;
            let v = gmm_json(&g);
            print(as_json, &v, || {
                format!(
                    "wrote {}: K = {}, {} effective, {} edges, held-out log-likelihood {:.3}, {:.1} s",
                    out.display(),
                    g.components.len(),
                    v["effective_components"],
                    g.edges.len(),
                    g.meta.heldout_loglik.unwrap_or(f64::NAN),
                    started.elapsed().as_secs_f64()
                )
            });
        }
    }
    Ok(())
}

#[derive(Args, Clone)]
struct TaskArg {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
    #[arg(long)]
    robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    srdf: Option<PathBuf>,
    /// A shipped task (slide_cup, pour_water, ...) or a path to a task file.
    #[arg(long)]
    task: String,
    /// Seed of the problem generation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Regenerate even when the problem is cached.
    #[arg(long)]
    no_cache: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum TaskCommand {
    /// Foliations, manifold and intersection counts, and the start/goal set of a task.
    Show {
        #[command(flatten)]
        task: TaskArg,
    },
    /// Generates (or reads from the cache) a task's problem and optionally writes it out.
    Generate {
        #[command(flatten)]
        task: TaskArg,
        /// Write the problem (JSON) here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Args, Clone)]
struct RobotArg {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml), or a URDF (SRDF beside it or
    /// via --srdf).
    #[arg(long)]
    robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    srdf: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum RobotCommand {
    /// Poses of the robot's links for a configuration.
    Fk {
        #[command(flatten)]
        robot: RobotArg,
        /// Joint values q1,...,qn in the planning group's order.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
        /// Only this link.
        #[arg(long)]
        link: Option<String>,
    },
    /// Validity of a configuration in a scene.
    Check {
        #[command(flatten)]
        robot: RobotArg,
        /// A shipped scene name or a scene file (empty world when omitted).
        #[arg(long)]
        scene: Option<String>,
        /// Joint values q1,...,qn.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
    },
    /// A configuration that puts a link at a pose.
    Ik {
        #[command(flatten)]
        robot: RobotArg,
        /// The link (default: the SRDF's end effector).
        #[arg(long)]
        link: Option<String>,
        /// Target pose x,y,z,qw,qx,qy,qz in the root frame.
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Require a collision-free solution in this scene.
        #[arg(long)]
        scene: Option<String>,
        /// Seed of the restarts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

#[derive(Args)]
struct MotionArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// A shipped scene name or a scene file (empty world when omitted).
    #[arg(long)]
    scene: Option<String>,
    /// Pose-constraint JSON file (DESIGN.md shape); the robot is free when omitted. With a scene
    /// object, the object is held by the constraint's link with `object_in_link`.
    #[arg(long)]
    constraint: Option<PathBuf>,
    /// Start configuration q1,...,qn.
    #[arg(long, allow_hyphen_values = true)]
    start: String,
    /// Goal configuration q1,...,qn; repeat for several goals (the first reached ends the search).
    #[arg(long, allow_hyphen_values = true, required = true)]
    goal: Vec<String>,
    /// Constrained state space: `projected` or `atlas`.
    #[arg(long, default_value = "projected")]
    space: String,
    /// Time limit of the search (s).
    #[arg(long, default_value_t = 1.0)]
    time: f64,
    /// Seed of the sampler.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Require that the scene's object is held (fails unless --constraint and a scene object are given).
    #[arg(long)]
    hold: bool,
}

#[derive(Args)]
struct DemoArgs {
    /// Which start/goal pair of the maze problem.
    #[arg(long, default_value_t = 0)]
    trial: usize,
    /// Where the picture goes.
    #[arg(long, default_value = "out/demo.svg")]
    out: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn parse_numbers(what: &str, text: &str) -> Result<Vec<f64>> {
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

fn pose_json(p: &Isometry3<f64>) -> Value {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    json!({
        "translation": [p.translation.x, p.translation.y, p.translation.z],
        "rotation": (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    })
}

fn load(robot: &RobotArg) -> Result<(Robot, World)> {
    let r = Robot::resolve(&robot.robot, robot.srdf.as_deref())?;
    let w = World::new(&r)?;
    Ok((r, w))
}

fn print(json_out: bool, value: &Value, text: impl FnOnce() -> String) {
    use std::io::Write;
    // A closed pipe (`foliated ... | head`) is not an error of ours.
    let out = if json_out {
        serde_json::to_string_pretty(value).unwrap_or_default()
    } else {
        text()
    };
    let _ = writeln!(std::io::stdout(), "{out}");
}

fn robot_command(cmd: RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::Fk {
            robot,
            joints,
            link,
        } => {
            let (r, mut w) = load(&robot)?;
            let q = parse_numbers("joints", &joints)?;
            let poses = w.fk(&q)?;
            let mut links = BTreeMap::new();
            match &link {
                Some(l) => {
                    let i = w.link_index(l)?;
                    links.insert(l.clone(), pose_json(&poses[i]));
                }
                None => {
                    for (name, p) in w.link_names().iter().zip(&poses) {
                        links.insert(name.clone(), pose_json(p));
                    }
                }
            }
            let value = json!({"robot": r.name, "joints": q, "links": links});
            print(robot.json, &value, || {
                let mut s = format!("{} at [{}]\n", r.name, joints);
                for (name, p) in &links {
                    s += &format!("{name:32} {}\n", p["translation"]);
                }
                s.trim_end().to_owned()
            });
        }
        RobotCommand::Check {
            robot,
            scene,
            joints,
        } => {
            let (_, mut w) = load(&robot)?;
            if let Some(s) = &scene {
                w.set_scene(&Scene::resolve(s)?)?;
            }
            let q = parse_numbers("joints", &joints)?;
            let report = w.check_report(&q)?;
            let value = json!({
                "valid": report.status == foliated::world::Validity::Valid,
                "status": report.status.as_str(),
                "pairs": report.pairs.iter().map(|(a, b)| [a, b]).collect::<Vec<_>>(),
            });
            print(robot.json, &value, || {
                let mut s = report.status.as_str().to_owned();
                for (a, b) in &report.pairs {
                    s += &format!("\n  {a} -- {b}");
                }
                s
            });
        }
        RobotCommand::Ik {
            robot,
            link,
            pose,
            scene,
            seed,
        } => {
            let (r, mut w) = load(&robot)?;
            let link_name = link.unwrap_or_else(|| r.srdf.end_effector.clone());
            let l = w.link_index(&link_name)?;
            let p = parse_numbers("pose", &pose)?;
            if p.len() != 7 {
                bail!(
                    "--pose: expected 7 numbers x,y,z,qw,qx,qy,qz, got {}",
                    p.len()
                );
            }
            let q = Quaternion::new(p[3], p[4], p[5], p[6]);
            if q.norm() < 1e-9 {
                bail!("--pose: the quaternion qw,qx,qy,qz must not be zero");
            }
            let target = Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_quaternion(q),
            );
            if let Some(s) = &scene {
                w.set_scene(&Scene::resolve(s)?)?;
            }
            let opts = IkOptions {
                seed,
                collision_free: scene.is_some(),
                ..Default::default()
            };
            let found = w.ik(l, &target, &opts)?;
            let value =
                json!({"found": found.is_some(), "joints": found.clone().unwrap_or_default()});
            print(robot.json, &value, || match &found {
                Some(q) => format!(
                    "found: {}",
                    q.iter()
                        .map(|x| format!("{x:.6}"))
                        .collect::<Vec<_>>()
                        .join(",")
                ),
                None => "not found".to_owned(),
            });
        }
    }
    Ok(())
}

fn task_command(cmd: TaskCommand) -> Result<()> {
    let (arg, out) = match cmd {
        TaskCommand::Show { task } => (task, None),
        TaskCommand::Generate { task, out } => (task, out),
    };
    let robot = Robot::resolve(&arg.robot, arg.srdf.as_deref())?;
    let source = foliated::tasks::TaskSource::resolve(&robot.name, &arg.task)?;
    let (problem, cached) =
        foliated::tasks::load_problem(&robot, &source, arg.seed, !arg.no_cache)?;
    if let Some(path) = &out {
        std::fs::write(path, problem.to_json())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let mut pairs: BTreeMap<String, usize> = BTreeMap::new();
    for x in &problem.intersections {
        let (a, b) = (
            &problem.foliation(x.a.foliation).name,
            &problem.foliation(x.b.foliation).name,
        );
        *pairs.entry(format!("{a} x {b}")).or_default() += 1;
    }
    let value = json!({
        "robot": problem.robot,
        "task": problem.task,
        "scene": problem.scene,
        "seed": problem.seed,
        "key": problem.key,
        "cached": cached,
        "foliations": problem.foliations.iter().map(|f| json!({
            "name": f.name,
            "kind": f.kind,
            "co_parameters": f.len(),
        })).collect::<Vec<_>>(),
        "manifolds": problem.manifold_count(),
        "intersections": problem.intersections.len(),
        "intersections_by_pair": pairs,
        "generation": problem.stats,
        "start_goal_pairs": problem.start_goal.len(),
        "stranded": problem.stranded_endpoints().iter().map(|(m, pairs)| json!({
            "foliation": problem.foliation(m.foliation).name,
            "co_parameter": m.co_parameter,
            "pairs": pairs,
        })).collect::<Vec<_>>(),
        "start_goal": problem.start_goal.iter().map(|(s, g)| [s.manifold.co_parameter, g.manifold.co_parameter]).collect::<Vec<_>>(),
        "out": out.map(|p| p.display().to_string()),
    });
    print(arg.json, &value, || {
        let mut s = format!(
            "{} on {} (scene {}, seed {}{})\n",
            problem.task,
            problem.robot,
            problem.scene,
            problem.seed,
            if cached { ", cached" } else { "" }
        );
        for f in &problem.foliations {
            s += &format!(
                "  foliation {:16} {:9} {:4} manifolds\n",
                f.name,
                format!("{:?}", f.kind).to_lowercase(),
                f.len()
            );
        }
        for x in &problem.stats.intersections {
            s += &format!(
                "  intersections {} x {}: {} found / {} attempts\n",
                x.between[0], x.between[1], x.found, x.attempts
            );
        }
        s += &format!(
            "  {} start/goal pairs; generated in {:.2} s ({} placements dropped)",
            problem.start_goal.len(),
            problem.stats.time_s,
            problem.stats.placements_dropped
        );
        for line in stranded_warnings(&problem) {
            s += &format!("\n  {line}");
        }
        s
    });
    Ok(())
}

/// One warning line per start or goal manifold no way leaves (`Problem::stranded_endpoints`).
fn stranded_warnings(problem: &foliated::foliation::Problem) -> Vec<String> {
    problem
        .stranded_endpoints()
        .into_iter()
        .map(|(m, pairs)| {
            let count = problem.intersections_of(m).count();
            format!(
                "warning: {} #{} (a start or goal of {pairs} of the {} start/goal pairs) cannot be \
                 left: {}; those queries most likely have no solution",
                problem.foliation(m.foliation).name,
                m.co_parameter,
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

fn demo(args: DemoArgs) -> Result<()> {
    use foliated::planners::{by_name, solve, verification_error, SolveOptions};
    // The main job: Fetch pushes a cup through the maze (paper Sec. VI-A, Table XI) with the full
    // planner (FoliatedRepMap with Atlas + Dynamic roadmap) on the shipped GMM (K = 91).
    let (task, planner_name) = ("navigate_maze", "repmap-atlas-dynamic");
    let robot = Robot::resolve("fetch", None)?;
    let source = foliated::tasks::TaskSource::resolve("fetch", task)?;
    let spec = source.spec()?;
    let scene = source.scene(&spec)?;
    eprintln!("foliated demo: generating the {task} problem for Fetch (placements, grasps, intersections)...");
    let (problem, cached) = foliated::tasks::load_problem(&robot, &source, 0, true)?;
    let gmm = foliated::data::load_gmm("fetch", None)?;
    let (start, goal) = problem.start_goal[args.trial % problem.start_goal.len()].clone();
    eprintln!(
        "foliated demo: {} manifolds, {} intersections{}; planning with {planner_name} from placement {} to placement {}...",
        problem.manifold_count(),
        problem.intersections.len(),
        if cached { " (cached)" } else { "" },
        start.manifold.co_parameter,
        goal.manifold.co_parameter
    );
    let built = std::time::Instant::now();
    let mut planner = by_name(
        planner_name,
        &problem,
        Some(&gmm),
        &foliated::repmap::RepMapParams::for_robot("fetch"),
    )?;
    let build_s = built.elapsed().as_secs_f64();
    let mut world = World::new(&robot)?;
    world.set_scene(&scene)?;
    let result = solve(
        &mut world,
        &problem,
        planner.as_mut(),
        &start,
        &goal,
        &SolveOptions {
            seed: args.trial as u64,
            ..Default::default()
        },
        false,
    );
    if !result.success {
        bail!(
            "{task}: no solution in {} attempts ({})",
            result.attempts,
            result.failure.unwrap_or_default()
        );
    }
    if let Some(e) = verification_error(&mut world, &problem, &start, &goal, &result) {
        bail!("the solution failed the independent check: {e}");
    }
    let caption = format!(
        "Fetch, {task}, {planner_name}: {} segments, length {:.2} rad, planned in {:.2} s",
        result.segments.len(),
        result.solution_length,
        result.planning_time_s + build_s
    );
    let svg =
        foliated::viz::solution_svg(&mut world, &scene, &problem, &result.segments, &caption)?;
    std::fs::create_dir_all(
        args.out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new(".")),
    )
    .with_context(|| format!("{}: cannot create its folder", args.out.display()))?;
    std::fs::write(&args.out, svg)
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    let value = json!({
        "robot": "fetch",
        "task": task,
        "planner": planner_name,
        "success": true,
        "verified": true,
        "planning_time_s": result.planning_time_s + build_s,
        "solution_length": result.solution_length,
        "attempts": result.attempts,
        "motion_tasks": result.motion_tasks,
        "time": result.time,
        "roadmap_used": result.roadmap_used,
        "roadmap_total": result.roadmap_total,
        "segments": result.segments.iter().map(|s| json!({
            "manifold": {"foliation": problem.foliation(s.manifold.foliation).name, "co_parameter": s.manifold.co_parameter},
            "waypoints": s.waypoints.len(),
            "constrained": s.constraint.is_some(),
        })).collect::<Vec<_>>(),
        "picture": args.out.display().to_string(),
    });
    print(args.json, &value, || {
        let mut s = format!(
            "{caption}\n  {} attempt(s), {} motion task(s); time: lead {:.3} s, motion {:.3} s, update {:.3} s; roadmap {}/{} nodes\n  every waypoint re-checked: collision-free, constraints held, segments meet at intersections",
            result.attempts,
            result.motion_tasks,
            result.time.lead_s,
            result.time.motion_s,
            result.time.update_s,
            result.roadmap_used,
            result.roadmap_total
        );
        for (i, seg) in result.segments.iter().enumerate() {
            s += &format!(
                "\n  {}. {:>10} #{:<4} {:4} waypoints{}",
                i + 1,
                problem.foliation(seg.manifold.foliation).name,
                seg.manifold.co_parameter,
                seg.waypoints.len(),
                if seg.constraint.is_some() {
                    "  (sliding, cup upright on the table)"
                } else {
                    "  (free: reach / re-grasp)"
                }
            );
        }
        s += &format!("\n  picture: {}", args.out.display());
        s
    });
    Ok(())
}

fn motion(args: MotionArgs) -> Result<()> {
    use foliated::motion::{
        plan_in_manifold, ConstraintSpec, MotionRequest, Outcome, SampleCounts, SpaceKind,
    };

    let (_, mut w) = load(&args.robot)?;
    let scene = args.scene.as_deref().map(Scene::resolve).transpose()?;
    if let Some(s) = &scene {
        w.set_scene(s)?;
    }
    let constraint = match &args.constraint {
        Some(path) => {
            let text =
                foliated::limits::read_text_capped(path, foliated::limits::MAX_TEXT_FILE_BYTES)
                    .context("--constraint")?;
            let spec = ConstraintSpec::from_json(&path.display().to_string(), &text)?;
            spec.validate(&w)
                .with_context(|| format!("--constraint {}", path.display()))?;
            Some(spec)
        }
        None => None,
    };
    let held = match (&constraint, scene.as_ref().and_then(|s| s.object.as_ref())) {
        (Some(c), Some(_)) => {
            c.hold_object(&mut w)?;
            true
        }
        _ => false,
    };
    if args.hold && !held {
        bail!("--hold: needs --constraint (the grasp) and a --scene with an object");
    }
    let space = match args.space.as_str() {
        "projected" => SpaceKind::Projected,
        "atlas" => SpaceKind::Atlas,
        other => bail!("--space: `{other}` is not a state space (expected projected or atlas)"),
    };
    if !(args.time.is_finite() && args.time > 0.0) {
        bail!("--time: {} is not a positive number of seconds", args.time);
    }
    let start = parse_numbers("start", &args.start)?;
    let goals = args
        .goal
        .iter()
        .map(|g| parse_numbers("goal", g))
        .collect::<Result<Vec<_>>>()?;
    let mut request = MotionRequest::new(constraint, start, goals[0].clone());
    request.goals = goals;
    request.space = space;
    request.time_limit = args.time;
    request.seed = args.seed;
    let r = plan_in_manifold(&mut w, &request)?;
    let counts = r.samples.counts();
    let reason = match &r.outcome {
        Outcome::PathRejected { reason } => Some(reason.clone()),
        _ => None,
    };
    let outcome = serde_json::to_value(&r.outcome).unwrap_or(Value::Null);
    let value = json!({
        "success": r.solved(),
        "outcome": outcome["outcome"],
        "reason": reason,
        "joints": w.joint_names(),
        "waypoints": r.path,
        "length": r.length,
        "time_s": r.time_s,
        "goal_index": r.goal_index,
        "samples": SampleCounts::to_map(&counts.last),
        "sample_stages": {
            "before_projection": SampleCounts::to_map(&counts.before),
            "after_projection": SampleCounts::to_map(&counts.after),
        },
        "space": space.as_str(),
        "object_held": held,
        "atlas_charts": r.atlas_charts,
        "tree_states": r.tree_states,
        "draws": r.draws,
    });
    print(args.robot.json, &value, || {
        let mut s = match &r.outcome {
            Outcome::Solved => format!(
                "solved: {} waypoints, length {:.3} rad, {:.3} s",
                r.path.len(),
                r.length,
                r.time_s
            ),
            Outcome::Timeout => format!("no path within {} s", args.time),
            Outcome::PathRejected { reason } => format!("path rejected: {reason}"),
        };
        s += &format!(
            "\nsamples: {} ({:?})\nsearch: {} draws, {} tree states",
            counts.samples(),
            SampleCounts::to_map(&counts.last),
            r.draws.uniform + r.draws.gaussian + r.draws.chart,
            r.tree_states
        );
        s
    });
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // Bad input is one line on stderr (DESIGN.md, "Command-line contract"): clap's first.
            let text = e.render().to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("error: invalid arguments");
            eprintln!("{}", line.trim_end());
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Robot { command } => robot_command(command),
        Command::Demo(args) => demo(args),
        Command::Motion(args) => motion(args),
        Command::Task { command } => task_command(command),
        Command::Gmm { command } => gmm_command(command),
        Command::Plan(args) => plan(args),
        Command::Bench(args) => bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            // One line (DESIGN.md, "Command-line contract"), whatever a message quotes from a file.
            let line = chain.join(": ").replace('\n', "\\n").replace('\r', "\\r");
            eprintln!("error: {line}");
            ExitCode::from(2)
        }
    }
}
