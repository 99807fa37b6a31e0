//! `[[intersection]]`: grasp/release between a placement and a grasp foliation, and handovers
//! between two grasp foliations of the same grasp set at given object poses.

use nalgebra::Isometry3;
use serde::Deserialize;

use super::fields::{exact, Ctx, RawPose};
use super::foliations::{self, FoliationSpec};
use crate::foliation::FoliationKind;
use crate::limits;
use crate::tasks::TaskError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawIntersection {
    #[serde(default, deserialize_with = "exact")]
    between: Option<[String; 2]>,
    attempts: Option<usize>,
    #[serde(default)]
    object_poses: Vec<RawPose>,
}

/// `attempts` of an `[[intersection]]` entry that does not give it.
pub const DEFAULT_INTERSECTION_ATTEMPTS: usize = 2000;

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

/// Reads the `[[intersection]]` entries between the task's `foliations`.
pub(super) fn intersections(
    c: &Ctx<'_>,
    raw: &[RawIntersection],
    foliations: &[FoliationSpec],
) -> Result<Vec<IntersectionSpec>, TaskError> {
    let find = |field: &str, name: &str| foliations::find(c, foliations, field, name);
    let mut intersections = Vec::new();
    for (i, x) in raw.iter().enumerate() {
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
            x.attempts.unwrap_or(DEFAULT_INTERSECTION_ATTEMPTS),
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
    Ok(intersections)
}
