<?xml version="1.0"?>
<!-- A tiny fixture: a 2 kg box with four point feet, one of them on a revolute "leg" joint.
     Used by tests/unit/test_vehicle.py to load a URDF that is not uavland's own. -->
<robot name="quad_box">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <link name="leg">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="leg_joint" type="revolute">
    <parent link="base"/>
    <child link="leg"/>
    <origin xyz="0.2 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <link name="foot_fl"/>
  <joint name="foot_fl_joint" type="fixed">
    <parent link="leg"/>
    <child link="foot_fl"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="foot_fr"/>
  <joint name="foot_fr_joint" type="fixed">
    <parent link="base"/>
    <child link="foot_fr"/>
    <origin xyz="0.2 -0.1 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="foot_hl"/>
  <joint name="foot_hl_joint" type="fixed">
    <parent link="base"/>
    <child link="foot_hl"/>
    <origin xyz="-0.2 0.1 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="foot_hr"/>
  <joint name="foot_hr_joint" type="fixed">
    <parent link="base"/>
    <child link="foot_hr"/>
    <origin xyz="-0.2 -0.1 -0.2" rpy="0 0 0"/>
  </joint>
</robot>
