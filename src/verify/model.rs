//! The verifier's own model of the robot and the scene: forward kinematics read from the URDF
//! text in Rust, and collision shapes in parry (`parry3d-f64`). Nothing here goes through the C++
//! world (urdfdom, FCL), so a path both accept has been checked by two engines.

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape, TriMesh};

use super::VerifyError;
use crate::world::{Robot, Scene, Shape};

/// A joint's motion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Fixed,
    Revolute(Vector3<f64>),
    Prismatic(Vector3<f64>),
}

/// One link of the kinematic tree: the transform from its parent link and its joint's motion.
#[derive(Debug, Clone)]
struct Link {
    name: String,
    parent: Option<usize>,
    origin: Isometry3<f64>,
    motion: Motion,
    /// Index of the joint's value in the configuration, for planning-group joints.
    q_index: Option<usize>,
    /// Value of a movable joint outside the group (SRDF `fixed` state, else 0).
    frozen: f64,
    /// The joint's `<limit lower upper>`, if it has one.
    limit: Option<(f64, f64)>,
}

/// The end effector's parts as the grasp checks of problem generation see them
/// ([`RobotModel::gripper_parts`]), posed in the end effector's frame.
pub(crate) struct GripperParts {
    /// Bodies rigidly joined to the end effector that are not fingers: the palm, the wrist.
    pub palm: Vec<(Isometry3<f64>, SharedShape)>,
    /// Bodies of the finger links.
    pub fingers: Vec<(Isometry3<f64>, SharedShape)>,
    /// `<limit lower upper>` of each prismatic finger joint (outside the planning group).
    pub finger_travel: Vec<(f64, f64)>,
}

/// A collision shape fixed to a link (or, for scene bodies, to the root or the object frame).
#[derive(Clone)]
pub(crate) struct Body {
    /// Link, obstacle or object name, as collision pairs report it.
    pub owner: String,
    /// Index of the owning link (robot bodies only).
    pub link: usize,
    /// The shape's pose in its owner's frame (parry's axis conventions already applied).
    pub local: Isometry3<f64>,
    /// The shape.
    pub shape: SharedShape,
}

/// The robot as the verifier sees it: kinematics, joint limits, collision bodies and the pairs to
/// check for self-collision (the SRDF's rules: not adjacent, not disabled, not rigidly joined).
pub(crate) struct RobotModel {
    links: Vec<Link>,
    /// Joint names of the planning group, in configuration order.
    pub joints: Vec<String>,
    /// Joint limits (rad or m), in configuration order.
    pub bounds: Vec<(f64, f64)>,
    /// Collision bodies of the links.
    pub bodies: Vec<Body>,
    /// Body index pairs checked for self-collision.
    pub self_pairs: Vec<(usize, usize)>,
    /// Per link: whether it may touch the manipulated object (SRDF gripper group).
    pub gripper: Vec<bool>,
}

fn model_err(file: &str, message: impl Into<String>) -> VerifyError {
    VerifyError::Model {
        file: file.to_owned(),
        message: message.into(),
    }
}

fn numbers<const N: usize>(
    file: &str,
    node: roxmltree::Node,
    key: &str,
    default: [f64; N],
) -> Result<[f64; N], VerifyError> {
    let Some(raw) = node.attribute(key) else {
        return Ok(default);
    };
    let values: Vec<f64> = raw
        .split_whitespace()
        .map(str::parse::<f64>)
        .collect::<Result<_, _>>()
        .map_err(|_| {
            model_err(
                file,
                format!(
                    "<{}> `{key}`: `{raw}` is not numbers",
                    node.tag_name().name()
                ),
            )
        })?;
    if values.len() != N || values.iter().any(|v| !v.is_finite()) {
        return Err(model_err(
            file,
            format!(
                "<{}> `{key}`: expected {N} finite numbers, found `{raw}`",
                node.tag_name().name()
            ),
        ));
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&values);
    Ok(out)
}

