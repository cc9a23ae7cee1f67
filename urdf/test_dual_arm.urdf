<?xml version="1.0"?>
<!-- A small dual-arm robot for unit tests, with forward kinematics easy to write down by hand.
     Each arm: a yaw joint at the mount, a pitch joint 0.3 m above it, a pitch joint 0.3 m further
     along x, and a tool point 0.2 m beyond. The right arm's yaw is continuous. -->
<robot name="test_dual_arm">
  <link name="base"/>
  <link name="torso"/>
  <joint name="torso_fixed" type="fixed">
    <parent link="base"/><child link="torso"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
  </joint>

  <link name="left_mount"/>
  <joint name="left_mount_fixed" type="fixed">
    <parent link="torso"/><child link="left_mount"/>
    <origin xyz="0 0.2 0" rpy="0 0 0"/>
  </joint>
  <link name="left_link1"/>
  <joint name="left_j1" type="revolute">
    <parent link="left_mount"/><child link="left_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.0"/>
  </joint>
  <link name="left_link2"/>
  <joint name="left_j2" type="revolute">
    <parent link="left_link1"/><child link="left_link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.5"/>
  </joint>
  <link name="left_link3"/>
  <joint name="left_j3" type="revolute">
    <parent link="left_link2"/><child link="left_link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2.0"/>
  </joint>
  <link name="left_tool"/>
  <joint name="left_tool_fixed" type="fixed">
    <parent link="left_link3"/><child link="left_tool"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>

  <link name="right_mount"/>
  <joint name="right_mount_fixed" type="fixed">
    <parent link="torso"/><child link="right_mount"/>
    <origin xyz="0 -0.2 0" rpy="0 0 0"/>
  </joint>
  <link name="right_link1"/>
  <joint name="right_j1" type="continuous">
    <parent link="right_mount"/><child link="right_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="1.0"/>
  </joint>
  <link name="right_link2"/>
  <joint name="right_j2" type="revolute">
    <parent link="right_link1"/><child link="right_link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.5"/>
  </joint>
  <link name="right_link3"/>
  <joint name="right_j3" type="revolute">
    <parent link="right_link2"/><child link="right_link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2.0"/>
  </joint>
  <link name="right_tool"/>
  <joint name="right_tool_fixed" type="fixed">
    <parent link="right_link3"/><child link="right_tool"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>
