//! The task file format (TOML, the same conventions as scene files): what a task's foliations,
//! co-parameters, intersections and start/goal sets are. `data/tasks/README.md` documents it with
//! a complete example; a user writes a new task without touching Rust.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::TaskError;
use crate::foliation::{Cone, FoliationKind, PoseTolerance};
use crate::limits::{self, at_most, LimitError};
use crate::motion::{FREE_ORIENTATION_AT, FREE_POSITION_AT};

/// Deserializes an optional array of exactly `N` values: serde's fixed-size arrays ignore extra
/// values (`position = [x, y, z, 5]` would load), so read a list and check its length.
fn exact<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    exact_required(d).map(Some)
}

/// [`exact`] for a required array.
fn exact_required<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v: Vec<T> = Vec::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| serde::de::Error::invalid_length(n, &format!("exactly {N} values").as_str()))
}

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

/// One azimuth interval `[low, high]` or a list of them.
#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum RawAzimuth {
    One(Vec<f64>),
    Many(Vec<Vec<f64>>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrasps {
    generator: Option<String>,
    count: Option<usize>,
    shape: Option<String>,
    azimuth: Option<RawAzimuth>,
    #[serde(default, deserialize_with = "exact")]
    height: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "exact")]
    tilt: Option<[f64; 2]>,
    depth: Option<f64>,
    flip: Option<bool>,
    /// Several generators: each entry a table of the keys above (the set's own keys are defaults).
    generators: Option<Vec<RawGenerator>>,
    check_opening: Option<bool>,
    check_palm: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGenerator {
    generator: Option<String>,
    count: Option<usize>,
    shape: Option<String>,
    azimuth: Option<RawAzimuth>,
    #[serde(default, deserialize_with = "exact")]
    height: Option<[f64; 2]>,
    #[serde(default, deserialize_with = "exact")]
    tilt: Option<[f64; 2]>,
    depth: Option<f64>,
    flip: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPose {
    #[serde(default, deserialize_with = "exact")]
    position: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact")]
    rpy: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlacement {
    #[serde(default, deserialize_with = "exact")]
    position: Option<[f64; 3]>,
    yaw: Option<f64>,
    #[serde(default, deserialize_with = "exact")]
    rpy: Option<[f64; 3]>,
    grid: Option<RawGrid>,
    #[serde(default, deserialize_with = "exact")]
    yaw_range: Option<[f64; 3]>,
    line: Option<RawLine>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    #[serde(deserialize_with = "exact_required")]
    x: [f64; 3],
    #[serde(deserialize_with = "exact_required")]
    y: [f64; 3],
    #[serde(deserialize_with = "exact_required")]
    z: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLine {
    #[serde(deserialize_with = "exact_required")]
    from: [f64; 3],
    #[serde(deserialize_with = "exact_required")]
    to: [f64; 3],
    count: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFoliation {
    name: Option<String>,
    kind: Option<String>,
    #[serde(default)]
    placements: Vec<RawPlacement>,
    grasps: Option<String>,
    reference: Option<RawPose>,
    #[serde(default, deserialize_with = "exact")]
    position_tolerance: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "exact")]
    orientation_tolerance: Option<[f64; 3]>,
    tilt_tolerance: Option<f64>,
    yaw_tolerance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntersection {
    #[serde(default, deserialize_with = "exact")]
    between: Option<[String; 2]>,
    attempts: Option<usize>,
    #[serde(default)]
    object_poses: Vec<RawPose>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStartGoal {
    foliation: Option<String>,
    start: Option<RawEnd>,
    goal: Option<RawEnd>,
    pairs: Option<usize>,
}

/// A start or goal set: placement indices of `[start_goal].foliation`, or a table naming its own
/// placement foliation.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawEnd {
    Indices(Vec<usize>),
    Set(RawEndSet),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEndSet {
    foliation: Option<String>,
    placements: Option<Vec<usize>>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawGeneration {
    ik_restarts: Option<u32>,
    approach: Option<f64>,
}

/// One grasp pattern of a set: how grasps (gripper poses in the object frame, gripper x =
/// approach axis, y = closing axis) are sampled on one of the object's shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorSpec {
    /// `around`: approaching the shape's z axis from the side; `top`: along −z from above.
    pub generator: GraspGenerator,
    /// Number of grasps.
    pub count: usize,
    /// Name of the object shape grasped ("" = the first shape).
    pub shape: String,
    /// Azimuth intervals of the approach about the shape's z axis (rad); one is drawn with
    /// probability proportional to its length (or uniformly when all are single angles).
    pub azimuth: Vec<[f64; 2]>,
    /// Height range of the grasp point along the shape's z axis, from its centre (m).
    pub height: [f64; 2],
    /// Elevation range of the approach: 0 = horizontal, > 0 = from above (rad; `around` only).
    pub tilt: [f64; 2],
    /// Offset of the grasp point back along the approach axis from the shape's axis (m).
    pub depth: f64,
    /// Also generate each grasp turned by π about its approach axis.
    pub flip: bool,
}

/// A named grasp set: its generators' grasps in order (the set's grasp indices), and the checks
/// that drop grasps the gripper cannot make.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSpec {
    /// The generators, in file order; at least one.
    pub generators: Vec<GeneratorSpec>,
    /// Drop grasps whose object is wider (or narrower) along the closing axis than the
    /// gripper's opening range ([`super::Gripper`]). Default false.
    pub check_opening: bool,
    /// Drop grasps that put the palm (the links no planning-group joint moves relative to the
    /// end effector, other than the fingers; [`super::Gripper`]) into the object. Default false.
    pub check_palm: bool,
}

impl GraspSpec {
    /// Number of grasps the set generates (before any check drops one).
    pub fn count(&self) -> usize {
        self.generators.iter().map(|g| g.count).sum()
    }
}

/// Grasp sampling patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspGenerator {
    /// Side grasps around the shape's z axis.
    Around,
    /// Top grasps along the shape's −z axis.
    Top,
}

/// One foliation of a task file.
#[derive(Debug, Clone, PartialEq)]
pub struct FoliationSpec {
    /// Name.
    pub name: String,
    /// Placement or grasp.
    pub kind: FoliationKind,
    /// Placement foliations: object poses in the root frame.
    pub placements: Vec<Isometry3<f64>>,
    /// Grasp foliations: the grasp set they use.
    pub grasps: String,
    /// Grasp foliations: the constraint on the held object.
    pub tolerance: Option<PoseTolerance>,
}

/// One `[[intersection]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub enum IntersectionSpec {
    /// Grasp/release between a placement and a grasp foliation, at every placement inside the
    /// grasp foliation's constraint.
    PlacementGrasp {
        /// Placement foliation index.
        placement: usize,
        /// Grasp foliation index.
        grasp: usize,
        /// (placement, grasp) pairs tried.
        attempts: usize,
    },
    /// Handover between two grasp foliations with the same grasp, at given object poses.
    GraspGrasp {
        /// First grasp foliation.
        a: usize,
        /// Second grasp foliation.
        b: usize,
        /// Object poses inside both constraints.
        object_poses: Vec<Isometry3<f64>>,
        /// (pose, grasp) pairs tried.
        attempts: usize,
    },
}

/// Where starts (or goals) may be: placements of one placement foliation.
#[derive(Debug, Clone, PartialEq)]
pub struct EndSetSpec {
    /// The placement foliation.
    pub foliation: usize,
    /// Its placement indices (file order) the start or goal may use.
    pub placements: Vec<usize>,
}

/// The start/goal rule: pairs of a start placement and a different goal placement, each set in
/// its own placement foliation (the same one in the short form).
#[derive(Debug, Clone, PartialEq)]
pub struct StartGoalSpec {
    /// Where a start may be.
    pub start: EndSetSpec,
    /// Where a goal may be.
    pub goal: EndSetSpec,
    /// Number of pairs (trials).
    pub pairs: usize,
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

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, message: impl Into<String>) -> TaskError {
        TaskError::Field {
            file: self.file.to_owned(),
            field: field.into(),
            message: message.into(),
        }
    }

    fn missing(&self, field: impl Into<String>, expected: &str) -> TaskError {
        self.err(field, format!("missing (expected {expected})"))
    }

    fn finite(&self, field: &str, v: &[f64]) -> Result<(), TaskError> {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(self.err(field, format!("expected finite numbers, found {x}")));
        }
        if let Some(x) = v.iter().find(|x| x.abs() > limits::MAX_ABS_COORDINATE) {
            return Err(LimitError::new(
                self.file,
                field,
                limits::number(*x),
                format!("magnitude at most {}", limits::MAX_ABS_COORDINATE),
            )
            .into());
        }
        Ok(())
    }

    fn limit<T: PartialOrd + std::fmt::Display>(
        &self,
        field: &str,
        value: T,
        max: T,
    ) -> Result<T, TaskError> {
        Ok(at_most(self.file, field, value, max)?)
    }

    /// The `count` of a `[from, to, count]` triple: a positive integer, at most `room` (checked
    /// on the float, before any cast or allocation).
    fn steps(&self, field: &str, n: f64, room: usize) -> Result<usize, TaskError> {
        if n.is_nan() || n < 1.0 || n.fract() != 0.0 {
            return Err(self.err(
                field,
                format!("expected [from, to, count] with count a positive integer, found {n}"),
            ));
        }
        if n > room as f64 {
            return Err(LimitError::new(
                self.file,
                field,
                n,
                format!(
                    "at most {} placements per foliation, {room} left",
                    limits::MAX_CO_PARAMETERS
                ),
            )
            .into());
        }
        Ok(n as usize)
    }

    fn pose(&self, field: &str, p: &RawPose) -> Result<Isometry3<f64>, TaskError> {
        let t = p
            .position
            .ok_or_else(|| self.missing(format!("{field}.position"), "[x, y, z]"))?;
        let r = p.rpy.unwrap_or([0.0; 3]);
        self.finite(field, &t)?;
        self.finite(field, &r)?;
        Ok(Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
        ))
    }

    fn range(
        &self,
        field: &str,
        v: Option<[f64; 2]>,
        default: [f64; 2],
    ) -> Result<[f64; 2], TaskError> {
        let v = v.unwrap_or(default);
        self.finite(field, &v)?;
        if v[0] > v[1] {
            return Err(self.err(field, "expected [low, high] with low <= high"));
        }
        Ok(v)
    }

    fn tolerance(
        &self,
        field: &str,
        v: Option<[f64; 3]>,
        free_at: f64,
    ) -> Result<[Option<f64>; 3], TaskError> {
        let v = v.ok_or_else(|| self.missing(field, "[tx, ty, tz] (use inf for a free axis)"))?;
        let mut out = [None; 3];
        for (i, t) in v.iter().enumerate() {
            if t.is_nan() || *t < 0.0 {
                return Err(self.err(
                    format!("{field}[{i}]"),
                    format!("expected a tolerance >= 0 or inf, got {t}"),
                ));
            }
            out[i] = (*t < free_at).then_some(*t);
        }
        Ok(out)
    }

    /// One generator of grasp set `set` from its own entry `entry` (keys missing there fall back
    /// to the set's), or from the set's keys alone.
    fn generator(
        &self,
        field: &str,
        set: &RawGrasps,
        entry: Option<&RawGenerator>,
    ) -> Result<GeneratorSpec, TaskError> {
        let kind = match entry {
            Some(e) => e.generator.clone(),
            None => set.generator.clone(),
        };
        let kind =
            kind.ok_or_else(|| self.missing(format!("{field}.generator"), "around or top"))?;
        let generator = match kind.as_str() {
            "around" => GraspGenerator::Around,
            "top" => GraspGenerator::Top,
            other => {
                return Err(self.err(
                    format!("{field}.generator"),
                    format!("`{other}` is not a generator (expected around or top)"),
                ))
            }
        };
        let count = match entry {
            Some(e) => e.count,
            None => set.count,
        }
        .ok_or_else(|| self.missing(format!("{field}.count"), "the number of grasps"))?;
        if count == 0 {
            return Err(self.err(format!("{field}.count"), "expected at least one grasp"));
        }
        self.limit(&format!("{field}.count"), count, limits::MAX_GRASPS)?;
        let depth = entry.and_then(|e| e.depth).or(set.depth).unwrap_or(0.0);
        self.finite(&format!("{field}.depth"), &[depth])?;
        let azimuth = entry
            .and_then(|e| e.azimuth.clone())
            .or_else(|| set.azimuth.clone());
        Ok(GeneratorSpec {
            generator,
            count,
            shape: entry
                .and_then(|e| e.shape.clone())
                .or_else(|| set.shape.clone())
                .unwrap_or_default(),
            azimuth: self.azimuth(&format!("{field}.azimuth"), azimuth)?,
            height: self.range(
                &format!("{field}.height"),
                entry.and_then(|e| e.height).or(set.height),
                [0.0, 0.0],
            )?,
            tilt: self.range(
                &format!("{field}.tilt"),
                entry.and_then(|e| e.tilt).or(set.tilt),
                [0.0, 0.0],
            )?,
            depth,
            flip: entry.and_then(|e| e.flip).or(set.flip).unwrap_or(false),
        })
    }

    /// Azimuth intervals: `[low, high]` or `[[low, high], ...]` (default the full turn).
    fn azimuth(&self, field: &str, v: Option<RawAzimuth>) -> Result<Vec<[f64; 2]>, TaskError> {
        let list = match v {
            None => return Ok(vec![[0.0, std::f64::consts::TAU]]),
            Some(RawAzimuth::One(v)) => vec![v],
            Some(RawAzimuth::Many(v)) => v,
        };
        if list.is_empty() {
            return Err(self.err(field, "expected [low, high] or a list of them"));
        }
        self.limit(field, list.len(), limits::MAX_GRASPS)?;
        list.iter()
            .enumerate()
            .map(|(k, v)| {
                let at = format!("{field}[{k}]");
                let pair: [f64; 2] = v.as_slice().try_into().map_err(|_| {
                    self.err(
                        &at,
                        format!("expected [low, high], found {} values", v.len()),
                    )
                })?;
                self.range(&at, Some(pair), [0.0, 0.0])
            })
            .collect()
    }

    /// The cone of a grasp foliation: `tilt_tolerance` (rad, >= 0; `inf` or >= pi free) and an
    /// optional `yaw_tolerance`, which needs a tilt tolerance.
    fn cone(
        &self,
        field: &str,
        tilt: Option<f64>,
        yaw: Option<f64>,
    ) -> Result<Option<Cone>, TaskError> {
        let angle = |name: &str, v: f64| -> Result<Option<f64>, TaskError> {
            if v.is_nan() || v < 0.0 {
                return Err(self.err(
                    format!("{field}.{name}"),
                    format!("expected an angle >= 0 (rad) or inf, got {v}"),
                ));
            }
            Ok((v < FREE_ORIENTATION_AT).then_some(v))
        };
        match (tilt, yaw) {
            (None, None) => Ok(None),
            (None, Some(_)) => Err(self.err(
                format!("{field}.yaw_tolerance"),
                "a yaw tolerance bounds the yaw of a cone: give `tilt_tolerance` too (inf \
                 leaves the tilt free)",
            )),
            (Some(t), y) => {
                let tilt = angle("tilt_tolerance", t)?.unwrap_or(FREE_ORIENTATION_AT);
                let yaw = match y {
                    Some(v) => angle("yaw_tolerance", v)?,
                    None => None,
                };
                Ok(Some(Cone { tilt, yaw }))
            }
        }
    }

    fn placements(
        &self,
        field: &str,
        list: &[RawPlacement],
    ) -> Result<Vec<Isometry3<f64>>, TaskError> {
        let mut out = Vec::new();
        for (i, p) in list.iter().enumerate() {
            let f = format!("{field}[{i}]");
            let rot = |yaw: f64| -> Result<UnitQuaternion<f64>, TaskError> {
                match (p.rpy, p.yaw) {
                    (Some(_), Some(_)) => Err(self.err(&f, "give either `yaw` or `rpy`, not both")),
                    (Some(r), None) => {
                        self.finite(&f, &r)?;
                        Ok(UnitQuaternion::from_euler_angles(r[0], r[1], r[2]))
                    }
                    (None, y) => Ok(UnitQuaternion::from_euler_angles(
                        0.0,
                        0.0,
                        y.unwrap_or(yaw),
                    )),
                }
            };
            let count = [p.grid.is_some(), p.yaw_range.is_some(), p.line.is_some()]
                .iter()
                .filter(|b| **b)
                .count();
            if count > 1 {
                return Err(self.err(
                    &f,
                    "give one of `grid`, `yaw_range`, `line` (or a single `position`)",
                ));
            }
            let at = |t: Vector3<f64>, r: UnitQuaternion<f64>| {
                Isometry3::from_parts(Translation3::from(t), r)
            };
            let room = limits::MAX_CO_PARAMETERS.saturating_sub(out.len());
            if room == 0 {
                return Err(LimitError::new(
                    self.file,
                    &f,
                    "another placement",
                    format!(
                        "at most {} placements per foliation",
                        limits::MAX_CO_PARAMETERS
                    ),
                )
                .into());
            }
            if let Some(g) = &p.grid {
                self.finite(&f, &[g.x[0], g.x[1], g.y[0], g.y[1], g.z[0], g.z[1]])?;
                let cells = g.x[2] * g.y[2] * g.z[2];
                if cells > room as f64 {
                    return Err(LimitError::new(
                        self.file,
                        format!("{f}.grid"),
                        format!("{cells} cells"),
                        format!(
                            "at most {} placements per foliation, {room} left",
                            limits::MAX_CO_PARAMETERS
                        ),
                    )
                    .into());
                }
                let axis = |a: [f64; 3], name: &str| -> Result<Vec<f64>, TaskError> {
                    let n = self.steps(&format!("{f}.grid.{name}"), a[2], room)?;
                    Ok((0..n)
                        .map(|k| {
                            if n == 1 {
                                a[0]
                            } else {
                                a[0] + (a[1] - a[0]) * k as f64 / (n - 1) as f64
                            }
                        })
                        .collect())
                };
                let r = rot(0.0)?;
                for x in axis(g.x, "x")? {
                    for y in axis(g.y, "y")? {
                        for z in axis(g.z, "z")? {
                            out.push(at(Vector3::new(x, y, z), r));
                        }
                    }
                }
            } else if let Some(yr) = p.yaw_range {
                let t = p.position.ok_or_else(|| {
                    self.missing(format!("{f}.position"), "[x, y, z] for a yaw_range")
                })?;
                self.finite(&f, &t)?;
                self.finite(&f, &yr[..2])?;
                let n = self.steps(&format!("{f}.yaw_range"), yr[2], room)?;
                for k in 0..n {
                    let yaw = if n == 1 {
                        yr[0]
                    } else {
                        yr[0] + (yr[1] - yr[0]) * k as f64 / (n - 1) as f64
                    };
                    out.push(at(
                        Vector3::from(t),
                        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
                    ));
                }
            } else if let Some(l) = &p.line {
                self.finite(&f, &[l.from, l.to].concat())?;
                if l.count == 0 {
                    return Err(self.err(format!("{f}.line.count"), "expected a positive count"));
                }
                self.limit(&format!("{f}.line.count"), l.count, room)?;
                let r = rot(0.0)?;
                for k in 0..l.count {
                    let s = if l.count == 1 {
                        0.0
                    } else {
                        k as f64 / (l.count - 1) as f64
                    };
                    out.push(at(
                        Vector3::from(l.from) * (1.0 - s) + Vector3::from(l.to) * s,
                        r,
                    ));
                }
            } else {
                let t = p
                    .position
                    .ok_or_else(|| self.missing(format!("{f}.position"), "[x, y, z]"))?;
                self.finite(&f, &t)?;
                out.push(at(Vector3::from(t), rot(0.0)?));
            }
        }
        Ok(out)
    }
}

