#!/usr/bin/env python3
"""Writes panda.urdf and panda.srdf (beside this script) from the published kinematic facts of
the Franka Emika Panda, in the MoveIt conventions (panda_link0 .. panda_link8, panda_hand,
panda_hand_tcp, panda_leftfinger/panda_rightfinger; groups panda_arm and hand; states ready,
open, close). Run: python3 data/robots/panda/make_panda.py  (standard library only).

Sources of every number:
  [DH]  Franka Control Interface documentation, "Robot and interface specifications",
        https://frankaemika.github.io/docs/control_parameters.html : the modified (Craig)
        Denavit-Hartenberg table a, d, alpha of joints 1..7 and the flange (d = 0.107 m), the joint
        position limits q_min/q_max, the joint velocity limits and the joint torque limits.
        (The same table is in Peter Corke's Robotics Toolbox, roboticstoolbox/models/DH/Panda.py,
        which cites that page.)
  [HAND] The same page and the Franka Hand product data: the hand is mounted on the flange turned
        by -pi/4 about the flange z axis; the fingers slide along the hand's y axis, each from 0 to
        0.04 m (an 8 cm stroke), their joints 0.0584 m above the flange; the tool centre point
        (between the finger pads) is 0.1034 m from the flange along z.
  [READY] The `ready` pose (0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4): libfranka's examples and
        panda_moveit_config's `ready` group state.
Collision geometry is ours: capsules and boxes chosen to enclose the published link outline
(link housings about 0.12 m across, the hand 0.2 m wide), not copied from any mesh.
"""

import math
import os

PI = math.pi

# [DH] modified DH rows (a, d, alpha) of joints 1..7, then the flange (fixed joint 8).
DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -PI / 2),
    (0.0, 0.316, PI / 2),
    (0.0825, 0.0, PI / 2),
    (-0.0825, 0.384, -PI / 2),
    (0.0, 0.0, PI / 2),
    (0.088, 0.0, PI / 2),
]
FLANGE_D = 0.107
# [DH] joint position limits (rad), velocity limits (rad/s), torque limits (Nm).
Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
VEL = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
TORQUE = [87, 87, 87, 87, 12, 12, 12]
# [HAND]
HAND_YAW = -PI / 4
FINGER_Z = 0.0584
FINGER_MAX = 0.04
TCP_Z = 0.1034
# [READY]
READY = [0.0, -PI / 4, 0.0, -3 * PI / 4, 0.0, PI / 2, PI / 4]


def num(x):
    """A number as written in the URDF: shortest round-trip form, no -0."""
    x = 0.0 if abs(x) < 1e-15 else x
    return repr(float(x))


def dh_origin(a, d, alpha):
    """Modified DH T = Rx(alpha) Tx(a) Tz(d) (then Rz(theta) about the joint axis z):
    translation (a, -d sin(alpha), d cos(alpha)), rotation rpy (alpha, 0, 0)."""
    return (a, -d * math.sin(alpha), d * math.cos(alpha)), (alpha, 0.0, 0.0)


def capsule(xyz, rpy, radius, length, note):
    return (
        f'    <!-- {note} -->\n'
        f'    <collision name="capsule">\n'
        f'      <origin xyz="{" ".join(num(v) for v in xyz)}" rpy="{" ".join(num(v) for v in rpy)}"/>\n'
        f'      <geometry><cylinder radius="{num(radius)}" length="{num(length)}"/></geometry>\n'
        f'    </collision>\n'
    )


def box(xyz, size, note):
    return (
        f'    <!-- {note} -->\n'
        f'    <collision>\n'
        f'      <origin xyz="{" ".join(num(v) for v in xyz)}" rpy="0.0 0.0 0.0"/>\n'
        f'      <geometry><box size="{" ".join(num(v) for v in size)}"/></geometry>\n'
        f'    </collision>\n'
    )


