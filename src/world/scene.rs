//! The scene file format (TOML): named static obstacles and at most one manipulated object.
//!
//! ```toml
//! name = "slide_cup"                 # optional, defaults to the file stem
//! description = "An empty table."     # optional
//!
//! [[obstacle]]                        # any number
//! name = "table"
//! shape = "box"                       # box | cylinder | sphere | capsule | mesh
//! size = [1.0, 1.6, 0.04]             # box: full extents (m)
//! position = [0.95, 0.0, 0.76]        # pose in the robot's root frame
//! rpy = [0.0, 0.0, 0.0]               # optional (rad, fixed-axis roll-pitch-yaw as in URDF);
//!                                     # or quaternion = [w, x, y, z]
//!
//! [object]                            # optional: the manipulated object
//! name = "cup"
//! position = [0.68, -0.55, 0.78]      # its placement (object frame) in the root frame
//! allowed_contacts = ["table"]        # obstacles it may touch (the gripper always may)
//! [[object.shape]]                    # one or more, posed in the object frame
//! shape = "cylinder"
//! radius = 0.035                      # cylinder, sphere, capsule
//! length = 0.12                       # cylinder (full length), capsule (segment length)
//! position = [0.0, 0.0, 0.061]
//! ```
//! A mesh shape takes `file = "meshes/x.stl"` (relative to the scene file) and an optional
//! `scale = [sx, sy, sz]`. Unknown keys are errors.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;

use super::WorldError;

/// Kind of a primitive or mesh shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Full extents along x, y, z.
    Box {
        /// Extents (m).
        size: [f64; 3],
    },
    /// Axis along local z, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Centred on the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Segment along local z, centred on the origin.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Segment length (m), without the caps.
        length: f64,
    },
    /// A triangle mesh read from an STL file.
    Mesh {
        /// Resolved path of the STL file.
        file: PathBuf,
        /// Scale per axis.
        scale: [f64; 3],
    },
}

/// A shape posed in its parent frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedShape {
    /// The shape's `name` in the file ("" when it has none); grasp generators select by it.
    pub name: String,
    /// The geometry.
    pub shape: Shape,
    /// Pose in the parent frame.
    pub pose: Isometry3<f64>,
}

/// A named static obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Name, reported in collision pairs.
    pub name: String,
    /// Geometry posed in the root frame.
    pub geometry: PosedShape,
}

/// The manipulated object: shapes in its own frame, its placement and what it may touch.
#[derive(Debug, Clone, PartialEq)]
pub struct MovableObject {
    /// Name, reported in collision pairs.
    pub name: String,
    /// Shapes posed in the object frame.
    pub shapes: Vec<PosedShape>,
    /// The object frame's placement in the root frame.
    pub placement: Isometry3<f64>,
    /// Obstacles the object may touch.
    pub allowed_contacts: Vec<String>,
}

/// A scene: static obstacles plus at most one manipulated object.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// Scene name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Static obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The manipulated object, if any.
    pub object: Option<MovableObject>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    obstacle: Vec<RawShape>,
    object: Option<RawObject>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: String,
    position: Option<Vec<f64>>,
    rpy: Option<Vec<f64>>,
    quaternion: Option<Vec<f64>>,
    #[serde(default)]
    allowed_contacts: Vec<String>,
    #[serde(default)]
    shape: Vec<RawShape>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    name: Option<String>,
    shape: String,
    size: Option<Vec<f64>>,
    radius: Option<f64>,
    length: Option<f64>,
    file: Option<String>,
    scale: Option<Vec<f64>>,
    position: Option<Vec<f64>>,
    rpy: Option<Vec<f64>>,
    quaternion: Option<Vec<f64>>,
}

