//! Robot description files (`NAME.toml`, format in `data/robots/README.md`): which URDF and SRDF
//! make the robot, which link holds objects and how its tool frame is oriented, which SRDF group
//! state starts every task, which GMM the FoliatedRepMap planners use, and where the robot's root
//! stands in the world.
//!
//! ```toml
//! urdf = "panda.urdf"                 # paths relative to this file
//! srdf = "panda.srdf"
//! end_effector = "panda_hand_tcp"     # default: the SRDF end_effector's parent_link
//! approach_axis = "z"                 # default "x"
//! closing_axis = "y"                  # default "y"
//! initial_state = "ready"             # default "initial"
//! gmm = "../../gmm/panda-k24.json"    # optional
//! mount = { position = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.0] }
//! ```

use std::path::{Component, Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::WorldError;

/// An axis of the tool frame, with its sign.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// +x
    X,
    /// +y
    Y,
    /// +z
    Z,
    /// −x
    NegX,
    /// −y
    NegY,
    /// −z
    NegZ,
}

impl Axis {
    /// The accepted spellings, for messages.
    pub const NAMES: &'static str = "x, y, z, -x, -y or -z";

    /// Parses `x`, `y`, `z`, `-x`, `-y`, `-z` (also `+x` ...).
    pub fn parse(s: &str) -> Option<Axis> {
        Some(match s.trim().trim_start_matches('+') {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            "-x" => Axis::NegX,
            "-y" => Axis::NegY,
            "-z" => Axis::NegZ,
            _ => return None,
        })
    }

    /// The unit vector.
    pub fn vector(self) -> Vector3<f64> {
        match self {
            Axis::X => Vector3::x(),
            Axis::Y => Vector3::y(),
            Axis::Z => Vector3::z(),
            Axis::NegX => -Vector3::x(),
            Axis::NegY => -Vector3::y(),
            Axis::NegZ => -Vector3::z(),
        }
    }

    /// The spelling of [`Axis::parse`].
    pub fn as_str(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
            Axis::NegX => "-x",
            Axis::NegY => "-y",
            Axis::NegZ => "-z",
        }
    }
}

/// The grasp convention of a robot's end-effector link: the tool-frame axis that points at the
/// object (approach) and the one along which the fingers close. Grasps are generated in the object
/// frame as gripper poses whose x is the approach and y the closing direction; [`ToolFrame::grasp_to_tool`]
/// maps them onto this tool frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ToolFrame {
    /// The axis pointing out of the tool, at the object. Default x.
    pub approach: Axis,
    /// The axis the fingers close along. Default y.
    pub closing: Axis,
}

impl Default for ToolFrame {
    fn default() -> Self {
        ToolFrame {
            approach: Axis::X,
            closing: Axis::Y,
        }
    }
}

impl ToolFrame {
    /// The rotation M with M·approach = x and M·closing = y: a grasp G (x approach, y closing)
    /// becomes the tool pose G·M. `None` for the default convention (M = identity), so the shipped
    /// robots' grasps are bit-for-bit what they were.
    pub fn grasp_to_tool(&self) -> Option<UnitQuaternion<f64>> {
        if *self == ToolFrame::default() {
            return None;
        }
        let a = self.approach.vector();
        let c = self.closing.vector();
        // Rows a, c, a × c: maps a to x, c to y (and is a rotation since a ⟂ c).
        let m = Matrix3::from_rows(&[a.transpose(), c.transpose(), a.cross(&c).transpose()]);
        Some(UnitQuaternion::from_rotation_matrix(
            &Rotation3::from_matrix_unchecked(m),
        ))
    }
}

