//! `foliated view`: one self-contained HTML page that shows a solution in 3-D and animates it.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use foliated::world::{Robot, World};

use crate::common::{print, write_beside};

#[derive(Args)]
pub(crate) struct ViewArgs {
    /// The solution: a file written by `foliated plan --out`.
    #[arg(long)]
    pub(crate) solution: PathBuf,
    /// Where the page goes.
    #[arg(long, default_value = "view.html")]
    pub(crate) out: PathBuf,
    /// `fetch`, `ur5` or a URDF path (default: the solution file's `robot`).
    #[arg(long)]
    pub(crate) robot: Option<String>,
    /// A shipped task or a task file (default: the solution file's `task`).
    #[arg(long)]
    pub(crate) task: Option<String>,
    /// Seed of the problem generation (default: the solution file's `seed`, else 0).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `foliated view`: the solution file checked against its problem, then the page written.
pub(crate) fn view(args: ViewArgs) -> Result<()> {
    let file = args.solution.display().to_string();
    let sol = foliated::viz::read_solution(&args.solution)?;
    let robot_arg = args
        .robot
        .clone()
        .or(sol.robot.clone())
        .with_context(|| format!("--robot: needed ({file} names no `robot`)"))?;
    let task_arg = args
        .task
        .clone()
        .or(sol.task.clone())
        .with_context(|| format!("--task: needed ({file} names no `task`)"))?;
    let robot = Robot::resolve(&robot_arg, None).context("--robot")?;
    let source =
        foliated::tasks::TaskSource::resolve(&robot.name, &task_arg).with_context(|| {
            if args.task.is_some() {
                "--task".to_owned()
            } else {
                format!("{file}: `task` (a task file is given with --task)")
            }
        })?;
    let spec = source.spec()?;
    let scene = source.scene(&spec)?;
    let seed = args.seed.or(sol.seed).unwrap_or(0);
    let (problem, _) = foliated::tasks::load_problem(&robot, &source, seed, true)?;
    let segments = sol.segments(&problem)?;
    let mut world = World::new(&robot)?;
    let caption = format!(
        "{}, {}{}: {} segments, {} waypoints",
        robot.name,
        problem.task,
        sol.planner
            .as_deref()
            .map(|p| format!(", {p}"))
            .unwrap_or_default(),
        segments.len(),
        segments.iter().map(|s| s.waypoints.len()).sum::<usize>()
    );
    let html = foliated::viz::solution_html(&mut world, &scene, &problem, &segments, &caption)?;
    write_beside(&args.out, &html)?;
    let value = json!({
        "out": args.out.display().to_string(),
        "robot": robot.name,
        "task": problem.task,
        "segments": segments.len(),
        "bytes": html.len(),
    });
    print(args.json, &value, || {
        format!("{caption}\n  wrote {}", args.out.display())
    });
    Ok(())
}