struct Ctx<'a> {
    file: &'a str,
    dir: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> WorldError {
        WorldError::Scene {
            file: self.file.to_owned(),
            field: field.to_owned(),
            message: message.into(),
        }
    }

    fn vec3(
        &self,
        field: &str,
        v: &Option<Vec<f64>>,
        default: [f64; 3],
    ) -> Result<[f64; 3], WorldError> {
        match v {
            None => Ok(default),
            Some(v)
                if v.len() == 3
                    && v.iter()
                        .all(|x| x.is_finite() && x.abs() <= crate::limits::MAX_ABS_COORDINATE) =>
            {
                Ok([v[0], v[1], v[2]])
            }
            Some(v) => Err(self.err(
                field,
                format!(
                    "expected 3 finite numbers of magnitude at most {}, found {v:?}",
                    crate::limits::MAX_ABS_COORDINATE
                ),
            )),
        }
    }

    fn pose(
        &self,
        field: &str,
        position: &Option<Vec<f64>>,
        rpy: &Option<Vec<f64>>,
        quaternion: &Option<Vec<f64>>,
    ) -> Result<Isometry3<f64>, WorldError> {
        let p = self.vec3(&format!("{field}.position"), position, [0.0; 3])?;
        let rotation = match (rpy, quaternion) {
            (Some(_), Some(_)) => {
                return Err(self.err(field, "give either `rpy` or `quaternion`, not both"))
            }
            (_, Some(q)) => {
                if q.len() != 4 || !q.iter().all(|x| x.is_finite()) {
                    return Err(self.err(
                        &format!("{field}.quaternion"),
                        "expected 4 finite numbers [w, x, y, z]",
                    ));
                }
                let q = Quaternion::new(q[0], q[1], q[2], q[3]);
                if q.norm() < 1e-9 {
                    return Err(self.err(
                        &format!("{field}.quaternion"),
                        "expected a non-zero quaternion",
                    ));
                }
                UnitQuaternion::from_quaternion(q)
            }
            (r, None) => {
                let r = self.vec3(&format!("{field}.rpy"), r, [0.0; 3])?;
                UnitQuaternion::from_euler_angles(r[0], r[1], r[2])
            }
        };
        Ok(Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rotation,
        ))
    }

    fn shape(&self, field: &str, s: &RawShape) -> Result<PosedShape, WorldError> {
        let positive = |name: &str, v: Option<f64>| -> Result<f64, WorldError> {
            match v {
                Some(x) if x > 0.0 && x <= crate::limits::MAX_ABS_COORDINATE => Ok(x),
                Some(x) => Err(self.err(
                    &format!("{field}.{name}"),
                    format!(
                        "expected a positive number of at most {}, found {x}",
                        crate::limits::MAX_ABS_COORDINATE
                    ),
                )),
                None => Err(self.err(
                    &format!("{field}.{name}"),
                    format!("missing (required for a {})", s.shape),
                )),
            }
        };
        let unused = |names: &[(&str, bool)]| -> Result<(), WorldError> {
            match names.iter().find(|(_, present)| *present) {
                Some((n, _)) => Err(self.err(
                    &format!("{field}.{n}"),
                    format!("not used by a {}", s.shape),
                )),
                None => Ok(()),
            }
        };
        let shape = match s.shape.as_str() {
            "box" => {
                unused(&[
                    ("radius", s.radius.is_some()),
                    ("length", s.length.is_some()),
                    ("file", s.file.is_some()),
                ])?;
                let size = self.vec3(&format!("{field}.size"), &s.size, [0.0; 3])?;
                if s.size.is_none() || size.iter().any(|x| *x <= 0.0) {
                    return Err(self.err(
                        &format!("{field}.size"),
                        "expected 3 positive numbers for a box",
                    ));
                }
                Shape::Box { size }
            }
            "cylinder" | "capsule" => {
                unused(&[("size", s.size.is_some()), ("file", s.file.is_some())])?;
                let radius = positive("radius", s.radius)?;
                if s.shape == "cylinder" {
                    Shape::Cylinder {
                        radius,
                        length: positive("length", s.length)?,
                    }
                } else {
                    let length = s.length.unwrap_or(0.0);
                    if !(0.0..=crate::limits::MAX_ABS_COORDINATE).contains(&length) {
                        return Err(
                            self.err(&format!("{field}.length"), "expected a non-negative number")
                        );
                    }
                    Shape::Capsule { radius, length }
                }
            }
            "sphere" => {
                unused(&[
                    ("size", s.size.is_some()),
                    ("length", s.length.is_some()),
                    ("file", s.file.is_some()),
                ])?;
                Shape::Sphere {
                    radius: positive("radius", s.radius)?,
                }
            }
            "mesh" => {
                let file = s.file.as_ref().ok_or_else(|| {
                    self.err(&format!("{field}.file"), "missing (required for a mesh)")
                })?;
                let path = self.dir.join(file);
                if !path.exists() {
                    return Err(self.err(
                        &format!("{field}.file"),
                        format!("`{}` does not exist", path.display()),
                    ));
                }
                if !path.is_file() {
                    return Err(self.err(
                        &format!("{field}.file"),
                        format!("`{}` is not a regular file", path.display()),
                    ));
                }
                let scale = self.vec3(&format!("{field}.scale"), &s.scale, [1.0; 3])?;
                if scale.iter().any(|x| *x <= 0.0) {
                    return Err(self.err(
                        &format!("{field}.scale"),
                        format!("expected 3 positive numbers, found {scale:?}"),
                    ));
                }
                Shape::Mesh { file: path, scale }
            }
            other => {
                return Err(self.err(
                    &format!("{field}.shape"),
                    format!(
                    "`{other}` is not a shape (expected box, cylinder, sphere, capsule or mesh)"
                ),
                ))
            }
        };
        if s.scale.is_some() && s.shape != "mesh" {
            return Err(self.err(
                &format!("{field}.scale"),
                format!("not used by a {}", s.shape),
            ));
        }
        Ok(PosedShape {
            name: s.name.clone().unwrap_or_default(),
            shape,
            pose: self.pose(field, &s.position, &s.rpy, &s.quaternion)?,
        })
    }
}