/// The `<origin xyz rpy>` child of `node` (identity when absent). URDF rpy: R = Rz(y) Ry(p) Rx(r).
fn origin(file: &str, node: roxmltree::Node) -> Result<Isometry3<f64>, VerifyError> {
    let Some(o) = node.children().find(|n| n.has_tag_name("origin")) else {
        return Ok(Isometry3::identity());
    };
    let xyz = numbers(file, o, "xyz", [0.0; 3])?;
    let rpy = numbers(file, o, "rpy", [0.0; 3])?;
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// parry's cylinders and capsules run along y; ours (URDF, scene files) along z. A quarter turn
/// about x maps y onto z.
fn z_axis_to_y() -> Isometry3<f64> {
    Isometry3::rotation(Vector3::x() * FRAC_PI_2)
}

/// A parry shape of one of our shapes and the pose correction it needs.
pub(crate) fn parry_shape(
    what: &str,
    shape: &Shape,
) -> Result<(SharedShape, Isometry3<f64>), VerifyError> {
    Ok(match shape {
        Shape::Box { size } => (
            SharedShape::new(Cuboid::new(Vector3::from(*size) / 2.0)),
            Isometry3::identity(),
        ),
        Shape::Sphere { radius } => (SharedShape::new(Ball::new(*radius)), Isometry3::identity()),
        Shape::Cylinder { radius, length } => (
            SharedShape::new(Cylinder::new(length / 2.0, *radius)),
            z_axis_to_y(),
        ),
        Shape::Capsule { radius, length } => (
            SharedShape::new(Capsule::new_z(length / 2.0, *radius)),
            Isometry3::identity(),
        ),
        Shape::Mesh { file, scale } => {
            let soup = super::stl::load(file, *scale)?;
            let vertices: Vec<Point3<f64>> = soup.into_iter().map(Point3::from).collect();
            let indices: Vec<[u32; 3]> = (0..vertices.len() as u32 / 3)
                .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                .collect();
            let mesh = TriMesh::new(vertices, indices).map_err(|e| VerifyError::Model {
                file: file.display().to_string(),
                message: format!("{what}: not a triangle mesh parry accepts ({e:?})"),
            })?;
            (SharedShape::new(mesh), Isometry3::identity())
        }
    })
}

/// Resolves a URDF mesh filename (`package://`, `file://`, absolute or relative to the URDF's
/// folder): inside a package, the path is tried below the URDF's folder and its parents.
fn resolve_mesh(file: &str, filename: &str, base: &Path) -> Result<PathBuf, VerifyError> {
    let base = if base.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base
    };
    let mut candidates = Vec::new();
    if let Some(rest) = filename.strip_prefix("package://") {
        let inside = rest.split_once('/').map_or(rest, |(_, p)| p);
        for dir in base.ancestors().take(6) {
            candidates.push(dir.join(inside));
            candidates.push(dir.join(rest));
        }
    } else if let Some(path) = filename.strip_prefix("file://") {
        candidates.push(PathBuf::from(path));
    } else {
        candidates.push(base.join(filename));
    }
    candidates.into_iter().find(|c| c.exists()).ok_or_else(|| {
        model_err(
            file,
            format!(
                "collision mesh `{filename}` not found (looked under `{}`)",
                base.display()
            ),
        )
    })
}

/// The geometry of one URDF `<collision>` element.
fn collision_shape(
    file: &str,
    link: &str,
    collision: roxmltree::Node,
    base: &Path,
) -> Result<Option<Shape>, VerifyError> {
    let Some(g) = collision.children().find(|n| n.has_tag_name("geometry")) else {
        return Ok(None);
    };
    let Some(s) = g.children().find(|n| n.is_element()) else {
        return Ok(None);
    };
    let one = |key: &str| numbers::<1>(file, s, key, [f64::NAN]).map(|v| v[0]);
    let shape = match s.tag_name().name() {
        "box" => Shape::Box {
            size: numbers(file, s, "size", [f64::NAN; 3])?,
        },
        "sphere" => Shape::Sphere {
            radius: one("radius")?,
        },
        // Convention shared with the C++ world: <collision name="capsule"> with a cylinder.
        "cylinder" if collision.attribute("name") == Some("capsule") => Shape::Capsule {
            radius: one("radius")?,
            length: one("length")?,
        },
        "cylinder" => Shape::Cylinder {
            radius: one("radius")?,
            length: one("length")?,
        },
        "capsule" => Shape::Capsule {
            radius: one("radius")?,
            length: one("length")?,
        },
        "mesh" => {
            let filename = s
                .attribute("filename")
                .ok_or_else(|| model_err(file, format!("link `{link}`: <mesh> has no filename")))?;
            Shape::Mesh {
                file: resolve_mesh(file, filename, base)?,
                scale: numbers(file, s, "scale", [1.0; 3])?,
            }
        }
        other => {
            return Err(model_err(
                file,
                format!("link `{link}`: geometry <{other}> is not supported"),
            ))
        }
    };
    let bad = |v: f64| !(v.is_finite() && v > 0.0);
    let invalid = match &shape {
        Shape::Box { size } => size.iter().any(|v| bad(*v)),
        Shape::Sphere { radius } => bad(*radius),
        Shape::Cylinder { radius, length } | Shape::Capsule { radius, length } => {
            bad(*radius) || bad(*length)
        }
        Shape::Mesh { .. } => false,
    };
    if invalid {
        return Err(model_err(
            file,
            format!(
                "link `{link}`: <{}> needs positive finite sizes",
                s.tag_name().name()
            ),
        ));
    }
    Ok(Some(shape))
}

