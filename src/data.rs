//! The data shipped under `data/` (robots, scenes, tasks, GMMs), embedded at build time by `build.rs` so that the
//! library and the binary work from any directory.

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// Names of the shipped robots (`data/robots/<name>/<name>.urdf` + `.srdf`, and their description
/// `<name>.toml`).
pub fn robot_names() -> Vec<&'static str> {
    embedded::ROBOTS.iter().map(|r| r.0).collect()
}

/// URDF and SRDF text of a shipped robot.
pub fn robot(name: &str) -> Option<(&'static str, &'static str)> {
    embedded::ROBOTS
        .iter()
        .find(|r| r.0 == name)
        .map(|r| (r.1, r.2))
}

/// The description file (`data/robots/<name>/<name>.toml`) of a shipped robot, if it has one.
pub fn robot_description(name: &str) -> Option<&'static str> {
    embedded::ROBOTS
        .iter()
        .find(|r| r.0 == name)
        .map(|r| r.3)
        .filter(|t| !t.is_empty())
}

/// Names of the shipped scenes (`data/scenes/<name>.toml`).
pub fn scene_names() -> Vec<&'static str> {
    embedded::SCENES.iter().map(|s| s.0).collect()
}

/// TOML text of a shipped scene.
pub fn scene(name: &str) -> Option<&'static str> {
    embedded::SCENES.iter().find(|s| s.0 == name).map(|s| s.1)
}

/// Names of the shipped tasks (`data/tasks/<name>.toml`, `data/tasks/hard/<name>.toml` as
/// `hard/<name>`). They are robot-independent: a `[robot.NAME]` section holds what one robot needs
/// otherwise (`data/tasks/README.md`).
pub fn task_names() -> Vec<&'static str> {
    embedded::TASKS.iter().map(|t| t.0).collect()
}

/// TOML text of a shipped task.
pub fn task(name: &str) -> Option<&'static str> {
    embedded::TASKS.iter().find(|t| t.0 == name).map(|t| t.1)
}

/// Names of the shipped GMMs (`data/gmm/<robot>-k<K>.json`).
pub fn gmm_names() -> Vec<&'static str> {
    embedded::GMMS.iter().map(|g| g.0).collect()
}

/// JSON text of a shipped GMM.
pub fn gmm(name: &str) -> Option<&'static str> {
    embedded::GMMS.iter().find(|g| g.0 == name).map(|g| g.1)
}

/// The default GMM of a robot: the paper's Table I setting (Fetch K = 91, UR5 K = 127).
pub fn default_gmm(robot: &str) -> Option<&'static str> {
    match robot {
        "fetch" => Some("fetch-k91"),
        "ur5" => Some("ur5-k127"),
        _ => None,
    }
}

/// Loads a GMM: a shipped name (`fetch-k91`), a file path, or with `None` the robot's default.
///
/// # Errors
/// [`crate::gmm::GmmError`] when the robot has no default, the file is missing or corrupt.
pub fn load_gmm(robot: &str, arg: Option<&str>) -> Result<crate::gmm::Gmm, crate::gmm::GmmError> {
    let name = match arg {
        Some(a) => a.to_owned(),
        None => default_gmm(robot)
            .ok_or_else(|| {
                crate::gmm::GmmError::Training(format!(
                    "no default GMM for robot `{robot}` (pass --gmm FILE)"
                ))
            })?
            .to_owned(),
    };
    load_gmm_named(&name)
}

/// How a GMM of the paper's Tables I and II is made: `foliated gmm fit --recipe NAME` runs
/// `foliated gmm fit --robot ROBOT --paths 10000 --components K --seed SEED --time TIME` with the
/// fit's defaults (Dirichlet process, 4 restarts, at most 500 iterations each).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmmRecipe {
    /// The GMM's name (`--gmm NAME`).
    pub name: &'static str,
    /// The shipped robot it is for.
    pub robot: &'static str,
    /// Components K.
    pub components: usize,
    /// Seed of the training paths' endpoints and of the fit.
    pub seed: u64,
    /// Time limit of one training query (s).
    pub time: f64,
    /// Roughly how long the fit takes on an idle 2-core machine (min).
    pub minutes: u32,
}

