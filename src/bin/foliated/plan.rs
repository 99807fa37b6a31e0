//! `foliated plan`: one start/goal query of a task with one task planner.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;

use foliated::world::{Robot, World};

use crate::common::*;

#[derive(Args, Clone)]
pub(crate) struct PlanArgs {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
    #[arg(long)]
    pub(crate) robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    pub(crate) srdf: Option<PathBuf>,
    /// A shipped task or a task file.
    #[arg(long)]
    pub(crate) task: String,
    /// mtg, alef, repmap, repmap-dynamic, repmap-atlas or repmap-atlas-dynamic.
    #[arg(long, default_value = "repmap-atlas-dynamic")]
    pub(crate) planner: String,
    /// Which start/goal pair of the problem (0-based).
    #[arg(long, default_value_t = 0)]
    pub(crate) trial: usize,
    /// Seed of the problem generation and of the planner.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// A GMM file or a shipped GMM name (default: the robot's Table I model).
    #[arg(long)]
    pub(crate) gmm: Option<String>,
    #[command(flatten)]
    pub(crate) limits: LimitArgs,
    /// FoliatedRepMap exactly as the paper: Eq. 1 alone, without the extensions (failure penalties, IK branches, one goal per task; short first tries, off by default).
    #[arg(long)]
    pub(crate) paper_exact: bool,
    /// A FoliatedRepMap tunable NAME=VALUE (repeatable), set after --paper-exact: the fields of
    /// RepMapParams (an unknown NAME lists them), e.g. max_goals=100 or failure_penalty=0.
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    pub(crate) params: Vec<(String, f64)>,
    /// Write the result (JSON) here.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn plan(args: PlanArgs) -> Result<()> {
    use foliated::planners::{PlannerKind, SolveOptions};
    use foliated::query::{run_query, Query};
    let robot = Robot::resolve(&args.robot, args.srdf.as_deref())?;
    let kind = PlannerKind::parse(&args.planner).context("--planner")?;
    let source = foliated::tasks::TaskSource::resolve(&robot.name, &args.task)?;
    let (problem, _) = foliated::tasks::load_problem(&robot, &source, args.seed, true)?;
    if args.trial >= problem.start_goal.len() {
        bail!(
            "--trial: {} is out of range (the problem has {} start/goal pairs)",
            args.trial,
            problem.start_goal.len()
        );
    }
    for line in generation_warnings(&problem)
        .into_iter()
        .chain(stranded_warnings(&problem))
    {
        eprintln!("{line}");
    }
    let gmm = if kind.needs_gmm() {
        Some(foliated::data::load_robot_gmm(&robot, args.gmm.as_deref())?)
    } else {
        None
    };
    if let Some(g) = &gmm {
        gmm_fits(g, &problem.joints, "the problem's joints are")?;
    }
    let params = repmap_params(&robot.name, args.paper_exact, &args.params)?;
    let spec = source.spec()?;
    let scene = source.scene(&spec)?;
    let mut world = World::new(&robot)?;
    world.set_scene(&scene)?;
    let opts = SolveOptions {
        seed: args.seed,
        ..args.limits.options()?
    };
    let record = run_query(
        &Query {
            robot: &robot,
            scene: &scene,
            problem: &problem,
            planner: kind,
            gmm: gmm.as_ref(),
            params: &params,
            trial: args.trial,
            opts: &opts,
        },
        &mut world,
    )?;
    let result = &record.result;
    let value = json!({
        "robot": robot.name,
        "task": problem.task,
        "planner": kind.as_str(),
        "trial": args.trial,
        "seed": args.seed,
        "success": record.verified,
        "claimed": record.claimed,
        "verified": record.verified,
        "verification": record.report,
        "planning_time_s": record.time_s,
        "roadmap_build_s": record.build_s,
        "solution_length": if record.verified { result.solution_length } else { 0.0 },
        "attempts": result.attempts,
        "motion_tasks": result.motion_tasks,
        "reused_motions": result.reused_motions,
        "time": result.time,
        "roadmap_used": result.roadmap_used,
        "roadmap_total": result.roadmap_total,
        "samples": result.samples,
        "failure": record.failure,
        "joints": problem.joints,
        "segments": segments_json(&problem, &result.segments),
    });
    // A solution the check rejects is a failure like any other (printed, `success` false), and
    // `--out` gets nothing.
    if let Some(path) = args.out.as_ref().filter(|_| record.verified) {
        std::fs::write(path, serde_json::to_string_pretty(&value)?)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    print(args.json, &value, || {
        let mut s = format!(
            "{} on {} with {} (trial {}): {} in {:.3} s, {} attempt(s), {} motion task(s) ({} reused), length {:.3}\n  time: lead {:.3} s, motion {:.3} s, update {:.3} s; roadmap {}/{} nodes",
            problem.task,
            robot.name,
            args.planner,
            args.trial,
            if record.verified { "solved" } else { "failed" },
            record.time_s,
            result.attempts,
            result.motion_tasks,
            result.reused_motions,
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
        if let Some(r) = &record.report {
            s += &format!("\n  {}", verification_line(r));
        }
        if let Some(f) = &record.failure {
            s += &format!("\n  failure: {f}");
        }
        s
    });
    Ok(())
}
