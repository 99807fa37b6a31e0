//! `foliated robot`: forward kinematics, validity checks, inverse kinematics.

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use clap::Subcommand;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_json::json;

use foliated::world::{IkOptions, Scene};

use crate::common::*;

#[derive(Subcommand)]
pub(crate) enum RobotCommand {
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

pub(crate) fn robot_command(cmd: RobotCommand) -> Result<()> {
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
