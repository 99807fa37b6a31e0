//! Pose constraints as plain data: the JSON shape of DESIGN.md ("Constraint semantics"), its
//! per-axis classification, and an independent evaluation from link poses for re-checking paths.
//!
//! The constraint planners use is `cpp/constraint.h` (`PoseConstraint`, an
//! `ompl::base::Constraint`); this module describes it, hands it over the bridge, and re-evaluates
//! it from forward kinematics (computed in C++) for verification. Rust never re-implements the
//! kinematics.

use std::f64::consts::PI;

use nalgebra::{DMatrix, Isometry3, Matrix3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use super::MotionError;
use crate::ffi;
use crate::world::World;

/// Position tolerances below this (m) are equality rows (paper's reference code).
pub const EQUALITY_BELOW: f64 = 1e-3;
/// Position tolerances at or above this (m) are free (the paper's "infinity").
pub const FREE_POSITION_AT: f64 = 10.0;
/// Orientation tolerances at or above this (rad) are free.
pub const FREE_ORIENTATION_AT: f64 = PI;
/// Default projection tolerance on |F| (row units: m and rad). OMPL's default.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// Default Newton iterations of one projection (`reference/implementation-facts.md`).
pub const DEFAULT_MAX_ITERATIONS: u32 = 600;

/// A rigid transform in the JSON shape of DESIGN.md: a translation and a 3×3 rotation matrix
/// given as rows.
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
        Frame {
            translation: [0.0; 3],
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }

    /// The frame of an isometry.
    pub fn from_isometry(p: &Isometry3<f64>) -> Frame {
        let r = p.rotation.to_rotation_matrix();
        let m = r.matrix();
        let mut rotation = [[0.0; 3]; 3];
        for (i, row) in rotation.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Frame {
            translation: [p.translation.x, p.translation.y, p.translation.z],
            rotation,
        }
    }

    /// The isometry of this frame (the rotation re-orthonormalised).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let t = self.translation;
        let rot = crate::world::rotation_from_matrix(&self.matrix());
        Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rot)
    }

    fn matrix(&self) -> Matrix3<f64> {
        let r = &self.rotation;
        Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        )
    }

    /// Checks that the values are finite and the rotation is a rotation (RᵀR = I within 1e-6,
    /// det = +1).
    fn validate(&self, field: &str) -> Result<(), MotionError> {
        let bad = |message: String| MotionError::Constraint {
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

    fn to_ffi(self) -> ffi::Pose {
        let mut rotation = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                rotation[3 * i + j] = self.rotation[i][j];
            }
        }
        ffi::Pose {
            translation: self.translation,
            rotation,
        }
    }
}

/// How one axis of a constraint is treated (DESIGN.md, "Constraint semantics").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisKind {
    /// No row.
    Free,
    /// Row F = e (target 0).
    Equality,
    /// Dead-zone row: F = 0 inside [-t, t], e ∓ t outside.
    Band(f64),
}

/// A pose constraint on the held object (paper Sec. III-A): the object's pose
/// x(q) = FK(q, `link`) · `object_in_link` compared with `reference`, per axis.
///
/// The JSON shape is DESIGN.md's:
/// ```json
/// {"link": "gripper_link",
///  "object_in_link": {"translation": [0.0, 0.0, -0.06], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
///  "reference": {"translation": [0.68, -0.55, 0.78], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
///  "position_tolerance": [null, null, 0.0008],
///  "orientation_tolerance": [0.01, 0.01, 0.01]}
/// ```
/// Position errors are in the reference frame, e_p = R_refᵀ (p − p_ref); orientation errors are
/// the rotation vector of R_refᵀ R. A position tolerance below 1e-3 m makes an equality row, one
/// at or above 10 m (or `null`) leaves the axis free, anything between is a dead-zone row. An
/// orientation tolerance at or above π (or `null`) leaves the axis free, anything below is a
/// dead-zone row (0 = equality). A whole `null` (or missing) tolerance array frees all three axes.
///
/// A configuration *satisfies* the constraint when |F(q)| ≤ the projection tolerance
/// ([`DEFAULT_TOLERANCE`] unless [`super::MotionOptions::tolerance`] says otherwise), the test OMPL
/// applies after projection.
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
}

