//! The `foliated` command line. See `DESIGN.md` ("Command-line contract"): every command prints JSON
//! with `--json` and human text otherwise; bad input exits with status 2 and one line on stderr.

mod bench;
mod common;
mod demo;
mod gmm;
mod motion;
mod plan;
mod robot;
mod task;
mod verify;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use bench::BenchArgs;
use demo::DemoArgs;
use gmm::GmmCommand;
use motion::MotionArgs;
use plan::PlanArgs;
use robot::RobotCommand;
use task::TaskCommand;
use verify::VerifyArgs;

#[derive(Parser)]
#[command(
    name = "foliated",
    version,
    about = "Motion planning in foliated manifolds (FoliatedRepMap)"
)]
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
    /// Plans one motion inside one manifold (free, or under a pose constraint) and prints the
    /// verified path, its length, the sample counts per status and the time.
    Motion(MotionArgs),
    /// The GMM of the self-collision-free space: fit one from training paths, inspect one.
    Gmm {
        #[command(subcommand)]
        command: GmmCommand,
    },
    /// Solves one start/goal query of a task with one task planner.
    Plan(PlanArgs),
    /// Runs the Table I benchmark: robots x tasks x planners x trials; writes results.jsonl,
    /// table.md, OMPL benchmark logs and SVG plots into --out.
    Bench(BenchArgs),
    /// Re-checks a solution file (ours or another planner's) with an independent verifier: its
    /// own kinematics and the parry collision engine; exit 0 when it holds, 1 when it does not.
    Verify(VerifyArgs),
    /// Task definitions: show a task's foliations, generate its problem.
    Task {
        #[command(subcommand)]
        command: TaskCommand,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // Bad input is one line on stderr (DESIGN.md, "Command-line contract"): clap's first.
            let text = e.render().to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("error: invalid arguments");
            eprintln!("{}", line.trim_end());
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Robot { command } => robot::robot_command(command),
        Command::Demo(args) => demo::demo(args),
        Command::Motion(args) => motion::motion(args),
        Command::Task { command } => task::task_command(command),
        Command::Gmm { command } => gmm::gmm_command(command),
        Command::Plan(args) => plan::plan(args),
        Command::Bench(args) => bench::bench(args),
        Command::Verify(args) => match verify::verify(args) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(1),
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            // One line (DESIGN.md, "Command-line contract"), whatever a message quotes from a file.
            let line = chain.join(": ").replace('\n', "\\n").replace('\r', "\\r");
            eprintln!("error: {line}");
            ExitCode::from(2)
        }
    }
}
