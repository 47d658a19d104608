"""Validations 3-5 (grasp constraint, static contact force, handle-spring reaction), plus the
grasp refusal and release behaviour."""

import math

import numpy as np
import pytest

from cosim.door import robot
from cosim.door.plant import DoorRobotPlant

K_HANDLE = 16.5 * 0.1 / math.radians(60.0)


def _handle_tangent_world(theta, door_angle):
    """Unit direction of the handle tip's motion for increasing theta (world axes)."""
    t = np.array([0.0, -math.sin(theta), math.cos(theta)])
    c, s = math.cos(-door_angle), math.sin(-door_angle)
    return np.array([c * t[0] - s * t[1], s * t[0] + c * t[1], t[2]])


def _door_axes(p_world, hinge_world):
    r = p_world[:2] - hinge_world
    er = np.array([r[0], r[1], 0.0]) / np.hypot(*r)
    et = np.array([er[1], -er[0], 0.0])
    return er, et


ARM = robot.ArmModel()
M_IN_WORLD = robot.ARM_BASE_IN_BASE  # base at the origin, heading 0
HINGE_WORLD = M_IN_WORLD[:2] + robot.HINGE_IN_M


def _hold_still(plant_factory, kit, theta, f_world, seconds=0.5):
    params, q = kit.grasp_params(theta)
    p = plant_factory(params)
    assert p.get("grasped")
    p.set("grasp", True)
    p_grip = M_IN_WORLD + ARM.position(q)
    tau, tw = kit.static_inputs(ARM, q, f_world, 0.0, p_grip, np.zeros(3))
    p.set_array("tau", tau)
    p.set_array("tau_wheel", tw)
    worst_bal = worst_f = 0.0
    for _ in range(int(seconds / 1e-3)):
        p.step(1e-3)
        qn = p.get_array("q", 5)
        bal = p.get_array("tau_contact", 5) - (ARM.gravity(qn) - tau)
        worst_bal = max(worst_bal, np.abs(bal).max())
        er, et = _door_axes(M_IN_WORLD + p.get_array("ee_pos", 3), HINGE_WORLD)
        f_expect = np.array([f_world @ er, f_world @ et, f_world[2]])
        worst_f = max(worst_f, np.abs(p.get_array("contact_force", 3) - f_expect).max())
    return p, q, worst_bal, worst_f


def test_static_contact_force_balances_gravity(plant_factory, kit):
    """4: holding the handle (at rest, door latched) while pressing on it: J^T lambda = G - tau."""
    f = np.array([5.0, -3.0, 0.0])  # into the door and along the lever: no handle torque
    p, q, worst_bal, worst_f = _hold_still(plant_factory, kit, 0.0, f)
    print(f"max |J^T lambda - (G - tau)| = {worst_bal:.3e} N m; max contact-force error {worst_f:.3e} N")
    assert worst_bal < 1e-6
    assert worst_f < 1e-6
    assert p.get("latch_closed") and p.get("grasped")
    assert np.abs(p.get_array("q", 5) - q).max() < 1e-6  # it really stayed still


@pytest.mark.parametrize("deg", [30.0, 60.0])
def test_handle_spring_reaction(plant_factory, kit, deg):
    """5: the handle turned by theta against its spring pushes back with k theta / lever."""
    theta = -math.radians(deg)
    alpha = K_HANDLE * theta / robot.HANDLE_LEVER  # along the tangent (theta increasing)
    f = alpha * _handle_tangent_world(theta, 0.0)
    p, q, worst_bal, worst_f = _hold_still(plant_factory, kit, theta, f)
    expected = K_HANDLE * abs(theta) / robot.HANDLE_LEVER
    norm = p.get("contact_force_norm")
    print(
        f"theta = -{deg} deg: |F| = {norm:.9f} N, k theta / lever = {expected:.9f} N, "
        f"balance error {worst_bal:.2e}"
    )
    assert abs(norm - expected) < 1e-6
    assert worst_f < 1e-6 and worst_bal < 1e-6
    assert abs(p.get("handle_angle") - theta) < 1e-6
    assert p.get("latch_closed") == (deg < 45.0)
    if deg == 60.0:
        assert abs(norm - 16.5) < 1e-6


