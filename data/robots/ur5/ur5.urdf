<?xml version="1.0"?>
<!-- UR5 arm on a pedestal with a two-finger parallel gripper, primitive collision model, written for foliated.
     Arm kinematics (base_link .. wrist_3_link, ee_link, tool0, base) copied verbatim from ur5_robot.urdf of
     example-robot-data 6.0.0 (ur_description, BSD-2-Clause). Arm collision shapes contain the spheres of
     ur5_spherized.urdf (KavrakiLab/vamp) plus a small margin. The pedestal, the world placement and the
     gripper are our own. <collision name="capsule"> + <cylinder> = capsule (see data/robots/README.md). -->
<robot name="ur5">
  <!-- world frame = the task frame (same as Fetch's base_link frame in the paper's tables) -->
  <link name="world"/>
  <!-- UR5 mounting pose in the world (our choice, see data/robots/README.md) -->
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.25 -0.3 0.8" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <!-- base housing -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
  </link>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 -3.14159265359"/>
  </joint>
  <link name="base"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.089159" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <!-- shoulder housing, pan axis to the lift axis -->
    <collision name="capsule">
      <origin xyz="0 0.067925 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.085" length="0.13585"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 0.13585 0.0" rpy="0.0 1.57079632679 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <!-- upper arm tube with shoulder-lift and elbow ends -->
    <collision name="capsule">
      <origin xyz="0 0 0.2125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.425"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.0 -0.1197 0.425" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150.0" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <!-- elbow housing -->
    <collision name="capsule">
      <origin xyz="0 0.05985 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.085" length="0.1197"/></geometry>
    </collision>
    <!-- forearm tube up to the wrist 1 axis -->
    <collision name="capsule">
      <origin xyz="0 0 0.196125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.39225"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0.0 0.0 0.39225" rpy="0.0 1.57079632679 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <!-- wrist 1 body (wrist 2 housing) -->
    <collision name="capsule">
      <origin xyz="0 0.09 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.0 0.093 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <!-- wrist 2 body (wrist 3 housing) -->
    <collision name="capsule">
      <origin xyz="0 0 0.09" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <!-- wrist 3 disc and tool flange -->
    <collision name="capsule">
      <origin xyz="0 0.055 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.045" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="ee_link"/>
    <origin xyz="0.0 0.0823 0.0" rpy="0.0 0.0 1.57079632679"/>
  </joint>
  <link name="ee_link"/>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.57079632679 0 0"/>
  </joint>
  <link name="tool0"/>
  <!-- our pedestal: a fixed box column under base_link, down to the floor (world z = 0) -->
  <joint name="pedestal_joint" type="fixed">
    <parent link="world"/>
    <child link="pedestal_link"/>
    <origin xyz="0.25 -0.3 0.8" rpy="0 0 0"/>
  </joint>
  <link name="pedestal_link">
    <!-- pedestal column from the floor up to the UR5 mounting plate -->
    <collision>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <geometry><box size="0.15 0.15 0.8"/></geometry>
    </collision>
  </link>
  <!-- our gripper: 0.15 m from the flange to the fingertips; gripper_link is the grasp frame,
       x = approach axis (= tool0 z, out of the flange), y = finger closing axis, like Fetch's gripper_link -->
  <joint name="gripper_base_joint" type="fixed">
    <parent link="tool0"/>
    <child link="gripper_base_link"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <link name="gripper_base_link">
    <!-- gripper body (coupling, motor, finger guides) -->
    <collision>
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.121 0.07"/></geometry>
    </collision>
  </link>
  <joint name="gripper_joint" type="fixed">
    <parent link="gripper_base_link"/>
    <child link="gripper_link"/>
    <origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_link"/>
  <joint name="r_gripper_finger_joint" type="fixed">
    <parent link="gripper_link"/>
    <child link="r_gripper_finger_link"/>
    <origin xyz="0 0.0505 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_finger_link">
    <!-- finger (open) -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.016 0.03"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_finger_joint" type="fixed">
    <parent link="gripper_link"/>
    <child link="l_gripper_finger_link"/>
    <origin xyz="0 -0.0505 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_finger_link">
    <!-- finger (open) -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.016 0.03"/></geometry>
    </collision>
  </link>
</robot>
