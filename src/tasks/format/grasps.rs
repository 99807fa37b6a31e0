//! `[grasps.NAME]`: the named grasp sets, each made by one generator (the set's own keys) or by a
//! `[[grasps.NAME.generators]]` list, and the checks that drop grasps the gripper cannot make.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::fields::{exact, Ctx};
use crate::limits;
use crate::tasks::TaskError;

/// One azimuth interval `[low, high]` or a list of them.
#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum RawAzimuth {
    One(Vec<f64>),
    Many(Vec<Vec<f64>>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGrasps {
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
    /// gripper's opening range ([`crate::tasks::Gripper`]). Default false.
    pub check_opening: bool,
    /// Drop grasps that put the palm (the links no planning-group joint moves relative to the
    /// end effector, other than the fingers; [`crate::tasks::Gripper`]) into the object. Default
    /// false.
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

/// Reads the `[grasps.NAME]` sets.
pub(super) fn grasp_sets(
    c: &Ctx<'_>,
    raw: &BTreeMap<String, RawGrasps>,
) -> Result<BTreeMap<String, GraspSpec>, TaskError> {
    let mut grasp_sets = BTreeMap::new();
    for (name, g) in raw {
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
    Ok(grasp_sets)
}

impl Ctx<'_> {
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
}
