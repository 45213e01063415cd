<?xml version="1.0"?>
<!--
  Barrett WAM, 7 degrees of freedom, written for demoplan from Barrett's
  published kinematics (standard Denavit-Hartenberg parameters of the WAM
  arm and wrist, in metres and radians):

    i   a_i      alpha_i   d_i     joint range
    1   0        -pi/2     0       -2.60 .. 2.60
    2   0         pi/2     0       -2.00 .. 2.00
    3   0.045    -pi/2     0.55    -2.80 .. 2.80
    4  -0.045     pi/2     0       -0.90 .. 3.10
    5   0        -pi/2     0.30    -4.76 .. 1.24
    6   0         pi/2     0       -1.60 .. 1.60
    7   0         0        0.06    -3.00 .. 3.00

  Link i's frame is the DH frame i-1 turned by joint i, so joint i+1's
  origin is Tz(d_i) Tx(a_i) Rx(alpha_i): xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0).
  The shoulder (joints 1 and 2) sits 0.346 m above the base's mounting face.
  Collision geometry is primitives that enclose the real links: the base
  housing, the shoulder, the upper arm and forearm tubes, the wrist and a
  touch probe at the tool flange.
-->
<robot name="wam7">
  <link name="wam_base">
    <collision>
      <origin xyz="-0.08 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.32 0.28 0.32"/></geometry>
    </collision>
  </link>

  <joint name="wam_j1" type="revolute">
    <parent link="wam_base"/>
    <child link="wam_link1"/>
    <origin xyz="0 0 0.346" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="2.0" effort="60"/>
  </joint>
  <link name="wam_link1">
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.13" length="0.12"/></geometry>
    </collision>
  </link>

  <joint name="wam_j2" type="revolute">
    <parent link="wam_link1"/>
    <child link="wam_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="60"/>
  </joint>
  <link name="wam_link2">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.12"/></geometry>
    </collision>
  </link>

  <joint name="wam_j3" type="revolute">
    <parent link="wam_link2"/>
    <child link="wam_link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2.0" effort="45"/>
  </joint>
  <link name="wam_link3">
    <!-- upper arm tube from the shoulder to the elbow -->
    <collision>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.40"/></geometry>
    </collision>
  </link>

  <joint name="wam_j4" type="revolute">
    <parent link="wam_link3"/>
    <child link="wam_link4"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.1" velocity="2.5" effort="30"/>
  </joint>
  <link name="wam_link4">
    <!-- elbow housing and forearm tube, which runs along -y of this frame -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.045 -0.15 0" rpy="1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.05" length="0.22"/></geometry>
    </collision>
  </link>

  <joint name="wam_j5" type="revolute">
    <parent link="wam_link4"/>
    <child link="wam_link5"/>
    <origin xyz="-0.045 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.76" upper="1.24" velocity="3.0" effort="10"/>
  </joint>
  <link name="wam_link5"/>

  <joint name="wam_j6" type="revolute">
    <parent link="wam_link5"/>
    <child link="wam_link6"/>
    <origin xyz="0 0 0.3" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" velocity="3.0" effort="10"/>
  </joint>
  <link name="wam_link6">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>

  <joint name="wam_j7" type="revolute">
    <parent link="wam_link6"/>
    <child link="wam_link7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" velocity="3.0" effort="5"/>
  </joint>
  <link name="wam_link7">
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>

  <joint name="wam_tool_joint" type="fixed">
    <parent link="wam_link7"/>
    <child link="wam_tool"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
  </joint>
  <link name="wam_tool">
    <!-- touch probe at the tool flange -->
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.10"/></geometry>
    </collision>
  </link>
</robot>
