//! `foliated motion`: one motion inside one manifold.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::{json, Value};

use foliated::world::Scene;

use crate::common::*;

#[derive(Args)]
pub(crate) struct MotionArgs {
    #[command(flatten)]
    pub(crate) robot: RobotArg,
    /// A shipped scene name or a scene file (empty world when omitted).
    #[arg(long)]
    pub(crate) scene: Option<String>,
    /// Pose-constraint JSON file (DESIGN.md shape); the robot is free when omitted. With a scene
    /// object, the object is held by the constraint's link with `object_in_link`.
    #[arg(long)]
    pub(crate) constraint: Option<PathBuf>,
    /// Start configuration q1,...,qn.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) start: String,
    /// Goal configuration q1,...,qn; repeat for several goals (the first reached ends the search).
    #[arg(long, allow_hyphen_values = true, required = true)]
    pub(crate) goal: Vec<String>,
    /// Constrained state space: `projected` or `atlas`.
    #[arg(long, default_value = "projected")]
    pub(crate) space: String,
    /// Time limit of the search (s).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) time: f64,
    /// Seed of the sampler.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Require that the scene's object is held (fails unless --constraint and a scene object are given).
    #[arg(long)]
    pub(crate) hold: bool,
}

pub(crate) fn motion(args: MotionArgs) -> Result<()> {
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