/// A parsed robot description file.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// The file, for messages.
    pub file: String,
    /// The directory the relative paths are resolved against.
    pub dir: PathBuf,
    /// The URDF path as written (relative to `dir`).
    pub urdf: PathBuf,
    /// The SRDF path as written (relative to `dir`).
    pub srdf: PathBuf,
    /// The end-effector link; `None` = the SRDF's `<end_effector parent_link>`.
    pub end_effector: Option<String>,
    /// The tool frame's grasp convention.
    pub tool: ToolFrame,
    /// The SRDF group state of start and goal. Default `initial`.
    pub initial_state: String,
    /// The SRDF planning group; `None` = `arm`, else the end effector's `parent_group`.
    pub group: Option<String>,
    /// The SRDF group state giving the movable joints outside the group. Default `fixed`.
    pub fixed_state: String,
    /// The GMM file of the FoliatedRepMap planners, as written (relative to `dir`).
    pub gmm: Option<PathBuf>,
    /// Position (m) of the robot's root link in the world.
    pub mount_position: [f64; 3],
    /// Roll, pitch, yaw (rad, URDF convention: R = Rz(yaw)·Ry(pitch)·Rx(roll)) of the root.
    pub mount_rpy: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDescription {
    urdf: Option<String>,
    srdf: Option<String>,
    end_effector: Option<String>,
    approach_axis: Option<String>,
    closing_axis: Option<String>,
    initial_state: Option<String>,
    group: Option<String>,
    fixed_state: Option<String>,
    gmm: Option<String>,
    mount: Option<RawMount>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMount {
    position: Option<Vec<f64>>,
    rpy: Option<Vec<f64>>,
}

fn err(file: &str, field: &str, message: impl Into<String>) -> WorldError {
    WorldError::Description {
        file: file.to_owned(),
        field: field.to_owned(),
        message: message.into(),
    }
}

impl Description {
    /// Reads and parses the description file at `path`.
    ///
    /// # Errors
    /// [`WorldError::Io`] when it cannot be read, [`WorldError::Description`] as [`Description::parse`].
    pub fn load(path: &Path) -> Result<Description, WorldError> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
        Description::parse(
            &path.display().to_string(),
            path.parent().map(Path::to_path_buf).unwrap_or_default(),
            &text,
        )
    }

    /// Parses description text; `file` names it in messages, `dir` resolves its relative paths.
    ///
    /// # Errors
    /// [`WorldError::Description`] naming the file, the field and what was expected: malformed
    /// TOML, an unknown key, a missing `urdf` or `srdf`, an axis that is not one of
    /// [`Axis::NAMES`], a closing axis not perpendicular to the approach axis, a mount that is not
    /// three finite numbers, an empty name.
    pub fn parse(file: &str, dir: PathBuf, text: &str) -> Result<Description, WorldError> {
        let raw: RawDescription = toml::from_str(text).map_err(|e| WorldError::Robot {
            file: file.to_owned(),
            message: format!(
                "not a robot description (data/robots/README.md): {}",
                crate::limits::toml_message(text, &e)
            ),
        })?;
        let path = |field: &str, v: Option<String>| -> Result<PathBuf, WorldError> {
            match v {
                Some(s) if !s.trim().is_empty() => Ok(PathBuf::from(s)),
                Some(_) => Err(err(
                    file,
                    field,
                    "expected a file path, got an empty string",
                )),
                None => Err(err(
                    file,
                    field,
                    format!("missing (expected the {field} file, relative to this file)"),
                )),
            }
        };
        let urdf = path("urdf", raw.urdf)?;
        let srdf = path("srdf", raw.srdf)?;
        let name = |field: &str, v: Option<String>| -> Result<Option<String>, WorldError> {
            match v {
                Some(s) if s.trim().is_empty() => {
                    Err(err(file, field, "expected a name, got an empty string"))
                }
                other => Ok(other),
            }
        };
        let end_effector = name("end_effector", raw.end_effector)?;
        let group = name("group", raw.group)?;
        let initial_state =
            name("initial_state", raw.initial_state)?.unwrap_or_else(|| "initial".to_owned());
        let fixed_state =
            name("fixed_state", raw.fixed_state)?.unwrap_or_else(|| "fixed".to_owned());
        let axis = |field: &str, v: Option<String>, default: Axis| -> Result<Axis, WorldError> {
            match v {
                None => Ok(default),
                Some(s) => Axis::parse(&s).ok_or_else(|| {
                    err(
                        file,
                        field,
                        format!("`{s}`, expected one of {}", Axis::NAMES),
                    )
                }),
            }
        };
        let tool = ToolFrame {
            approach: axis("approach_axis", raw.approach_axis, Axis::X)?,
            closing: axis("closing_axis", raw.closing_axis, Axis::Y)?,
        };
        if tool.approach.vector().dot(&tool.closing.vector()) != 0.0 {
            return Err(err(
                file,
                "closing_axis",
                format!(
                    "`{}` is not perpendicular to approach_axis `{}` (expected another axis)",
                    tool.closing.as_str(),
                    tool.approach.as_str()
                ),
            ));
        }
        let gmm = match raw.gmm {
            Some(s) if s.trim().is_empty() => {
                return Err(err(
                    file,
                    "gmm",
                    "expected a file path, got an empty string",
                ))
            }
            other => other.map(PathBuf::from),
        };
        let triple = |field: &str, v: Option<Vec<f64>>| -> Result<[f64; 3], WorldError> {
            let Some(v) = v else {
                return Ok([0.0; 3]);
            };
            let max = crate::limits::MAX_ABS_COORDINATE;
            if v.len() != 3 {
                return Err(err(
                    file,
                    field,
                    format!("{} value(s), expected exactly 3 numbers", v.len()),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite() || x.abs() > max) {
                return Err(err(
                    file,
                    field,
                    format!("{x} is not a finite number of magnitude at most {max}"),
                ));
            }
            Ok([v[0], v[1], v[2]])
        };
        let (mount_position, mount_rpy) = match raw.mount {
            None => ([0.0; 3], [0.0; 3]),
            Some(m) => (
                triple("mount.position", m.position)?,
                triple("mount.rpy", m.rpy)?,
            ),
        };
        Ok(Description {
            file: file.to_owned(),
            dir,
            urdf,
            srdf,
            end_effector,
            tool,
            initial_state,
            group,
            fixed_state,
            gmm,
            mount_position,
            mount_rpy,
        })
    }

    /// The mount as an isometry: the root link's pose in the world.
    pub fn mount(&self) -> Isometry3<f64> {
        let [x, y, z] = self.mount_position;
        let [r, p, yaw] = self.mount_rpy;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, yaw),
        )
    }

    /// Whether the mount is the identity (the root at the world origin).
    pub fn mount_is_identity(&self) -> bool {
        self.mount_position == [0.0; 3] && self.mount_rpy == [0.0; 3]
    }

    /// A path of the description resolved against its directory, lexically normalised
    /// (`data/robots/fetch/../../gmm/x.json` is `data/gmm/x.json`).
    pub fn resolve(&self, p: &Path) -> PathBuf {
        normalize(&self.dir.join(p))
    }
}

