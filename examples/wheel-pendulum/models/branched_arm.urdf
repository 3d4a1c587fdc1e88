<?xml version="1.0"?>
<!-- A 9-joint tree for the articulated-body algorithm (models/ of the example crate):
     a six-link trunk and two branches (one link with a hand, two links); axes X, Y, Z and
     tilted, two sliders,
     a joint origin turned by rpy, an inertial frame turned, products of inertia, a damper, a
     hand welded on by a fixed joint. -->
<robot name="branched_arm">
  <link name="base"/>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 -0.024 0.06" rpy="0 0 0"/>
      <mass value="0.91"/>
      <inertia ixx="0.0111" ixy="0.0000" ixz="0.0000" iyy="0.0129" iyz="0.0000" izz="0.0103"/>
    </inertial>
  </link>
  <link name="l2">
    <inertial>
      <origin xyz="0.02 -0.012 0.07" rpy="0 0 0"/>
      <mass value="1.02"/>
      <inertia ixx="0.0122" ixy="0.0000" ixz="0.0000" iyy="0.0138" iyz="0.0000" izz="0.0116"/>
    </inertial>
  </link>
  <link name="l3">
    <inertial>
      <origin xyz="0.00 -0.024 0.08" rpy="0 0 0"/>
      <mass value="1.13"/>
      <inertia ixx="0.0133" ixy="0.0000" ixz="0.0000" iyy="0.0147" iyz="0.0000" izz="0.0129"/>
    </inertial>
  </link>
  <link name="l4">
    <inertial>
      <origin xyz="0.01 -0.012 0.05" rpy="0.3 0 0"/>
      <mass value="1.24"/>
      <inertia ixx="0.0144" ixy="0.0000" ixz="0.0000" iyy="0.0156" iyz="0.0000" izz="0.0142"/>
    </inertial>
  </link>
  <link name="a1">
    <inertial>
      <origin xyz="0.02 -0.024 0.06" rpy="0 0 0"/>
      <mass value="1.35"/>
      <inertia ixx="0.0155" ixy="0.0000" ixz="0.0000" iyy="0.0165" iyz="0.0000" izz="0.0155"/>
    </inertial>
  </link>
  <link name="a2">
    <inertial>
      <origin xyz="0.00 -0.012 0.07" rpy="0 0 0"/>
      <mass value="1.46"/>
      <inertia ixx="0.0166" ixy="0.0004" ixz="-0.0003" iyy="0.0174" iyz="0.0002" izz="0.0168"/>
    </inertial>
  </link>
  <link name="a3">
    <inertial>
      <origin xyz="0.01 -0.024 0.08" rpy="0 0 0"/>
      <mass value="1.57"/>
      <inertia ixx="0.0177" ixy="0.0000" ixz="0.0000" iyy="0.0183" iyz="0.0000" izz="0.0181"/>
    </inertial>
  </link>
  <link name="b1">
    <inertial>
      <origin xyz="0.02 -0.012 0.05" rpy="0 0 0"/>
      <mass value="1.68"/>
      <inertia ixx="0.0188" ixy="0.0000" ixz="0.0000" iyy="0.0192" iyz="0.0000" izz="0.0194"/>
    </inertial>
  </link>
  <link name="b2">
    <inertial>
      <origin xyz="0.00 -0.024 0.06" rpy="0 0 0"/>
      <mass value="1.79"/>
      <inertia ixx="0.0199" ixy="0.0000" ixz="0.0000" iyy="0.0201" iyz="0.0000" izz="0.0207"/>
    </inertial>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0 0.03 0.01"/>
      <mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="j01" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j02" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.05 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j03" type="prismatic">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j04" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.01 0 0.2" rpy="0 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
    <dynamics damping="0.3"/>
  </joint>
  <joint name="j05" type="revolute">
    <parent link="l4"/>
    <child link="a1"/>
    <origin xyz="0 0.15 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j06" type="revolute">
    <parent link="a1"/>
    <child link="a2"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j07" type="continuous">
    <parent link="a2"/>
    <child link="a3"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="j08" type="revolute">
    <parent link="a2"/>
    <child link="b1"/>
    <origin xyz="0 -0.15 0.1" rpy="0.5 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="j09" type="prismatic">
    <parent link="b1"/>
    <child link="b2"/>
    <origin xyz="0 -0.2 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="hand_weld" type="fixed">
    <parent link="a3"/>
    <child link="hand"/>
    <origin xyz="0 0.1 0" rpy="0 0 0.5"/>
  </joint>
</robot>