fn tolerances(t: &Option<[Option<f64>; 3]>) -> [f64; 3] {
    match t {
        None => [f64::INFINITY; 3],
        Some(a) => a.map(|v| v.unwrap_or(f64::INFINITY)),
    }
}

impl ConstraintSpec {
    /// Parses a constraint from its JSON text; `file` names it in errors.
    pub fn from_json(file: &str, text: &str) -> Result<ConstraintSpec, MotionError> {
        serde_json::from_str(text).map_err(|e| MotionError::Constraint {
            field: file.to_owned(),
            // One line, whatever the file's keys hold.
            message: e.to_string().replace('\n', "\\n").replace('\r', "\\r"),
        })
    }

    /// The classification of the six axes: position x, y, z, then rotation x, y, z.
    pub fn axes(&self) -> [AxisKind; 6] {
        let p = tolerances(&self.position_tolerance);
        let o = tolerances(&self.orientation_tolerance);
        let mut out = [AxisKind::Free; 6];
        for a in 0..3 {
            out[a] = if p[a].is_nan() || p[a] >= FREE_POSITION_AT {
                AxisKind::Free
            } else if p[a] < EQUALITY_BELOW {
                AxisKind::Equality
            } else {
                AxisKind::Band(p[a])
            };
            out[3 + a] = if o[a].is_nan() || o[a] >= FREE_ORIENTATION_AT {
                AxisKind::Free
            } else if o[a] == 0.0 {
                AxisKind::Equality
            } else {
                AxisKind::Band(o[a])
            };
        }
        out
    }

    /// Number of constrained rows: the manifold's co-dimension (never a fixed 6).
    pub fn rows(&self) -> usize {
        self.axes()
            .iter()
            .filter(|a| !matches!(a, AxisKind::Free))
            .count()
    }

    /// Rows of F for a robot of `dof` joints: [`ConstraintSpec::rows`], except that when there are
    /// at least `dof` of them the widest dead bands become inequalities (checked, not rows) until
    /// `dof - 1` rows are left, or only equality rows are (`cpp/constraint.h`,
    /// `split_inequalities`). E.g. turning a lid with UR5 (6 joints): 5 tight rows and the yaw band
    /// give a 1-dimensional manifold within the band.
    pub fn codimension(&self, dof: usize) -> usize {
        let rows = self.rows();
        let equalities = self
            .axes()
            .iter()
            .filter(|a| matches!(a, AxisKind::Equality))
            .count();
        if rows >= dof {
            equalities.max(dof.saturating_sub(1))
        } else {
            rows
        }
    }

    /// Checks the spec against a world and returns the link's index.
    ///
    /// # Errors
    /// [`MotionError::Constraint`] naming the field: unknown link, a non-rotation matrix, a
    /// negative or non-finite tolerance.
    pub fn validate(&self, world: &World) -> Result<usize, MotionError> {
        let link = world
            .link_index(&self.link)
            .map_err(|e| MotionError::Constraint {
                field: "link".into(),
                message: e.to_string(),
            })?;
        self.object_in_link.validate("object_in_link")?;
        self.reference.validate("reference")?;
        for (field, t) in [
            ("position_tolerance", &self.position_tolerance),
            ("orientation_tolerance", &self.orientation_tolerance),
        ] {
            for (axis, v) in t.iter().flatten().enumerate() {
                if let Some(v) = v {
                    if v.is_nan() || *v < 0.0 {
                        return Err(MotionError::Constraint {
                            field: format!("{field}[{axis}]"),
                            message: format!(
                                "{v} is not a tolerance (expected a non-negative number or null)"
                            ),
                        });
                    }
                }
            }
        }
        Ok(link)
    }

    /// The description `cpp/constraint.h` takes.
    pub(crate) fn to_ffi(
        &self,
        link: usize,
        tolerance: f64,
        max_iterations: u32,
    ) -> ffi::ConstraintData {
        ffi::ConstraintData {
            link,
            object_in_link: self.object_in_link.to_ffi(),
            reference: self.reference.to_ffi(),
            position_tolerance: tolerances(&self.position_tolerance),
            orientation_tolerance: tolerances(&self.orientation_tolerance),
            tolerance,
            max_iterations,
        }
    }

