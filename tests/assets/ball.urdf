<?xml version="1.0"?>
<!-- A tiny fixture: a free solid sphere of 1 kg and radius 0.05 m (inertia 2/5 m r^2 = 1e-3
     kg m^2), with a massless frame 'ball_contact' at its centre for the contact sphere.
     Used by the physics tests (tests/integration/test_engine.py, tests/unit/test_kernel.py). -->
<robot name="ball">
  <link name="ball">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="ball_contact"/>
  <joint name="ball_contact_joint" type="fixed">
    <parent link="ball"/>
    <child link="ball_contact"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
