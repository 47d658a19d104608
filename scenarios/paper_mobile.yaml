# The mobile variant of paper_realistic (issue #14, item 6): the same realistic plant and
# controllers, and the base backs up 0.15 m while the arm pulls the door (12-22 s), so the
# paper's coupled base/arm dynamics (eqs 3-8) carry the pull: the gripper's path is fixed in the
# world, its references in {M} move forwards as the vehicle moves back, and the wheels (10 N m
# limit, 5 N rolling resistance) must resist the door closer's pull through the arm.
name: paper_mobile
description: >-
  paper_realistic with the base backing up 0.15 m during the pull; a compliant grasp, a door that resists (closer, friction, stops), stick/slip
  friction, a noisy filtered force sensor, per-link model errors, payload, geometry errors and delay.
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
      base_backup: 0.15
  plant:
    fmu: ../fmus/DoorRobot.fmu
    parameters:
      friction_viscous: 1.0
      friction_coulomb: 0.5
      disturbance_amplitude: 1.0
      disturbance_frequency: 3.0
      friction_stick_slip: true
      grasp_compliant: true
      grasp_clench_delay: 7.0
      grasp_clench_time: 1.0
      grasp_force: 40.0
      grasp_friction: 0.8
      door_stop_unilateral: true
      door_closer_preload: 10.0
      door_spring: 12.7
      door_friction: 1.0
      latch_friction: 0.2
      handle_friction: 0.05
      handle_preload: 0.5
      handle_stops: true
      payload_mass: 0.3
      force_sensor_noise: 0.3
      force_sensor_cutoff: 100.0
      tau_max[1]: 60.0
      tau_max[2]: 60.0
      tau_max[3]: 40.0
      tau_max[4]: 20.0
      tau_max[5]: 10.0
      wheel_torque_max: 10.0
      rolling_resistance: 5.0
  controller:
    python: cosim.door.controllers:ModelBased
    parameters:
      model_error: 0.1
      link_mass_spread: 0.1
      link_com_spread: 0.01
      link_inertia_spread: 0.2
      model_seed: 7
      hinge_error_x: 0.005
      hinge_error_y: 0.005
      handle_error_z: 0.003
      measurement_delay: 1
      contact_threshold: 2.0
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
  - plant.contact_force_measured -> controller.contact_force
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
