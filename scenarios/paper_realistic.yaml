# Section 4.1 under realistic conditions (issue #14): the paper's schedule, controllers and gains,
# with a plant and a model that make the force task and the comparison informative.
#
# Plant (all plant parameters; paper_numerical keeps the paper-faithful defaults):
#  * grasp: compliant contact (20 kN/m, 150 N s/m). While the handle turns (4-11 s) the gripper
#    only presses on the lever (unilateral, friction mu = 0.8 times the pressing load); the grip
#    force builds up over the clench 11-12 s to 40 N; beyond mu x (grip + pressing) the fingers slip.
#  * door: closer 10 N m preload + 12.7 N m/rad (20 N m at 45 deg), hinge friction 1 N m, latch-bolt
#    friction 0.2 N m on the handle, handle friction 0.05 N m, handle preload 0.5 N m, handle stops
#    at -70 and 0 deg; the door stop is a unilateral constraint (plastic impacts).
#  * friction: Coulomb with stiction as located stick/slip events (friction_model: stick_slip), the
#    paper's levels (0.5 N m, viscous 1 N m s/rad); disturbance sin(3t) as in the paper.
#  * payload 0.3 kg at the gripper (unknown to the controllers); force sensor: 0.3 N noise,
#    first-order filter at 100 Hz (sampled every 1 ms step, the paper's 1 kHz FSR).
#  * motors: 60/60/40/20/10 N m joint limits, 10 N m wheel limit; rolling resistance 5 N.
# Controllers: model 10 % low plus per-body errors (mass +-10 %, centre of mass +-1 cm, inertia
# +-20 %, seed 7), hinge believed 5 mm off in x and y, handle height 3 mm off, one-step
# measurement delay; force feedback from the filtered sensor.
name: paper_realistic
description: >-
  Paper section 4.1 with a compliant grasp, a door that resists (closer, friction, stops), stick/slip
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
