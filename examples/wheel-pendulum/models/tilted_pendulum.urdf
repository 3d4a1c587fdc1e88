<?xml version="1.0"?>
<!-- One link on a hinge about a tilted axis, its inertial frame rotated and its inertia full:
     the URDF conventions (origin rpy = Rz Ry Rx, axis in the joint frame, inertia in the
     inertial frame) checked against a closed form (tests/urdf_closed_form.rs). -->
<robot name="TiltedPendulum">
  <link name="base"/>
  <joint name="hinge" type="revolute">
    <origin xyz="0.1 -0.2 1.0" rpy="0.3 -0.5 0.7"/>
    <parent link="base"/>
    <child link="bob"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="bob">
    <inertial>
      <origin xyz="0.05 0.3 -0.4" rpy="0.2 0.4 -0.6"/>
      <mass value="1.7"/>
      <inertia ixx="0.031" ixy="0.002" ixz="-0.004" iyy="0.025" iyz="0.003" izz="0.018"/>
    </inertial>
  </link>
</robot>
