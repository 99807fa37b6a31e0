//! `[[foliation]]`: placement foliations (their `placements` are read in [`super::placements`])
//! and grasp foliations (a grasp set, the reference pose, and the tolerances or the cone that
//! constrain the held object).

use std::collections::BTreeMap;

use nalgebra::Isometry3;
use serde::Deserialize;

use super::fields::{exact, Ctx, RawPose};
use super::grasps::GraspSpec;
use super::placements::RawPlacement;
use crate::foliation::{Cone, FoliationKind, PoseTolerance};
use crate::motion::{FREE_ORIENTATION_AT, FREE_POSITION_AT};
use crate::tasks::TaskError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFoliation {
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

/// Reads the `[[foliation]]` entries, in file order; `grasp_sets` are the task's grasp sets.
pub(super) fn foliations(
    c: &Ctx<'_>,
    raw: &[RawFoliation],
    grasp_sets: &BTreeMap<String, GraspSpec>,
) -> Result<Vec<FoliationSpec>, TaskError> {
    let mut foliations: Vec<FoliationSpec> = Vec::new();
    for (i, f) in raw.iter().enumerate() {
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
                    return Err(c.missing(format!("{field}.placements"), "at least one placement"));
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
    Ok(foliations)
}

/// The index of the foliation named `name`; `field` is where the name was read.
pub(super) fn find(
    c: &Ctx<'_>,
    foliations: &[FoliationSpec],
    field: &str,
    name: &str,
) -> Result<usize, TaskError> {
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
}

impl Ctx<'_> {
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
}
