//! The pose constraint of a grasp manifold, defined once (paper Sec. III-A; `docs/cli.md`,
//! "Constraint spec"): the held object's pose x(q) = FK(q, link) · object_in_link against a
//! reference pose, per axis.
//!
//! - errors: e_p = R_refᵀ (p − p_ref) in the reference frame, e_o = the rotation vector of
//!   R_refᵀ R ([`PoseTolerance::errors`]);
//! - classification of each axis by its tolerance t: free, an equality row (F = e), or a
//!   dead-band row (F = 0 inside [−t, t], e ∓ t outside) ([`PoseTolerance::axes`]);
//! - the rows of F for a robot of n joints, with the widest bands turned into inequalities when
//!   there would be n or more rows ([`PoseTolerance::rows`]): this is what the C++ projection
//!   (`cpp/constraint.h`) receives, already classified;
//! - |F|, the excess a state has over the constraint ([`PoseTolerance::excess`]), which problem
//!   generation, the verifier and the tests evaluate;
//! - the cone ([`Cone`]): the tilt θ of the object's z axis from the reference's z axis bounded by
//!   one dead-band row (F = 0 for θ ≤ t, θ − t beyond), whatever the yaw, and optionally the yaw
//!   (the twist about z of the swing-twist split R_refᵀ R = R_swing · R_z(ψ)) by another
//!   ([`PoseTolerance::cone_errors`]).

use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix3, Translation3};

use crate::world::rotation_vector;
use serde::{Deserialize, Serialize};

/// Position tolerances below this (m) are equality rows (paper's reference code).
pub const EQUALITY_BELOW: f64 = 1e-3;
/// Position tolerances at or above this (m) are free (the paper's "infinity").
pub const FREE_POSITION_AT: f64 = 10.0;
/// Orientation tolerances at or above this (rad) are free.
pub const FREE_ORIENTATION_AT: f64 = PI;
/// Number of quantities a constraint can bound ([`PoseTolerance::axes`]): position x, y, z,
/// rotation-vector x, y, z, the cone's tilt and its yaw.
pub const AXES: usize = 8;
/// Axis index of the cone's tilt θ: the angle between the object's and the reference's z axes.
pub const TILT_AXIS: usize = 6;
/// Axis index of the cone's yaw ψ: the twist about the object's z axis (swing-twist split).
pub const YAW_AXIS: usize = 7;

/// A cone on the held object's z axis: the angle θ between it and the reference's z axis stays
/// within `tilt` (rad), exactly and at every yaw (unlike per-axis bounds on the rotation vector,
/// which let a tilt about a diagonal reach √2 times the bound); the yaw ψ about the z axis
/// (twist of the swing-twist split of R_refᵀ R) is free unless `yaw` bounds |ψ|.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cone {
    /// Largest tilt θ (rad); 0 is an equality row, at or above π free.
    pub tilt: f64,
    /// Largest |yaw| ψ (rad); `None` (or at or above π) = free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
}

/// A malformed constraint: the field and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("constraint `{field}`: {message}")]
pub struct ConstraintError {
    /// The offending field, e.g. `position_tolerance[2]`.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

/// How one axis of a constraint is treated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisKind {
    /// No row.
    Free,
    /// Row F = e (target 0).
    Equality,
    /// Dead-zone row: F = 0 inside [-t, t], e ∓ t outside.
    Band(f64),
}

/// One row of F: an axis (0..2 position x, y, z in the reference frame; 3..5 rotation-vector x,
/// y, z; 6 the cone's tilt, 7 its yaw) and its dead band (0 = equality).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The axis, 0..[`AXES`].
    pub axis: usize,
    /// Half-width of the dead band; 0 for an equality row.
    pub band: f64,
}

