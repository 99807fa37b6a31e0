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

/// The SRDF names a robot description chooses ([`Srdf::parse_with`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SrdfNames {
    /// The planning group; `None` = `arm`, else the end effector's `parent_group`.
    pub group: Option<String>,
    /// The group state of start and goal.
    pub initial: String,
    /// The group state of the movable joints outside the group.
    pub fixed: String,
}

impl Default for SrdfNames {
    fn default() -> Self {
        SrdfNames {
            group: None,
            initial: "initial".into(),
            fixed: "fixed".into(),
        }
    }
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
    check_urdf_numbers(file, &doc)?;
    let mut links = Vec::new();
    for l in root.children().filter(|n| n.has_tag_name("link")) {
        let lname = l
            .attribute("name")
            .ok_or_else(|| robot_err(file, "a <link> has no `name`"))?;
        links.push(lname);
        crate::limits::at_most(file, "link", links.len(), crate::limits::MAX_LINKS)?;
    }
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
    check_tree(file, &links, &joints)?;
    Ok((name, joints))
}

/// The links and joints form one tree: unique link names, joints between declared links, each
/// link with at most one parent, exactly one root, every link reachable from it (so no cycle).
fn check_tree(file: &str, links: &[&str], joints: &[UrdfJoint]) -> Result<(), WorldError> {
    let mut declared = std::collections::HashSet::new();
    for l in links {
        if !declared.insert(*l) {
            return Err(robot_err(file, format!("link `{l}` is declared twice")));
        }
    }
    let mut joint_names = std::collections::HashSet::new();
    let mut parent_of: HashMap<&str, &UrdfJoint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&str>> = HashMap::new();
    for j in joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(robot_err(
                file,
                format!("joint `{}` is declared twice", j.name),
            ));
        }
        for l in [&j.parent, &j.child] {
            if !declared.contains(l.as_str()) {
                return Err(robot_err(
                    file,
                    format!("joint `{}`: link `{l}` is not a <link>", j.name),
                ));
            }
        }
        if j.parent == j.child {
            return Err(robot_err(
                file,
                format!("joint `{}`: link `{}` is its own parent", j.name, j.child),
            ));
        }
        if let Some(first) = parent_of.insert(j.child.as_str(), j) {
            return Err(robot_err(
                file,
                format!(
                    "link `{}` has two parents (joints `{}` and `{}`); a URDF is a tree",
                    j.child, first.name, j.name
                ),
            ));
        }
        children
            .entry(j.parent.as_str())
            .or_default()
            .push(j.child.as_str());
    }
    let roots: Vec<&str> = links
        .iter()
        .copied()
        .filter(|l| !parent_of.contains_key(l))
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(robot_err(
                file,
                "no root link (every link has a parent: the joints form a cycle)",
            ))
        }
        many => {
            return Err(robot_err(
                file,
                format!(
                    "{} root links ({}); a URDF has exactly one",
                    many.len(),
                    many.iter().take(5).copied().collect::<Vec<_>>().join(", ")
                ),
            ))
        }
    };
    let mut seen = std::collections::HashSet::from([root]);
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        for c in children.get(l).into_iter().flatten() {
            if seen.insert(c) {
                stack.push(c);
            }
        }
    }
    if let Some(l) = links.iter().find(|l| !seen.contains(*l)) {
        return Err(robot_err(
            file,
            format!("link `{l}` is not reachable from the root `{root}` (the joints form a cycle)"),
        ));
    }
    Ok(())
}

