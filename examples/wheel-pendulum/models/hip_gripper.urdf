<?xml version="1.0"?>
<!-- What humanoid and gripper URDFs hold besides an arm's joints: a two-axis hip written as two
     hinges with a massless link between them, turning mimic joints (a
     finger that follows the other mirrored, multiplier -1 with an offset; a knuckle that turns
     twice as fast about a tilted axis), a massless tool frame.
     Checked against Pinocchio's mimic model (cli/tests/urdf.rs). -->
<robot name="hip_gripper">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <joint name="hip_z" type="revolute">
    <origin xyz="0 0.1 -0.05" rpy="0 0 0"/>
    <parent link="pelvis"/>
    <child link="hip_virtual"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="5"/>
  </joint>
  <link name="hip_virtual"/>
  <joint name="hip_x" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="hip_virtual"/>
    <child link="thigh"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="100" velocity="5"/>
  </joint>
  <link name="thigh">
    <inertial>
      <origin xyz="0.01 0.02 -0.2" rpy="0.2 0 0.1"/>
      <mass value="3.0"/>
      <inertia ixx="0.06" ixy="0.001" ixz="-0.002" iyy="0.055" iyz="0.0015" izz="0.01"/>
    </inertial>
  </link>
  <joint name="wrist" type="continuous">
    <origin xyz="0 0 -0.4" rpy="0.3 0 0"/>
    <parent link="thigh"/>
    <child link="palm"/>
    <axis xyz="0 0.6 0.8"/>
  </joint>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="tool" type="fixed">
    <origin xyz="0 0 -0.08" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="tool_frame"/>
  </joint>
  <link name="tool_frame"/>
  <joint name="finger_a" type="revolute">
    <origin xyz="0.02 0 -0.06" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="finger_a_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <link name="finger_a_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000005"/>
    </inertial>
  </link>
  <joint name="finger_b" type="revolute">
    <origin xyz="-0.02 0 -0.06" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="finger_b_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
    <mimic joint="finger_a" multiplier="-1" offset="0.1"/>
  </joint>
  <link name="finger_b_link">
    <inertial>
      <origin xyz="0 0.005 -0.02" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000005"/>
    </inertial>
  </link>
  <joint name="knuckle" type="revolute">
    <origin xyz="0 0.03 -0.05" rpy="0 0 0"/>
    <parent link="palm"/>
    <child link="knuckle_link"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2" upper="2" effort="10" velocity="5"/>
    <mimic joint="finger_a" multiplier="2"/>
  </joint>
  <link name="knuckle_link">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.00004" iyz="0" izz="0.00005"/>
    </inertial>
  </link>
</robot>
