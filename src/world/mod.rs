//! The world: a robot (URDF + SRDF) and a scene, behind the C++ shim's `World` handle.
//!
//! Entry points: [`Robot::resolve`] (a shipped robot by name or a URDF path), [`Scene::resolve`],
//! [`World::new`], then [`World::fk`], [`World::jacobian`], [`World::check`] and [`World::ik`].
//!
//! ```no_run
//! use foliated::world::{Robot, Scene, World};
//! let robot = Robot::resolve("fetch", None)?;
//! let mut world = World::new(&robot)?;
//! world.set_scene(&Scene::resolve("slide_cup")?)?;
//! let q = robot.srdf.initial.clone();
//! println!("{:?}", world.check(&q)?);
//! # Ok::<(), foliated::world::WorldError>(())
//! ```

mod description;
mod scene;
mod srdf;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::ffi;
pub use description::{Axis, Description, ToolFrame};
pub use scene::{MovableObject, Obstacle, PosedShape, Scene, Shape};
pub use srdf::Srdf;

/// Errors of robot and scene loading and of world queries.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A URDF or SRDF is malformed or inconsistent. Fix: correct the named element.
    #[error("{file}: {message}")]
    Robot {
        /// The URDF or SRDF file.
        file: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A scene file is malformed. Fix: correct the named field (see `data/scenes/README.md`).
    #[error("{file}: `{field}`: {message}")]
    Scene {
        /// The scene file.
        file: String,
        /// The offending key, e.g. `obstacle[2].size`.
        field: String,
        /// What was expected.
        message: String,
    },
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// A robot description file (`NAME.toml`) is malformed. Fix: correct the named field (see
    /// `data/robots/README.md`).
    #[error("{file}: `{field}`: {message}")]
    Description {
        /// The description file.
        file: String,
        /// The offending key, e.g. `mount.rpy`.
        field: String,
        /// What was expected.
        message: String,
    },
    /// `--robot` names neither a shipped robot nor an existing URDF file.
    #[error("unknown robot `{name}` (expected one of {known}, a path to a .urdf file, or a robot description .toml file)")]
    UnknownRobot {
        /// What was asked for.
        name: String,
        /// The shipped robots.
        known: String,
    },
    /// `--scene` names neither a shipped scene nor an existing file.
    #[error("unknown scene `{name}` (expected one of {known}, or a path to a .toml scene file)")]
    UnknownScene {
        /// What was asked for.
        name: String,
        /// The shipped scenes.
        known: String,
    },
    /// A configuration has the wrong number of values.
    #[error("configuration has {got} values, expected {expected} ({joints})")]
    Dof {
        /// Values given.
        got: usize,
        /// The robot's dof.
        expected: usize,
        /// Joint names in order.
        joints: String,
    },
    /// A link name is not part of the robot.
    #[error("unknown link `{name}` (links: {known})")]
    UnknownLink {
        /// What was asked for.
        name: String,
        /// The robot's links.
        known: String,
    },
    /// A count or size beyond its documented limit ([`crate::limits`]). Fix: ask for less.
    #[error(transparent)]
    Limit(#[from] crate::limits::LimitError),
    /// The C++ shim reported an error (urdfdom, FCL or OMPL), with its context.
    #[error("{0}")]
    Shim(String),
}

impl From<crate::limits::ReadError> for WorldError {
    fn from(e: crate::limits::ReadError) -> Self {
        match e {
            crate::limits::ReadError::Io { path, message } => WorldError::Io { path, message },
            crate::limits::ReadError::Limit(l) => WorldError::Limit(l),
        }
    }
}

impl From<cxx::Exception> for WorldError {
    fn from(e: cxx::Exception) -> Self {
        WorldError::Shim(e.what().to_owned())
    }
}

/// A robot description: URDF text plus its SRDF facts, and what its description file adds.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Robot name (shipped name, the description file's stem, or the URDF's `<robot name>`).
    pub name: String,
    /// Where the URDF came from, for messages.
    pub urdf_file: String,
    /// The URDF document (with the description's mount added as a fixed root joint).
    pub urdf: String,
    /// Directory relative mesh paths are resolved against.
    pub base_dir: PathBuf,
    /// Semantic facts from the SRDF (the end effector as the description chose it).
    pub srdf: Srdf,
    /// The end effector's grasp convention (approach and closing axes).
    pub tool: ToolFrame,
    /// The GMM file the description points to (resolved against its directory), if any.
    pub gmm: Option<PathBuf>,
    /// The description file the robot was loaded from, if any.
    pub description_file: Option<String>,
}

