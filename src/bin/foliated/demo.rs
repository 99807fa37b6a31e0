//! `foliated demo`: the main job on the embedded defaults.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;

use foliated::world::{Robot, World};

use crate::common::*;

#[derive(Args)]
pub(crate) struct DemoArgs {
    /// Which start/goal pair of the maze problem.
    #[arg(long, default_value_t = 0)]
    pub(crate) trial: usize,
    /// Where the picture goes.
    #[arg(long, default_value = "out/demo.svg")]
    pub(crate) out: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

pub(crate) fn demo(args: DemoArgs) -> Result<()> {
    use foliated::planners::{PlannerKind, SolveOptions};
    use foliated::query::{run_query, Query};
    // The main job: Fetch pushes a cup through the maze (paper Sec. VI-A, Table XI) with the full
    // planner (FoliatedRepMap with Atlas + Dynamic roadmap) on the shipped GMM (K = 91).
    let (task, kind) = ("navigate_maze", PlannerKind::RepMapAtlasDynamic);
    let planner_name = kind.as_str();
    let robot = Robot::resolve("fetch", None)?;
    let source = foliated::tasks::TaskSource::resolve("fetch", task)?;
    let spec = source.spec()?;
    let scene = source.scene(&spec)?;
    eprintln!("foliated demo: generating the {task} problem for Fetch (placements, grasps, intersections)...");
    let (problem, cached) = foliated::tasks::load_problem(&robot, &source, 0, true)?;
    let gmm = foliated::data::load_gmm("fetch", None)?;
    let trial = args.trial % problem.start_goal.len();
    let (start, goal) = problem.start_goal[trial].clone();
    eprintln!(
        "foliated demo: {} manifolds, {} intersections{}; planning with {planner_name} from placement {} to placement {}...",
        problem.manifold_count(),
        problem.intersections.len(),
        if cached { " (cached)" } else { "" },
        start.manifold.co_parameter,
        goal.manifold.co_parameter
    );
    let mut world = World::new(&robot)?;
    world.set_scene(&scene)?;
    let params = foliated::repmap::RepMapParams::for_robot("fetch");
    // The query's seed is the trial index (`seed ^ trial` with seed 0).
    let opts = SolveOptions::default();
    let record = run_query(
        &Query {
            robot: &robot,
            scene: &scene,
            problem: &problem,
            planner: kind,
            gmm: Some(&gmm),
            params: &params,
            trial,
            opts: &opts,
        },
        &mut world,
    )?;
    let result = &record.result;
    if !record.verified {
        bail!(
            "{task}: no verified solution in {} attempts ({})",
            result.attempts,
            record.failure.as_deref().unwrap_or_default()
        );
    }
    let caption = format!(
        "Fetch, {task}, {planner_name}: {} segments, length {:.2} rad, planned in {:.2} s",
        result.segments.len(),
        result.solution_length,
        record.time_s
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
        "verification": record.report,
        "planning_time_s": record.time_s,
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
            "{caption}\n  {} attempt(s), {} motion task(s); time: lead {:.3} s, motion {:.3} s, update {:.3} s; roadmap {}/{} nodes\n  {}",
            result.attempts,
            result.motion_tasks,
            result.time.lead_s,
            result.time.motion_s,
            result.time.update_s,
            result.roadmap_used,
            result.roadmap_total,
            record.report.as_ref().map(verification_line).unwrap_or_default()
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
