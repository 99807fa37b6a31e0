//! The SRDF facts the planner needs, read with `roxmltree` (Debian has no srdfdom).
//!
//! Read from the SRDF: the planning group `arm` (a `<chain base_link tip_link/>` or a list of
//! `<joint name/>`, root to tip), the end effector (`<end_effector parent_link/>`), the gripper
//! links (group `gripper`: they may touch the manipulated object), `<disable_collisions>` pairs,
//! and two group states: `fixed` (values of joints outside the group) and `initial` (the arm's
//! start configuration of every task).

use std::collections::HashMap;

use super::WorldError;

/// Semantic facts of one robot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Srdf {
    /// Robot name (the `<robot name>` attribute).
    pub name: String,
    /// Actuated joints of the planning group, root to tip.
    pub group_joints: Vec<String>,
    /// The end-effector link (grasp frame).
    pub end_effector: String,
    /// Links allowed to touch the manipulated object.
    pub gripper_links: Vec<String>,
    /// Values of joints outside the group.
    pub fixed_joints: Vec<(String, f64)>,
    /// The arm's initial configuration, in group order (empty when the SRDF has none).
    pub initial: Vec<f64>,
    /// Link pairs never checked for self-collision.
    pub disabled_pairs: Vec<(String, String)>,
}

/// Joint structure of a URDF: enough to resolve a `<chain>` (name, type, parent link, child link).
#[derive(Debug, Clone)]
pub(crate) struct UrdfJoint {
    pub name: String,
    pub kind: String,
    pub parent: String,
    pub child: String,
}

/// Reads the joints of a URDF document (names, types, parent and child links).
pub(crate) fn urdf_joints(file: &str, urdf: &str) -> Result<(String, Vec<UrdfJoint>), WorldError> {
    let doc =
        roxmltree::Document::parse(urdf).map_err(|e| robot_err(file, format!("not XML: {e}")))?;
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(robot_err(file, "the root element must be <robot>"));
    }
    let name = root.attribute("name").unwrap_or("robot").to_owned();
    let mut joints = Vec::new();
    for j in root.children().filter(|n| n.has_tag_name("joint")) {
        let jname = j
            .attribute("name")
            .ok_or_else(|| robot_err(file, "a <joint> has no `name`"))?;
        let link_of = |tag: &str| -> Result<String, WorldError> {
            j.children()
                .find(|c| c.has_tag_name(tag))
                .and_then(|c| c.attribute("link"))
                .map(str::to_owned)
                .ok_or_else(|| {
                    robot_err(
                        file,
                        format!("joint `{jname}`: <{tag} link=\"..\"/> missing"),
                    )
                })
        };
        joints.push(UrdfJoint {
            name: jname.to_owned(),
            kind: j.attribute("type").unwrap_or("").to_owned(),
            parent: link_of("parent")?,
            child: link_of("child")?,
        });
    }
    Ok((name, joints))
}

fn robot_err(file: &str, message: impl Into<String>) -> WorldError {
    WorldError::Robot {
        file: file.to_owned(),
        message: message.into(),
    }
}

impl Srdf {
    /// Parses `srdf` (named `file` in messages) against the joints of the URDF.
    ///
    /// # Errors
    /// [`WorldError::Robot`] naming the file and the element when the XML is malformed, the group
    /// `arm` or the end effector is missing, or an element names an unknown joint or link.
    pub(crate) fn parse(file: &str, srdf: &str, joints: &[UrdfJoint]) -> Result<Srdf, WorldError> {
        let doc = roxmltree::Document::parse(srdf)
            .map_err(|e| robot_err(file, format!("not XML: {e}")))?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(robot_err(file, "the root element must be <robot>"));
        }
        let mut out = Srdf {
            name: root.attribute("name").unwrap_or("robot").to_owned(),
            ..Default::default()
        };
        let by_name: HashMap<&str, &UrdfJoint> =
            joints.iter().map(|j| (j.name.as_str(), j)).collect();
        let links: std::collections::HashSet<&str> = joints
            .iter()
            .flat_map(|j| [j.parent.as_str(), j.child.as_str()])
            .collect();
        let attr = |n: roxmltree::Node, key: &str| -> Result<String, WorldError> {
            n.attribute(key).map(str::to_owned).ok_or_else(|| {
                robot_err(
                    file,
                    format!("<{}> without `{key}` attribute", n.tag_name().name()),
                )
            })
        };