impl Robot {
    /// A shipped robot (`fetch`, `ur5`, ...: its description file `data/robots/NAME/NAME.toml`), a
    /// robot description file (`.toml`, `data/robots/README.md`), or the URDF at a path, with its
    /// SRDF from `srdf` (which also overrides a description's) or beside the URDF (same stem,
    /// `.srdf`).
    ///
    /// # Errors
    /// [`WorldError::UnknownRobot`], [`WorldError::Io`], [`WorldError::Description`], or
    /// [`WorldError::Robot`] naming the file and element that is malformed.
    pub fn resolve(arg: &str, srdf: Option<&Path>) -> Result<Robot, WorldError> {
        if let (Some((urdf, shipped_srdf)), None) = (crate::data::robot(arg), srdf) {
            let dir = PathBuf::from(format!("data/robots/{arg}"));
            let urdf_file = format!("data/robots/{arg}/{arg}.urdf");
            let srdf_file = format!("data/robots/{arg}/{arg}.srdf");
            let Some(text) = crate::data::robot_description(arg) else {
                return Robot::from_text(arg, &urdf_file, urdf, &srdf_file, shipped_srdf, dir);
            };
            let file = format!("data/robots/{arg}/{arg}.toml");
            let d = Description::parse(&file, dir.clone(), text)?;
            for (field, p, want) in [("urdf", &d.urdf, "urdf"), ("srdf", &d.srdf, "srdf")] {
                if p != Path::new(&format!("{arg}.{want}")) {
                    return Err(WorldError::Description {
                        file,
                        field: field.into(),
                        message: format!(
                            "a shipped robot's {field} is `{arg}.{want}` beside it, not `{}`",
                            p.display()
                        ),
                    });
                }
            }
            return Robot::from_description(
                arg,
                &d,
                (&urdf_file, urdf),
                (&srdf_file, shipped_srdf),
            );
        }
        let path = Path::new(arg);
        if !path.exists() {
            return Err(WorldError::UnknownRobot {
                name: arg.to_owned(),
                known: crate::data::robot_names().join(", "),
            });
        }
        let read = |p: &Path| -> Result<String, WorldError> {
            Ok(crate::limits::read_text_capped(
                p,
                crate::limits::MAX_TEXT_FILE_BYTES,
            )?)
        };
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let d = Description::load(path)?;
            let urdf_path = d.dir.join(&d.urdf);
            let srdf_path = srdf
                .map(Path::to_path_buf)
                .unwrap_or_else(|| d.dir.join(&d.srdf));
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("robot")
                .to_owned();
            return Robot::from_description(
                &name,
                &d,
                (&urdf_path.display().to_string(), &read(&urdf_path)?),
                (&srdf_path.display().to_string(), &read(&srdf_path)?),
            );
        }
        let srdf_path = srdf
            .map(Path::to_path_buf)
            .unwrap_or_else(|| path.with_extension("srdf"));
        if !srdf_path.exists() {
            return Err(WorldError::Io {
                path: srdf_path.display().to_string(),
                message: "no SRDF beside the URDF (pass --srdf FILE)".into(),
            });
        }
        let urdf = read(path)?;
        let srdf_text = read(&srdf_path)?;
        Robot::from_text(
            "",
            &path.display().to_string(),
            &urdf,
            &srdf_path.display().to_string(),
            &srdf_text,
            path.parent().map(Path::to_path_buf).unwrap_or_default(),
        )
    }

    /// Builds a robot from URDF and SRDF text; the file names are used in messages.
    pub fn from_text(
        name: &str,
        urdf_file: &str,
        urdf: &str,
        srdf_file: &str,
        srdf: &str,
        base_dir: PathBuf,
    ) -> Result<Robot, WorldError> {
        let (urdf_name, joints) = srdf::urdf_joints(urdf_file, urdf)?;
        let srdf = Srdf::parse(srdf_file, srdf, &joints)?;
        Ok(Robot {
            name: if name.is_empty() {
                urdf_name
            } else {
                name.to_owned()
            },
            urdf_file: urdf_file.to_owned(),
            urdf: urdf.to_owned(),
            base_dir,
            srdf,
            tool: ToolFrame::default(),
            gmm: None,
            description_file: None,
        })
    }

    /// Builds a robot from a description and the (file name, text) of its URDF and SRDF: the SRDF
    /// read with the description's group and state names, its end effector and tool frame, and
    /// the URDF given a root link `world` (or `world_mount` when `world` is taken) fixed at the
    /// mount, when the mount is not the identity.
    pub fn from_description(
        name: &str,
        d: &Description,
        (urdf_file, urdf): (&str, &str),
        (srdf_file, srdf): (&str, &str),
    ) -> Result<Robot, WorldError> {
        let (_, joints) = srdf::urdf_joints(urdf_file, urdf)?;
        let names = srdf::SrdfNames {
            group: d.group.clone(),
            initial: d.initial_state.clone(),
            fixed: d.fixed_state.clone(),
        };
        let mut facts = Srdf::parse_with(srdf_file, srdf, &joints, &names)?;
        let links: std::collections::HashSet<&str> = joints
            .iter()
            .flat_map(|j| [j.parent.as_str(), j.child.as_str()])
            .collect();
        if let Some(ee) = &d.end_effector {
            if !links.contains(ee.as_str()) {
                return Err(WorldError::Description {
                    file: d.file.clone(),
                    field: "end_effector".into(),
                    message: format!("`{ee}` is not a link of {urdf_file}"),
                });
            }
            facts.end_effector = ee.clone();
        }
        let urdf = if d.mount_is_identity() {
            urdf.to_owned()
        } else {
            let children: std::collections::HashSet<&str> =
                joints.iter().map(|j| j.child.as_str()).collect();
            let root = joints
                .iter()
                .map(|j| j.parent.as_str())
                .find(|p| !children.contains(p))
                .or_else(|| urdf_first_link(urdf))
                .ok_or_else(|| WorldError::Robot {
                    file: urdf_file.to_owned(),
                    message: "no root link to mount".into(),
                })?
                .to_owned();
            let mount_link = if links.contains("world") || root == "world" {
                "world_mount"
            } else {
                "world"
            };
            description::mounted_urdf(urdf, &root, mount_link, d.mount_position, d.mount_rpy)
                .ok_or_else(|| WorldError::Robot {
                    file: urdf_file.to_owned(),
                    message: "no closing </robot> to add the mount before".into(),
                })?
        };
        let base_dir = Path::new(urdf_file)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        Ok(Robot {
            name: name.to_owned(),
            urdf_file: urdf_file.to_owned(),
            urdf,
            base_dir,
            srdf: facts,
            tool: d.tool,
            gmm: d.gmm.as_ref().map(|g| d.resolve(g)),
            description_file: Some(d.file.clone()),
        })
    }

    fn spec(&self) -> ffi::RobotSpec {
        ffi::RobotSpec {
            urdf_xml: self.urdf.clone(),
            base_dir: self.base_dir.display().to_string(),
            group_joints: self.srdf.group_joints.clone(),
            gripper_links: self.srdf.gripper_links.clone(),
            fixed_joints: self
                .srdf
                .fixed_joints
                .iter()
                .map(|(name, value)| ffi::NamedValue {
                    name: name.clone(),
                    value: *value,
                })
                .collect(),
            disabled_pairs: self
                .srdf
                .disabled_pairs
                .iter()
                .map(|(a, b)| ffi::NamePair {
                    a: a.clone(),
                    b: b.clone(),
                })
                .collect(),
        }
    }
}

