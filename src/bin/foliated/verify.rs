//! `foliated verify`: re-checks a solution file in the `plan --json` shape, ours or another
//! planner's, with the verifier's own kinematics and parry (`foliated::verify`).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};

use foliated::foliation::{ManifoldId, Problem};
use foliated::planners::Segment;
use foliated::verify::{Verifier, VerifyOptions};
use foliated::world::{Robot, World};

use crate::common::print;

#[derive(Args)]
pub(crate) struct VerifyArgs {
    /// The solution: JSON with `segments` (each `manifold` {foliation, co_parameter}, optional
    /// `constraint`, `waypoints`), as `plan --out` writes.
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

/// A field of the solution file, or the flag's value.
fn field<T: serde::de::DeserializeOwned>(
    file: &str,
    doc: &Value,
    key: &str,
    flag: Option<T>,
) -> Result<Option<T>> {
    if flag.is_some() {
        return Ok(flag);
    }
    match doc.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => serde_json::from_value(v.clone())
            .map(Some)
            .with_context(|| format!("{file}: `{key}`: unexpected value {v}")),
    }
}

/// The segments of a solution file, their manifolds resolved by foliation name.
fn segments(file: &str, doc: &Value, problem: &Problem) -> Result<Vec<Segment>> {
    let list = doc
        .get("segments")
        .and_then(Value::as_array)
        .with_context(|| format!("{file}: `segments`: expected an array"))?;
    foliated::limits::at_most(
        file,
        "segments",
        list.len(),
        foliated::limits::MAX_PATH_WAYPOINTS,
    )?;
    let mut out = Vec::with_capacity(list.len());
    let mut total = 0usize;
    for (i, s) in list.iter().enumerate() {
        let at = |key: &str| format!("{file}: `segments[{i}].{key}`");
        let m = s
            .get("manifold")
            .with_context(|| format!("{}: missing", at("manifold")))?;
        let name = m
            .get("foliation")
            .and_then(Value::as_str)
            .with_context(|| format!("{}: expected a foliation name", at("manifold.foliation")))?;
        let foliation = problem
            .foliations
            .iter()
            .position(|f| f.name == name)
            .with_context(|| {
                let names: Vec<&str> = problem.foliations.iter().map(|f| f.name.as_str()).collect();
                format!(
                    "{}: `{name}` is not a foliation of the task (expected one of {})",
                    at("manifold.foliation"),
                    names.join(", ")
                )
            })?;
        let co_parameter = m
            .get("co_parameter")
            .and_then(Value::as_u64)
            .with_context(|| format!("{}: expected an index", at("manifold.co_parameter")))?
            as usize;
        let count = problem.foliations[foliation].len();
        if co_parameter >= count {
            bail!(
                "{}: {co_parameter} is out of range (`{name}` has {count} co-parameters)",
                at("manifold.co_parameter")
            );
        }
        let manifold = ManifoldId {
            foliation: foliated::foliation::FoliationId(foliation),
            co_parameter,
        };
        let waypoints: Vec<Vec<f64>> =
            serde_json::from_value(s.get("waypoints").cloned().unwrap_or(Value::Null))
                .with_context(|| {
                    format!(
                        "{}: expected an array of arrays of numbers",
                        at("waypoints")
                    )
                })?;
        total += waypoints.len();
        foliated::limits::at_most(
            file,
            "waypoints",
            total,
            foliated::limits::MAX_PATH_WAYPOINTS,
        )?;
        // The constraint is the manifold's; one the file states must be the same.
        let constraint = problem.constraint(manifold);
        if let Some(stated) = s.get("constraint").filter(|c| !c.is_null()) {
            let stated: foliated::motion::ConstraintSpec =
                serde_json::from_value(stated.clone())
                    .with_context(|| format!("{}: not a constraint", at("constraint")))?;
            if Some(&stated) != constraint.as_ref() {
                bail!(
                    "{}: not the constraint of manifold {name} #{co_parameter}",
                    at("constraint")
                );
            }
        }
        out.push(Segment {
            manifold,
            constraint,
            waypoints,
        });
    }
    Ok(out)
}

/// Exit status 0 when the solution holds, 1 when it does not; errors (exit 2) for bad input.
pub(crate) fn verify(args: VerifyArgs) -> Result<bool> {
    let file = args.solution.display().to_string();
    let text =
        foliated::limits::read_text_capped(&args.solution, foliated::limits::MAX_DATA_FILE_BYTES)
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    let doc: Value = serde_json::from_str(&text).with_context(|| format!("{file}: not JSON"))?;
    let robot_arg: String = field(&file, &doc, "robot", args.robot.clone())?
        .with_context(|| format!("{file}: no `robot`; give --robot"))?;
    let task_arg: String = field(&file, &doc, "task", args.task.clone())?
        .with_context(|| format!("{file}: no `task`; give --task"))?;
    let seed: u64 = field(&file, &doc, "seed", args.seed)?.unwrap_or(0);
    let trial: usize = field(&file, &doc, "trial", args.trial)?.unwrap_or(0);
    let robot = Robot::resolve(&robot_arg, args.srdf.as_deref())?;
    let source = foliated::tasks::TaskSource::resolve(&robot.name, &task_arg)?;
    let (problem, _) = foliated::tasks::load_problem(&robot, &source, seed, true)?;
    if let Some(joints) = doc.get("joints").filter(|j| !j.is_null()) {
        let joints: Vec<String> = serde_json::from_value(joints.clone())
            .with_context(|| format!("{file}: `joints`: expected joint names"))?;
        if joints != problem.joints {
            bail!(
                "{file}: `joints`: {joints:?}, expected the problem's {:?}",
                problem.joints
            );
        }
    }
    let (start, goal) = problem.start_goal.get(trial).cloned().with_context(|| {
        format!(
            "trial {trial} is out of range (the problem has {} start/goal pairs)",
            problem.start_goal.len()
        )
    })?;
    let segments = segments(&file, &doc, &problem)?;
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