        let groups: Vec<_> = root
            .children()
            .filter(|n| n.has_tag_name("group"))
            .collect();
        let arm = groups
            .iter()
            .find(|g| g.attribute("name") == Some("arm"))
            .ok_or_else(|| robot_err(file, "no <group name=\"arm\"> (the planning group)"))?;
        for item in arm.children().filter(|n| n.is_element()) {
            match item.tag_name().name() {
                "joint" => {
                    let name = attr(item, "name")?;
                    let j = by_name.get(name.as_str()).ok_or_else(|| {
                        robot_err(
                            file,
                            format!("group `arm`: <joint name=\"{name}\"> is not a URDF joint"),
                        )
                    })?;
                    if j.kind != "fixed" {
                        out.group_joints.push(name);
                    }
                }
                "chain" => {
                    let base = attr(item, "base_link")?;
                    let tip = attr(item, "tip_link")?;
                    out.group_joints.extend(chain(file, joints, &base, &tip)?);
                }
                other => {
                    return Err(robot_err(
                        file,
                        format!("group `arm`: <{other}> not supported (use <joint> or <chain>)"),
                    ))
                }
            }
        }
        if out.group_joints.is_empty() {
            return Err(robot_err(file, "group `arm` has no movable joints"));
        }
        if let Some(g) = groups
            .iter()
            .find(|g| g.attribute("name") == Some("gripper"))
        {
            for l in g.children().filter(|n| n.has_tag_name("link")) {
                let name = attr(l, "name")?;
                if !links.contains(name.as_str()) {
                    return Err(robot_err(
                        file,
                        format!("group `gripper`: link `{name}` is not a URDF link"),
                    ));
                }
                out.gripper_links.push(name);
            }
        }
        let ee = root
            .children()
            .find(|n| n.has_tag_name("end_effector"))
            .ok_or_else(|| robot_err(file, "no <end_effector parent_link=\"..\"/>"))?;
        out.end_effector = attr(ee, "parent_link")?;
        if !links.contains(out.end_effector.as_str()) {
            return Err(robot_err(
                file,
                format!(
                    "<end_effector>: parent_link `{}` is not a URDF link",
                    out.end_effector
                ),
            ));
        }
        for d in root
            .children()
            .filter(|n| n.has_tag_name("disable_collisions"))
        {
            let (a, b) = (attr(d, "link1")?, attr(d, "link2")?);
            for l in [&a, &b] {
                if !links.contains(l.as_str()) {
                    return Err(robot_err(
                        file,
                        format!("<disable_collisions>: `{l}` is not a URDF link"),
                    ));
                }
            }
            out.disabled_pairs.push((a, b));
        }
        for state in root.children().filter(|n| n.has_tag_name("group_state")) {
            let sname = attr(state, "name")?;
            let mut values = HashMap::new();
            for j in state.children().filter(|n| n.has_tag_name("joint")) {
                let name = attr(j, "name")?;
                let raw = attr(j, "value")?;
                let value: f64 = raw.trim().parse().map_err(|_| {
                    robot_err(
                        file,
                        format!(
                            "group_state `{sname}`: joint `{name}` value `{raw}` is not a number"
                        ),
                    )
                })?;
                if !by_name.contains_key(name.as_str()) {
                    return Err(robot_err(
                        file,
                        format!("group_state `{sname}`: `{name}` is not a URDF joint"),
                    ));
                }
                values.insert(name, value);
            }
            match sname.as_str() {
                "fixed" => {
                    let mut v: Vec<_> = values.into_iter().collect();
                    v.sort_by(|a, b| a.0.cmp(&b.0));
                    out.fixed_joints = v;
                }
                "initial" => {
                    out.initial = out
                        .group_joints
                        .iter()
                        .map(|j| {
                            values.get(j).copied().ok_or_else(|| {
                                robot_err(
                                    file,
                                    format!("group_state `initial`: no value for `{j}`"),
                                )
                            })
                        })
                        .collect::<Result<_, _>>()?;
                }
                _ => {}
            }
        }
        Ok(out)
    }
}

/// The movable joints from `base` to `tip`, root first.
fn chain(
    file: &str,
    joints: &[UrdfJoint],
    base: &str,
    tip: &str,
) -> Result<Vec<String>, WorldError> {
    let mut out = Vec::new();
    let mut link = tip.to_owned();
    while link != base {
        let j = joints.iter().find(|j| j.child == link).ok_or_else(|| {
            robot_err(file, format!("<chain base_link=\"{base}\" tip_link=\"{tip}\">: `{base}` is not an ancestor of `{tip}`"))
        })?;
        if j.kind != "fixed" {
            out.push(j.name.clone());
        }
        link = j.parent.clone();
    }
    out.reverse();
    Ok(out)
}