/// Removes `.` and resolves `..` against the preceding component, without touching the disk.
pub(crate) fn normalize(p: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) => {}
                _ => out.push(c),
            },
            other => out.push(other),
        }
    }
    out.iter().collect()
}

/// The URDF with a root link `mount_link` added in front of `root`, joined to it by a fixed joint
/// whose origin is the mount: every link's pose, Jacobian, IK target and collision shape is then in
/// the world frame, the C++ shim unchanged.
pub(crate) fn mounted_urdf(
    urdf: &str,
    root: &str,
    mount_link: &str,
    position: [f64; 3],
    rpy: [f64; 3],
) -> Option<String> {
    let end = urdf.rfind("</robot>")?;
    let [x, y, z] = position;
    let [r, p, w] = rpy;
    let insert = format!(
        "  <!-- Added by foliated from the description file's `mount`. -->\n  <link name=\"{mount_link}\"/>\n  <joint name=\"{mount_link}_joint\" type=\"fixed\">\n    <parent link=\"{mount_link}\"/>\n    <child link=\"{root}\"/>\n    <origin xyz=\"{x:?} {y:?} {z:?}\" rpy=\"{r:?} {p:?} {w:?}\"/>\n  </joint>\n"
    );
    Some(format!("{}{insert}{}", &urdf[..end], &urdf[end..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Description, WorldError> {
        Description::parse("r.toml", PathBuf::from("d"), text)
    }

    #[test]
    fn defaults_are_the_shipped_convention() {
        let d = parse("urdf = \"a.urdf\"\nsrdf = \"a.srdf\"\n").unwrap();
        assert_eq!(d.tool, ToolFrame::default());
        assert!(d.tool.grasp_to_tool().is_none());
        assert_eq!(d.initial_state, "initial");
        assert_eq!(d.fixed_state, "fixed");
        assert!(d.mount_is_identity());
        assert_eq!(
            d.resolve(Path::new("../x/a.urdf")),
            PathBuf::from("x/a.urdf")
        );
    }

    #[test]
    fn the_tool_rotation_maps_the_grasp_axes_onto_the_tool_axes() {
        let t = ToolFrame {
            approach: Axis::Z,
            closing: Axis::NegY,
        };
        let m = t.grasp_to_tool().unwrap();
        // A grasp G (x = approach, y = closing) becomes G·M: (G·M)·z = G·x, (G·M)·(−y) = G·y.
        assert!((m * Vector3::z() - Vector3::x()).norm() < 1e-12);
        assert!((m * -Vector3::y() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn errors_name_the_file_the_field_and_what_was_expected() {
        let cases = [
            ("srdf = \"a.srdf\"", "`urdf`", "missing"),
            (
                "urdf = \"a\"\nsrdf = \"b\"\ncolour = 1",
                "description",
                "unknown field `colour`",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\napproach_axis = \"w\"",
                "`approach_axis`",
                "x, y, z",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\napproach_axis = \"z\"\nclosing_axis = \"-z\"",
                "`closing_axis`",
                "perpendicular",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\nmount = { position = [0, 0] }",
                "`mount.position`",
                "exactly 3",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\nmount = { rpy = [0, nan, 0] }",
                "`mount.rpy`",
                "finite",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\nmount = { position = [0, 0, 0], yaw = 1 }",
                "description",
                "unknown field `yaw`",
            ),
            (
                "urdf = \"a\"\nsrdf = \"b\"\ninitial_state = \"\"",
                "`initial_state`",
                "empty",
            ),
            ("urdf = 3\nsrdf = \"b\"", "description", "string"),
        ];
        for (text, field, what) in cases {
            let e = parse(text).unwrap_err().to_string();
            assert!(e.starts_with("r.toml: "), "{e}");
            assert!(e.contains(field), "{text:?}: {e}");
            assert!(e.contains(what), "{text:?}: {e}");
        }
    }

    #[test]
    fn the_mount_joint_is_added_before_the_end_of_the_urdf() {
        let u = mounted_urdf(
            "<robot name=\"r\"><link name=\"base\"/></robot>",
            "base",
            "world",
            [0.1, 0.0, 0.5],
            [0.0, 0.0, 1.5],
        )
        .unwrap();
        assert!(u.contains("<child link=\"base\"/>"), "{u}");
        assert!(u.contains("xyz=\"0.1 0.0 0.5\" rpy=\"0.0 0.0 1.5\""), "{u}");
        assert!(u.trim_end().ends_with("</robot>"));
    }
}
