<?xml version="1.0"?>
<!-- A small arm with what real URDFs hold: a massless root and tool frame, a revolute joint
     about a tilted axis, a prismatic joint, a continuous joint about -Z, a massive link
     welded to a moving one, rotated inertial frames with products of inertia, joint damping,
     visuals (a box, a cylinder turned onto X, a sphere; the motor draws as its inertia box),
     a finger that mimics the slide (travel -0.5 slide + 0.01, no coordinate of its own)
     (tests/urdf_closed_form.rs: energy and power balance; cli/tests/urdf.rs: Pinocchio). -->
<robot name="tilted_arm">
  <link name="base_link"/>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.4" rpy="0.1 -0.2 0.3"/>
    <parent link="base_link"/>
    <child link="upper"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.15 0.02 -0.01" rpy="0.4 0 -0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.012" ixy="0.001" ixz="0.0005" iyy="0.05" iyz="-0.0008" izz="0.048"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.04 0.04"/></geometry>
    </visual>
  </link>
  <joint name="slide" type="prismatic">
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <parent link="upper"/>
    <child link="carriage"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="100" velocity="1"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.02 0 0.01" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.08"/></geometry>
    </visual>
  </link>
  <joint name="mount" type="fixed">
    <origin xyz="0.05 0 0.03" rpy="0 1.5707963267948966 0"/>
    <parent link="carriage"/>
    <child link="motor"/>
  </joint>
  <link name="motor">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="wrist" type="continuous">
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <parent link="motor"/>
    <child link="hand"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.01 0.02 0.03" rpy="0.5 0.1 0.2"/>
      <mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0.00005" ixz="0" iyy="0.0004" iyz="0.00002" izz="0.0003"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </visual>
  </link>
  <joint name="tcp_joint" type="fixed">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <parent link="hand"/>
    <child link="tcp"/>
  </joint>
  <link name="tcp"/>
  <joint name="finger" type="prismatic">
    <origin xyz="0.02 0 0.05" rpy="0 0 0"/>
    <parent link="hand"/>
    <child link="finger_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="slide" multiplier="-0.5" offset="0.01"/>
  </joint>
  <link name="finger_link">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