def test_constraint_residual_during_pull(plant_factory, kit):
    """3: while grasped, the constraint residual stays below 1e-6 m over a 10 s pull."""
    theta_ref = -math.radians(60.0)
    params, q = kit.grasp_params(theta_ref)
    p = plant_factory(params)
    p.set("grasp", True)
    h = 1e-3
    names_q = p.vr([f"q[{i}]" for i in range(1, 6)])
    names_qd = p.vr([f"qd[{i}]" for i in range(1, 6)])
    vr_misc = p.vr(
        [
            "door_angle",
            "handle_angle",
            "base_pose[3]",
            "base_vel[1]",
            "base_vel[2]",
            "constraint_residual",
            "ee_pos[1]",
            "ee_pos[2]",
            "ee_pos[3]",
            "base_pose[1]",
            "base_pose[2]",
        ]
    )
    vr_tau = p.vr([f"tau[{i}]" for i in range(1, 6)])
    vr_tw = p.vr(["tau_wheel[1]", "tau_wheel[2]"])
    worst = 0.0
    rw, b = robot.WHEEL_RADIUS, robot.TRACK_WIDTH
    for k in range(10000):
        t = k * h
        qn = np.array(p.fmu.getReal(names_q))
        qd = np.array(p.fmu.getReal(names_qd))
        door, th, head, v, w, res, ex, ey, ez, bx, by = p.fmu.getReal(vr_misc)
        worst = max(worst, res)
        c, s = math.cos(head), math.sin(head)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        p_grip = np.array([bx, by, 0.0]) + R @ (M_IN_WORLD + np.array([ex, ey, ez]))
        er, et = _door_axes(p_grip, HINGE_WORLD)
        door_ref = math.radians(45.0) * min(t / 8.0, 1.0)
        f_pull = float(np.clip(2.0 + 80.0 * (door_ref - door), -5.0, 30.0))
        alpha = K_HANDLE * th / robot.HANDLE_LEVER - 30.0 * (th - theta_ref)
        f = f_pull * et + alpha * _handle_tangent_world(th, door)
        tau = ARM.gravity(qn) + ARM.position_jacobian(qn).T @ (R.T @ f) - 3.0 * qd
        F, T = -80.0 * v, -20.0 * w
        p.fmu.setReal(vr_tau, list(tau))
        p.fmu.setReal(vr_tw, [(F * rw - 2 * T * rw / b) / 2, (F * rw + 2 * T * rw / b) / 2])
        p.step(h)
    door = p.get("door_angle")
    print(
        f"pull: max constraint residual {worst:.3e} m, door angle after 10 s "
        f"{math.degrees(door):.1f} deg, handle {math.degrees(p.get('handle_angle')):.1f} deg"
    )
    assert p.get("grasped")
    assert worst < 1e-6
    assert p.get("constraint_residual") < 1e-6
    assert door > math.radians(20.0)  # the closed chain really swung the door
    assert not p.get("latch_closed")


def test_grasp_refused_out_of_tolerance_and_release(plant_factory, kit):
    p = plant_factory()  # default pose: 0.16 m short of the handle
    p.set("grasp", True)
    p.step()
    assert p.get("grasp_refused") and not p.get("grasped")
    assert p.get("contact_force_norm") == 0.0
    p.set("grasp", False)
    p.step()
    assert not p.get("grasp_refused")

    params, q = kit.grasp_params(0.0)
    g = plant_factory(params, instance="g")
    g.set("grasp", True)
    g.step()
    assert g.get("grasped")
    g.set("grasp", False)  # release: free again
    g.step()
    assert not g.get("grasped") and g.get("contact_force_norm") == 0.0


def test_grasp_refusal_is_logged():
    logs = []
    plant = DoorRobotPlant(log=lambda msg, level="info": logs.append((level, msg)))
    plant.initialize()
    plant.grasp = True
    plant.do_step(0.0, 1e-3)
    assert plant.grasp_refused and not plant.grasped
    assert any(level == "warning" and "refused" in msg for level, msg in logs)


def test_grasp_closes_within_tolerance_from_nearby(kit):
    """A grasp commanded a few mm from the tip closes (residual starts at 0, the anchor is where
    the gripper closed) and the handle then follows the gripper."""
    plant = DoorRobotPlant()
    tip = kit.handle_tip_in_M(0.0) + np.array([0.0, 0.0, 0.005])
    q = robot.inverse_kinematics(tip, math.pi / 2, 0.0)
    for i in range(5):
        plant.params[f"q0[{i + 1}]"] = q[i]
    plant.initialize()
    plant.grasp = True
    plant.do_step(0.0, 1e-3)
    assert plant.grasped and plant.constraint_residual < 1e-9
