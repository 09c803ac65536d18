<?xml version="1.0"?>
<robot name="malformed">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="l1"/>
  <link name="l1"/>
</robot>
