<?xml version="1.0"?>
<!-- table1: Table 1 of Nakanishi, Fukuda, Koditschek (ICRA 1998): the identified robot
     Written by brachio 0.1.0 (brachio model export). The robot moves in the y-z plane (the
     hinge axes are x); the joint positions are brachio's theta1 (pivot) and theta2 (elbow), rad.
     The elbow torque constant is K = 1.752 N*m/V: the effort limit is K times the voltage limit.
     Read back with: brachio model import FILE.urdf --pivot-link link1 --elbow-joint elbow
       --tip-frame gripper --torque-constant 1.752 -->
<robot name="table1">
  <link name="bar"/>
  <link name="bar_behind"/>
  <joint name="bar_behind" type="fixed">
    <parent link="bar"/>
    <child link="bar_behind"/>
    <origin xyz="0 -0.6 0" rpy="0 0 0"/>
  </joint>
  <link name="bar_ahead"/>
  <joint name="bar_ahead" type="fixed">
    <parent link="bar"/>
    <child link="bar_ahead"/>
    <origin xyz="0 0.6 0" rpy="0 0 0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.414" rpy="0 0 0"/>
      <mass value="3.499"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>
    </inertial>
  </link>
  <joint name="pivot" type="continuous">
    <parent link="bar"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.02" friction="0.02"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.333" rpy="0 0 0"/>
      <mass value="1.232"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.033" iyz="0" izz="0.033"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="17.52" velocity="12.566370614359172"/>
    <dynamics damping="0.14" friction="0.45"/>
  </joint>
  <link name="gripper"/>
  <joint name="gripper" type="fixed">
    <parent link="link2"/>
    <child link="gripper"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
  </joint>
</robot>
