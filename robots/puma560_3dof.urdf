<?xml version="1.0"?>
<!-- The first three joints of the Unimation PUMA 560 (waist, shoulder, elbow), tip = the wrist
     centre (task xyz).

     Kinematics and inertial parameters: the standard-DH model of P. Corke's Robotics Toolbox,
     roboticstoolbox-python models/DH/Puma560.py (mdl_puma560), whose values are those of
     B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial parameters of
     the PUMA 560 arm", IEEE ICRA 1986, pp. 510-518:
       a = [0, 0.4318, 0.0203] m, d = [0, 0, 0.15005] m, α = [π/2, 0, -π/2], d4 = 0.4318 m;
       m = [-, 17.4, 4.8] kg; r (centre of mass in DH frame i) = [-, (-0.3638, 0.006, 0.2275),
       (-0.0203, -0.0141, 0.070)] m; I (about the centre of mass, DH frame axes) =
       diag[(-, 0.35, -), (0.13, 0.524, 0.539), (0.066, 0.086, 0.0125)] kg m².
     Motor inertias and friction are not included.

     DH to URDF: URDF link i is DH frame i-1 rotated by θi (the joint frame), so the constant
     part Tz(di) Tx(ai) Rx(αi) of DH link i is the origin of joint i+1 (and of the wrist frame
     for i = 3); the inertial origin of link i is (ai, 0, di) + Rx(αi) ri with rpy (αi, 0, 0).

     Link 1: the published data give only its inertia about the waist axis (Iyy of DH frame 1,
     0.35 kg m²), no mass. A body that only rotates about a fixed axis contributes to M, C, g
     only through that moment, so the mass (1 kg, on the axis) and Ixx = Izz = 0.2 kg m² below
     are placeholders that change no joint torque; they make the body physical. -->
<robot name="puma560_3dof">
  <link name="base_link"/>
  <joint name="waist" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7925" upper="2.7925" effort="97.6" velocity="8"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.2"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9199" upper="1.9199" effort="186.4" velocity="8"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.3562" upper="2.3562" effort="89.4" velocity="8"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.070 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"/>
    </inertial>
  </link>
  <joint name="link3_dh_joint" type="fixed">
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <parent link="link3"/>
    <child link="link3_dh"/>
  </joint>
  <link name="link3_dh"/>
  <joint name="wrist_joint" type="fixed">
    <origin xyz="0 0 0.4318" rpy="0 0 0"/>
    <parent link="link3_dh"/>
    <child link="wrist"/>
  </joint>
  <link name="wrist"/>
</robot>