/// The rows of F and the inequalities |e| ≤ band checked beside them
/// ([`PoseTolerance::rows`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rows {
    /// Rows of F, in axis order.
    pub rows: Vec<Row>,
    /// Bands moved out of F because the manifold would otherwise have no dimension, widest first.
    pub inequalities: Vec<Row>,
}

/// Per-axis tolerances of the held object's pose about a reference pose: position in the
/// reference frame (m), orientation as rotation-vector axes (rad) or as a [`Cone`]; `None` = free.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseTolerance {
    /// Reference pose of the object in the robot's root frame.
    pub reference: Isometry3<f64>,
    /// Position tolerance per axis; `None` = free.
    pub position: [Option<f64>; 3],
    /// Orientation tolerance per axis; `None` = free.
    pub orientation: [Option<f64>; 3],
    /// A cone on the object's z axis (with every orientation axis free); `None` = no cone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cone: Option<Cone>,
}

/// Classifies an angle bound: `None`, NaN or at least [`FREE_ORIENTATION_AT`] free, 0 an
/// equality row, anything between a band.
fn angle_kind(t: Option<f64>) -> AxisKind {
    let o = t.unwrap_or(f64::INFINITY);
    if o.is_nan() || o >= FREE_ORIENTATION_AT {
        AxisKind::Free
    } else if o == 0.0 {
        AxisKind::Equality
    } else {
        AxisKind::Band(o)
    }
}

/// The cone's quantities of a relative rotation R_refᵀ R given as a unit quaternion (w, x, y, z):
/// the tilt θ = 2 atan2(√(x² + y²), √(w² + z²)) ∈ [0, π] (the angle between the z axes) and the
/// yaw ψ = 2 atan2(z, w) ∈ [−π, π] with w ≥ 0 (the twist about z of R = R_swing · R_z(ψ)). The
/// same formulas as `cone_errors` in `cpp/constraint.cpp`.
pub fn tilt_and_yaw(w: f64, x: f64, y: f64, z: f64) -> [f64; 2] {
    let (w, z) = if w < 0.0 { (-w, -z) } else { (w, z) };
    let tilt = 2.0 * (x * x + y * y).sqrt().atan2((w * w + z * z).sqrt());
    let yaw = 2.0 * z.atan2(w);
    [tilt, yaw]
}

impl PoseTolerance {
    /// The six raw errors of an object pose: e_p = R_refᵀ (p − p_ref), then the rotation vector
    /// of R_refᵀ R.
    pub fn errors(&self, object: &Isometry3<f64>) -> [f64; 6] {
        let r_inv = self.reference.rotation.inverse();
        let ep = r_inv * (object.translation.vector - self.reference.translation.vector);
        let eo = rotation_vector(&(r_inv * object.rotation));
        [ep.x, ep.y, ep.z, eo.x, eo.y, eo.z]
    }

    /// The cone's two quantities of an object pose: the tilt θ (rad, ≥ 0) of its z axis from the
    /// reference's and its yaw ψ about it ([`tilt_and_yaw`] of R_refᵀ R).
    pub fn cone_errors(&self, object: &Isometry3<f64>) -> [f64; 2] {
        let q = self.reference.rotation.inverse() * object.rotation;
        tilt_and_yaw(q.w, q.i, q.j, q.k)
    }

    /// The errors of every axis of [`PoseTolerance::axes`]: [`PoseTolerance::errors`], then
    /// [`PoseTolerance::cone_errors`].
    pub fn all_errors(&self, object: &Isometry3<f64>) -> [f64; AXES] {
        let e = self.errors(object);
        let c = self.cone_errors(object);
        [e[0], e[1], e[2], e[3], e[4], e[5], c[0], c[1]]
    }

