# Section 4.2 of the paper: the door-opening application.
#
# Paper schedule: approach the handle 0-8 s, rotate it 8-25 s, clench 25-26 s, pull the door open
# 26-40 s; the vehicle stays still. The contact force should settle near the reaction of the handle's
# torsional spring (16.5 N at 60 deg; the plant's handle_spring is set so, cosim/door/plant.py).
# The door is the plant's default family door: 0.9 m x 2.0 m, 25 kg, hinge damping 1 N m s/rad,
# a latch that holds until the handle is pressed past 45 deg (see the plant's docstring).
#
# Our realisation (cosim/door/CONTROL.md): the approach line of section 4.1 over 0-8 s, the
# gripper closes on the handle at 8 s (the plant's grasp is a bilateral point weld, so the handle
# cannot be turned "without clenching": the gripper holds it from 8 s on), handle arc 9-24 s
# (0 -> -60 deg; the latch opens at -45 deg), hold 24-26 s with the clench phase 25-26 s (the
# controller keeps the door normal as a constraint until 26 s, then only the lever), door arc
# 26-39 s (0 -> 45 deg), hold to 40 s. Same controllers, model error, friction and disturbance
# as section 4.1.
name: door_opening
description: >-
  Paper section 4.2: the mobile manipulator opens a latched family door with a sprung lever handle
  (approach 0-8 s, rotate 8-25 s, clench 25-26 s, pull 26-40 s); model-based vs robust adaptive control.
time: {start: 0.0, stop: 40.0, step: 0.001}
algorithm: gauss-seidel
components:
  planner:
    python: cosim.door.planner:DoorPlanner
    parameters:
      t_approach: [0.0, 8.0]
      t_rotate: [9.0, 24.0]
      t_clench: 25.0
      t_pull: [26.0, 39.0]
      lambda_ad: [0.5, 0.5]
      base_excursion: 0.0
  plant:
    fmu: ../fmus/DoorRobot.fmu
    parameters:
      friction_viscous: 1.0
      friction_coulomb: 0.5
      disturbance_amplitude: 1.0
      disturbance_frequency: 3.0
  controller:
    python: cosim.door.controllers:ModelBased
    parameters:
      model_error: 0.1
connections:
  - planner.grasp -> plant.grasp
  - planner.q_d -> controller.q_d
  - planner.qd_d -> controller.qd_d
  - planner.qdd_d -> controller.qdd_d
  - planner.base_d -> controller.base_d
  - planner.base_vel_d -> controller.base_vel_d
  - planner.base_acc_d -> controller.base_acc_d
  - planner.lambda_d -> controller.lambda_d
  - planner.phase -> controller.phase
  - plant.q -> controller.q
  - plant.qd -> controller.qd
  - plant.base_pose -> controller.base_pose
  - plant.base_vel -> controller.base_vel
  - plant.contact_force -> controller.contact_force
  - plant.door_angle -> controller.door_angle
  - plant.grasped -> controller.grasped
  - controller.tau -> plant.tau
  - controller.tau_wheel -> plant.tau_wheel
phases:
  - {name: approach, start: 0.0, stop: 8.0}
  - {name: rotate, start: 8.0, stop: 25.0}
  - {name: clench, start: 25.0, stop: 26.0}
  - {name: pull, start: 26.0, stop: 40.0}
metrics: cosim.door.metrics:compute
report:
  figures: cosim.door.figures:paper_figures   # the paper's Figs 4-8 (a report hook, like metrics:)
  plots:
    - title: "Fig. 4 - vehicle path (x-y)"
      kind: xy
      signals: ["plant.base_pose[1]", "plant.base_pose[2]"]
      reference: ["planner.base_d[1]", "planner.base_d[2]"]
      unit: m
    - title: "Fig. 4 - vehicle position over time"
      signals: ["plant.base_pose[1]"]
      reference: ["planner.base_d[1]"]
      unit: m
    - title: "Fig. 5 - end-effector path (x-y in {M})"
      kind: xy
      signals: ["plant.ee_pos[1]", "plant.ee_pos[2]"]
      reference: ["planner.x_d[1]", "planner.x_d[2]"]
      unit: m
    - title: "Fig. 5 - end-effector position over time"
      signals: ["plant.ee_pos[*]"]
      reference: ["planner.x_d[*]"]
      unit: m
    - title: "Fig. 6a - waist joint q1 vs q_d1"
      signals: ["plant.q[1]"]
      reference: ["planner.q_d[1]"]
      unit: rad
    - title: "Fig. 6b - constraint forces vs references"
      signals: ["controller.lambda_a[*]"]
      reference: ["controller.lambda_ref[*]"]
      unit: N
    - title: "Fig. 7 - Euler angles vs references"
      signals: ["plant.ee_euler[*]"]
      reference: ["planner.euler_d[*]"]
      unit: rad
    - title: "Door and handle angles"
      signals: ["plant.door_angle", "plant.handle_angle"]
      reference: ["planner.door_angle_d", "planner.handle_angle_d"]
      unit: rad
    - title: "Fig. 8c - contact force on the gripper vs the handle-spring reaction"
      signals: ["plant.contact_force_norm"]
      reference: ["planner.force_d"]
      unit: N
    - title: "Contact force components (radial, tangential, vertical)"
      signals: ["plant.contact_force[*]"]
      unit: N
      error: false
    - title: "Arm joint torques"
      signals: ["controller.tau[*]"]
      unit: N.m
      error: false
variants:
  model_based:
    description: model-based control (paper eqs 9, 10)
  robust_adaptive:
    description: robust adaptive control (paper eqs 15-19, NOTES corrections)
    components:
      controller:
        python: cosim.door.controllers:RobustAdaptive
