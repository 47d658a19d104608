<?xml version="1.0"?>
<!--
  cosim door-opening study: a family door with a lever handle.
  Frame door_frame: on the floor, on the vertical hinge axis; x points away from the robot
  (the door's normal), y along the closed leaf from the free edge towards the hinge, z up.
  The plant places door_frame in the world so that the hinge axis is at (0.66, 0.55) in the arm
  base frame {M} at the initial base pose (NOTES.md: the misprinted -0.55 is +0.55).
  Leaf: 0.90 m wide, 2.00 m tall, 0.04 m thick, 25 kg, a uniform box whose mid-plane is 0.08 m
  behind the hinge/handle plane (the lever stands 0.06 m proud of the leaf face).
  door_hinge: axis -z, so a positive angle opens the door towards the robot.
  handle_joint: axis +x (the door normal) through the spindle at y = -0.74 (0.74 m from the hinge),
  z = 1.01 m (0.76 m above {M}, which is 0.25 m above the floor).  Lever 0.10 m pointing to +y at
  rest; a positive angle lifts the tip, the handle is pressed down to about -60 deg.
  The handle (0.3 kg) is balanced about its spindle (centre of mass on the axis), so the force
  needed to hold it is the spring's alone, as in the paper (16.5 N at 60 deg).
-->
<robot name="door">
  <link name="door_frame"/>

  <joint name="door_hinge" type="revolute">
    <parent link="door_frame"/>
    <child link="door_leaf"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="1.745329" effort="1000" velocity="5"/>
  </joint>
  <link name="door_leaf">
    <inertial>
      <origin xyz="0.08 -0.45 1.0" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="10.0208" ixy="0" ixz="0" iyy="8.33667" iyz="0" izz="1.69083"/>
    </inertial>
  </link>

  <joint name="handle_joint" type="revolute">
    <parent link="door_leaf"/>
    <child link="handle"/>
    <origin xyz="0 -0.74 1.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.570796" upper="0.2" effort="50" velocity="10"/>
  </joint>
  <link name="handle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0010075" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="0.0010075"/>
    </inertial>
  </link>

  <link name="handle_tip"/>
  <joint name="handle_tip_mount" type="fixed">
    <parent link="handle"/>
    <child link="handle_tip"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
  </joint>
</robot>
