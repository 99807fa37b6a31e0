//! The `foliated` command line. See `DESIGN.md` ("Command-line contract"): every command prints JSON
//! with `--json` and human text otherwise; bad input exits with status 2 and one line on stderr.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_json::{json, Value};

use foliated::world::{IkOptions, Robot, Scene, World};

#[derive(Parser)]
#[command(name = "foliated", version, about = "Motion planning in foliated manifolds (FoliatedRepMap)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Robot queries: forward kinematics, validity checks, inverse kinematics.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// The main job on the embedded defaults.
    Demo(DemoArgs),
}

#[derive(Args, Clone)]
struct RobotArg {
    /// `fetch`, `ur5`, or a path to a URDF file (SRDF beside it or via --srdf).
    #[arg(long)]
    robot: String,
    /// SRDF file for a URDF given by path.
    #[arg(long)]
    srdf: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum RobotCommand {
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

#[derive(Args)]
struct DemoArgs {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn parse_numbers(what: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("--{what}: `{s}` is not a finite number (expected comma-separated numbers)"))
        })
        .collect()
}

fn pose_json(p: &Isometry3<f64>) -> Value {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    json!({
        "translation": [p.translation.x, p.translation.y, p.translation.z],
        "rotation": (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    })
}

fn load(robot: &RobotArg) -> Result<(Robot, World)> {
    let r = Robot::resolve(&robot.robot, robot.srdf.as_deref())?;
    let w = World::new(&r)?;
    Ok((r, w))
}

fn print(json_out: bool, value: &Value, text: impl FnOnce() -> String) {
    if json_out {
        println!("{}", serde_json::to_string_pretty(value).unwrap_or_default());
    } else {
        println!("{}", text());
    }
}

fn robot_command(cmd: RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::Fk { robot, joints, link } => {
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
        RobotCommand::Check { robot, scene, joints } => {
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
        RobotCommand::Ik { robot, link, pose, scene, seed } => {
            let (r, mut w) = load(&robot)?;
            let link_name = link.unwrap_or_else(|| r.srdf.end_effector.clone());
            let l = w.link_index(&link_name)?;
            let p = parse_numbers("pose", &pose)?;
            if p.len() != 7 {
                bail!("--pose: expected 7 numbers x,y,z,qw,qx,qy,qz, got {}", p.len());
            }
            let q = Quaternion::new(p[3], p[4], p[5], p[6]);
            if q.norm() < 1e-9 {
                bail!("--pose: the quaternion qw,qx,qy,qz must not be zero");
            }
            let target = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::from_quaternion(q));
            if let Some(s) = &scene {
                w.set_scene(&Scene::resolve(s)?)?;
            }
            let opts = IkOptions { seed, collision_free: scene.is_some(), ..Default::default() };
            let found = w.ik(l, &target, &opts)?;
            let value = json!({"found": found.is_some(), "joints": found.clone().unwrap_or_default()});
            print(robot.json, &value, || match &found {
                Some(q) => format!("found: {}", q.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(",")),
                None => "not found".to_owned(),
            });
        }
    }
    Ok(())
}

fn demo(args: DemoArgs) -> Result<()> {
    // Until the task planners exist, the demo runs the world check of the paper's scenes.
    let robot = Robot::resolve("fetch", None)?;
    let mut world = World::new(&robot)?;
    let q = robot.srdf.initial.clone();
    let ee = world.link_index(&robot.srdf.end_effector)?;
    let mut rows = Vec::new();
    for name in foliated::data::scene_names() {
        let scene = Scene::resolve(name)?;
        world.set_scene(&scene)?;
        let report = world.check_report(&q)?;
        rows.push(json!({
            "scene": name,
            "obstacles": scene.obstacles.len(),
            "object": scene.object.as_ref().map(|o| o.name.clone()),
            "status": report.status.as_str(),
            "pairs": report.pairs,
        }));
    }
    let pose = world.link_pose(&q, ee)?;
    let value = json!({
        "robot": robot.name,
        "joints": world.joint_names(),
        "initial": q,
        "end_effector": {"link": robot.srdf.end_effector, "pose": pose_json(&pose)},
        "scenes": rows,
        "note": "the task planners are not built yet: this demo checks Fetch's initial configuration in every shipped scene",
    });
    print(args.json, &value, || {
        let mut s = format!(
            "foliated demo: the task planners are not built yet, so this checks the world model.\n\
             Fetch ({} joints), initial configuration {:?}\n{} at {}\n",
            world.dof(),
            q,
            robot.srdf.end_effector,
            pose_json(&pose)["translation"]
        );
        for r in &rows {
            s += &format!("  scene {:18} {:>2} obstacles  -> {}\n", r["scene"].as_str().unwrap_or(""), r["obstacles"], r["status"]);
        }
        s.trim_end().to_owned()
    });
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Robot { command } => robot_command(command),
        Command::Demo(args) => demo(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("error: {}", chain.join(": "));
            ExitCode::from(2)
        }
    }
}
