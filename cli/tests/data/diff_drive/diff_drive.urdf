<?xml version="1.0"?>
<robot name="diff_drive">
  <link name="chassis">
    <inertial><origin xyz="0.05 0 0.1"/><mass value="5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.15"/></inertial>
  </link>
  <joint name="left" type="continuous"><origin xyz="0 0.2 0"/><parent link="chassis"/><child link="left_wheel"/><axis xyz="0 1 0"/></joint>
  <link name="left_wheel"><inertial><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
  <joint name="right" type="continuous"><origin xyz="0 -0.2 0"/><parent link="chassis"/><child link="right_wheel"/><axis xyz="0 1 0"/></joint>
  <link name="right_wheel"><inertial><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial></link>
</robot>