/// Merges a `[robot.NAME]` section into the task: tables key by key, an array of tables element
/// by element (the section's i-th entry into the task's i-th; it may have fewer, not more),
/// anything else replaced.
fn merge_override(base: &mut toml::Value, over: &toml::Value, at: &str) -> Result<(), String> {
    use toml::Value;
    match (base, over) {
        (Value::Table(b), Value::Table(o)) => {
            for (k, v) in o {
                let here = format!("{at}.{k}");
                match b.get_mut(k) {
                    Some(bv) => merge_override(bv, v, &here)?,
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
            Ok(())
        }
        (Value::Array(b), Value::Array(o))
            if !o.is_empty() && o.iter().all(Value::is_table) && b.iter().all(Value::is_table) =>
        {
            if o.len() > b.len() {
                return Err(format!(
                    "`{at}` has {} entries, the task {} (expected at most as many: entry i overrides the task's i-th)",
                    o.len(),
                    b.len()
                ));
            }
            for (i, v) in o.iter().enumerate() {
                merge_override(&mut b[i], v, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
        (b, o) => {
            *b = o.clone();
            Ok(())
        }
    }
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

        let mut grasp_sets = BTreeMap::new();
        for (name, g) in &raw.grasps {
            let f = format!("grasps.{name}");
            let generators = match &g.generators {
                None => vec![c.generator(&f, g, None)?],
                Some(list) => {
                    if g.generator.is_some() || g.count.is_some() {
                        return Err(c.err(
                            &f,
                            "give either `generator` and `count`, or a `generators` list",
                        ));
                    }
                    if list.is_empty() {
                        return Err(c.missing(
                            format!("{f}.generators"),
                            "at least one [[grasps.NAME.generators]] entry",
                        ));
                    }
                    c.limit(&format!("{f}.generators"), list.len(), limits::MAX_GRASPS)?;
                    list.iter()
                        .enumerate()
                        .map(|(k, e)| c.generator(&format!("{f}.generators[{k}]"), g, Some(e)))
                        .collect::<Result<Vec<_>, _>>()?
                }
            };
            let spec = GraspSpec {
                generators,
                check_opening: g.check_opening.unwrap_or(false),
                check_palm: g.check_palm.unwrap_or(false),
            };
            c.limit(&format!("{f}.count"), spec.count(), limits::MAX_GRASPS)?;
            grasp_sets.insert(name.clone(), spec);
        }

        if raw.foliation.is_empty() {
            return Err(c.missing("foliation", "at least one [[foliation]]"));
        }
        c.limit("foliation", raw.foliation.len(), limits::MAX_FOLIATIONS)?;
        c.limit(
            "intersection",
            raw.intersection.len(),
            limits::MAX_INTERSECTION_ENTRIES,
        )?;
        let mut foliations: Vec<FoliationSpec> = Vec::new();
        for (i, f) in raw.foliation.iter().enumerate() {
            let field = format!("foliation[{i}]");
            let name = f
                .name
                .clone()
                .ok_or_else(|| c.missing(format!("{field}.name"), "a name"))?;
            if foliations.iter().any(|x| x.name == name) {
                return Err(c.err(format!("{field}.name"), format!("`{name}` is used twice")));
            }
            let kind = match f.kind.as_deref() {
                Some("placement") => FoliationKind::Placement,
                Some("grasp") => FoliationKind::Grasp,
                Some(other) => {
                    return Err(c.err(
                        format!("{field}.kind"),
                        format!("`{other}` is not a kind (expected placement or grasp)"),
                    ))
                }
                None => return Err(c.missing(format!("{field}.kind"), "placement or grasp")),
            };
            let spec = match kind {
                FoliationKind::Custom => {
                    return Err(c.err(
                        format!("{field}.kind"),
                        "custom foliations are built through the C ABI, not in task files",
                    ))
                }
                FoliationKind::Placement => {
                    if f.grasps.is_some()
                        || f.reference.is_some()
                        || f.position_tolerance.is_some()
                        || f.orientation_tolerance.is_some()
                        || f.tilt_tolerance.is_some()
                        || f.yaw_tolerance.is_some()
                    {
                        return Err(c.err(&field, "a placement foliation takes only `placements`"));
                    }
                    let placements = c.placements(&format!("{field}.placements"), &f.placements)?;
                    if placements.is_empty() {
                        return Err(
                            c.missing(format!("{field}.placements"), "at least one placement")
                        );
                    }
                    FoliationSpec {
                        name,
                        kind,
                        placements,
                        grasps: String::new(),
                        tolerance: None,
                    }
                }
                FoliationKind::Grasp => {
                    if !f.placements.is_empty() {
                        return Err(c.err(
                            format!("{field}.placements"),
                            "a grasp foliation has grasps, not placements",
                        ));
                    }
                    let grasps = f.grasps.clone().ok_or_else(|| {
                        c.missing(format!("{field}.grasps"), "the name of a [grasps.NAME] set")
                    })?;
                    if !grasp_sets.contains_key(&grasps) {
                        return Err(c.err(
                            format!("{field}.grasps"),
                            format!("`{grasps}` is not a [grasps.NAME] set"),
                        ));
                    }
                    let reference = c.pose(
                        &format!("{field}.reference"),
                        f.reference.as_ref().ok_or_else(|| {
                            c.missing(
                                format!("{field}.reference"),
                                "{ position = [..], rpy = [..] }",
                            )
                        })?,
                    )?;
                    let cone = c.cone(&field, f.tilt_tolerance, f.yaw_tolerance)?;
                    if cone.is_some() && f.orientation_tolerance.is_some() {
                        return Err(c.err(
                            format!("{field}.orientation_tolerance"),
                            "a cone (`tilt_tolerance`) bounds the orientation on its own: give \
                             either `orientation_tolerance` or `tilt_tolerance`",
                        ));
                    }
                    let tolerance = PoseTolerance {
                        reference,
                        position: c.tolerance(
                            &format!("{field}.position_tolerance"),
                            f.position_tolerance,
                            FREE_POSITION_AT,
                        )?,
                        orientation: match cone {
                            Some(_) => [None; 3],
                            None => c.tolerance(
                                &format!("{field}.orientation_tolerance"),
                                f.orientation_tolerance,
                                FREE_ORIENTATION_AT,
                            )?,
                        },
                        cone,
                    };
                    FoliationSpec {
                        name,
                        kind,
                        placements: Vec::new(),
                        grasps,
                        tolerance: Some(tolerance),
                    }
                }
            };
            foliations.push(spec);
        }
        let find = |field: &str, name: &str| -> Result<usize, TaskError> {
            foliations
                .iter()
                .position(|f| f.name == name)
                .ok_or_else(|| {
                    let known: Vec<_> = foliations.iter().map(|f| f.name.as_str()).collect();
                    c.err(
                        field,
                        format!(
                            "`{name}` is not a foliation (foliations: {})",
                            known.join(", ")
                        ),
                    )
                })
        };

        let mut intersections = Vec::new();
        for (i, x) in raw.intersection.iter().enumerate() {
            let field = format!("intersection[{i}]");
            let [a, b] = x
                .between
                .clone()
                .ok_or_else(|| c.missing(format!("{field}.between"), "[foliation, foliation]"))?;
            let (ia, ib) = (
                find(&format!("{field}.between[0]"), &a)?,
                find(&format!("{field}.between[1]"), &b)?,
            );
            let attempts = c.limit(
                &format!("{field}.attempts"),
                x.attempts.unwrap_or(2000),
                limits::MAX_INTERSECTION_ATTEMPTS,
            )?;
            if attempts == 0 {
                return Err(c.err(format!("{field}.attempts"), "expected at least 1"));
            }
            c.limit(
                &format!("{field}.object_poses"),
                x.object_poses.len(),
                limits::MAX_OBJECT_POSES,
            )?;
            let (ka, kb) = (foliations[ia].kind, foliations[ib].kind);
            let spec = match (ka, kb) {
                (FoliationKind::Placement, FoliationKind::Placement) => {
                    return Err(c.err(
                        format!("{field}.between"),
                        "two placement foliations cannot intersect (the object rests in both)",
                    ))
                }
                (FoliationKind::Grasp, FoliationKind::Grasp) => {
                    if foliations[ia].grasps != foliations[ib].grasps {
                        return Err(c.err(format!("{field}.between"), "grasp foliations hand over with the same grasp: they must use the same [grasps] set"));
                    }
                    if x.object_poses.is_empty() {
                        return Err(c.missing(
                            format!("{field}.object_poses"),
                            "object poses inside both constraints",
                        ));
                    }
                    let poses = x
                        .object_poses
                        .iter()
                        .enumerate()
                        .map(|(k, p)| c.pose(&format!("{field}.object_poses[{k}]"), p))
                        .collect::<Result<Vec<_>, _>>()?;
                    for (k, p) in poses.iter().enumerate() {
                        for f in [ia, ib] {
                            let v = foliations[f]
                                .tolerance
                                .as_ref()
                                .map_or(0.0, |t| t.excess(p));
                            if v > 1e-9 {
                                return Err(c.err(
                                    format!("{field}.object_poses[{k}]"),
                                    format!(
                                        "outside the constraint of `{}` by {v:.4}",
                                        foliations[f].name
                                    ),
                                ));
                            }
                        }
                    }
                    IntersectionSpec::GraspGrasp {
                        a: ia,
                        b: ib,
                        object_poses: poses,
                        attempts,
                    }
                }
                _ => {
                    if !x.object_poses.is_empty() {
                        return Err(c.err(
                            format!("{field}.object_poses"),
                            "placement/grasp intersections happen at the placements",
                        ));
                    }
                    let (p, g) = if ka == FoliationKind::Placement {
                        (ia, ib)
                    } else {
                        (ib, ia)
                    };
                    IntersectionSpec::PlacementGrasp {
                        placement: p,
                        grasp: g,
                        attempts,
                    }
                }
            };
            intersections.push(spec);
        }

        let sg = raw.start_goal.ok_or_else(|| {
            c.missing(
                "start_goal",
                "[start_goal] with foliation, start, goal, pairs",
            )
        })?;
        let default_foliation = sg.foliation.clone();
        let end = |which: &str, v: Option<RawEnd>| -> Result<EndSetSpec, TaskError> {
            let field = format!("start_goal.{which}");
            let (name, name_field, list, list_field) = match v {
                Some(RawEnd::Set(s)) => (
                    s.foliation.or_else(|| default_foliation.clone()),
                    format!("{field}.foliation"),
                    s.placements,
                    format!("{field}.placements"),
                ),
                Some(RawEnd::Indices(v)) => (
                    default_foliation.clone(),
                    "start_goal.foliation".to_owned(),
                    Some(v),
                    field.clone(),
                ),
                None => (
                    default_foliation.clone(),
                    "start_goal.foliation".to_owned(),
                    None,
                    field.clone(),
                ),
            };
            let name =
                name.ok_or_else(|| c.missing(&name_field, "the name of a placement foliation"))?;
            let fi = find(&name_field, &name)?;
            if foliations[fi].kind != FoliationKind::Placement {
                return Err(c.err(
                    &name_field,
                    format!("`{name}` is not a placement foliation"),
                ));
            }
            let n = foliations[fi].placements.len();
            let v = list.unwrap_or_else(|| (0..n).collect());
            if v.is_empty() {
                return Err(c.err(&list_field, "expected at least one placement index"));
            }
            c.limit(&list_field, v.len(), limits::MAX_CO_PARAMETERS)?;
            if let Some(bad) = v.iter().find(|i| **i >= n) {
                return Err(c.err(
                    &list_field,
                    format!("placement {bad} does not exist (`{name}` has {n})"),
                ));
            }
            Ok(EndSetSpec {
                foliation: fi,
                placements: v,
            })
        };
        let start = end("start", sg.start)?;
        let goal = end("goal", sg.goal)?;
        if start.placements.len() == 1 && goal == start {
            return Err(c.err("start_goal.goal", "start and goal must be able to differ"));
        }
        let pairs = c.limit(
            "start_goal.pairs",
            sg.pairs.unwrap_or(50),
            limits::MAX_PAIRS,
        )?;
        if pairs == 0 {
            return Err(c.err("start_goal.pairs", "expected at least 1"));
        }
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
            start_goal: StartGoalSpec { start, goal, pairs },
            ik_restarts,
            approach,
        })
    }
}
