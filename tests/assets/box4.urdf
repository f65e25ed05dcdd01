<?xml version="1.0"?>
<!-- A tiny fixture: a rigid 0.4 x 0.3 x 0.1 m box of 4 kg (inertia m (b^2 + c^2) / 12 about each
     axis) with four massless contact frames at its bottom corners (z = -0.05 m).
     Used by the static-penetration test of tests/integration/test_engine.py. -->
<robot name="box4">
  <link name="box">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.0333333333333" ixy="0" ixz="0" iyy="0.0566666666667" iyz="0"
               izz="0.0833333333333"/>
    </inertial>
  </link>
  <link name="corner_fl"/>
  <joint name="corner_fl_joint" type="fixed">
    <parent link="box"/>
    <child link="corner_fl"/>
    <origin xyz="0.2 0.15 -0.05" rpy="0 0 0"/>
  </joint>
  <link name="corner_fr"/>
  <joint name="corner_fr_joint" type="fixed">
    <parent link="box"/>
    <child link="corner_fr"/>
    <origin xyz="0.2 -0.15 -0.05" rpy="0 0 0"/>
  </joint>
  <link name="corner_hl"/>
  <joint name="corner_hl_joint" type="fixed">
    <parent link="box"/>
    <child link="corner_hl"/>
    <origin xyz="-0.2 0.15 -0.05" rpy="0 0 0"/>
  </joint>
  <link name="corner_hr"/>
  <joint name="corner_hr_joint" type="fixed">
    <parent link="box"/>
    <child link="corner_hr"/>
    <origin xyz="-0.2 -0.15 -0.05" rpy="0 0 0"/>
  </joint>
</robot>