/// The first `<link name>` of a URDF (the root of a robot without joints).
fn urdf_first_link(urdf: &str) -> Option<&str> {
    let i = urdf.find("<link")?;
    let rest = &urdf[i..];
    let n = rest.find("name=\"")? + 6;
    let end = rest[n..].find('"')?;
    Some(&rest[n..n + end])
}

/// Verdict of a validity check, in the order they are tested.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Validity {
    /// Inside the joint limits and collision-free.
    Valid,
    /// A joint is outside its limits.
    JointLimits,
    /// Two robot links collide (SRDF-disabled and adjacent pairs excepted).
    SelfCollision,
    /// The robot collides with a static obstacle.
    EnvCollision,
    /// The manipulated object collides with the robot or an obstacle it must not touch.
    ObjectCollision,
}

impl Validity {
    /// The name used in JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            Validity::Valid => "valid",
            Validity::JointLimits => "joint_limits",
            Validity::SelfCollision => "self_collision",
            Validity::EnvCollision => "env_collision",
            Validity::ObjectCollision => "object_collision",
        }
    }

    fn from_ffi(v: ffi::Validity) -> Validity {
        match v {
            ffi::Validity::Valid => Validity::Valid,
            ffi::Validity::JointLimits => Validity::JointLimits,
            ffi::Validity::SelfCollision => Validity::SelfCollision,
            ffi::Validity::EnvCollision => Validity::EnvCollision,
            _ => Validity::ObjectCollision,
        }
    }
}

