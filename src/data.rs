//! The data shipped under `data/` (robots, scenes, tasks, GMMs), embedded at build time by `build.rs` so that the
//! library and the binary work from any directory.

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// Names of the shipped robots (`data/robots/<name>/<name>.urdf` + `.srdf`).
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

/// Names of the shipped scenes (`data/scenes/<name>.toml`).
pub fn scene_names() -> Vec<&'static str> {
    embedded::SCENES.iter().map(|s| s.0).collect()
}

/// TOML text of a shipped scene.
pub fn scene(name: &str) -> Option<&'static str> {
    embedded::SCENES.iter().find(|s| s.0 == name).map(|s| s.1)
}

/// Names of the shipped tasks of a robot (`data/tasks/<robot>/<name>.toml`).
pub fn task_names(robot: &str) -> Vec<&'static str> {
    embedded::TASKS
        .iter()
        .filter(|t| t.0 == robot)
        .map(|t| t.1)
        .collect()
}

/// TOML text of a shipped task.
pub fn task(robot: &str, name: &str) -> Option<&'static str> {
    embedded::TASKS
        .iter()
        .find(|t| t.0 == robot && t.1 == name)
        .map(|t| t.2)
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
    match gmm(&name) {
        Some(text) => crate::gmm::from_str(text, &format!("data/gmm/{name}.json")),
        None => crate::gmm::load(&name),
    }
}