    /// The classification of the [`AXES`] axes: position x, y, z, rotation x, y, z, the cone's
    /// tilt and yaw. A position tolerance below [`EQUALITY_BELOW`] is an equality row, one at or
    /// above [`FREE_POSITION_AT`] (or `None`) is free, anything between a band; an angle
    /// tolerance (orientation, tilt, yaw) at or above [`FREE_ORIENTATION_AT`] (or `None`) is
    /// free, 0 an equality row, anything between a band.
    pub fn axes(&self) -> [AxisKind; AXES] {
        let mut out = [AxisKind::Free; AXES];
        for a in 0..3 {
            let p = self.position[a].unwrap_or(f64::INFINITY);
            out[a] = if p.is_nan() || p >= FREE_POSITION_AT {
                AxisKind::Free
            } else if p < EQUALITY_BELOW {
                AxisKind::Equality
            } else {
                AxisKind::Band(p)
            };
            out[3 + a] = angle_kind(self.orientation[a]);
        }
        if let Some(c) = &self.cone {
            out[TILT_AXIS] = angle_kind(Some(c.tilt));
            out[YAW_AXIS] = angle_kind(c.yaw);
        }
        out
    }

    /// The rows of F for a robot of `dof` joints: one per constrained axis, except that while
    /// there are `dof` or more, the widest band (the first of equals) becomes an inequality,
    /// until `dof - 1` rows are left or only equality rows are. E.g. turning a lid with the UR5
    /// (6 joints): 5 tight rows and the yaw band give a 1-dimensional manifold within the band.
    pub fn rows(&self, dof: usize) -> Rows {
        let mut rows: Vec<Row> = self
            .axes()
            .iter()
            .enumerate()
            .filter_map(|(axis, kind)| match *kind {
                AxisKind::Free => None,
                AxisKind::Equality => Some(Row { axis, band: 0.0 }),
                AxisKind::Band(t) => Some(Row { axis, band: t }),
            })
            .collect();
        let mut inequalities = Vec::new();
        while rows.len() >= dof {
            let widest = rows.iter().enumerate().fold(
                None,
                |best: Option<(usize, f64)>, (i, r)| match best {
                    Some((_, b)) if b >= r.band => best,
                    _ => Some((i, r.band)),
                },
            );
            match widest {
                Some((i, band)) if band > 0.0 => inequalities.push(rows.remove(i)),
                _ => break,
            }
        }
        Rows { rows, inequalities }
    }

    /// The banded errors of every constrained axis, in axis order (the rows of F, and the
    /// inequalities' excess over their bands).
    pub fn row_values(&self, object: &Isometry3<f64>) -> Vec<f64> {
        let e = self.all_errors(object);
        self.axes()
            .iter()
            .zip(e)
            .filter_map(|(kind, e)| match *kind {
                AxisKind::Free => None,
                AxisKind::Equality => Some(e),
                AxisKind::Band(t) => Some(if e > t {
                    e - t
                } else if e < -t {
                    e + t
                } else {
                    0.0
                }),
            })
            .collect()
    }

    /// |F| over every constrained axis: how far (m and rad, beyond the bands) an object pose is
    /// from satisfying the constraint; 0 inside every band.
    pub fn excess(&self, object: &Isometry3<f64>) -> f64 {
        self.row_values(object)
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    }

    /// Checks that every tolerance is a non-negative number (or `None`), and that a cone comes
    /// with every orientation axis free (the cone bounds the orientation on its own).
    ///
    /// # Errors
    /// [`ConstraintError`] naming `position_tolerance[i]`, `orientation_tolerance[i]`,
    /// `tilt_tolerance` or `yaw_tolerance`.
    pub fn validate(&self) -> Result<(), ConstraintError> {
        if let Some(c) = &self.cone {
            for (field, v) in [("tilt_tolerance", Some(c.tilt)), ("yaw_tolerance", c.yaw)] {
                if let Some(v) = v {
                    if v.is_nan() || v < 0.0 {
                        return Err(ConstraintError {
                            field: field.into(),
                            message: format!(
                                "{v} is not an angle tolerance (expected a number >= 0, rad)"
                            ),
                        });
                    }
                }
            }
            if let Some(a) = (3..6).find(|a| self.axes()[*a] != AxisKind::Free) {
                return Err(ConstraintError {
                    field: format!("orientation_tolerance[{}]", a - 3),
                    message: "a cone (`tilt_tolerance`) bounds the orientation on its own: \
                              expected every orientation axis free (null)"
                        .into(),
                });
            }
        }
        for (field, t) in [
            ("position_tolerance", &self.position),
            ("orientation_tolerance", &self.orientation),
        ] {
            for (axis, v) in t.iter().enumerate() {
                if let Some(v) = v {
                    if v.is_nan() || *v < 0.0 {
                        return Err(ConstraintError {
                            field: format!("{field}[{axis}]"),
                            message: format!(
                                "{v} is not a tolerance (expected a non-negative number or null)"
                            ),
                        });
                    }
                }
            }
        }
        Ok(())
    }
}

