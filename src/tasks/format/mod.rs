//! The task file format (TOML, the same conventions as scene files): what a task's foliations,
//! co-parameters, intersections and start/goal sets are. `data/tasks/README.md` documents it with
//! a complete example; a user writes a new task without touching Rust.
//!
//! One file per section of the task file: `grasps.rs` (`[grasps.NAME]`), `foliations.rs`
//! (`[[foliation]]`, their `placements` in `placements.rs`), `intersections.rs`
//! (`[[intersection]]`), `start_goal.rs` (`[start_goal]`) and `overrides.rs` (`[robot.NAME]`);
//! `fields.rs` holds what they all read the same way. This file holds [`TaskSpec`],
//! `[generation]` and the top-level parse: the `[robot.NAME]` section merged first, then the
//! other sections read in the order above.

mod fields;
mod foliations;
mod grasps;
mod intersections;
mod overrides;
mod placements;
mod start_goal;

use std::collections::BTreeMap;

use serde::Deserialize;

use super::TaskError;
use crate::limits;
use fields::Ctx;
use foliations::RawFoliation;
use grasps::RawGrasps;
use intersections::RawIntersection;
use overrides::merge_override;
use start_goal::RawStartGoal;

pub use foliations::FoliationSpec;
pub use grasps::{GeneratorSpec, GraspGenerator, GraspSpec};
pub use intersections::{IntersectionSpec, DEFAULT_INTERSECTION_ATTEMPTS};
pub use start_goal::{EndSetSpec, StartGoalSpec};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTask {
    name: Option<String>,
    description: Option<String>,
    scene: Option<String>,
    #[serde(default)]
    grasps: BTreeMap<String, RawGrasps>,
    #[serde(default)]
    foliation: Vec<RawFoliation>,
    #[serde(default)]
    intersection: Vec<RawIntersection>,
    start_goal: Option<RawStartGoal>,
    #[serde(default)]
    generation: RawGeneration,
    /// Per-robot overrides, `[robot.NAME]` ([`TaskSpec::parse_for`]); read as TOML and merged.
    #[serde(default)]
    robot: Option<toml::Value>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawGeneration {
    ik_restarts: Option<u32>,
    approach: Option<f64>,
}

/// A validated task file.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// Task name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Scene: a shipped scene name or a path.
    pub scene: String,
    /// Named grasp sets.
    pub grasp_sets: BTreeMap<String, GraspSpec>,
    /// Foliations in file order (index = [`crate::foliation::FoliationId`]).
    pub foliations: Vec<FoliationSpec>,
    /// Intersection entries.
    pub intersections: Vec<IntersectionSpec>,
    /// The start/goal rule.
    pub start_goal: StartGoalSpec,
    /// IK restarts per intersection attempt. Default 8.
    pub ik_restarts: u32,
    /// Length of the straight pre-grasp approach (m). Default 0.05 (reference code).
    pub approach: f64,
}

impl TaskSpec {
    /// Parses and validates task text; `file` names it in messages.
    ///
    /// # Errors
    /// [`TaskError::Toml`] for malformed TOML or an unknown key, [`TaskError::Field`] naming the
    /// field for a missing or inconsistent value (an unknown foliation, a bad tolerance, ...).
    pub fn parse(file: &str, default_name: &str, text: &str) -> Result<TaskSpec, TaskError> {
        TaskSpec::parse_for(file, default_name, text, None)
    }

