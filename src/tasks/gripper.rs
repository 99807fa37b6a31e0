//! The grasp checks of a grasp set (`check_opening`, `check_palm`): what the gripper can close
//! on and where its palm is, read from the robot's URDF and SRDF (the verifier's own model of
//! them, `verify::model`, with parry shapes), and the grasps that fail them.
//!
//! Frames: a grasp G is the gripper's pose in the object frame in the grasp convention (x
//! approaches, y closes; `tasks::grasps`); the robot's tool frame is G·M with M =
//! `ToolFrame::grasp_to_tool`, so a body at pose B in the tool frame is at M·B in the grasp frame.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::query::Ray;
use parry3d_f64::shape::SharedShape;

use super::grasps::Grasp;
use super::TaskError;
use crate::verify::model::{parry_shape, RobotModel};
use crate::world::{MovableObject, Robot};

/// How far (m) the palm may reach into the object before a grasp is dropped: contact, not
/// rounding, is what the check is about.
pub const PALM_ALLOWANCE: f64 = 1e-3;

/// Why a grasp is dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspFault {
    /// The closing line misses the object: the fingers close on nothing.
    Misses,
    /// The object is wider at the grasp than the gripper opens.
    TooWide,
    /// The object is narrower at the grasp than the gripper closes.
    TooNarrow,
    /// The palm reaches into the object.
    PalmInside,
}

impl GraspFault {
    /// A few words for reports.
    pub fn reason(self) -> &'static str {
        match self {
            GraspFault::Misses => "the closing line misses the object",
            GraspFault::TooWide => "the object is wider than the gripper opens",
            GraspFault::TooNarrow => "the object is narrower than the gripper closes",
            GraspFault::PalmInside => "the palm is inside the object",
        }
    }
}

/// The gripper, in the grasp frame: its opening range and its palm's bodies.
pub struct Gripper {
    /// [min, max] distance between the fingers (m), if the model says.
    pub opening: Option<[f64; 2]>,
    /// Where `opening` comes from, for messages.
    pub opening_source: String,
    /// Palm bodies in the grasp frame.
    palm: Vec<(Isometry3<f64>, SharedShape)>,
}

fn model_error(robot: &Robot, message: String) -> TaskError {
    TaskError::Field {
        file: robot.urdf_file.clone(),
        field: "gripper".into(),
        message,
    }
}

impl Gripper {
    /// Reads the gripper of `robot`. The opening range is the sum of the prismatic finger
    /// joints' `<limit lower upper>` (fingers that meet at 0, as the Panda's and the Fetch's
    /// finger joints are defined); a model whose fingers are fixed joints (drawn open, like the
    /// shipped Fetch and UR5) opens from 0 to the gap between the finger bodies' inner faces
    /// along the closing axis.
    ///
    /// # Errors
    /// [`TaskError::Field`] naming the URDF when it cannot be read or the end effector is not a
    /// link of it.
    pub fn new(robot: &Robot) -> Result<Gripper, TaskError> {
        let model = RobotModel::new(robot).map_err(|e| model_error(robot, e.to_string()))?;
        let ee = &robot.srdf.end_effector;
        let parts = model
            .gripper_parts(ee, &robot.srdf.gripper_links)
            .ok_or_else(|| model_error(robot, format!("end effector `{ee}` is not a link")))?;
        let m = robot
            .tool
            .grasp_to_tool()
            .map_or(Isometry3::identity(), |r: UnitQuaternion<f64>| {
                Isometry3::from_parts(Default::default(), r)
            });
        let (opening, opening_source) = if !parts.finger_travel.is_empty() {
            let lo: f64 = parts.finger_travel.iter().map(|t| t.0).sum();
            let hi: f64 = parts.finger_travel.iter().map(|t| t.1).sum();
            (
                Some([lo, hi]),
                format!(
                    "{} prismatic finger joint limits",
                    parts.finger_travel.len()
                ),
            )
        } else {
            // Fixed fingers: the gap between the innermost faces on either side of y = 0.
            let (mut pos, mut neg) = (f64::INFINITY, f64::NEG_INFINITY);
            for (pose, shape) in &parts.fingers {
                let aabb = shape.compute_aabb(&(m * pose));
                if aabb.mins.y > 0.0 {
                    pos = pos.min(aabb.mins.y);
                } else if aabb.maxs.y < 0.0 {
                    neg = neg.max(aabb.maxs.y);
                }
            }
            if pos.is_finite() && neg.is_finite() {
                (
                    Some([0.0, pos - neg]),
                    "the gap between the fixed finger links".to_owned(),
                )
            } else {
                (None, "no finger joints or finger links".to_owned())
            }
        };
        Ok(Gripper {
            opening,
            opening_source,
            palm: parts
                .palm
                .into_iter()
                .map(|(pose, shape)| (m * pose, shape))
                .collect(),
        })
    }

    /// The fault of `grasp` on `object` under the asked checks, if any: the opening first (the
    /// object along the closing line, through every shape it meets, must fit between the
    /// fingers centred on the grasp point, 2·max|s| ≤ max opening, and be at least the smallest
    /// opening wide), then the palm (no palm body more than [`PALM_ALLOWANCE`] inside a shape).
    ///
    /// # Errors
    /// A message when the opening is asked for but unknown, or a shape is a mesh parry cannot
    /// read.
    pub fn fault(
        &self,
        grasp: &Grasp,
        object: &MovableObject,
        opening: bool,
        palm: bool,
    ) -> Result<Option<GraspFault>, String> {
        let shapes = object
            .shapes
            .iter()
            .map(|s| {
                parry_shape(&s.name, &s.shape)
                    .map(|(shape, fix)| (s.pose * fix, shape))
                    .map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<_>, _>>()?;
        let g = &grasp.pose;
        if opening {
            let [lo, hi] = self.opening.ok_or_else(|| {
                format!(
                    "`check_opening`: the gripper's opening is unknown ({})",
                    self.opening_source
                )
            })?;
            let p = Point3::from(g.translation.vector);
            let y = g.rotation * Vector3::y();
            const REACH: f64 = 10.0;
            let (mut s_min, mut s_max) = (f64::INFINITY, f64::NEG_INFINITY);
            for (pose, shape) in &shapes {
                let from_neg = Ray::new(p - y * REACH, y);
                let from_pos = Ray::new(p + y * REACH, -y);
                if let (Some(a), Some(b)) = (
                    shape.cast_ray(pose, &from_neg, 2.0 * REACH, true),
                    shape.cast_ray(pose, &from_pos, 2.0 * REACH, true),
                ) {
                    s_min = s_min.min(a - REACH);
                    s_max = s_max.max(REACH - b);
                }
            }
            if !(s_min.is_finite() && s_max.is_finite()) {
                return Ok(Some(GraspFault::Misses));
            }
            if 2.0 * s_min.abs().max(s_max.abs()) > hi + 1e-9 {
                return Ok(Some(GraspFault::TooWide));
            }
            if s_max - s_min < lo - 1e-9 {
                return Ok(Some(GraspFault::TooNarrow));
            }
        }
        if palm {
            for (local, body) in &self.palm {
                let at = g * local;
                for (pose, shape) in &shapes {
                    let c =
                        parry3d_f64::query::contact(&at, body.as_ref(), pose, shape.as_ref(), 0.0)
                            .map_err(|e| format!("palm check: {e:?}"))?;
                    if c.is_some_and(|c| c.dist < -PALM_ALLOWANCE) {
                        return Ok(Some(GraspFault::PalmInside));
                    }
                }
            }
        }
        Ok(None)
    }
}
