<?xml version="1.0"?>
<!--
  cosim door-opening study: differential-drive mobile base + 5-DOF arm.
  Arm numbers from the paper (NOTES.md, section 4.1): L1 0.245, L2 0.500, L3 0.400, L4 0.317 m,
  lateral offset d 0.092 m, masses m1..m4 = 4.56, 8.77, 5.00, 4.29 kg, joint limits in rad.
  Inertias are NOT in the paper: every link is a solid cylinder along its own axis
  (I_axial = m r^2 / 2, I_transverse = m (3 r^2 + L^2) / 12 about the centre of mass),
  radii r1..r4 = 0.060, 0.050, 0.040, 0.035 m.  Vehicle: 40 kg box chassis 0.60 x 0.46 x 0.20 m
  plus two 2 kg wheels (radius 0.10 m, track 0.50 m) lumped rigidly into base_link (wheel spin
  inertia is neglected).
  Frames:
    base_link   origin on the floor, midway between the wheel contact points (the no-slip point);
                x forward, z up.  The plant attaches it to the world with a planar joint.
    arm_base    the paper's {M}: 0.10 m ahead of the axle, 0.25 m above the floor.
    gripper     tool tip; its z axis is the tool axis.  Zero configuration = arm straight up.
-->
<robot name="mobile_manipulator">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="0.838667" ixy="0" ixz="0" iyy="1.333333" iyz="0" izz="1.905333"/>
    </inertial>
  </link>

  <link name="wheel_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0052667" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.0052667"/>
    </inertial>
  </link>
  <joint name="wheel_left_mount" type="fixed">
    <parent link="base_link"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.25 0.10" rpy="0 0 0"/>
  </joint>

  <link name="wheel_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0052667" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.0052667"/>
    </inertial>
  </link>
  <joint name="wheel_right_mount" type="fixed">
    <parent link="base_link"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.25 0.10" rpy="0 0 0"/>
  </joint>

  <!-- the paper's arm base frame {M} -->
  <link name="arm_base"/>
  <joint name="arm_mount" type="fixed">
    <parent link="base_link"/>
    <child link="arm_base"/>
    <origin xyz="0.10 0 0.25" rpy="0 0 0"/>
  </joint>

  <!-- q1: waist about the vertical z axis of {M} -->
  <joint name="joint1" type="revolute">
    <parent link="arm_base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" effort="200" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <mass value="4.56"/>
      <inertia ixx="0.0269135" ixy="0" ixz="0" iyy="0.0269135" iyz="0" izz="0.008208"/>
    </inertial>
  </link>

  <!-- q2: shoulder pitch, L1 up and the lateral offset d = 0.092 m towards -y -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 -0.092 0.245" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.919862" upper="1.919862" effort="200" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="8.77"/>
      <inertia ixx="0.18819" ixy="0" ixz="0" iyy="0.18819" iyz="0" izz="0.0109625"/>
    </inertial>
  </link>

  <!-- q3: elbow pitch -->
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.617994" upper="2.617994" effort="200" velocity="3"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0686667" ixy="0" ixz="0" iyy="0.0686667" iyz="0" izz="0.004"/>
    </inertial>
  </link>

  <!-- q4: wrist pitch -->
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="wrist_link"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.617994" upper="2.617994" effort="100" velocity="3"/>
  </joint>
  <!-- wrist bearing housing between the pitch and roll axes (0.1 kg) -->
  <link name="wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.33333e-05" ixy="0" ixz="0" iyy="4.33333e-05" iyz="0" izz="4.5e-05"/>
    </inertial>
  </link>

  <!-- q5: wrist roll about the tool axis; link4 (m4) is the roll body, L4 = wrist pitch to tool tip -->
  <joint name="joint5" type="revolute">
    <parent link="wrist_link"/>
    <child link="link4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141593" upper="3.141593" effort="50" velocity="3"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.1585" rpy="0 0 0"/>
      <mass value="4.29"/>
      <inertia ixx="0.0372386" ixy="0" ixz="0" iyy="0.0372386" iyz="0" izz="0.00262763"/>
    </inertial>
  </link>

  <link name="gripper"/>
  <joint name="gripper_mount" type="fixed">
    <parent link="link4"/>
    <child link="gripper"/>
    <origin xyz="0 0 0.317" rpy="0 0 0"/>
  </joint>
</robot>
