//! The data shipped under `data/` (robots, scenes), embedded at build time by `build.rs` so that the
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
    embedded::ROBOTS.iter().find(|r| r.0 == name).map(|r| (r.1, r.2))
}

/// Names of the shipped scenes (`data/scenes/<name>.toml`).
pub fn scene_names() -> Vec<&'static str> {
    embedded::SCENES.iter().map(|s| s.0).collect()
}

/// TOML text of a shipped scene.
pub fn scene(name: &str) -> Option<&'static str> {
    embedded::SCENES.iter().find(|s| s.0 == name).map(|s| s.1)
}
