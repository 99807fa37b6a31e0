//! `foliated task`: show a task, generate its problem.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use serde_json::json;

use foliated::world::Robot;

use crate::common::*;

#[derive(Args, Clone)]
pub(crate) struct TaskArg {
    /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
    #[arg(long)]
    pub(crate) robot: String,
    /// SRDF file for a URDF given by path (or instead of a description's).
    #[arg(long)]
    pub(crate) srdf: Option<PathBuf>,
    /// A shipped task (slide_cup, pour_water, ...) or a path to a task file.
    #[arg(long)]
    pub(crate) task: String,
    /// Seed of the problem generation.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Regenerate even when the problem is cached.
    #[arg(long)]
    pub(crate) no_cache: bool,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Subcommand)]
pub(crate) enum TaskCommand {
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

pub(crate) fn task_command(cmd: TaskCommand) -> Result<()> {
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
    for line in generation_warnings(&problem) {
        eprintln!("{line}");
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
        "dropped": dropped_json(&problem),
        "unreached": unreached_json(&problem),
        "stranded": problem.stranded_endpoints().iter().map(|(m, pairs)| json!({
            "foliation": problem.foliation(m.foliation).name,
            "co_parameter": m.co_parameter,
            "pairs": pairs,
        })).collect::<Vec<_>>(),
        "start_goal": problem.start_goal.iter().map(|(s, g)| [s.manifold.co_parameter, g.manifold.co_parameter]).collect::<Vec<_>>(),
        "start_goal_foliations": problem.start_goal.first().map(|(s, g)| [&problem.foliation(s.manifold.foliation).name, &problem.foliation(g.manifold.foliation).name]),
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
