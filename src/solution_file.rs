//! A solution file as `foliated plan --out` writes it (`docs/formats.md`), read for
//! `foliated view` and `foliated verify` and checked before anything is drawn or verified: every
//! number finite, every waypoint as long as the robot's planning group, the joints those of the
//! problem, every segment's manifold one of the problem's.
//!
//! Entry points: [`read_solution`] (or [`parse_solution`] for text) gives a [`SolutionFile`];
//! [`SolutionFile::segments`] matches it to its problem. Its errors are [`SolutionError`]s. The
//! same items stay reachable as `foliated::viz::read_solution`, `foliated::viz::solution::...`.

use std::path::Path;

use serde_json::Value;

use crate::foliation::{FoliationId, ManifoldId, Problem};
use crate::motion::ConstraintSpec;
use crate::planners::Segment;

/// Errors of reading a solution file: it cannot be read, or a field does not hold what it must.
#[derive(Debug, thiserror::Error)]
pub enum SolutionError {
    /// The file cannot be read or is beyond [`crate::limits::MAX_TEXT_FILE_BYTES`].
    #[error(transparent)]
    Read(#[from] crate::limits::ReadError),
    /// A field is missing or holds the wrong thing. Fix: write the file with `foliated plan --out`,
    /// or correct the named field.
    #[error("{file}: `{field}`: expected {expected}")]
    Field {
        /// The solution file.
        file: String,
        /// The offending key, e.g. `segments[2].waypoints[5][3]`.
        field: String,
        /// What was expected (and what was found).
        expected: String,
    },
}

/// What a solution file says, before it is matched to a problem ([`SolutionFile::segments`]).
#[derive(Debug, Clone)]
pub struct SolutionFile {
    /// The file, for messages.
    pub file: String,
    /// `robot`: the robot the plan was made for, if the file names it.
    pub robot: Option<String>,
    /// `task`: the task's name, if the file names it.
    pub task: Option<String>,
    /// `seed`: the problem's seed, if given.
    pub seed: Option<u64>,
    /// `planner`, if given.
    pub planner: Option<String>,
    /// `trial`: which start/goal pair, if given.
    pub trial: Option<usize>,
    /// `joints`: joint names in waypoint order.
    pub joints: Vec<String>,
    /// `segments`, in order.
    pub segments: Vec<FileSegment>,
}

/// One segment as the file gives it, before its foliation is looked up in a problem.
#[derive(Debug, Clone)]
pub struct FileSegment {
    /// `manifold.foliation`: the foliation's name.
    pub foliation: String,
    /// `manifold.co_parameter`.
    pub co_parameter: usize,
    /// `constraint` (`null`: none).
    pub constraint: Option<ConstraintSpec>,
    /// `waypoints`, each as long as `joints`.
    pub waypoints: Vec<Vec<f64>>,
}

/// Reads and checks the shape of a solution file (at most [`crate::limits::MAX_DATA_FILE_BYTES`],
/// at most [`crate::limits::MAX_PATH_WAYPOINTS`] waypoints in all, every number finite and of
/// magnitude at most [`crate::limits::MAX_ABS_COORDINATE`]).
///
/// # Errors
/// [`SolutionError::Read`] when the file cannot be read, [`SolutionError::Field`] naming the field and
/// what was expected otherwise.
pub fn read_solution(path: &Path) -> Result<SolutionFile, SolutionError> {
    let file = path.display().to_string();
    let text = crate::limits::read_text_capped(path, crate::limits::MAX_DATA_FILE_BYTES)?;
    parse_solution(&file, &text)
}

fn field_err(file: &str, field: &str, expected: impl Into<String>) -> SolutionError {
    SolutionError::Field {
        file: file.to_owned(),
        field: field.to_owned(),
        expected: expected.into(),
    }
}

/// A JSON value's kind, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Parses the text of a solution file (`file` names it in messages); see [`read_solution`].
///
/// # Errors
/// [`SolutionError::Field`] naming the field and what was expected.
pub fn parse_solution(file: &str, text: &str) -> Result<SolutionFile, SolutionError> {
    let root: Value = serde_json::from_str(text).map_err(|e| {
        field_err(
            file,
            "(file)",
            format!("a JSON object as `foliated plan --out` writes ({e})"),
        )
    })?;
    let Value::Object(map) = &root else {
        return Err(field_err(
            file,
            "(file)",
            format!("a JSON object, found {}", kind(&root)),
        ));
    };
    let text_field = |key: &str| -> Result<Option<String>, SolutionError> {
        match map.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(field_err(file, key, format!("a string, found {}", kind(v)))),
        }
    };
    let seed =
        match map.get("seed") {
            None | Some(Value::Null) => None,
            Some(v) => Some(v.as_u64().ok_or_else(|| {
                field_err(file, "seed", format!("an unsigned integer, found {v}"))
            })?),
        };
    let trial =
        match map.get("trial") {
            None | Some(Value::Null) => None,
            Some(v) => Some(v.as_u64().ok_or_else(|| {
                field_err(file, "trial", format!("an unsigned integer, found {v}"))
            })? as usize),
        };
    let joints = match map.get("joints") {
        Some(Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, j)| {
                j.as_str().map(str::to_owned).ok_or_else(|| {
                    field_err(
                        file,
                        &format!("joints[{i}]"),
                        format!("a joint name, found {}", kind(j)),
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?,
        Some(v) => {
            return Err(field_err(
                file,
                "joints",
                format!("an array of joint names, found {}", kind(v)),
            ))
        }
        None => {
            return Err(field_err(
                file,
                "joints",
                "the joint names in waypoint order (missing)",
            ))
        }
    };
    let segs = match map.get("segments") {
        Some(Value::Array(a)) if !a.is_empty() => a,
        Some(Value::Array(_)) => {
            return Err(field_err(
                file,
                "segments",
                "at least one segment (the file holds none: did the plan fail?)",
            ))
        }
        Some(v) => {
            return Err(field_err(
                file,
                "segments",
                format!("an array of segments, found {}", kind(v)),
            ))
        }
        None => {
            return Err(field_err(
                file,
                "segments",
                "the solution's segments (missing)",
            ))
        }
    };
    let max_abs = crate::limits::MAX_ABS_COORDINATE;
    let mut total = 0usize;
    let mut segments = Vec::with_capacity(segs.len().min(1024));
    for (i, s) in segs.iter().enumerate() {
        let at = |f: &str| format!("segments[{i}].{f}");
        let foliation = s["manifold"]["foliation"].as_str().ok_or_else(|| {
            field_err(
                file,
                &at("manifold.foliation"),
                format!(
                    "a foliation name, found {}",
                    kind(&s["manifold"]["foliation"])
                ),
            )
        })?;
        let co = s["manifold"]["co_parameter"].as_u64().ok_or_else(|| {
            field_err(
                file,
                &at("manifold.co_parameter"),
                format!(
                    "an index (unsigned integer), found {}",
                    s["manifold"]["co_parameter"]
                ),
            )
        })?;
        let constraint = match &s["constraint"] {
            Value::Null => None,
            c => {
                let spec: ConstraintSpec = serde_json::from_value(c.clone()).map_err(|e| {
                    field_err(file, &at("constraint"), format!("a constraint spec ({e})"))
                })?;
                let frames = [&spec.object_in_link, &spec.reference];
                if frames.iter().any(|f| {
                    f.translation
                        .iter()
                        .chain(f.rotation.iter().flatten())
                        .any(|x| !x.is_finite() || x.abs() > max_abs)
                }) {
                    return Err(field_err(
                        file,
                        &at("constraint"),
                        format!("finite poses of magnitude at most {max_abs}"),
                    ));
                }
                Some(spec)
            }
        };
        let Value::Array(wps) = &s["waypoints"] else {
            return Err(field_err(
                file,
                &at("waypoints"),
                format!(
                    "an array of configurations, found {}",
                    kind(&s["waypoints"])
                ),
            ));
        };
        if wps.is_empty() {
            return Err(field_err(file, &at("waypoints"), "at least one waypoint"));
        }
        total += wps.len();
        if total > crate::limits::MAX_PATH_WAYPOINTS {
            return Err(field_err(
                file,
                &at("waypoints"),
                format!(
                    "at most {} waypoints in all segments together",
                    crate::limits::MAX_PATH_WAYPOINTS
                ),
            ));
        }
        let mut waypoints = Vec::with_capacity(wps.len());
        for (k, w) in wps.iter().enumerate() {
            let here = at(&format!("waypoints[{k}]"));
            let Value::Array(xs) = w else {
                return Err(field_err(
                    file,
                    &here,
                    format!("a configuration (array of numbers), found {}", kind(w)),
                ));
            };
            if xs.len() != joints.len() {
                return Err(field_err(
                    file,
                    &here,
                    format!(
                        "{} joint values (one per entry of `joints`), found {}",
                        joints.len(),
                        xs.len()
                    ),
                ));
            }
            let mut q = Vec::with_capacity(xs.len());
            for (j, x) in xs.iter().enumerate() {
                match x.as_f64() {
                    Some(v) if v.is_finite() && v.abs() <= max_abs => q.push(v),
                    _ => {
                        return Err(field_err(
                            file,
                            &format!("{here}[{j}]"),
                            format!(
                                "a finite joint value of magnitude at most {max_abs}, found {x}"
                            ),
                        ))
                    }
                }
            }
            waypoints.push(q);
        }
        segments.push(FileSegment {
            foliation: foliation.to_owned(),
            co_parameter: co as usize,
            constraint,
            waypoints,
        });
    }
    Ok(SolutionFile {
        file: file.to_owned(),
        robot: text_field("robot")?,
        task: text_field("task")?,
        seed,
        planner: text_field("planner")?,
        trial,
        joints,
        segments,
    })
}

impl SolutionFile {
    /// The segments matched to `problem`: the file's joints must be the problem's (same names,
    /// same order), each manifold a foliation of the problem with a co-parameter in range.
    ///
    /// # Errors
    /// [`SolutionError::Field`] naming the field, what was expected and what the problem has.
    pub fn segments(&self, problem: &Problem) -> Result<Vec<Segment>, SolutionError> {
        if self.joints != problem.joints {
            return Err(field_err(
                &self.file,
                "joints",
                format!(
                    "the joints of the {} problem of `{}`, {:?}; found {:?} (give the --robot and \
                     --task the plan was made with)",
                    problem.robot, problem.task, problem.joints, self.joints
                ),
            ));
        }
        self.segments
            .iter()
            .enumerate()
            .map(|(i, seg)| {
                let (name, co) = (&seg.foliation, &seg.co_parameter);
                let Some(f) = problem.foliations.iter().position(|f| &f.name == name) else {
                    return Err(field_err(
                        &self.file,
                        &format!("segments[{i}].manifold.foliation"),
                        format!(
                            "a foliation of task `{}` ({}), found `{name}`",
                            problem.task,
                            problem
                                .foliations
                                .iter()
                                .map(|f| f.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                };
                let n = problem.foliations[f].len();
                if *co >= n {
                    return Err(field_err(
                        &self.file,
                        &format!("segments[{i}].manifold.co_parameter"),
                        format!("an index below {n} (foliation `{name}` has {n}), found {co}"),
                    ));
                }
                Ok(Segment {
                    manifold: ManifoldId {
                        foliation: FoliationId(f),
                        co_parameter: *co,
                    },
                    constraint: seg.constraint.clone(),
                    waypoints: seg.waypoints.clone(),
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_solution("plan.json", text)
            .expect_err("refused")
            .to_string()
    }

    #[test]
    fn hostile_solution_files_are_refused_naming_the_field() {
        let ok = r#"{"robot":"fetch","task":"slide_cup","seed":0,"joints":["a","b"],
            "segments":[{"manifold":{"foliation":"f","co_parameter":1},"constraint":null,
            "waypoints":[[0,1],[0.5,1]]}]}"#;
        let s = parse_solution("plan.json", ok).expect("a valid file");
        assert_eq!(s.segments.len(), 1);
        assert_eq!(s.segments[0].waypoints[1], vec![0.5, 1.0]);
        assert_eq!(s.robot.as_deref(), Some("fetch"));
        let e = err(&ok.replace("[0.5,1]", "[0.5]"));
        assert!(
            e.contains("`segments[0].waypoints[1]`") && e.contains("2 joint values"),
            "{e}"
        );
        let e = err(&ok.replace("[0.5,1]", "[0.5,1e300]"));
        assert!(e.contains("`segments[0].waypoints[1][1]`"), "{e}");
        let e = err(&ok.replace("[0.5,1]", "[0.5,\"x\"]"));
        assert!(e.contains("finite joint value"), "{e}");
        let e = err(&ok.replace("\"co_parameter\":1", "\"co_parameter\":-1"));
        assert!(e.contains("`segments[0].manifold.co_parameter`"), "{e}");
        let e = err(&ok.replace("\"segments\":[{", "\"segments\":[],\"x\":[{"));
        assert!(e.contains("at least one segment"), "{e}");
        let e = err(r#"{"joints":["a"]}"#);
        assert!(e.contains("`segments`"), "{e}");
        let e = err("[1, 2]");
        assert!(
            e.starts_with("plan.json: `(file)`: expected a JSON object"),
            "{e}"
        );
        let e = err("{");
        assert!(e.contains("(file)"), "{e}");
    }
}
