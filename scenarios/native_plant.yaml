# Section 4.1 of the paper on the native plant: DoorRobotNative.fmu (MuJoCo 3, C, no Python at run
# time; contact model: the gripper's pads close on the lever with pad_grip_force 60 N each and
# grip_friction 1 (elliptic friction cones), the wheels roll on the floor with friction, the stops
# are joint limits; implicitfast at 1 ms, the joints' Coulomb friction smooth and implicit).
# Compared with paper_numerical.yaml the one line that differs is the plant's `fmu:`
#     fmu: ../fmus/DoorRobot.fmu    ->    fmu: ../fmus/DoorRobotNative.fmu
# (same ports and parameter names, e.g. door_closer_preload, door_friction, handle_preload,
# force_sensor_*; the native plant adds contact parameters: pad_grip_force, grip_friction,
# wheel_friction, door_stop; docs/native_plant.md lists them).
# The pads hold the lever through the whole pull (door 44.8 deg at 24 s with both controllers).
# two_plants.yaml runs both controllers on both plants into one comparative report.
name: native_plant
description: >-
  Paper section 4.1 on the native MuJoCo plant (pads on the lever, wheels on the floor): a 5-DOF mobile manipulator approaches, turns and pulls a door handle under 10 %
  model error, joint friction and a sin(3t) disturbance; model-based vs robust adaptive control.
time: {start: 0.0, stop: 24.0, step: 0.001}
algorithm: gauss-seidel
components:
  planner:
    python: cosim.door.planner:DoorPlanner
    parameters:
      t_approach: [0.0, 4.0]
      t_rotate: [5.0, 11.0]
      t_pull: [12.0, 22.0]
      lambda_ad: [0.5, 0.5]
      base_excursion: 0.03
      base_excursion_time: [0.0, 3.5]
  plant:
    fmu: ../fmus/DoorRobotNative.fmu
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
  - {name: approach, start: 0.0, stop: 4.0}
  - {name: rotate, start: 4.0, stop: 11.0}
  - {name: clench, start: 11.0, stop: 12.0}
  - {name: pull, start: 12.0, stop: 24.0}
metrics: cosim.door.metrics:compute
report:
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
    - title: "Contact force magnitude"
      signals: ["plant.contact_force_norm"]
      reference: ["planner.force_d"]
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