/// Training paths of every recipe (the paper's 10,000).
pub const RECIPE_PATHS: usize = 10_000;

/// The GMMs of the paper's Tables I and II (Fetch K = 91, 112, 262, 1310; UR5 K = 127, 186, 275,
/// 443), fitted with this build's rule. `fetch-k91`, `fetch-k262`, `ur5-k127` and `ur5-k275`
/// (shipped) are earlier fits that stopped on the per-sample rule (README, "Shipped GMMs"); the
/// `-refit` ones are the same commands fitted again. Shipped too: the refits, `fetch-k112`
/// (`--threads 1`, 3,185 s), `ur5-k186` (`--threads 1`, 3,301 s), `ur5-k443` (both cores,
/// 2,526 s) and `fetch-k1310` (both cores, 8,369 s).
pub const GMM_RECIPES: &[GmmRecipe] = &[
    recipe("fetch-k91-refit", "fetch", 91, 1, 1.0, 30),
    recipe("fetch-k112", "fetch", 112, 6, 1.0, 30),
    recipe("fetch-k262-refit", "fetch", 262, 2, 1.0, 45),
    recipe("fetch-k1310", "fetch", 1310, 7, 1.0, 140),
    recipe("ur5-k127-refit", "ur5", 127, 3, 0.1, 25),
    recipe("ur5-k186", "ur5", 186, 8, 0.1, 30),
    recipe("ur5-k275-refit", "ur5", 275, 4, 0.1, 45),
    recipe("ur5-k443", "ur5", 443, 9, 0.1, 45),
];

const fn recipe(
    name: &'static str,
    robot: &'static str,
    components: usize,
    seed: u64,
    time: f64,
    minutes: u32,
) -> GmmRecipe {
    GmmRecipe {
        name,
        robot,
        components,
        seed,
        time,
        minutes,
    }
}

/// The recipe of a GMM name, if it has one.
pub fn gmm_recipe(name: &str) -> Option<&'static GmmRecipe> {
    GMM_RECIPES.iter().find(|r| r.name == name)
}

impl GmmRecipe {
    /// Where `foliated gmm fit --recipe` writes a GMM that is not shipped:
    /// `<cache>/gmm/NAME.json` ([`crate::tasks::cache_dir`]).
    pub fn cached_file(&self) -> std::path::PathBuf {
        crate::tasks::cache_dir()
            .join("gmm")
            .join(format!("{}.json", self.name))
    }

    /// The command that makes it.
    pub fn command(&self) -> String {
        format!("foliated gmm fit --recipe {}", self.name)
    }

    /// The same command with every setting spelled out.
    pub fn full_command(&self) -> String {
        format!(
            "foliated gmm fit --robot {} --paths {RECIPE_PATHS} --components {} --seed {} --time {}",
            self.robot, self.components, self.seed, self.time
        )
    }

    /// The recipe's GMM as `foliated gmm fit --recipe` made it, from the cache (checked against
    /// the recipe), whether or not this build ships one ([`gmm`] is looked up first by name).
    ///
    /// # Errors
    /// [`crate::gmm::GmmError::NotMade`] naming the command when the cache has no file;
    /// [`GmmRecipe::check`]'s error when the file is another model.
    pub fn load_made(&self) -> Result<crate::gmm::Gmm, crate::gmm::GmmError> {
        let file = self.cached_file();
        let shown = file.display().to_string();
        if !file.exists() {
            return Err(crate::gmm::GmmError::NotMade {
                name: self.name.to_owned(),
                command: self.command(),
                minutes: self.minutes,
                file: shown,
            });
        }
        let g = crate::gmm::load(&file)?;
        self.check(&g, &shown)?;
        Ok(g)
    }

