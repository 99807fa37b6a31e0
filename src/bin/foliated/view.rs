//! `foliated view`: one self-contained HTML page that shows a solution in 3-D and animates it.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use foliated::world::World;

use crate::common::{print, read_solution_input, write_beside, SolutionInput};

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
    let SolutionInput {
        sol,
        robot,
        source,
        problem,
        ..
    } = read_solution_input(
        &args.solution,
        args.robot.as_deref(),
        None,
        args.task.as_deref(),
        args.seed,
    )?;
    let scene = source.scene(&source.spec()?)?;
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
