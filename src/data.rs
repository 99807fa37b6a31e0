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

/// A shipped GMM by name, or a GMM file.
fn load_gmm_named(name: &str) -> Result<crate::gmm::Gmm, crate::gmm::GmmError> {
    match gmm(name) {
        Some(text) => crate::gmm::from_str(text, &format!("data/gmm/{name}.json")),
        None => crate::gmm::load(name),
    }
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
