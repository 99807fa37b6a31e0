//! `foliated gmm`: fit and inspect GMMs.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use serde_json::{json, Value};

use foliated::world::Robot;

use crate::common::*;

#[derive(Subcommand)]
pub(crate) enum GmmCommand {
    /// Plans training paths in an empty world and fits a Dirichlet-process GMM to their waypoints.
    Fit {
        /// `fetch`, `ur5`, `panda`, a robot description file (.toml) or a URDF.
        #[arg(long, required_unless_present = "recipe")]
        robot: Option<String>,
        /// A GMM of the paper's tables by name (`fetch-k1310`, ...; `foliated gmm recipes`):
        /// sets --robot, --paths, --components, --seed and --time, and writes to the cache
        /// (`.foliated-cache/gmm/NAME.json`) unless --out is given.
        #[arg(long, conflicts_with_all = ["robot", "srdf", "paths", "components", "seed", "time"])]
        recipe: Option<String>,
        /// SRDF file for a URDF given by path (or instead of a description's).
        #[arg(long)]
        srdf: Option<PathBuf>,
        /// Number of training paths (the paper used 10,000); every 10th is held out.
        #[arg(long, default_value_t = 10_000)]
        paths: usize,
        /// Components K (the truncation level of the Dirichlet process).
        #[arg(long, default_value_t = 91)]
        components: usize,
        /// Seed of the endpoints and of the fit.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output file (default: where the robot's description points, its `gmm`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// `dp` (variational Dirichlet process) or `em` (maximum likelihood, fixed K).
        #[arg(long, default_value = "dp")]
        method: String,
        /// Joint-space spacing of the waypoints (rad).
        #[arg(long, default_value_t = 0.1)]
        resolution: f64,
        /// Restarts of the fit (the best lower bound is kept).
        #[arg(long, default_value_t = 4)]
        restarts: usize,
        /// Worker threads for the paths (0 = one per core; 1 makes the paths repeatable).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Time limit of one training query (s); a query that times out is skipped.
        #[arg(long, default_value_t = 1.0)]
        time: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// The GMMs of the paper's Tables I and II: name, K, the command that makes each, and
    /// whether it is shipped, made (in the cache) or not made yet.
    Recipes {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Held-out log-likelihood of GMMs on one common set of fresh training-style paths (the files'
    /// own `heldout_loglik` is each on its own held-out paths, so it does not compare fits).
    Score {
        /// GMM files or names (shipped, or recipes made), all of one robot.
        #[arg(required = true)]
        gmms: Vec<String>,
        /// The robot (`fetch`, `ur5`, ... as for `fit`).
        #[arg(long)]
        robot: String,
        /// Fresh paths to score on.
        #[arg(long, default_value_t = 1000)]
        paths: usize,
        /// Seed of their endpoints (use one no fit used).
        #[arg(long, default_value_t = 777)]
        seed: u64,
        /// Time limit of one query (s), as the fit's `--time`.
        #[arg(long, default_value_t = 1.0)]
        time: f64,
        /// Joint-space spacing of the waypoints (rad).
        #[arg(long, default_value_t = 0.1)]
        resolution: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Components, effective components, edges and held-out log-likelihood of a GMM file.
    Info {
        /// The GMM file.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn gmm_json(g: &foliated::gmm::Gmm) -> Value {
    json!({
        "robot": g.robot,
        "joints": g.joints,
        "components": g.components.len(),
        "effective_components": g.effective_components(1e-3),
        "edges": g.edges.len(),
        "connected_components": foliated::gmm::connected_component_count(g, 1e-3),
        "heldout_loglik": g.meta.heldout_loglik,
        "meta": g.meta,
    })
}

pub(crate) fn gmm_command(cmd: GmmCommand) -> Result<()> {
    use foliated::gmm::{self, FitMethod, FitOptions, PathOptions};
    match cmd {
        GmmCommand::Info {
            file,
            json: as_json,
        } => {
            let g = gmm::load(&file)?;
            let v = gmm_json(&g);
            print(as_json, &v, || {
                format!(
                    "{}: {} ({} joints), K = {}, {} effective (weight > 1e-3), {} edges, {} connected part(s), held-out log-likelihood {}",
                    file.display(),
                    g.robot,
                    g.joints.len(),
                    g.components.len(),
                    v["effective_components"],
                    g.edges.len(),
                    v["connected_components"],
                    g.meta.heldout_loglik.map_or("not measured".to_owned(), |x| format!("{x:.3}"))
                )
            });
        }
        GmmCommand::Score {
            gmms,
            robot,
            paths,
            seed,
            time,
            resolution,
            json: as_json,
        } => {
            if !(time.is_finite() && time > 0.0) {
                bail!("--time: {time}, expected a finite time limit > 0 in seconds");
            }
            if !(resolution.is_finite() && resolution >= foliated::limits::MIN_RESOLUTION) {
                bail!(
                    "--resolution: {resolution}, expected at least {} rad",
                    foliated::limits::MIN_RESOLUTION
                );
            }
            if paths == 0 || paths > foliated::limits::MAX_TRAINING_PATHS {
                bail!(
                    "--paths: {paths}, expected 1..={}",
                    foliated::limits::MAX_TRAINING_PATHS
                );
            }
            let r = Robot::resolve(&robot, None)?;
            let models: Vec<gmm::Gmm> = gmms
                .iter()
                .map(|g| {
                    foliated::data::load_robot_gmm(&r, Some(g)).with_context(|| format!("`{g}`"))
                })
                .collect::<Result<_>>()?;
            for (g, name) in models.iter().zip(&gmms) {
                if g.joints != r.srdf.group_joints {
                    bail!(
                        "`{name}`: its joints are not robot `{}`'s planning group",
                        r.name
                    );
                }
            }
            let bar = progress_bar(
                paths as u64,
                "scoring paths [{bar:40}] {pos}/{len} [{elapsed_precise} < {eta}]",
            );
            // One thread: the same paths for the same seed, whatever the machine.
            let opts = PathOptions {
                paths,
                resolution,
                seed,
                threads: 1,
                time_limit: time,
            };
            let (all, failed) = gmm::training_paths(&r, &opts, &|_| bar.inc(1))?;
            bar.finish_and_clear();
            let data: Vec<f64> = all.into_iter().flatten().flatten().collect();
            let n = data.len() / r.srdf.group_joints.len().max(1);
            let scores: Vec<Value> = models
                .iter()
                .zip(&gmms)
                .map(|(g, name)| {
                    Ok(json!({"gmm": name, "components": g.components.len(),
                              "mean_log_likelihood": g.mean_log_likelihood(&data)?}))
                })
                .collect::<Result<_>>()?;
            let v = json!({"robot": r.name, "paths": paths - failed, "failed": failed,
                           "waypoints": n, "seed": seed, "scores": scores});
            print(as_json, &v, || {
                let mut lines = vec![format!(
                    "{} waypoints of {} fresh paths (seed {seed}; {failed} queries failed):",
                    n,
                    paths - failed
                )];
                for s in &scores {
                    lines.push(format!(
                        "  {:<24} K = {:<5} mean log-likelihood {:.4}",
                        s["gmm"].as_str().unwrap_or_default(),
                        s["components"].as_u64().unwrap_or_default(),
                        s["mean_log_likelihood"].as_f64().unwrap_or(f64::NAN)
                    ));
                }
                lines.join("\n")
            });
        }
        GmmCommand::Recipes { json: as_json } => {
            let rows: Vec<Value> = foliated::data::GMM_RECIPES
                .iter()
                .map(|r| {
                    let state = if foliated::data::gmm(r.name).is_some() {
                        "shipped".to_owned()
                    } else if r.cached_file().exists() {
                        format!("made ({})", r.cached_file().display())
                    } else {
                        "not made".to_owned()
                    };
                    json!({
                        "name": r.name,
                        "robot": r.robot,
                        "components": r.components,
                        "seed": r.seed,
                        "command": r.full_command(),
                        "minutes": r.minutes,
                        "state": state,
                    })
                })
                .collect();
            print(as_json, &Value::Array(rows.clone()), || {
                rows.iter()
                    .map(|r| {
                        format!(
                            "{:<17} K = {:<5} {} (about {} min; {})",
                            r["name"].as_str().unwrap_or_default(),
                            r["components"].as_u64().unwrap_or_default(),
                            r["command"].as_str().unwrap_or_default(),
                            r["minutes"],
                            r["state"].as_str().unwrap_or_default()
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
            });
        }
        GmmCommand::Fit {
            robot,
            recipe,
            srdf,
            paths,
            components,
            seed,
            out,
            method,
            resolution,
            restarts,
            threads,
            time,
            json: as_json,
        } => {
            let (robot, paths, components, seed, time, out) = match recipe {
                Some(name) => {
                    let Some(r) = foliated::data::gmm_recipe(&name) else {
                        let names: Vec<&str> =
                            foliated::data::GMM_RECIPES.iter().map(|r| r.name).collect();
                        bail!(
                            "--recipe: `{name}` is not a recipe (expected one of {})",
                            names.join(", ")
                        );
                    };
                    let out = out.unwrap_or_else(|| r.cached_file());
                    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                        std::fs::create_dir_all(dir).with_context(|| {
                            format!("{}: cannot create the directory", dir.display())
                        })?;
                    }
                    eprintln!(
                        "recipe {name}: {} --out {}",
                        r.full_command(),
                        out.display()
                    );
                    let robot = r.robot.to_owned();
                    (
                        robot,
                        foliated::data::RECIPE_PATHS,
                        r.components,
                        r.seed,
                        r.time,
                        Some(out),
                    )
                }
                None => {
                    let robot = robot.context("--robot: required without --recipe")?;
                    (robot, paths, components, seed, time, out)
                }
            };
            let method = match method.as_str() {
                "dp" => FitMethod::Dp,
                "em" => FitMethod::Em,
                other => bail!("--method: `{other}` is not a method (expected dp or em)"),
            };
            if !(resolution.is_finite() && resolution > 0.0) {
                bail!("--resolution: {resolution}, expected a positive spacing in radians");
            }
            if resolution < foliated::limits::MIN_RESOLUTION {
                bail!(
                    "--resolution: {} is beyond the limit (at least {} rad)",
                    foliated::limits::number(resolution),
                    foliated::limits::MIN_RESOLUTION
                );
            }
            if paths < 10 {
                bail!("--paths: expected at least 10 (every 10th path is held out)");
            }
            for (flag, value, max) in [
                ("--paths", paths, foliated::limits::MAX_TRAINING_PATHS),
                ("--threads", threads, foliated::limits::MAX_THREADS),
                (
                    "--components",
                    components,
                    foliated::limits::MAX_GMM_COMPONENTS,
                ),
                ("--restarts", restarts, foliated::limits::MAX_GMM_RESTARTS),
            ] {
                if value > max {
                    bail!("{flag}: {value} is beyond the limit (at most {max})");
                }
            }
            if components == 0 {
                bail!("--components: 0, expected at least 1");
            }
            if restarts == 0 {
                bail!("--restarts: 0, expected at least 1");
            }
            if !(time.is_finite() && time > 0.0) {
                bail!("--time: {time}, expected a finite time limit > 0 in seconds");
            }
            let r = Robot::resolve(&robot, srdf.as_deref())?;
            let out = match out {
                Some(out) => out,
                None => match &r.gmm {
                    Some(g) if g.exists() => bail!(
                        "{}: the GMM robot `{}`'s description points to exists; pass --out to replace it",
                        g.display(),
                        r.name
                    ),
                    Some(g) => g.clone(),
                    None => bail!(
                        "--out: required (robot `{}` has no description with `gmm = ...` to write to)",
                        r.name
                    ),
                },
            };
            let started = std::time::Instant::now();
            let bar = progress_bar(
                paths as u64,
                "training paths [{bar:40}] {pos}/{len} [{elapsed_precise} < {eta}]",
            );
            if time.is_nan() || time <= 0.0 {
                bail!("--time: expected a positive time limit in seconds");
            }
            let opts = PathOptions {
                paths,
                resolution,
                seed,
                threads,
                time_limit: time,
            };
            let (all, failed) = gmm::training_paths(&r, &opts, &|_| bar.inc(1))?;
            bar.finish_and_clear();
            let path_time = started.elapsed().as_secs_f64();
            let (train, heldout): (Vec<_>, Vec<_>) =
                all.into_iter().enumerate().partition(|(i, _)| i % 10 != 0);
            let train: Vec<Vec<Vec<f64>>> = train.into_iter().map(|(_, p)| p).collect();
            let heldout: Vec<f64> = heldout
                .into_iter()
                .flat_map(|(_, p)| p.into_iter().flatten())
                .collect();
            let data: Vec<f64> = train.iter().flatten().flatten().copied().collect();
            let dof = r.srdf.group_joints.len();
            eprintln!(
                "fitting K = {components} ({}) to {} waypoints of {} paths ({failed} queries failed; paths took {path_time:.1} s)",
                method.as_str(),
                data.len() / dof,
                train.len()
            );
            let options = FitOptions {
                components,
                method,
                seed,
                n_init: restarts,
                ..Default::default()
            };
            let iterations = options.max_iter as u64;
            let fit_bar = progress_bar(
                restarts as u64 * iterations,
                "fit [{bar:40}] restart {msg} [{elapsed_precise} < {eta}]",
            );
            let result = gmm::fit_observed(&data, dof, &options, &mut |p| {
                let done = if p.converged {
                    iterations
                } else {
                    p.iteration as u64
                };
                fit_bar.set_position(p.restart as u64 * iterations + done);
                fit_bar.set_message(format!(
                    "{}/{restarts}, iteration {}, bound {:.4}",
                    p.restart + 1,
                    p.iteration,
                    p.bound
                ));
            })?;
            fit_bar.finish_and_clear();
            let mut g = result.into_gmm(r.name.clone(), r.srdf.group_joints.clone())?;
            g.edges = gmm::edges_from_paths(&g, &train)?;
            g.meta.paths = train.len();
            g.meta.resolution = resolution;
            g.meta.heldout_waypoints = heldout.len() / dof;
            g.meta.heldout_loglik = Some(g.mean_log_likelihood(&heldout)?);
            g.meta.time_s = Some(started.elapsed().as_secs_f64());
            gmm::save(&g, &out)?;
            let v = gmm_json(&g);
            print(as_json, &v, || {
                format!(
                    "wrote {}: K = {}, {} effective, {} edges, held-out log-likelihood {:.3}, {:.1} s",
                    out.display(),
                    g.components.len(),
                    v["effective_components"],
                    g.edges.len(),
                    g.meta.heldout_loglik.unwrap_or(f64::NAN),
                    started.elapsed().as_secs_f64()
                )
            });
        }
    }
    Ok(())
}