/// A validity verdict with the colliding pairs of the failing category.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    /// The verdict.
    pub status: Validity,
    /// Colliding pairs (link, obstacle or object names), sorted; for `joint_limits`, the joint and
    /// `"limit"`.
    pub pairs: Vec<(String, String)>,
}

/// Options of [`World::ik`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Seed of the restart sampler.
    pub seed: u64,
    /// Number of random restarts. Default 100.
    pub attempts: u32,
    /// Require a collision-free solution in the current scene. Default false.
    pub collision_free: bool,
    /// Configuration the first attempt starts from (random when `None`). With it, a joint whose
    /// range spans more than 2π (the UR5's ±2π) comes back as the copy q + 2πk nearest this
    /// guess: the same pose, and one the guess's configuration reaches without a full turn.
    pub initial: Option<Vec<f64>>,
    /// Position tolerance (m). Default 1e-6.
    pub position_tolerance: f64,
    /// Orientation tolerance (rad). Default 1e-5.
    pub orientation_tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            seed: 0,
            attempts: 100,
            collision_free: false,
            initial: None,
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-5,
        }
    }
}

/// Robot + scene behind the C++ shim. Not `Sync`: queries reuse internal buffers, so use one
/// `World` per thread.
pub struct World {
    inner: cxx::UniquePtr<ffi::World>,
    robot: Robot,
    joint_names: Vec<String>,
    bounds: Vec<(f64, f64)>,
    link_names: Vec<String>,
    fk_buffer: Vec<f64>,
}

/// Converts a nalgebra isometry into the bridge's pose.
pub(crate) fn to_ffi_pose(p: &Isometry3<f64>) -> ffi::Pose {
    let r = p.rotation.to_rotation_matrix();
    let m = r.matrix();
    let mut rotation = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            rotation[3 * i + j] = m[(i, j)];
        }
    }
    ffi::Pose {
        translation: [p.translation.x, p.translation.y, p.translation.z],
        rotation,
    }
}