# Our collision shapes per link, in the link's (DH) frame. A capsule is a segment of `length`
# along the local z axis of its origin, swept by `radius` (data/robots/README.md, "Capsules").
# rpy (pi/2, 0, 0) lays the segment along -y, (0, pi/2, 0) along x.
SHAPES = {
    "panda_link0": [
        capsule((-0.04, 0.0, 0.07), (0, 0, 0), 0.09, 0.05, "base housing, 0.14 m tall"),
    ],
    "panda_link1": [
        capsule((0.0, 0.0, -0.13), (0, 0, 0), 0.065, 0.17, "shoulder column, joint 1 up to joint 2"),
    ],
    "panda_link2": [
        capsule((0.0, 0.0, 0.0), (0, 0, 0), 0.065, 0.08, "joint 2 housing, along its axis"),
        capsule((0.0, -0.06, 0.0), (PI / 2, 0, 0), 0.06, 0.12, "upper arm, first part (along -y to joint 3)"),
    ],
    "panda_link3": [
        capsule((0.0, 0.0, -0.12), (0, 0, 0), 0.06, 0.16, "upper arm, second part (down to joint 2)"),
    ],
    "panda_link4": [
        capsule((0.0, 0.0, 0.0), (0, 0, 0), 0.06, 0.09, "elbow housing, along joint 4's axis"),
        capsule((-0.04, 0.06, 0.0), (PI / 2, 0, 0), 0.055, 0.1, "forearm root, towards joint 5"),
    ],
    "panda_link5": [
        capsule((0.0, 0.0, -0.17), (0, 0, 0), 0.055, 0.24, "forearm, up to the wrist"),
    ],
    "panda_link6": [
        capsule((0.0, 0.0, 0.0), (0, 0, 0), 0.055, 0.06, "wrist housing, along joint 6's axis"),
        capsule((0.044, 0.0, 0.0), (0, PI / 2, 0), 0.05, 0.088, "wrist offset to joint 7"),
    ],
    "panda_link7": [
        capsule((0.0, 0.0, 0.035), (0, 0, 0), 0.045, 0.06, "flange housing, joint 7 to the flange"),
    ],
    "panda_hand": [
        box((0.0, 0.0, 0.033), (0.05, 0.2, 0.066), "hand body, 0.2 m wide along the finger (y) axis"),
    ],
    "panda_leftfinger": [
        box((0.0, 0.009, 0.027), (0.022, 0.018, 0.054), "finger, its pad facing -y"),
    ],
    "panda_rightfinger": [
        box((0.0, -0.009, 0.027), (0.022, 0.018, 0.054), "finger, its pad facing +y"),
    ],
}


def urdf():
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Franka Emika Panda with the Franka Hand, primitive collision model, written for foliated by\n"
        "     data/robots/panda/make_panda.py (do not edit: run the script). Joint origins from the published\n"
        "     modified-DH table, limits from the published specifications; the sources of every number are in\n"
        "     the script. Link and joint names follow franka_description / MoveIt. No world placement: the\n"
        "     description file panda.toml mounts panda_link0 in the world. <collision name=\"capsule\"> +\n"
        "     <cylinder> = capsule (data/robots/README.md). -->\n",
        '<robot name="panda">\n',
    ]

    def link(name):
        out.append(f'  <link name="{name}">\n')
        for s in SHAPES.get(name, []):
            out.append(s)
        out.append("  </link>\n")

    link("panda_link0")
    for i, (a, d, alpha) in enumerate(DH):
        (x, y, z), (r, p, w) = dh_origin(a, d, alpha)
        out.append(
            f'  <!-- [DH] joint {i + 1}: a = {a}, d = {d}, alpha = {num(alpha)} -->\n'
            f'  <joint name="panda_joint{i + 1}" type="revolute">\n'
            f'    <parent link="panda_link{i}"/>\n'
            f'    <child link="panda_link{i + 1}"/>\n'
            f'    <origin xyz="{num(x)} {num(y)} {num(z)}" rpy="{num(r)} {num(p)} {num(w)}"/>\n'
            f'    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{Q_MIN[i]}" upper="{Q_MAX[i]}" effort="{TORQUE[i]}" velocity="{VEL[i]}"/>\n'
            f"  </joint>\n"
        )
        link(f"panda_link{i + 1}")
    out.append(
        f"  <!-- [DH] flange: d = {FLANGE_D} -->\n"
        '  <joint name="panda_joint8" type="fixed">\n'
        '    <parent link="panda_link7"/>\n'
        '    <child link="panda_link8"/>\n'
        f'    <origin xyz="0.0 0.0 {FLANGE_D}" rpy="0.0 0.0 0.0"/>\n'
        "  </joint>\n"
    )
    link("panda_link8")
    out.append(
        "  <!-- [HAND] the hand on the flange, turned by -pi/4 -->\n"
        '  <joint name="panda_hand_joint" type="fixed">\n'
        '    <parent link="panda_link8"/>\n'
        '    <child link="panda_hand"/>\n'
        f'    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 {num(HAND_YAW)}"/>\n'
        "  </joint>\n"
    )
    link("panda_hand")
    out.append(
        "  <!-- [HAND] tool centre point between the finger pads: z approaches, the fingers close along y -->\n"
        '  <joint name="panda_hand_tcp_joint" type="fixed">\n'
        '    <parent link="panda_hand"/>\n'
        '    <child link="panda_hand_tcp"/>\n'
        f'    <origin xyz="0.0 0.0 {TCP_Z}" rpy="0.0 0.0 0.0"/>\n'
        "  </joint>\n"
    )
    link("panda_hand_tcp")
    for side, sign in (("left", 1), ("right", -1)):
        out.append(
            f"  <!-- [HAND] {side} finger: slides along {'+' if sign > 0 else '-'}y, 0 .. {FINGER_MAX} m -->\n"
            f'  <joint name="panda_finger_joint{1 if sign > 0 else 2}" type="prismatic">\n'
            '    <parent link="panda_hand"/>\n'
            f'    <child link="panda_{side}finger"/>\n'
            f'    <origin xyz="0.0 0.0 {FINGER_Z}" rpy="0.0 0.0 0.0"/>\n'
            f'    <axis xyz="0 {sign} 0"/>\n'
            f'    <limit lower="0.0" upper="{FINGER_MAX}" effort="20" velocity="0.2"/>\n'
            "  </joint>\n"
        )
        link(f"panda_{side}finger")
    out.append("</robot>\n")
    return "".join(out)