/// Every number a URDF element carries is finite, sizes and scales positive, and coordinates of
/// at most [`crate::limits::MAX_ABS_COORDINATE`].
fn check_urdf_numbers(file: &str, doc: &roxmltree::Document) -> Result<(), WorldError> {
    let max = crate::limits::MAX_ABS_COORDINATE;
    for n in doc.descendants().filter(|n| n.is_element()) {
        let tag = n.tag_name().name();
        // (attribute, count of numbers (0 = any), must be > 0)
        let rules: &[(&str, usize, bool)] = match tag {
            "origin" => &[("xyz", 3, false), ("rpy", 3, false)],
            "axis" => &[("xyz", 3, false)],
            "box" => &[("size", 3, true)],
            "cylinder" | "capsule" => &[("radius", 1, true), ("length", 1, true)],
            "sphere" => &[("radius", 1, true)],
            "mesh" => &[("scale", 3, true)],
            "limit" => &[
                ("lower", 1, false),
                ("upper", 1, false),
                ("effort", 1, false),
                ("velocity", 1, false),
            ],
            "mass" => &[("value", 1, false)],
            "inertia" => &[
                ("ixx", 1, false),
                ("ixy", 1, false),
                ("ixz", 1, false),
                ("iyy", 1, false),
                ("iyz", 1, false),
                ("izz", 1, false),
            ],
            _ => &[],
        };
        for (key, count, positive) in rules {
            let Some(raw) = n.attribute(*key) else {
                continue;
            };
            let owner = n
                .ancestors()
                .find(|a| a.has_tag_name("link") || a.has_tag_name("joint"))
                .map(|a| {
                    format!(
                        "{} `{}`: ",
                        a.tag_name().name(),
                        a.attribute("name").unwrap_or("?")
                    )
                })
                .unwrap_or_default();
            let bad = |what: &str| {
                robot_err(
                    file,
                    format!("{owner}<{tag} {key}=\"{raw}\">: expected {what}"),
                )
            };
            let values: Vec<f64> = raw
                .split_whitespace()
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|_| bad("numbers"))?;
            if values.len() != *count {
                return Err(bad(&format!("{count} number(s)")));
            }
            if values.iter().any(|v| !v.is_finite() || v.abs() > max) {
                return Err(bad(&format!("finite numbers of magnitude at most {max}")));
            }
            if *positive && values.iter().any(|v| *v <= 0.0) {
                return Err(bad("positive numbers"));
            }
        }
    }
    Ok(())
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
        Srdf::parse_with(file, srdf, joints, &SrdfNames::default())
    }

    /// [`Srdf::parse`] with the names a robot description chose: the planning group (by default
    /// `arm`, else the `<end_effector parent_group>`), the group state of start and goal (by
    /// default `initial`) and the one giving the joints outside the group (by default `fixed`).
    /// Without a group `gripper`, the gripper links are those of the end effector's `group`
    /// (MoveIt's `hand`).
    pub(crate) fn parse_with(
        file: &str,
        srdf: &str,
        joints: &[UrdfJoint],
        names: &SrdfNames,
    ) -> Result<Srdf, WorldError> {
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
        let ee_node = root.children().find(|n| n.has_tag_name("end_effector"));
        let group_name: String = match &names.group {
            Some(g) => g.clone(),
            None if groups.iter().any(|g| g.attribute("name") == Some("arm")) => "arm".into(),
            None => ee_node
                .and_then(|e| e.attribute("parent_group"))
                .unwrap_or("arm")
                .to_owned(),
        };
        let group_name = group_name.as_str();
        let arm = groups
            .iter()
            .find(|g| g.attribute("name") == Some(group_name))
            .ok_or_else(|| {
                robot_err(
                    file,
                    format!("no <group name=\"{group_name}\"> (the planning group)"),
                )
            })?;
        for item in arm.children().filter(|n| n.is_element()) {
            match item.tag_name().name() {
                "joint" => {
                    let name = attr(item, "name")?;
                    let j = by_name.get(name.as_str()).ok_or_else(|| {
                        robot_err(
                            file,
                            format!(
                                "group `{group_name}`: <joint name=\"{name}\"> is not a URDF joint"
                            ),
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
                        format!(
                            "group `{group_name}`: <{other}> not supported (use <joint> or <chain>)"
                        ),
                    ))
                }
            }
        }
        if out.group_joints.is_empty() {
            return Err(robot_err(
                file,
                format!("group `{group_name}` has no movable joints"),
            ));
        }
        crate::limits::at_most(
            file,
            &format!("group `{group_name}` joints"),
            out.group_joints.len(),
            crate::limits::MAX_GROUP_JOINTS,
        )?;
        let mut in_group = std::collections::HashSet::new();
        if let Some(j) = out
            .group_joints
            .iter()
            .find(|j| !in_group.insert(j.as_str()))
        {
            return Err(robot_err(
                file,
                format!("group `{group_name}`: joint `{j}` is listed twice"),
            ));
        }
        let gripper_name = if groups
            .iter()
            .any(|g| g.attribute("name") == Some("gripper"))
        {
            "gripper"
        } else {
            ee_node
                .and_then(|e| e.attribute("group"))
                .unwrap_or("gripper")
        };
        if let Some(g) = groups
            .iter()
            .find(|g| g.attribute("name") == Some(gripper_name))
        {
            for l in g.children().filter(|n| n.has_tag_name("link")) {
                let name = attr(l, "name")?;
                if !links.contains(name.as_str()) {
                    return Err(robot_err(
                        file,
                        format!("group `{gripper_name}`: link `{name}` is not a URDF link"),
                    ));
                }
                out.gripper_links.push(name);
            }
        }
        let ee = ee_node.ok_or_else(|| robot_err(file, "no <end_effector parent_link=\"..\"/>"))?;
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
        let mut found_initial = false;
        for state in root.children().filter(|n| n.has_tag_name("group_state")) {
            let sname = attr(state, "name")?;
            let mut values = HashMap::new();
            for j in state.children().filter(|n| n.has_tag_name("joint")) {
                let name = attr(j, "name")?;
                let raw = attr(j, "value")?;
                let value: f64 = raw
                    .trim()
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        robot_err(
                            file,
                            format!(
                            "group_state `{sname}`: joint `{name}` value `{raw}` is not a finite number"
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
            if sname == names.fixed {
                let mut v: Vec<_> = values.iter().map(|(k, v)| (k.clone(), *v)).collect();
                v.sort_by(|a, b| a.0.cmp(&b.0));
                out.fixed_joints = v;
            }
            if sname == names.initial {
                found_initial = true;
                out.initial = out
                    .group_joints
                    .iter()
                    .map(|j| {
                        values.get(j).copied().ok_or_else(|| {
                            robot_err(file, format!("group_state `{sname}`: no value for `{j}`"))
                        })
                    })
                    .collect::<Result<_, _>>()?;
            }
        }
        if !found_initial && names.initial != "initial" {
            return Err(robot_err(
                file,
                format!(
                    "no <group_state name=\"{}\"> (the description's initial_state)",
                    names.initial
                ),
            ));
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
    // A tree has at most `joints.len()` joints between two links; the bound also ends the walk
    // on a cyclic input that got past `check_tree`.
    let mut steps = 0;
    while link != base {
        steps += 1;
        if steps > joints.len() {
            return Err(robot_err(
                file,
                format!(
                    "<chain base_link=\"{base}\" tip_link=\"{tip}\">: does not terminate (a cycle)"
                ),
            ));
        }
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
