//! The pose constraint in the world: the link it names looked up, handed over the bridge already
//! classified (`cpp/constraint.h`, `PoseConstraint`, an `ompl::base::Constraint`), evaluated and
//! projected there. Its definition, classification and Rust evaluation are the base model's
//! ([`crate::foliation::constraint`]).

use nalgebra::{DMatrix, Isometry3};

use super::MotionError;
use crate::ffi;
pub use crate::foliation::constraint::{
    AxisKind, Cone, ConstraintError, ConstraintSpec, Frame, Row, AXES, EQUALITY_BELOW,
    FREE_ORIENTATION_AT, FREE_POSITION_AT, TILT_AXIS, YAW_AXIS,
};
use crate::world::World;

/// Default projection tolerance on |F| (row units: m and rad). OMPL's default.
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// Default Newton iterations of one projection (`reference/implementation-facts.md`).
pub const DEFAULT_MAX_ITERATIONS: u32 = 600;

impl From<ConstraintError> for MotionError {
    fn from(e: ConstraintError) -> Self {
        MotionError::Constraint {
            field: e.field,
            message: e.message,
        }
    }
}

fn ffi_pose(f: &Frame) -> ffi::Pose {
    ffi::Pose {
        translation: f.translation,
        rotation: [0, 1, 2, 3, 4, 5, 6, 7, 8].map(|k| f.rotation[k / 3][k % 3]),
    }
}

fn ffi_rows(rows: &[Row]) -> Vec<ffi::RowData> {
    rows.iter()
        .map(|r| ffi::RowData {
            axis: r.axis as u32,
            band: r.band,
        })
        .collect()
}

impl ConstraintSpec {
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
        self.validate_fields()?;
        Ok(link)
    }

    /// The description `cpp/constraint.h` takes: the rows of F and the inequalities for a robot
    /// of `dof` joints, already classified.
    pub(crate) fn to_ffi(
        &self,
        link: usize,
        dof: usize,
        tolerance: f64,
        max_iterations: u32,
    ) -> ffi::ConstraintData {
        let rows = self.tolerance().rows(dof);
        ffi::ConstraintData {
            link,
            object_in_link: ffi_pose(&self.object_in_link),
            reference: ffi_pose(&self.reference),
            rows: ffi_rows(&rows.rows),
            inequalities: ffi_rows(&rows.inequalities),
            tolerance,
            max_iterations,
        }
    }

    /// The object's pose at `q`: FK(q, link) · object_in_link (FK from the C++ kinematics).
    pub fn object_pose(&self, world: &mut World, q: &[f64]) -> Result<Isometry3<f64>, MotionError> {
        let link = self.validate(world)?;
        Ok(self.object_at(&world.link_pose(q, link)?))
    }

    /// |F(q)| from the FK pose ([`ConstraintSpec::excess`]).
    pub fn violation(&self, world: &mut World, q: &[f64]) -> Result<f64, MotionError> {
        Ok(self.excess(&self.object_pose(world, q)?))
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
        let data = self.to_ffi(link, world.dof(), DEFAULT_TOLERANCE, DEFAULT_MAX_ITERATIONS);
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
        let data = self.to_ffi(link, world.dof(), tolerance, max_iterations);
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