/// A rigid transform in the JSON shape of the constraint spec: a translation and a 3×3 rotation
/// matrix given as rows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    /// Translation (m).
    pub translation: [f64; 3],
    /// Rotation matrix, row by row.
    pub rotation: [[f64; 3]; 3],
}

impl Frame {
    /// The identity transform.
    pub fn identity() -> Frame {
        Frame::from_isometry(&Isometry3::identity())
    }

    /// The frame of an isometry.
    pub fn from_isometry(p: &Isometry3<f64>) -> Frame {
        let m = p.rotation.to_rotation_matrix().into_inner();
        Frame {
            translation: p.translation.vector.into(),
            rotation: [0, 1, 2].map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]]),
        }
    }

    /// The rotation matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.rotation[i][j])
    }

    /// The isometry of this frame (the rotation re-orthonormalised).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let t = self.translation;
        let rot = crate::world::rotation_from_matrix(&self.matrix());
        Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rot)
    }

    /// Checks that the values are finite and the rotation is a rotation (RᵀR = I within 1e-6,
    /// det = +1).
    ///
    /// # Errors
    /// [`ConstraintError`] naming `field`.
    pub fn validate(&self, field: &str) -> Result<(), ConstraintError> {
        let bad = |message: String| ConstraintError {
            field: field.to_owned(),
            message,
        };
        if self
            .translation
            .iter()
            .chain(self.rotation.iter().flatten())
            .any(|v| !v.is_finite())
        {
            return Err(bad("values must be finite numbers".into()));
        }
        let m = self.matrix();
        let orth = (m.transpose() * m - Matrix3::identity()).amax();
        if orth > 1e-6 || m.determinant() < 0.0 {
            return Err(bad(format!(
                "`rotation` is not a rotation matrix (|RᵀR - I| = {orth:.2e}, det = {:.6})",
                m.determinant()
            )));
        }
        Ok(())
    }
}

/// A pose constraint on the held object, as plain data: the JSON shape of `docs/cli.md`:
/// ```json
/// {"link": "gripper_link",
///  "object_in_link": {"translation": [0.0, 0.0, -0.06], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
///  "reference": {"translation": [0.68, -0.55, 0.78], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
///  "position_tolerance": [null, null, 0.0008],
///  "orientation_tolerance": [0.01, 0.01, 0.01]}
/// ```
/// A whole `null` (or missing) tolerance array frees all three axes. Its semantics are those of
/// [`PoseTolerance`] ([`ConstraintSpec::tolerance`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// The link that holds the object.
    pub link: String,
    /// The object's frame in the link's frame (the grasp).
    pub object_in_link: Frame,
    /// Reference pose of the object in the robot's root frame.
    pub reference: Frame,
    /// Position tolerances (m) per reference-frame axis; `null` = free.
    #[serde(default)]
    pub position_tolerance: Option<[Option<f64>; 3]>,
    /// Orientation tolerances (rad) per rotation-vector axis; `null` = free.
    #[serde(default)]
    pub orientation_tolerance: Option<[Option<f64>; 3]>,
    /// A cone (rad): the object's z axis stays within this angle of the reference's z axis, at
    /// every yaw ([`Cone`]); `null` (or absent) = no cone. Needs `orientation_tolerance` free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_tolerance: Option<f64>,
    /// With a cone: the largest |yaw| (rad) about the object's z axis; `null` = free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_tolerance: Option<f64>,
}

