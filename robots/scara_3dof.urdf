<?xml version="1.0"?>
<!-- The first three axes of a SCARA arm (two vertical revolute axes, one vertical prismatic
     quill), tip = the quill's tool point (task xyz). Dimensions of the class of a 600 mm-reach
     SCARA (l1 = 0.325 m, l2 = 0.275 m, 0.4 m column); masses and inertias are illustrative,
     not a vendor's data. The quill feels gravity (axis vertical); the joints have viscous
     friction (<dynamics damping>). The prismatic joint makes J affine in the offsets,
     Ĵ = J0 + Σ ϕk,i Ji (docs/chain.md). -->
<robot name="scara_3dof">
  <link name="base_link"/>
  <joint name="axis1" type="revolute">
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="arm1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="6"/>
    <dynamics damping="0.8" friction="0"/>
  </joint>
  <link name="arm1">
    <inertial>
      <origin xyz="0.16 0 0.02" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.3" iyz="0" izz="0.3"/>
    </inertial>
  </link>
  <joint name="axis2" type="revolute">
    <origin xyz="0.325 0 0" rpy="0 0 0"/>
    <parent link="arm1"/>
    <child link="arm2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="6"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="arm2">
    <inertial>
      <origin xyz="0.13 0.005 -0.01" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.01" ixy="0.0005" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="quill" type="prismatic">
    <origin xyz="0.275 0 0" rpy="0 0 0"/>
    <parent link="arm2"/>
    <child link="quill_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0" effort="200" velocity="1"/>
    <dynamics damping="2.0" friction="0"/>
  </joint>
  <link name="quill_link">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="quill_link"/>
    <child link="tool"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
