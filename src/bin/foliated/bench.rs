//! `foliated bench`: the Table I benchmark.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde_json::json;

use crate::common::*;

#[derive(Args, Clone)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub(crate) struct BenchArgs {
    #[command(subcommand)]
    pub(crate) action: Option<BenchAction>,
    /// `fetch`, `ur5`, `all` (the two of Table I), another shipped robot or a robot description
    /// file.
    #[arg(long, default_value = "all")]
    pub(crate) robot: String,
    /// Comma-separated task names, `all` (the seven paper tasks) or `hard` (the hard set:
    /// hard/pour_water, hard/slide_cup, hard/rearrange_shelf).
    #[arg(long, default_value = "all")]
    pub(crate) tasks: String,
    /// Comma-separated planner names, or `all` (the six of Table I).
    #[arg(long, default_value = "all")]
    pub(crate) planners: String,
    /// Trials (start/goal pairs 0..N) per planner and task (the paper ran 50).
    #[arg(long, default_value_t = 50)]
    pub(crate) trials: usize,
    /// Seed of the problem generation (each query's seed is seed ^ trial).
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Output directory.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
    /// The FoliatedRepMap planners' GMM: a shipped name (fetch-k91, fetch-k112, fetch-k262,
    /// ur5-k127, ur5-k186, ur5-k275, ur5-k443, fetch-k1310, their -refit), a recipe made by `gmm fit --recipe` (`gmm recipes`) or a
    /// GMM file; default the robot's Table I model. Needs one --robot.
    #[arg(long)]
    pub(crate) gmm: Option<String>,
    /// Every grasp set of every task with N grasps (before `flip`), the intersections' attempts
    /// scaled alike: a sweep over the grasp count (issue 12). 1..=2000.
    #[arg(long, value_name = "N")]
    pub(crate) grasps: Option<usize>,
    /// Run only shard I of N (0-based, e.g. a Slurm array index): the cells k of the grid with
    /// k % N == I; combine the shards' directories with `foliated bench merge`.
    #[arg(long, value_name = "I/N", value_parser = foliated::bench::Shard::parse)]
    pub(crate) shard: Option<foliated::bench::Shard>,
    /// Continue the run in --out (same settings and shard): keep its finished trials, run the rest.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Also time the oracle lead of every verified solution: its manifolds and intersections
    /// re-planned with the same motion planner (table.md's "Oracle" column).
    #[arg(long)]
    pub(crate) oracle: bool,
    /// FoliatedRepMap exactly as the paper: Eq. 1 alone, without the extensions (failure penalties, IK branches, one goal per task; short first tries, off by default).
    #[arg(long)]
    pub(crate) paper_exact: bool,
    /// A FoliatedRepMap tunable NAME=VALUE (repeatable), set after --paper-exact: the fields of
    /// RepMapParams (an unknown NAME lists them), e.g. max_goals=100 or failure_penalty=0.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    pub(crate) params: Vec<(String, f64)>,
    /// The equal-budget comparison: run the grid once per motion-time limit (comma-separated
    /// seconds, e.g. 0.05,0.1,0.25,1) into OUT/motion-<t>/ and plot OUT/budget-<robot>.svg.
    #[arg(long)]
    pub(crate) motion_times: Option<String>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Subcommand, Clone)]
pub(crate) enum BenchAction {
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

pub(crate) fn bench_list(arg: &str, all: &[&str], what: &str) -> Result<Vec<String>> {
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

pub(crate) fn bench(args: BenchArgs) -> Result<()> {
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
    if let Some(n) = args.grasps {
        let max = foliated::limits::MAX_GRASPS;
        if n == 0 || n > max {
            bail!("--grasps: {n}, expected 1..={max} grasps per grasp set");
        }
    }
    for r in &robots {
        if let Err(e) = foliated::world::Robot::resolve(r, None) {
            bail!("--robot: {e}");
        }
        for t in &tasks {
            // Parsed here, before anything is written: a task file beyond its limits is refused
            // with exit 2, not run as error rows.
            let context = || format!("--tasks: `{t}` for robot `{r}`");
            let source = foliated::tasks::TaskSource::resolve_with(r, t, args.grasps)
                .with_context(context)?;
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
        if planners.iter().any(|p| {
            foliated::planners::PlannerKind::parse(p)
                .is_ok_and(foliated::planners::PlannerKind::needs_gmm)
        }) {
            let robot = foliated::world::Robot::resolve(&robots[0], None)?;
            let gmm = foliated::data::load_robot_gmm(&robot, Some(g)).context("--gmm")?;
            let whose = format!("robot `{}` plans", robots[0]);
            gmm_fits(&gmm, &robot.srdf.group_joints, &whose)?;
        }
    }
    let mut cfg = BenchConfig {
        robots,
        tasks,
        task_names: Vec::new(),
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
        grasps: args.grasps,
        shard: args.shard.unwrap_or_default(),
    };
    cfg.name_tasks().context("--tasks")?;
    if let Err(e) = cfg.check() {
        bail!("{e}");
    }
    let bar = progress_bar(
        cfg.shard_total() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} eta {eta} {msg}",
    );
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