/// Builds an isometry from a translation and a row-major rotation matrix (re-orthonormalised).
pub fn pose_from_parts(t: [f64; 3], r: &[f64]) -> Isometry3<f64> {
    let m = Matrix3::from_row_slice(&r[..9]);
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        rotation_from_matrix(&m),
    )
}

/// The rotation nearest a (nearly) orthonormal matrix. nalgebra's `Rotation3::from_matrix`
/// iterates from the identity, which is a stationary point for a rotation by π: it returned the
/// identity for the flipped grasps (quaternion w = 0), and the verifier then read every
/// intersection of such a grasp as π off its constraint. Here the iteration starts from the
/// closed-form quaternion of the matrix (Shepperd's method, exact at π) and only refines it.
pub fn rotation_from_matrix(m: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let guess = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m));
    let refined = Rotation3::from_matrix_eps(m, 1e-12, 16, guess.to_rotation_matrix());
    UnitQuaternion::from_rotation_matrix(&refined)
}

fn shape_spec(s: &PosedShape) -> ffi::ShapeSpec {
    let (kind, dims, mesh_path) = match &s.shape {
        Shape::Box { size } => (ffi::ShapeKind::Box, *size, String::new()),
        Shape::Cylinder { radius, length } => (
            ffi::ShapeKind::Cylinder,
            [*radius, *length, 0.0],
            String::new(),
        ),
        Shape::Sphere { radius } => (ffi::ShapeKind::Sphere, [*radius, 0.0, 0.0], String::new()),
        Shape::Capsule { radius, length } => (
            ffi::ShapeKind::Capsule,
            [*radius, *length, 0.0],
            String::new(),
        ),
        Shape::Mesh { file, scale } => (ffi::ShapeKind::Mesh, *scale, file.display().to_string()),
    };
    ffi::ShapeSpec {
        kind,
        dims,
        mesh_path,
        pose: to_ffi_pose(&s.pose),
    }
}

impl World {
    /// Loads the robot into the C++ shim (kinematics and collision geometry), with an empty scene.
    ///
    /// # Errors
    /// [`WorldError::Shim`] when urdfdom rejects the URDF or the SRDF names what the URDF lacks.
    pub fn new(robot: &Robot) -> Result<World, WorldError> {
        let inner = ffi::new_world(&robot.spec()).map_err(|e| WorldError::Robot {
            file: robot.urdf_file.clone(),
            message: e.what().to_owned(),
        })?;
        let b = inner.joint_bounds();
        let link_names = inner.link_names();
        Ok(World {
            joint_names: inner.joint_names(),
            bounds: b.chunks(2).map(|c| (c[0], c[1])).collect(),
            fk_buffer: vec![0.0; 12 * link_names.len()],
            link_names,
            robot: robot.clone(),
            inner,
        })
    }

    /// The robot this world was built from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Actuated joint names in configuration order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// (lower, upper) bound of each joint; continuous joints get [-π, π].
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// All link names, parents before children.
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Result<usize, WorldError> {
        self.link_names
            .iter()
            .position(|l| l == name)
            .ok_or_else(|| WorldError::UnknownLink {
                name: name.to_owned(),
                known: self.link_names.join(", "),
            })
    }

    fn require(&self, q: &[f64]) -> Result<(), WorldError> {
        if q.len() != self.dof() {
            return Err(WorldError::Dof {
                got: q.len(),
                expected: self.dof(),
                joints: self.joint_names.join(", "),
            });
        }
        Ok(())
    }

    /// Replaces the scene: its obstacles and its manipulated object, placed at its placement.
    pub fn set_scene(&mut self, scene: &Scene) -> Result<(), WorldError> {
        self.inner.pin_mut().clear_obstacles();
        self.inner.pin_mut().remove_object();
        if let Some(o) = &scene.object {
            let shapes: Vec<_> = o.shapes.iter().map(shape_spec).collect();
            self.inner
                .pin_mut()
                .set_object(&o.name, &shapes, &o.allowed_contacts)?;
            self.inner
                .pin_mut()
                .place_object(&to_ffi_pose(&o.placement));
        }
        for o in &scene.obstacles {
            self.inner
                .pin_mut()
                .add_obstacle(&o.name, &shape_spec(&o.geometry))?;
        }
        Ok(())
    }

