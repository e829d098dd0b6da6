<?xml version="1.0"?>
<robot name="visuals">
  <material name="blue"><color rgba="0 0 0.8 1"/><texture filename="missing.png"/></material>
  <link name="base">
    <visual name="body"><origin xyz="0 0 0.1" rpy="0 0 0.5"/>
      <geometry><box size="0.3 0.2 0.2"/></geometry><material name="blue"/></visual>
    <visual><geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="own"><color rgba="1 0.5 0 0.5"/></material></visual>
  </link>
  <link name="head">
    <visual><geometry><sphere radius="0.1"/></geometry><material name="undefined"/></visual>
    <visual><geometry><mesh filename="package://none/meshes/head.stl" scale="0.001 0.001 0.001"/></geometry></visual>
    <visual><geometry><capsule radius="1" length="2"/></geometry></visual>
    <visual><origin xyz="1 2"/><geometry><box size="1 1 1"/></geometry></visual>
  </link>
  <joint name="neck" type="continuous"><parent link="base"/><child link="head"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/></joint>
</robot>
