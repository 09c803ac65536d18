<?xml version="1.0"?>
<!-- The planar 2R arm of Zhou, Yang, Wang, Chen, Chen (Complexity 2020, 5070354), Sec. 4.1,
     holding a tool: l1 = 0.31 m, l2 = 0.35 m, tool length lo = 0.10 m at θo = 45° to link 2.
     Horizontal: both axes are vertical (z), so gravity along -z has no effect (G = 0).

     Kinematic parameters read from this file (docs/chain.md): ϕk = [joint2.x, tool.x, tool.y]
     = [l1, l2 + lo cos θo, lo sin θo], exactly the paper's (40).

     Inertias: chosen so that the paper's dynamic parameters come out exactly,
     ϕd = [a1, a2, a3, a4] = [0.6278, 0.2875, 0.1162, 0.2013] kg m² (src/robot.rs PAPER_PHI_D),
     with a1 = Izz1 + m2 l1² + Izz2, a2 = Izz2, a3 = l1 m2 cx2, a4 = -l1 m2 cy2 (Izz about the
     joint axes):
       link 1: m1 = 1 kg, c1 = (0.155, 0, 0), Izz about c1 = 0.027975 → Izz1 = 0.052;
       link 2 (with the tool): m2 = 3 kg, c2 = (a3, -a4) / (m2 l1), Izz about c2 = a2 - m2 |c2|².
     The paper gives only a1..a4; these masses are one physical arm that has them. Ixx, Iyy do
     not enter the planar dynamics; they are chosen to make each inertia physical. -->
<robot name="planar_2r_paper">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.155 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.027975"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <origin xyz="0.31 0 0" rpy="0 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.12494623655913979 -0.21645161290322582 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.1001114117238987"/>
    </inertial>
  </link>
  <!-- The end of link 2 (l2 = 0.35 m), then the grasped tool: lo = 0.1 m at θo = 45°. -->
  <joint name="link2_end_joint" type="fixed">
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link2_end"/>
  </joint>
  <link name="link2_end"/>
  <joint name="tool_joint" type="fixed">
    <origin xyz="0.07071067811865477 0.07071067811865475 0" rpy="0 0 0"/>
    <parent link="link2_end"/>
    <child link="tool"/>
  </joint>
  <link name="tool"/>
</robot>