def srdf():
    arm = [f"panda_link{i}" for i in range(8)] + ["panda_hand"]
    adjacent = [(arm[i], arm[i + 1]) for i in range(7)] + [
        ("panda_link7", "panda_hand"),  # through the flange panda_link8, which has no shape
        ("panda_hand", "panda_leftfinger"),
        ("panda_hand", "panda_rightfinger"),
        ("panda_leftfinger", "panda_rightfinger"),
    ]
    ready = "".join(
        f'    <joint name="panda_joint{i + 1}" value="{num(v)}"/>\n' for i, v in enumerate(READY)
    )
    pairs = "".join(
        f'  <disable_collisions link1="{a}" link2="{b}" reason="Adjacent"/>\n' for a, b in adjacent
    )
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Semantic description of panda.urdf in the MoveIt conventions (panda_moveit_config's group and\n"
        "     state names), written by data/robots/panda/make_panda.py. Disabled pairs: the adjacent links. -->\n"
        '<robot name="panda">\n'
        '  <virtual_joint name="virtual_joint" type="fixed" parent_frame="world" child_link="panda_link0"/>\n'
        '  <group name="panda_arm">\n'
        '    <chain base_link="panda_link0" tip_link="panda_link8"/>\n'
        "  </group>\n"
        '  <group name="hand">\n'
        '    <link name="panda_hand"/>\n'
        '    <link name="panda_leftfinger"/>\n'
        '    <link name="panda_rightfinger"/>\n'
        "  </group>\n"
        "  <!-- [READY] -->\n"
        '  <group_state name="ready" group="panda_arm">\n'
        f"{ready}"
        "  </group_state>\n"
        "  <!-- [HAND] fingers fully open (8 cm) and closed -->\n"
        '  <group_state name="open" group="hand">\n'
        f'    <joint name="panda_finger_joint1" value="{FINGER_MAX}"/>\n'
        f'    <joint name="panda_finger_joint2" value="{FINGER_MAX}"/>\n'
        "  </group_state>\n"
        '  <group_state name="close" group="hand">\n'
        '    <joint name="panda_finger_joint1" value="0.0"/>\n'
        '    <joint name="panda_finger_joint2" value="0.0"/>\n'
        "  </group_state>\n"
        '  <end_effector name="hand" parent_link="panda_link8" group="hand" parent_group="panda_arm"/>\n'
        f"{pairs}"
        "</robot>\n"
    )


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    for name, text in (("panda.urdf", urdf()), ("panda.srdf", srdf())):
        with open(os.path.join(here, name), "w") as f:
            f.write(text)
        print("wrote", os.path.join(here, name))