    /// [`TaskSpec::parse`] for one robot: the file's `[robot.NAME]` section for `robot` (if any)
    /// is merged into the task before it is read (tables key by key, arrays of tables element by
    /// element, anything else replaced; `data/tasks/README.md`, "Per-robot overrides"). Every
    /// robot's section is checked, whichever robot plans, so a mistake in one is found by all.
    ///
    /// # Errors
    /// As [`TaskSpec::parse`]; in a section, the message names `[robot.NAME]`.
    pub fn parse_for(
        file: &str,
        default_name: &str,
        text: &str,
        robot: Option<&str>,
    ) -> Result<TaskSpec, TaskError> {
        let toml_err = |e: toml::de::Error| TaskError::Toml {
            file: file.to_owned(),
            message: limits::toml_message(text, &e),
        };
        // The task without its sections first, so that its errors carry their line.
        let raw: RawTask = toml::from_str(text).map_err(toml_err)?;
        if raw.robot.is_none() {
            return TaskSpec::from_raw(file, default_name, raw);
        }
        let mut doc: toml::Table = toml::from_str(text).map_err(toml_err)?;
        let Some(sections) = doc.remove("robot") else {
            return TaskSpec::from_raw(file, default_name, raw);
        };
        let section_err = |name: &str, message: String| TaskError::Toml {
            file: file.to_owned(),
            message: format!("[robot.{name}]: {message}"),
        };
        let toml::Value::Table(sections) = sections else {
            return Err(TaskError::Field {
                file: file.to_owned(),
                field: "robot".into(),
                message: "expected [robot.NAME] sections (tables), one per robot".into(),
            });
        };
        let base = toml::Value::Table(doc);
        let read = |over: Option<(&String, &toml::Value)>| -> Result<TaskSpec, TaskError> {
            let mut merged = base.clone();
            if let Some((name, v)) = over {
                if !v.is_table() {
                    return Err(TaskError::Field {
                        file: file.to_owned(),
                        field: format!("robot.{name}"),
                        message: "expected a table of the task's keys to override".into(),
                    });
                }
                merge_override(&mut merged, v, &format!("robot.{name}"))
                    .map_err(|m| section_err(name, m))?;
            }
            let raw: RawTask = merged.try_into().map_err(|e: toml::de::Error| match over {
                Some((name, _)) => section_err(name, limits::toml_message("", &e)),
                None => toml_err(e),
            })?;
            TaskSpec::from_raw(file, default_name, raw).map_err(|e| match (over, e) {
                (
                    Some((name, _)),
                    TaskError::Field {
                        file,
                        field,
                        message,
                    },
                ) => TaskError::Field {
                    file,
                    field: format!("[robot.{name}] {field}"),
                    message,
                },
                (_, e) => e,
            })
        };
        let mut chosen = None;
        for (name, v) in &sections {
            let spec = read(Some((name, v)))?;
            if Some(name.as_str()) == robot {
                chosen = Some(spec);
            }
        }
        match chosen {
            Some(spec) => Ok(spec),
            None => read(None),
        }
    }

    fn from_raw(file: &str, default_name: &str, raw: RawTask) -> Result<TaskSpec, TaskError> {
        let c = Ctx { file };
        let scene = raw
            .scene
            .ok_or_else(|| c.missing("scene", "a shipped scene name or a scene file"))?;

        let grasp_sets = grasps::grasp_sets(&c, &raw.grasps)?;

        if raw.foliation.is_empty() {
            return Err(c.missing("foliation", "at least one [[foliation]]"));
        }
        c.limit("foliation", raw.foliation.len(), limits::MAX_FOLIATIONS)?;
        c.limit(
            "intersection",
            raw.intersection.len(),
            limits::MAX_INTERSECTION_ENTRIES,
        )?;
        let foliations = foliations::foliations(&c, &raw.foliation, &grasp_sets)?;
        let intersections = intersections::intersections(&c, &raw.intersection, &foliations)?;
        let start_goal = start_goal::start_goal(&c, raw.start_goal, &foliations)?;
        let ik_restarts = c.limit(
            "generation.ik_restarts",
            raw.generation.ik_restarts.unwrap_or(8),
            limits::MAX_IK_RESTARTS,
        )?;
        let approach = raw.generation.approach.unwrap_or(0.05);
        if !(approach >= 0.0 && approach.is_finite()) {
            return Err(c.err("generation.approach", "expected a length >= 0 (m)"));
        }
        Ok(TaskSpec {
            name: raw.name.unwrap_or_else(|| default_name.to_owned()),
            description: raw.description.unwrap_or_default(),
            scene,
            grasp_sets,
            foliations,
            intersections,
            start_goal,
            ik_restarts,
            approach,
        })
    }
}
