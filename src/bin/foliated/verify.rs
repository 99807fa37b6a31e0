//! `foliated verify`: re-checks a solution file in the `plan --json` shape, ours or another
//! planner's, with the verifier's own kinematics and parry (`foliated::verify`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use foliated::verify::{Verifier, VerifyOptions};
use foliated::world::World;

use crate::common::{print, read_solution_input, SolutionInput};

#[derive(Args)]
pub(crate) struct VerifyArgs {
    /// The solution: JSON with `joints` and `segments` (each `manifold` {foliation,
    /// co_parameter}, optional `constraint`, `waypoints`), as `plan --out` writes.
    #[arg(long)]
    pub(crate) solution: PathBuf,
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF (default: the file's
    /// `robot`).
    #[arg(long)]
    pub(crate) robot: Option<String>,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    pub(crate) srdf: Option<PathBuf>,
    /// A shipped task or a task file (default: the file's `task`).
    #[arg(long)]
    pub(crate) task: Option<String>,
    /// Seed of the problem generation (default: the file's `seed`, else 0).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Which start/goal pair (default: the file's `trial`, else 0).
    #[arg(long)]
    pub(crate) trial: Option<usize>,
    /// Largest joint step between checked states along a chord (rad).
    #[arg(long, default_value_t = foliated::verify::DEFAULT_STEP)]
    pub(crate) step: f64,
    /// Largest constraint violation |F| accepted (m, rad).
    #[arg(long, default_value_t = foliated::verify::DEFAULT_TOLERANCE)]
    pub(crate) tolerance: f64,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Exit status 0 when the solution holds, 1 when it does not; errors (exit 2) for bad input.
pub(crate) fn verify(args: VerifyArgs) -> Result<bool> {
    let SolutionInput {
        file,
        sol,
        robot,
        source,
        problem,
        seed,
    } = read_solution_input(
        &args.solution,
        args.robot.as_deref(),
        args.srdf.as_deref(),
        args.task.as_deref(),
        args.seed,
    )?;
    let trial = args.trial.or(sol.trial).unwrap_or(0);
    let (start, goal) = problem.start_goal.get(trial).cloned().with_context(|| {
        format!(
            "trial {trial} is out of range (the problem has {} start/goal pairs)",
            problem.start_goal.len()
        )
    })?;
    let mut segments = sol.segments(&problem)?;
    // A segment that states no constraint is checked against its manifold's; one that states
    // another is a violation the check reports.
    for s in &mut segments {
        if s.constraint.is_none() {
            s.constraint = problem.constraint(s.manifold);
        }
    }
    let scene = source.scene(&source.spec()?)?;
    let mut world = World::new(&robot)?;
    world.set_scene(&scene)?;
    let mut verifier = Verifier::new(&robot, &scene)?;
    let opts = VerifyOptions {
        step: args.step,
        tolerance: args.tolerance,
    };
    let report = verifier.verify(&problem, &start, &goal, &segments, &opts, Some(&mut world))?;
    let value = json!({
        "solution": file,
        "robot": robot.name,
        "task": problem.task,
        "seed": seed,
        "trial": trial,
        "segments": segments.len(),
        "report": report,
    });
    print(args.json, &value, || {
        let mut s = crate::common::verification_line(&report);
        if let Some(v) = &report.violation {
            s += &format!("\n  first violation: {}", v.message);
        }
        for d in &report.disagreements {
            s += &format!(
                "\n  FCL {} / parry {} at {}: {} – {}, {:.2e} m",
                d.fcl.as_str(),
                d.parry.as_str(),
                d.place,
                d.pair.0,
                d.pair.1,
                d.magnitude_m
            );
        }
        s
    });
    Ok(report.valid)
}
