<?xml version="1.0"?>
<!-- Generated from config/hoap2.toml by `rhythm urdf`; edit the TOML, not this file. -->
<robot name="HOAP-2">
  <material name="shell"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="joint"><color rgba="0.2 0.3 0.8 1"/></material>
  <link name="torso">
    <visual><origin xyz="0 0 -0.06" rpy="0 0 0"/><geometry><box size="0.08 0.182 0.14"/></geometry><material name="shell"/></visual>
  </link>
  <link name="right_shoulder_pitch_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.199"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><sphere radius="0.022"/></geometry><material name="joint"/></visual>
  </link>
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso"/><child link="right_shoulder_pitch_link"/>
    <origin xyz="0 -0.111 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.588" upper="2.635" velocity="5" effort="9"/>
  </joint>
  <link name="right_shoulder_roll_link">
    <inertial><origin xyz="0 0 -0.025" rpy="0 0 0"/><mass value="0.201"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_pitch_link"/><child link="right_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1.676" upper="0.017" velocity="5" effort="9"/>
  </joint>
  <link name="right_upper_arm_yaw_link">
    <inertial><origin xyz="0 0 -0.076" rpy="0 0 0"/><mass value="0.218"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 -0.0505" rpy="0 0 0"/><geometry><cylinder radius="0.018" length="0.101"/></geometry><material name="shell"/></visual>
  </link>
  <joint name="right_upper_arm_yaw" type="revolute">
    <parent link="right_shoulder_roll_link"/><child link="right_upper_arm_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.588" upper="1.588" velocity="5" effort="9"/>
  </joint>
  <link name="right_elbow_link">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.168"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><sphere radius="0.018"/></geometry><material name="joint"/></visual>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="shell"/></visual>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm_yaw_link"/><child link="right_elbow_link"/>
    <origin xyz="0 0 -0.101" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.007" upper="0.017" velocity="5" effort="9"/>
  </joint>
  <link name="right_hand"><visual><geometry><sphere radius="0.02"/></geometry><material name="shell"/></visual></link>
  <joint name="right_hand_fixed" type="fixed">
    <parent link="right_elbow_link"/><child link="right_hand"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
  </joint>
  <link name="left_shoulder_pitch_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.199"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><sphere radius="0.022"/></geometry><material name="joint"/></visual>
  </link>
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso"/><child link="left_shoulder_pitch_link"/>
    <origin xyz="0 0.111 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.588" upper="2.635" velocity="5" effort="9"/>
  </joint>
  <link name="left_shoulder_roll_link">
    <inertial><origin xyz="0 0 -0.025" rpy="0 0 0"/><mass value="0.201"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_pitch_link"/><child link="left_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.017" upper="1.676" velocity="5" effort="9"/>
  </joint>
  <link name="left_upper_arm_yaw_link">
    <inertial><origin xyz="0 0 -0.076" rpy="0 0 0"/><mass value="0.218"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 -0.0505" rpy="0 0 0"/><geometry><cylinder radius="0.018" length="0.101"/></geometry><material name="shell"/></visual>
  </link>
  <joint name="left_upper_arm_yaw" type="revolute">
    <parent link="left_shoulder_roll_link"/><child link="left_upper_arm_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.588" upper="1.588" velocity="5" effort="9"/>
  </joint>
  <link name="left_elbow_link">
    <inertial><origin xyz="0 0 -0.05" rpy="0 0 0"/><mass value="0.168"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><sphere radius="0.018"/></geometry><material name="joint"/></visual>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.015" length="0.1"/></geometry><material name="shell"/></visual>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm_yaw_link"/><child link="left_elbow_link"/>
    <origin xyz="0 0 -0.101" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.007" upper="0.017" velocity="5" effort="9"/>
  </joint>
  <link name="left_hand"><visual><geometry><sphere radius="0.02"/></geometry><material name="shell"/></visual></link>
  <joint name="left_hand_fixed" type="fixed">
    <parent link="left_elbow_link"/><child link="left_hand"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
  </joint>
</robot>