    /// Places the manipulated object at `pose` (root frame).
    pub fn place_object(&mut self, pose: &Isometry3<f64>) {
        self.inner.pin_mut().place_object(&to_ffi_pose(pose));
    }

    /// Attaches the manipulated object to `link` with the fixed transform `object_in_link`.
    pub fn attach_object(
        &mut self,
        link: usize,
        object_in_link: &Isometry3<f64>,
    ) -> Result<(), WorldError> {
        Ok(self
            .inner
            .pin_mut()
            .attach_object(link, &to_ffi_pose(object_in_link))?)
    }

    /// Poses of all links in the root frame.
    pub fn fk(&mut self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, WorldError> {
        self.require(q)?;
        self.inner.pin_mut().fk_all(q, &mut self.fk_buffer)?;
        Ok(self
            .fk_buffer
            .chunks(12)
            .map(|c| pose_from_parts([c[0], c[1], c[2]], &c[3..12]))
            .collect())
    }

    /// All link poses written into `out` (12 values per link: translation, then the rotation
    /// row-major); no allocation.
    pub fn fk_into(&mut self, q: &[f64], out: &mut [f64]) -> Result<(), WorldError> {
        self.require(q)?;
        Ok(self.inner.pin_mut().fk_all(q, out)?)
    }

    /// Pose of one link in the root frame.
    pub fn link_pose(&mut self, q: &[f64], link: usize) -> Result<Isometry3<f64>, WorldError> {
        self.require(q)?;
        let p = self.inner.pin_mut().link_pose(q, link)?;
        Ok(pose_from_parts(p.translation, &p.rotation))
    }

    /// Geometric Jacobian of `link` (rows: linear velocity of the link origin, then angular
    /// velocity, in the root frame).
    pub fn jacobian(&mut self, q: &[f64], link: usize) -> Result<Matrix6xX<f64>, WorldError> {
        self.require(q)?;
        let mut buf = vec![0.0; 6 * self.dof()];
        self.inner.pin_mut().jacobian(q, link, &mut buf)?;
        Ok(Matrix6xX::from_row_slice(&buf))
    }

    /// Fast validity verdict (no pair names).
    pub fn check(&mut self, q: &[f64]) -> Result<Validity, WorldError> {
        self.require(q)?;
        Ok(Validity::from_ffi(self.inner.pin_mut().check(q)))
    }

    /// Validity verdict with the colliding pairs.
    pub fn check_report(&mut self, q: &[f64]) -> Result<CheckReport, WorldError> {
        self.require(q)?;
        let r = self.inner.pin_mut().check_report(q)?;
        Ok(CheckReport {
            status: Validity::from_ffi(r.status),
            pairs: r.pairs.into_iter().map(|p| (p.a, p.b)).collect(),
        })
    }

    /// Numerical IK (damped least squares with random restarts) for the pose of `link`.
    /// Returns the configuration, or `None` when no attempt converged (collision-free when asked).
    pub fn ik(
        &mut self,
        link: usize,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<Option<Vec<f64>>, WorldError> {
        if let Some(q) = &opts.initial {
            self.require(q)?;
        }
        if link >= self.link_names.len() {
            return Err(WorldError::UnknownLink {
                name: link.to_string(),
                known: self.link_names.join(", "),
            });
        }
        let r = self.inner.pin_mut().ik(&ffi::IkRequest {
            link,
            target: to_ffi_pose(target),
            seed: opts.seed,
            attempts: opts.attempts,
            collision_free: opts.collision_free,
            initial: opts.initial.clone().unwrap_or_default(),
            position_tolerance: opts.position_tolerance,
            orientation_tolerance: opts.orientation_tolerance,
        })?;
        Ok(r.found.then_some(r.joints))
    }
}

/// Below this |w| of a unit quaternion (a rotation within about 2e-9 rad of π) the sign of the
/// rotation axis is decided by rounding, not by the rotation: [`rotation_vector`] then makes the
/// largest axis component positive. The C++ constraint (`cpp/constraint.cpp`, `kTieW`) uses the same.
pub const ROTATION_TIE_W: f64 = 1e-9;

/// Rotation vector (axis × angle, angle in [0, π]) of a rotation: the one reading of orientation
/// errors shared by the C++ constraint (`rotation_vector` in `cpp/constraint.cpp`) and the Rust
/// verifier. Near π, where φ and −φ are the same rotation, the sign follows the quaternion (w ≥ 0);
/// within [`ROTATION_TIE_W`] of π, where that sign is rounding noise, the largest component of the
/// axis is made positive (ties to the lower index), so both sides agree.
pub fn rotation_vector(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = r.quaternion();
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    if w < ROTATION_TIE_W {
        let mut i = 0;
        for k in 1..3 {
            if v[k].abs() > v[i].abs() {
                i = k;
            }
        }
        if v[i] < 0.0 {
            v = -v;
        }
    }
    let s = v.norm();
    if s < 1e-12 {
        return 2.0 * v / w;
    }
    (2.0 * s.atan2(w) / s) * v
}

/// The shape a [`ffi::ShapeSpec`] describes (the inverse of `shape_spec`).
fn shape_of(s: &ffi::ShapeSpec) -> Shape {
    let d = s.dims;
    match s.kind {
        ffi::ShapeKind::Box => Shape::Box { size: d },
        ffi::ShapeKind::Cylinder => Shape::Cylinder {
            radius: d[0],
            length: d[1],
        },
        ffi::ShapeKind::Capsule => Shape::Capsule {
            radius: d[0],
            length: d[1],
        },
        ffi::ShapeKind::Mesh => Shape::Mesh {
            file: PathBuf::from(&s.mesh_path),
            scale: d,
        },
        _ => Shape::Sphere { radius: d[0] },
    }
}

impl World {
    /// The robot's collision shapes as the checker loaded them (the capsule convention applied,
    /// mesh files resolved), each with the index of its link and its pose in the link's frame:
    /// what pictures of the robot draw ([`crate::viz`]).
    pub fn link_shapes(&self) -> Vec<(usize, PosedShape)> {
        self.inner
            .link_shapes()
            .iter()
            .map(|s| {
                (
                    s.link,
                    PosedShape {
                        name: String::new(),
                        shape: shape_of(&s.shape),
                        pose: pose_from_parts(s.shape.pose.translation, &s.shape.pose.rotation),
                    },
                )
            })
            .collect()
    }
}

/// The triangles of an STL file (binary or ASCII, read by the C++ shim's reader within
/// [`crate::limits::MAX_MESH_BYTES`] and [`crate::limits::MAX_MESH_TRIANGLES`]) times `scale`: nine
/// numbers (three vertices) per triangle.
///
/// # Errors
/// [`WorldError::Shim`] naming the file when it cannot be read or is not an STL mesh.
pub fn mesh_triangles(path: &Path, scale: [f64; 3]) -> Result<Vec<f64>, WorldError> {
    Ok(ffi::mesh_triangles(&path.display().to_string(), scale)?)
}

// Crate-internal access to the C++ handle for the motion planner (`crate::motion`), which passes it
// to its own bridged functions (added with the "Planning inside one manifold" issue).
impl World {
    /// The C++ world, for read-only bridged calls.
    pub(crate) fn shim(&self) -> &ffi::World {
        &self.inner
    }

    /// The C++ world, for bridged calls that update its buffers.
    pub(crate) fn shim_mut(&mut self) -> std::pin::Pin<&mut ffi::World> {
        self.inner.pin_mut()
    }
}