impl RobotModel {
    /// Reads the robot's URDF text (kinematics, limits, collision geometry) and applies its SRDF
    /// facts (group joints, frozen joints, gripper links, disabled pairs).
    pub fn new(robot: &Robot) -> Result<RobotModel, VerifyError> {
        let file = robot.urdf_file.as_str();
        let doc = roxmltree::Document::parse(&robot.urdf)
            .map_err(|e| model_err(file, format!("not XML: {e}")))?;
        let root = doc.root_element();
        let link_nodes: Vec<_> = root.children().filter(|n| n.has_tag_name("link")).collect();
        let joint_nodes: Vec<_> = root
            .children()
            .filter(|n| n.has_tag_name("joint"))
            .collect();
        let name_of = |n: roxmltree::Node, what: &str| {
            n.attribute("name")
                .map(str::to_owned)
                .ok_or_else(|| model_err(file, format!("a <{what}> has no name")))
        };
        let child_link = |j: roxmltree::Node, tag: &str| {
            j.children()
                .find(|n| n.has_tag_name(tag))
                .and_then(|n| n.attribute("link"))
                .map(str::to_owned)
                .ok_or_else(|| model_err(file, format!("a <joint> has no <{tag} link>")))
        };
        let mut link_names = Vec::new();
        for l in &link_nodes {
            link_names.push(name_of(*l, "link")?);
        }
        let mut parent_joint = vec![None; link_names.len()];
        for j in &joint_nodes {
            let child = child_link(*j, "child")?;
            let c = link_names
                .iter()
                .position(|n| *n == child)
                .ok_or_else(|| model_err(file, format!("joint child `{child}` is not a link")))?;
            if parent_joint[c].replace(*j).is_some() {
                return Err(model_err(
                    file,
                    format!("link `{child}` has two parent joints"),
                ));
            }
        }
        let roots: Vec<usize> = (0..link_names.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        if roots.len() != 1 {
            return Err(model_err(
                file,
                format!("expected one root link, found {}", roots.len()),
            ));
        }
        // Breadth-first from the root: parents before children.
        let mut order = vec![roots[0]];
        let mut k = 0;
        while k < order.len() {
            let parent = &link_names[order[k]];
            for (c, j) in parent_joint.iter().enumerate() {
                if let Some(j) = j {
                    if child_link(*j, "parent")? == *parent {
                        order.push(c);
                    }
                }
            }
            k += 1;
        }
        if order.len() != link_names.len() {
            return Err(model_err(file, "the links do not form one tree"));
        }
        let srdf = &robot.srdf;
        let mut links: Vec<Link> = Vec::with_capacity(order.len());
        let mut joint_of_link: Vec<Option<String>> = Vec::new();
        let mut limits: Vec<Option<(f64, f64)>> = Vec::new();
        for &l in &order {
            let (parent, origin_t, motion, joint, limit) = match parent_joint[l] {
                None => (None, Isometry3::identity(), Motion::Fixed, None, None),
                Some(j) => {
                    let jname = name_of(j, "joint")?;
                    let pname = child_link(j, "parent")?;
                    let parent = links.iter().position(|x| x.name == pname);
                    let axis = j
                        .children()
                        .find(|n| n.has_tag_name("axis"))
                        .map(|a| numbers(file, a, "xyz", [1.0, 0.0, 0.0]))
                        .transpose()?
                        .unwrap_or([1.0, 0.0, 0.0]);
                    let axis = Vector3::from(axis);
                    let kind = j.attribute("type").unwrap_or("");
                    if kind != "fixed" && axis.norm() < 1e-12 {
                        return Err(model_err(file, format!("joint `{jname}`: zero axis")));
                    }
                    let motion = match kind {
                        "fixed" => Motion::Fixed,
                        "revolute" | "continuous" => Motion::Revolute(axis.normalize()),
                        "prismatic" => Motion::Prismatic(axis.normalize()),
                        other => {
                            return Err(model_err(
                                file,
                                format!("joint `{jname}`: type `{other}` is not supported"),
                            ))
                        }
                    };
                    let limit = match (kind, j.children().find(|n| n.has_tag_name("limit"))) {
                        ("continuous", _) | (_, None) => None,
                        (_, Some(n)) => {
                            let lo = numbers::<1>(file, n, "lower", [0.0])?[0];
                            let hi = numbers::<1>(file, n, "upper", [0.0])?[0];
                            Some((lo, hi))
                        }
                    };
                    (parent, origin(file, j)?, motion, Some(jname), limit)
                }
            };
            links.push(Link {
                name: link_names[l].clone(),
                parent,
                origin: origin_t,
                motion,
                q_index: None,
                frozen: 0.0,
                limit,
            });
            joint_of_link.push(joint);
            limits.push(limit);
        }
        let mut bounds = Vec::new();
        for (i, g) in srdf.group_joints.iter().enumerate() {
            let l = joint_of_link
                .iter()
                .position(|j| j.as_deref() == Some(g.as_str()))
                .ok_or_else(|| model_err(file, format!("group joint `{g}` is not a joint")))?;
            if links[l].motion == Motion::Fixed {
                return Err(model_err(file, format!("group joint `{g}` is fixed")));
            }
            links[l].q_index = Some(i);
            bounds.push(limits[l].unwrap_or((-std::f64::consts::PI, std::f64::consts::PI)));
        }
        for (name, value) in &srdf.fixed_joints {
            if let Some(l) = joint_of_link
                .iter()
                .position(|j| j.as_deref() == Some(name.as_str()))
            {
                links[l].frozen = *value;
            }
        }
        let base = robot.base_dir.as_path();
        let mut bodies = Vec::new();
        for (i, &l) in order.iter().enumerate() {
            for c in link_nodes[l]
                .children()
                .filter(|n| n.has_tag_name("collision"))
            {
                let Some(shape) = collision_shape(file, &links[i].name, c, base)? else {
                    continue;
                };
                let (shape, fix) = parry_shape(&links[i].name, &shape)?;
                bodies.push(Body {
                    owner: links[i].name.clone(),
                    link: i,
                    local: origin(file, c)? * fix,
                    shape,
                });
            }
        }
        let gripper = links
            .iter()
            .map(|l| srdf.gripper_links.contains(&l.name))
            .collect();
        let mut model = RobotModel {
            links,
            joints: srdf.group_joints.clone(),
            bounds,
            bodies,
            self_pairs: Vec::new(),
            gripper,
        };
        model.self_pairs = model.self_pairs_of(&srdf.disabled_pairs);
        Ok(model)
    }

    /// Whether group joint `q` moves link `l` (is on its path to the root).
    fn moved_by(&self, mut l: usize, q: usize) -> bool {
        loop {
            if self.links[l].q_index == Some(q) {
                return true;
            }
            match self.links[l].parent {
                Some(p) => l = p,
                None => return false,
            }
        }
    }

    fn self_pairs_of(&self, disabled: &[(String, String)]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for i in 0..self.bodies.len() {
            for j in i + 1..self.bodies.len() {
                let (a, b) = (self.bodies[i].link, self.bodies[j].link);
                let (na, nb) = (&self.links[a].name, &self.links[b].name);
                let adjacent = self.links[a].parent == Some(b) || self.links[b].parent == Some(a);
                let off = disabled
                    .iter()
                    .any(|(x, y)| (x == na && y == nb) || (x == nb && y == na));
                let relative =
                    (0..self.joints.len()).any(|q| self.moved_by(a, q) != self.moved_by(b, q));
                if a != b && !adjacent && !off && relative {
                    pairs.push((i, j));
                }
            }
        }
        pairs
    }

    /// The parts of the end effector link `ee` (SRDF gripper group `gripper_links`), in its
    /// frame. Finger links are the gripper-group links below `ee` in the tree or moved by a
    /// prismatic joint outside the planning group; the palm is every other link that no
    /// planning-group joint moves relative to `ee` (`ee` itself included). `None` for an unknown
    /// link.
    pub fn gripper_parts(&self, ee: &str, gripper_links: &[String]) -> Option<GripperParts> {
        let e = self.link(ee)?;
        let q: Vec<f64> = self.bounds.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect();
        let mut poses = Vec::new();
        self.forward(&q, &mut poses);
        let below_ee = |mut l: usize| loop {
            match self.links[l].parent {
                Some(p) if p == e => return true,
                Some(p) => l = p,
                None => return false,
            }
        };
        let prismatic = |l: usize| {
            matches!(self.links[l].motion, Motion::Prismatic(_)) && self.links[l].q_index.is_none()
        };
        let finger =
            |l: usize| gripper_links.contains(&self.links[l].name) && (below_ee(l) || prismatic(l));
        let rigid =
            |l: usize| (0..self.joints.len()).all(|j| self.moved_by(l, j) == self.moved_by(e, j));
        let inv = poses[e].inverse();
        let mut parts = GripperParts {
            palm: Vec::new(),
            fingers: Vec::new(),
            finger_travel: (0..self.links.len())
                .filter(|&l| finger(l) && prismatic(l))
                .filter_map(|l| self.links[l].limit)
                .collect(),
        };
        for b in &self.bodies {
            let at = inv * poses[b.link] * b.local;
            if finger(b.link) {
                parts.fingers.push((at, b.shape.clone()));
            } else if rigid(b.link) {
                parts.palm.push((at, b.shape.clone()));
            }
        }
        Some(parts)
    }

    /// Index of a link by name.
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Poses of all links in the root frame at configuration `q` (group order).
    pub fn forward(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        for l in &self.links {
            let value = l.q_index.map_or(l.frozen, |i| q[i]);
            let motion = match l.motion {
                Motion::Fixed => Isometry3::identity(),
                Motion::Revolute(axis) => Isometry3::rotation(axis * value),
                Motion::Prismatic(axis) => {
                    Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
                }
            };
            let parent = l.parent.map_or(Isometry3::identity(), |p| out[p]);
            out.push(parent * l.origin * motion);
        }
    }
}

/// The scene's bodies in the verifier's shapes: obstacles (root frame) and the object's shapes
/// (object frame), with the obstacles the object may touch.
pub(crate) struct SceneModel {
    /// Static obstacles, posed in the root frame.
    pub obstacles: Vec<Body>,
    /// The manipulated object's shapes, posed in the object frame (empty when there is none).
    pub object: Vec<Body>,
    /// The object's placement in the scene file.
    pub object_placement: Isometry3<f64>,
    /// Per obstacle: whether the object may touch it.
    pub object_allowed: Vec<bool>,
}

impl SceneModel {
    /// The parry bodies of a scene.
    pub fn new(scene: &Scene) -> Result<SceneModel, VerifyError> {
        let mut obstacles = Vec::new();
        for o in &scene.obstacles {
            let (shape, fix) = parry_shape(&o.name, &o.geometry.shape)?;
            obstacles.push(Body {
                owner: o.name.clone(),
                link: usize::MAX,
                local: o.geometry.pose * fix,
                shape,
            });
        }
        let mut object = Vec::new();
        let (mut placement, mut allowed) = (Isometry3::identity(), vec![false; obstacles.len()]);
        if let Some(ob) = &scene.object {
            for s in &ob.shapes {
                let (shape, fix) = parry_shape(&ob.name, &s.shape)?;
                object.push(Body {
                    owner: ob.name.clone(),
                    link: usize::MAX,
                    local: s.pose * fix,
                    shape,
                });
            }
            placement = ob.placement;
            allowed = scene
                .obstacles
                .iter()
                .map(|o| ob.allowed_contacts.contains(&o.name))
                .collect();
        }
        Ok(SceneModel {
            obstacles,
            object,
            object_placement: placement,
            object_allowed: allowed,
        })
    }
}
