# The study on both plants: paper section 4.1 (paper_numerical.yaml), model-based and robust
# adaptive control, each on the Pinocchio plant (DoorRobot.fmu: ideal constraints, a bilateral
# point-weld grasp, no lateral slip by construction) and on the native MuJoCo plant
# (DoorRobotNative.fmu: a contact engine, pads closing on the lever with friction, wheels rolling
# with friction). One comparative report; docs/study.md ("The study on both plants") says which of the paper's
# conclusions survive the change of plant. The variants differ only in the plant's `fmu:` and
# the controller's class; connections and parameters are those of paper_numerical.yaml.
name: two_plants
description: >-
  Paper section 4.1 on two plants (Pinocchio ideal constraints vs MuJoCo contact): a 5-DOF mobile manipulator approaches, turns and pulls a door handle under 10 %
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
  pinocchio_model_based:
    description: Pinocchio plant, model-based control (paper eqs 9, 10)
  pinocchio_robust_adaptive:
    description: Pinocchio plant, robust adaptive control (paper eqs 15-19)
    components:
      controller:
        python: cosim.door.controllers:RobustAdaptive
  native_model_based:
    description: native MuJoCo plant (contact), model-based control
    components:
      plant:
        fmu: ../fmus/DoorRobotNative.fmu
  native_robust_adaptive:
    description: native MuJoCo plant (contact), robust adaptive control
    components:
      plant:
        fmu: ../fmus/DoorRobotNative.fmu
      controller:
        python: cosim.door.controllers:RobustAdaptive
