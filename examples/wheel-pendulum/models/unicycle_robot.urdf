<?xml version="1.0"?>
<!-- The thesis' unicycle (chapter 4) as a robot description: the frame (a rod) is the root
     link, its origin at the wheel's axle; the wheel turns on it about Y, the reaction disk
     about X, 0.6 m above the axle. The numbers are those of models/unicycle.toml. What URDF
     cannot say — the frame's pose over the ground, the wheel rolling — is in
     unicycle_robot.toml, which imports this file (tests/urdf_import.rs). -->
<robot name="UnicycleRobot">
  <link name="frame">
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.6"/></geometry>
    </visual>
  </link>
  <joint name="wheel_joint" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="frame"/>
    <child link="wheel"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.25" length="0.04"/></geometry>
    </visual>
  </link>
  <joint name="disk_joint" type="continuous">
    <origin xyz="0 0 0.6" rpy="0 0 0"/>
    <parent link="frame"/>
    <child link="disk"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="disk">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.2" length="0.02"/></geometry>
    </visual>
  </link>
</robot>