    /// The object's pose at `q`: FK(q, link) · object_in_link (FK from the C++ kinematics).
    pub fn object_pose(&self, world: &mut World, q: &[f64]) -> Result<Isometry3<f64>, MotionError> {
        let link = self.validate(world)?;
        Ok(world.link_pose(q, link)? * self.object_in_link.to_isometry())
    }

    /// The six raw errors of an object pose: e_p = R_refᵀ (p − p_ref), then the rotation vector of
    /// R_refᵀ R.
    pub fn errors(&self, object: &Isometry3<f64>) -> [f64; 6] {
        let reference = self.reference.to_isometry();
        let ep = reference.rotation.inverse()
            * (object.translation.vector - reference.translation.vector);
        let eo: Vector3<f64> =
            crate::world::rotation_vector(&(reference.rotation.inverse() * object.rotation));
        [ep.x, ep.y, ep.z, eo.x, eo.y, eo.z]
    }

    /// The row values F of an object pose, in row order (constrained position axes, then
    /// constrained orientation axes), computed in Rust from the pose.
    pub fn row_values(&self, object: &Isometry3<f64>) -> Vec<f64> {
        let e = self.errors(object);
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

    /// |F(q)|, computed in Rust from the FK pose (an independent re-check of the C++ constraint).
    pub fn violation(&self, world: &mut World, q: &[f64]) -> Result<f64, MotionError> {
        let pose = self.object_pose(world, q)?;
        Ok(self
            .row_values(&pose)
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt())
    }

    /// F(q) and its analytic Jacobian (rows × dof) from the C++ `PoseConstraint`.
    pub fn evaluate(
        &self,
        world: &World,
        q: &[f64],
    ) -> Result<(Vec<f64>, DMatrix<f64>), MotionError> {
        let link = self.validate(world)?;
        check_dof("q", q, world)?;
        let rows = self.codimension(world.dof());
        if rows == 0 {
            return Ok((Vec::new(), DMatrix::zeros(0, world.dof())));
        }
        let data = self.to_ffi(link, DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS);
        let mut values = vec![0.0; rows];
        let mut jac = vec![0.0; rows * world.dof()];
        ffi::constraint_evaluate(world.shim(), &data, q, &mut values, &mut jac)?;
        Ok((values, DMatrix::from_row_slice(rows, world.dof(), &jac)))
    }

    /// Projects `q` onto the manifold in place (OMPL's Newton iteration with the SVD
    /// pseudo-inverse, in C++); `true` when |F| ≤ `tolerance` was reached.
    pub fn project(
        &self,
        world: &World,
        q: &mut [f64],
        tolerance: f64,
        max_iterations: u32,
    ) -> Result<bool, MotionError> {
        let mut ok = [0u8];
        self.project_many(world, q, &mut ok, tolerance, max_iterations)?;
        Ok(ok[0] == 1)
    }

    /// Projects every configuration of `qs` (stride dof) in place; `ok[i]` is 1 when projection i
    /// converged. One bridge call for all of them.
    pub fn project_many(
        &self,
        world: &World,
        qs: &mut [f64],
        ok: &mut [u8],
        tolerance: f64,
        max_iterations: u32,
    ) -> Result<(), MotionError> {
        let link = self.validate(world)?;
        if qs.len() != ok.len() * world.dof() {
            return Err(MotionError::Dof {
                what: "configurations".into(),
                got: qs.len(),
                expected: ok.len() * world.dof(),
            });
        }
        if self.rows() == 0 {
            ok.fill(1);
            return Ok(());
        }
        let data = self.to_ffi(link, tolerance, max_iterations);
        ffi::constraint_project(world.shim(), &data, qs, ok)?;
        Ok(())
    }
}

pub(crate) fn check_dof(what: &str, q: &[f64], world: &World) -> Result<(), MotionError> {
    if q.len() != world.dof() {
        return Err(MotionError::Dof {
            what: what.to_owned(),
            got: q.len(),
            expected: world.dof(),
        });
    }
    if q.iter().any(|v| !v.is_finite()) {
        return Err(MotionError::NotFinite {
            what: what.to_owned(),
        });
    }
    Ok(())
}
