<?xml version="1.0"?>
<!-- A 7-joint serial arm shipped with pyrobocop: the joint layout, limits and masses of a typical
     7-DoF collaborative arm (alternating vertical and horizontal axes), with box collision shapes.
     Lengths in m, masses in kg, limits in rad, rad/s and N m. -->
<robot name="chain7">
  <link name="base">
    <inertial><origin xyz="0 0 0.15"/><mass value="4.0"/><inertia ixx="0.0385333" ixy="0" ixz="0" iyy="0.0385333" iyz="0" izz="0.0170667"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.16 0.16 0.3"/></geometry></collision>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0"/><mass value="3.0"/><inertia ixx="0.0098" ixy="0" ixz="0" iyy="0.0098" iyz="0" izz="0.0098"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.14 0.14 0.14"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 0.158"/><mass value="3.0"/><inertia ixx="0.051124" ixy="0" ixz="0" iyy="0.051124" iyz="0" izz="0.0072"/></inertial>
    <collision><origin xyz="0 0 0.158"/><geometry><box size="0.12 0.12 0.436"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0.0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/></joint>
  <link name="link3">
    <inertial><origin xyz="0 0 0"/><mass value="2.5"/><inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.12 0.12 0.12"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 0 0.316" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/></joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0.192"/><mass value="2.5"/><inertia ixx="0.0508867" ixy="0" ixz="0" iyy="0.0508867" iyz="0" izz="0.00416667"/></inertial>
    <collision><origin xyz="0 0 0.192"/><geometry><box size="0.1 0.1 0.484"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0 0 0.0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.0718" upper="3.0718" effort="87" velocity="2.175"/></joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0"/><mass value="2.0"/><inertia ixx="0.00333333" ixy="0" ixz="0" iyy="0.00333333" iyz="0" izz="0.00333333"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0 0.384" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/></joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0.0535"/><mass value="1.5"/><inertia ixx="0.00586363" ixy="0" ixz="0" iyy="0.00586363" iyz="0" izz="0.002025"/></inertial>
    <collision><origin xyz="0 0 0.0535"/><geometry><box size="0.09 0.09 0.197"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0 0 0.0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.7525" upper="3.7525" effort="12" velocity="2.61"/></joint>
  <link name="link7">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.08 0.08 0.08"/></geometry></collision>
  </link>
  <joint name="joint7" type="revolute"><parent link="link6"/><child link="link7"/><origin xyz="0 0 0.107" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/></joint>
  <link name="hand">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.7"/><inertia ixx="0.00291667" ixy="0" ixz="0" iyy="0.000956667" iyz="0" izz="0.00270667"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.08 0.2 0.1"/></geometry></collision>
  </link>
  <joint name="hand_joint" type="fixed"><parent link="link7"/><child link="hand"/><origin xyz="0 0 0.05" rpy="0 0 -0.785398"/></joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed"><parent link="hand"/><child link="tcp"/><origin xyz="0 0 0.1"/></joint>
</robot>
