<?xml version="1.0"?>
<!-- Franka Emika Panda with the Franka Hand, primitive collision model, written for foliated by
     data/robots/panda/make_panda.py (do not edit: run the script). Joint origins from the published
     modified-DH table, limits from the published specifications; the sources of every number are in
     the script. Link and joint names follow franka_description / MoveIt. No world placement: the
     description file panda.toml mounts panda_link0 in the world. <collision name="capsule"> +
     <cylinder> = capsule (data/robots/README.md). -->
<robot name="panda">
  <link name="panda_link0">
    <!-- base housing, 0.14 m tall -->
    <collision name="capsule">
      <origin xyz="-0.04 0.0 0.07" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.09" length="0.05"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 1: a = 0.0, d = 0.333, alpha = 0.0 -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0.0 0.0 0.333" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <!-- shoulder column, joint 1 up to joint 2 -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 -0.13" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.065" length="0.17"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 2: a = 0.0, d = 0.0, alpha = -1.5707963267948966 -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <!-- joint 2 housing, along its axis -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.065" length="0.08"/></geometry>
    </collision>
    <!-- upper arm, first part (along -y to joint 3) -->
    <collision name="capsule">
      <origin xyz="0.0 -0.06 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 3: a = 0.0, d = 0.316, alpha = 1.5707963267948966 -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0.0 -0.316 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <!-- upper arm, second part (down to joint 2) -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 -0.12" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.16"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 4: a = 0.0825, d = 0.0, alpha = 1.5707963267948966 -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <!-- elbow housing, along joint 4's axis -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.09"/></geometry>
    </collision>
    <!-- forearm root, towards joint 5 -->
    <collision name="capsule">
      <origin xyz="-0.04 0.06 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.055" length="0.1"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 5: a = -0.0825, d = 0.384, alpha = -1.5707963267948966 -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <!-- forearm, up to the wrist -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 -0.17" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.055" length="0.24"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 6: a = 0.0, d = 0.0, alpha = 1.5707963267948966 -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <!-- wrist housing, along joint 6's axis -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.055" length="0.06"/></geometry>
    </collision>
    <!-- wrist offset to joint 7 -->
    <collision name="capsule">
      <origin xyz="0.044 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
      <geometry><cylinder radius="0.05" length="0.088"/></geometry>
    </collision>
  </link>
  <!-- [DH] joint 7: a = 0.088, d = 0.0, alpha = 1.5707963267948966 -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <!-- flange housing, joint 7 to the flange -->
    <collision name="capsule">
      <origin xyz="0.0 0.0 0.035" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <!-- [DH] flange: d = 0.107 -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0.0 0.0 0.107" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="panda_link8">
  </link>
  <!-- [HAND] the hand on the flange, turned by -pi/4 -->
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 -0.7853981633974483"/>
  </joint>
  <link name="panda_hand">
    <!-- hand body, 0.2 m wide along the finger (y) axis -->
    <collision>
      <origin xyz="0.0 0.0 0.033" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.05 0.2 0.066"/></geometry>
    </collision>
  </link>
  <!-- [HAND] tool centre point between the finger pads: z approaches, the fingers close along y -->
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0.0 0.0 0.1034" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="panda_hand_tcp">
  </link>
  <!-- [HAND] left finger: slides along +y, 0 .. 0.04 m -->
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0.0 0.0 0.0584" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="panda_leftfinger">
    <!-- finger, its pad facing -y -->
    <collision>
      <origin xyz="0.0 0.009 0.027" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.022 0.018 0.054"/></geometry>
    </collision>
  </link>
  <!-- [HAND] right finger: slides along -y, 0 .. 0.04 m -->
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0.0 0.0 0.0584" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="panda_rightfinger">
    <!-- finger, its pad facing +y -->
    <collision>
      <origin xyz="0.0 -0.009 0.027" rpy="0.0 0.0 0.0"/>
      <geometry><box size="0.022 0.018 0.054"/></geometry>
    </collision>
  </link>
</robot>