impl Scene {
    /// Reads a scene file.
    ///
    /// # Errors
    /// [`WorldError::Io`] when the file cannot be read, [`WorldError::Scene`] naming the file
    /// and the field when its content is malformed.
    pub fn from_file(path: &Path) -> Result<Scene, WorldError> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
        Scene::parse(
            &path.display().to_string(),
            stem,
            &text,
            path.parent().unwrap_or(Path::new(".")),
        )
    }

    /// A shipped scene by name (`slide_cup`, `pour_water`, ...), or a path to a scene file.
    pub fn resolve(arg: &str) -> Result<Scene, WorldError> {
        if let Some(text) = crate::data::scene(arg) {
            return Scene::parse(
                &format!("data/scenes/{arg}.toml"),
                arg,
                text,
                Path::new("data/scenes"),
            );
        }
        let path = Path::new(arg);
        if path.exists() {
            return Scene::from_file(path);
        }
        Err(WorldError::UnknownScene {
            name: arg.to_owned(),
            known: crate::data::scene_names().join(", "),
        })
    }

    /// Parses scene text; `file` names it in messages, `dir` resolves mesh paths.
    pub fn parse(
        file: &str,
        default_name: &str,
        text: &str,
        dir: &Path,
    ) -> Result<Scene, WorldError> {
        let ctx = Ctx { file, dir };
        let raw: RawScene = toml::from_str(text).map_err(|e| WorldError::Scene {
            file: file.to_owned(),
            field: "toml".to_owned(),
            message: crate::limits::toml_message(text, &e),
        })?;
        for (field, n) in [
            ("obstacle", raw.obstacle.len()),
            (
                "object.shape",
                raw.object.as_ref().map_or(0, |o| o.shape.len()),
            ),
        ] {
            crate::limits::at_most(file, field, n, crate::limits::MAX_SCENE_SHAPES)?;
        }
        let mut names = HashSet::new();
        let mut obstacles = Vec::new();
        for (i, o) in raw.obstacle.iter().enumerate() {
            let field = format!("obstacle[{i}]");
            let name = o
                .name
                .clone()
                .ok_or_else(|| ctx.err(&format!("{field}.name"), "missing"))?;
            if !names.insert(name.clone()) {
                return Err(ctx.err(&format!("{field}.name"), format!("`{name}` is used twice")));
            }
            obstacles.push(Obstacle {
                name,
                geometry: ctx.shape(&field, o)?,
            });
        }
        let object = match &raw.object {
            None => None,
            Some(o) => {
                if o.shape.is_empty() {
                    return Err(ctx.err("object.shape", "expected at least one [[object.shape]]"));
                }
                if names.contains(&o.name) {
                    return Err(ctx.err(
                        "object.name",
                        format!("`{}` is also an obstacle name", o.name),
                    ));
                }
                for (i, a) in o.allowed_contacts.iter().enumerate() {
                    if !names.contains(a) {
                        return Err(ctx.err(
                            &format!("object.allowed_contacts[{i}]"),
                            format!("`{a}` is not an obstacle"),
                        ));
                    }
                }
                let shapes = o
                    .shape
                    .iter()
                    .enumerate()
                    .map(|(i, s)| ctx.shape(&format!("object.shape[{i}]"), s))
                    .collect::<Result<_, _>>()?;
                Some(MovableObject {
                    name: o.name.clone(),
                    shapes,
                    placement: ctx.pose("object", &o.position, &o.rpy, &o.quaternion)?,
                    allowed_contacts: o.allowed_contacts.clone(),
                })
            }
        };
        Ok(Scene {
            name: raw.name.unwrap_or_else(|| default_name.to_owned()),
            description: raw.description.unwrap_or_default(),
            obstacles,
            object,
        })
    }
}