    /// Checks that a model read for this recipe is one: its robot, K and seed.
    ///
    /// # Errors
    /// [`crate::gmm::GmmError::Model`] naming the file and the field that differs.
    pub fn check(&self, g: &crate::gmm::Gmm, file: &str) -> Result<(), crate::gmm::GmmError> {
        let differs = |field: &str, expected: String, found: String| {
            Err(crate::gmm::GmmError::Model {
                field: format!("{file}: {field}"),
                expected: format!(
                    "{expected} (recipe `{}`; remake it with `{}`)",
                    self.name,
                    self.command()
                ),
                found,
            })
        };
        if g.robot != self.robot {
            return differs("robot", self.robot.to_owned(), g.robot.clone());
        }
        if g.meta.components_requested != self.components {
            return differs(
                "meta.components_requested",
                self.components.to_string(),
                g.meta.components_requested.to_string(),
            );
        }
        if g.meta.seed != self.seed {
            return differs("meta.seed", self.seed.to_string(), g.meta.seed.to_string());
        }
        Ok(())
    }
}

/// A shipped GMM by name, a recipe's GMM made by `foliated gmm fit --recipe` (checked against
/// its recipe), or a GMM file.
fn load_gmm_named(name: &str) -> Result<crate::gmm::Gmm, crate::gmm::GmmError> {
    if let Some(text) = gmm(name) {
        return crate::gmm::from_str(text, &format!("data/gmm/{name}.json"));
    }
    if let Some(r) = gmm_recipe(name) {
        return r.load_made();
    }
    crate::gmm::load(name)
}

/// The shipped GMM a path names, when it is `data/gmm/<name>.json` (as a shipped robot's
/// description points to it, from any working directory).
fn shipped_gmm_at(path: &std::path::Path) -> Option<&'static str> {
    let parent = path.parent()?;
    if parent != std::path::Path::new("data/gmm") {
        return None;
    }
    let stem = path.file_stem()?.to_str()?;
    embedded::GMMS.iter().find(|g| g.0 == stem).map(|g| g.0)
}

/// The GMM of a robot's FoliatedRepMap planners: `arg` (a shipped name or a file) when given,
/// else the file the robot's description points to (`gmm = ...`), else the robot's default.
///
/// # Errors
/// [`crate::gmm::GmmError`] when there is none (the message names the `foliated gmm fit` command
/// that makes one), or the file is missing or corrupt.
pub fn load_robot_gmm(
    robot: &crate::world::Robot,
    arg: Option<&str>,
) -> Result<crate::gmm::Gmm, crate::gmm::GmmError> {
    if let Some(a) = arg {
        return load_gmm_named(a);
    }
    if let Some(path) = &robot.gmm {
        if let Some(name) = shipped_gmm_at(path) {
            return load_gmm_named(name);
        }
        if !path.exists() {
            return Err(crate::gmm::GmmError::Training(format!(
                "{}: the GMM of robot `{}` (its description's `gmm`) does not exist; make it with \
                 `foliated gmm fit --robot {} --paths 1000 --components 30 --seed 0` (it writes \
                 there), or pass --gmm FILE",
                path.display(),
                robot.name,
                robot.description_file.as_deref().unwrap_or(&robot.name)
            )));
        }
        return crate::gmm::load(path);
    }
    if let Some(name) = default_gmm(&robot.name) {
        return load_gmm_named(name);
    }
    let how = match &robot.description_file {
        Some(file) => format!(
            "add `gmm = \"NAME.json\"` to {file} and run `foliated gmm fit --robot {file} \
             --paths 1000 --components 30 --seed 0` (it writes there)"
        ),
        None => format!(
            "run `foliated gmm fit --robot NAME.toml --paths 1000 --components 30 --seed 0 --out \
             FILE` on a description file of `{}` (data/robots/README.md) and pass --gmm FILE",
            robot.name
        ),
    };
    Err(crate::gmm::GmmError::Training(format!(
        "robot `{}` has no GMM for the repmap planners: {how}",
        robot.name
    )))
}
