<?xml version="1.0"?>
<!-- link1 has two child joints (elbow and gripper_arm): a tree; with tip link2 the
     link link2b (behind gripper_arm, off the path) is merged into link1 at gripper_arm = 0 -->
<robot name="branch">
  <link name="base_link"/>
  <link name="link1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="link2"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="link2b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="shoulder" type="revolute"><origin xyz="0 0 0"/><parent link="base_link"/><child link="link1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><origin xyz="0.3 0 0"/><parent link="link1"/><child link="link2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="gripper_arm" type="revolute"><origin xyz="0.3 0 0"/><parent link="link1"/><child link="link2b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