impl ConstraintSpec {
    /// Parses a constraint from its JSON text; `file` names it in errors.
    ///
    /// # Errors
    /// [`ConstraintError`] with serde's message on one line.
    pub fn from_json(file: &str, text: &str) -> Result<ConstraintSpec, ConstraintError> {
        serde_json::from_str(text).map_err(|e| ConstraintError {
            field: file.to_owned(),
            // One line, whatever the file's keys hold.
            message: e.to_string().replace('\n', "\\n").replace('\r', "\\r"),
        })
    }

    /// The tolerances about the reference pose (the constraint without its link and grasp).
    pub fn tolerance(&self) -> PoseTolerance {
        PoseTolerance {
            reference: self.reference.to_isometry(),
            position: self.position_tolerance.unwrap_or([None; 3]),
            orientation: self.orientation_tolerance.unwrap_or([None; 3]),
            cone: self.cone(),
        }
    }

    /// The cone of `tilt_tolerance` and `yaw_tolerance`: `None` without a tilt tolerance. A yaw
    /// tolerance alone is refused by [`ConstraintSpec::validate_fields`].
    pub fn cone(&self) -> Option<Cone> {
        self.tilt_tolerance.map(|tilt| Cone {
            tilt,
            yaw: self.yaw_tolerance,
        })
    }

    /// The classification of the [`AXES`] axes ([`PoseTolerance::axes`]).
    pub fn axes(&self) -> [AxisKind; AXES] {
        self.tolerance().axes()
    }

    /// Number of constrained axes.
    pub fn rows(&self) -> usize {
        self.axes()
            .iter()
            .filter(|a| !matches!(a, AxisKind::Free))
            .count()
    }

    /// Rows of F for a robot of `dof` joints: the manifold's co-dimension
    /// ([`PoseTolerance::rows`]).
    pub fn codimension(&self, dof: usize) -> usize {
        self.tolerance().rows(dof).rows.len()
    }

    /// The object's pose when the holding link is at `link_pose`.
    pub fn object_at(&self, link_pose: &Isometry3<f64>) -> Isometry3<f64> {
        link_pose * self.object_in_link.to_isometry()
    }

    /// The six raw errors of an object pose ([`PoseTolerance::errors`]).
    pub fn errors(&self, object: &Isometry3<f64>) -> [f64; 6] {
        self.tolerance().errors(object)
    }

    /// The banded errors of the constrained axes ([`PoseTolerance::row_values`]).
    pub fn row_values(&self, object: &Isometry3<f64>) -> Vec<f64> {
        self.tolerance().row_values(object)
    }

    /// |F| of an object pose ([`PoseTolerance::excess`]).
    pub fn excess(&self, object: &Isometry3<f64>) -> f64 {
        self.tolerance().excess(object)
    }

    /// Checks the frames and the tolerances (not the link: that needs a robot).
    ///
    /// # Errors
    /// [`ConstraintError`] naming the field.
    pub fn validate_fields(&self) -> Result<(), ConstraintError> {
        self.object_in_link.validate("object_in_link")?;
        self.reference.validate("reference")?;
        if self.yaw_tolerance.is_some() && self.tilt_tolerance.is_none() {
            return Err(ConstraintError {
                field: "yaw_tolerance".into(),
                message: "a yaw tolerance bounds the yaw of a cone: expected `tilt_tolerance` \
                          too (3.1416 or more leaves the tilt free)"
                    .into(),
            });
        }
        self.tolerance().validate()
    }
}
