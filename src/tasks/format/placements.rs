//! The `placements` of a placement foliation: single poses, grids, yaw ranges and lines, at most
//! `limits::MAX_CO_PARAMETERS` of them in all.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::fields::{exact, exact_required, Ctx};
use crate::limits::{self, LimitError};
use crate::tasks::TaskError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlacement {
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

impl Ctx<'_> {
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

    pub(super) fn placements(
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
