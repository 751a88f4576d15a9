<?xml version="1.0"?>
<!-- A 2-axis gantry (lateral y and vertical z slides) carrying a spherical wrist (z, y, x
     axes through one point), written for the tests of arm-kinematics. The last wrist joint
     is continuous. -->
<robot name="gantry_wrist">
  <link name="frame"/>
  <link name="carriage_y"/>
  <link name="carriage_z"/>
  <link name="wrist_base"/>
  <link name="wrist_1"/>
  <link name="wrist_2"/>
  <link name="flange"/>
  <joint name="rail_y" type="prismatic">
    <parent link="frame"/>
    <child link="carriage_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" velocity="3" effort="100"/>
  </joint>
  <joint name="rail_z" type="prismatic">
    <parent link="carriage_y"/>
    <child link="carriage_z"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.8" velocity="3" effort="100"/>
  </joint>
  <joint name="drop" type="fixed">
    <parent link="carriage_z"/>
    <child link="wrist_base"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="wrist_z" type="revolute">
    <parent link="wrist_base"/>
    <child link="wrist_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="10" effort="10"/>
  </joint>
  <joint name="wrist_y" type="revolute">
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="10" effort="10"/>
  </joint>
  <joint name="wrist_x" type="continuous">
    <parent link="wrist_2"/>
    <child link="flange"/>
    <axis xyz="1 0 0"/>
    <limit velocity="10" effort="10"/>
  </joint>
</robot>
