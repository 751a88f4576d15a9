<?xml version="1.0"?>
<!-- A planar 3-link arm (links 0.4, 0.3, 0.2 m, all axes +z) written for the tests of
     arm-kinematics, with a fixed tool joint and a side branch that the chain must skip. -->
<robot name="planar3">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <link name="sensor"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3" effort="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3" effort="10"/>
  </joint>
  <joint name="sensor_mount" type="fixed">
    <parent link="l1"/>
    <child link="sensor"/>
    <origin xyz="0.1 0.05 0" rpy="0 0 0.3"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3" effort="10"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="l3"/>
    <child link="tip"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>
