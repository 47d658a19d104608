"""Cross-validation of the native (MuJoCo) plant against the Pinocchio plant.

With contacts and friction off (``model = "ideal"``: the Pinocchio plant's joint structure, exact
no-slip planar base, point-weld grasp) both plants integrate the same equations of motion from the
same URDF values: RK4 at 1 ms in both, the joint states agree to < 1e-4 over 2 s of free motion
(measured 1e-5 .. 1e-4; the difference is the RK4 truncation error of the two plants' different
base coordinates -- MuJoCo world-frame slides, Pinocchio vehicle-frame velocities -- and falls 16x
when the step is halved, i.e. it is integration error, not model error). Static holding torques
agree to 1e-6 N m (measured ~1e-13). Where the contact model legitimately differs, the tests say
by how much and why (tests/door/test_native_contact.py).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from native_kit import live_fmpy_logger, native_fmus, native_unzipped  # noqa: F401  (fixtures)

from cosim.door import robot
from cosim.door.plant import DoorRobotPlant

H = 1e-3
IDEAL = 1  # parameter model: 0 contact, 1 ideal
EULER, RK4 = 1, 2  # parameter integrator: 0 implicitfast, 1 Euler, 2 RK4
FREE = dict(friction_viscous=0.0, friction_coulomb=0.0, disturbance_amplitude=0.0)
STATE = (
    [f"q[{i}]" for i in range(1, 6)]
    + [f"qd[{i}]" for i in range(1, 6)]
    + [f"base_pose[{i}]" for i in range(1, 4)]
    + [f"base_vel[{i}]" for i in range(1, 3)]
)
DOOR = ["door_angle", "handle_angle"]
K_HANDLE = 16.5 * 0.1 / math.radians(60.0)
ARM = robot.ArmModel()
M_IN_WORLD = robot.ARM_BASE_IN_BASE
HINGE_WORLD = M_IN_WORLD[:2] + robot.HINGE_IN_M

CASES = {
    # the arm falls from the default pose under gravity (a fast, chaotic swing: q4 passes 20 rad)
    "falling": ({}, [0.0] * 5, [0.0, 0.0]),
    # torques near gravity compensation, the base driving and turning, the door swinging free
    # (unlatched, closing on its spring; it does not reach the stop within the 2 s)
    "driving": (
        dict(base_v0=0.3, base_omega0=0.5, door_angle0=0.3, handle_angle0=-0.9, door_spring=2.0),
        list(
            robot.ArmModel().gravity(
                robot.inverse_kinematics([0.5, -0.09, 0.76], math.pi / 2, math.pi / 2, elbow=1)
            )
            + np.array([0.05, 1.0, -1.0, 0.3, 0.02])
        ),
        [1.5, 2.5],
    ),
}


def _pin_run(params, tau, tw, seconds, substep):
    p = DoorRobotPlant()
    p.params.update(FREE, substep=substep, **params)
    p.initialize()
    p.tau[:] = tau
    p.tau_wheel[:] = tw
    out = []
    for k in range(int(round(seconds / H))):
        p.do_step(k * H, H)
        p.refresh()
        out.append(np.r_[p.q, p.qd, p.base_pose, p.base_vel, p.door_angle, p.handle_angle])
    return np.array(out)


def _pin_energy(params, tau, tw):
    """Energy after the first step of the Pinocchio plant."""
    p = DoorRobotPlant()
    p.params.update(FREE, **params)
    p.initialize()
    p.tau[:] = tau
    p.tau_wheel[:] = tw
    p.do_step(0.0, H)
    return p.refresh().energy


def _native_run(unzipped, kit, params, tau, tw, seconds, substep, extra_outs=()):
    p = kit.Plant(unzipped, dict(model=IDEAL, integrator=RK4, substep=substep, **FREE, **params))
    p.set_array("tau", tau)
    p.set_array("tau_wheel", tw)
    vrs = p.vr(STATE + DOOR + list(extra_outs))
    out = []
    for _ in range(int(round(seconds / H))):
        p.step(H)
        out.append(p.fmu.getReal(vrs))
    p.free()
    return np.array(out)


@pytest.mark.parametrize("case", sorted(CASES))
def test_free_motion_agrees_with_pinocchio(native_unzipped, kit, case):
    params, tau, tw = CASES[case]
    ref = _pin_run(params, tau, tw, 2.0, 1e-3)
    got = _native_run(native_unzipped, kit, params, tau, tw, 2.0, 1e-3, ["base_lateral_velocity", "energy"])
    err = np.abs(got[:, :17] - ref).max(axis=0)
    print(
        f"{case}: max |joint state difference| over 2 s = {err.max():.3e} "
        f"(q {err[:5].max():.2e}, qd {err[5:10].max():.2e}, base {err[10:15].max():.2e}, "
        f"door/handle {err[15:].max():.2e}); max |v_lateral| {np.abs(got[:, 17]).max():.1e}"
    )
    assert err[:10].max() < 1e-4  # arm joint state
    assert err[10:].max() < 1e-4  # base pose/velocity, door and handle
    assert np.abs(got[:, 17]).max() < 1e-6  # no lateral slip in the ideal model (measured < 3e-9)
    # total energy (kinetic + gravity + springs): the same definition in both plants
    e_pin = _pin_energy(params, tau, tw)
    assert abs(got[0, 18] - e_pin) < 1e-6 * abs(e_pin)
    # the motion is large: the comparison is not trivially satisfied
    assert np.abs(ref[-1, :5] - ref[0, :5]).max() > 0.5


def test_difference_is_integration_error(native_unzipped, kit):
    """Halving the RK4 step in both plants divides the difference by ~16 (4th order)."""
    params, tau, tw = CASES["falling"]
    e = []
    for sub in (1e-3, 5e-4):
        ref = _pin_run(params, tau, tw, 1.0, sub)
        got = _native_run(native_unzipped, kit, params, tau, tw, 1.0, sub)
        e.append(np.abs(got[:, :10] - ref[:, :10]).max())
    print(f"max |difference| over 1 s: {e[0]:.3e} at 1 ms, {e[1]:.3e} at 0.5 ms (ratio {e[0] / e[1]:.1f})")
    assert e[1] < e[0] / 8


POSES = [
    robot.inverse_kinematics([0.5, -0.09, 0.76], math.pi / 2, math.pi / 2, elbow=1),
    np.array([0.4, 0.3, -0.8, 1.2, -0.5]),
    np.array([-1.0, -1.2, 2.0, -0.4, 2.0]),
]


@pytest.mark.parametrize("pose", range(len(POSES)))
def test_static_holding_torques(native_unzipped, kit, pose):
    """tau = G_pinocchio(q) holds the MuJoCo arm: after one semi-implicit Euler step from rest,
    qd1 = h M^-1 (tau - G_mujoco), so M qd1 / h = G_pinocchio - G_mujoco."""
    q = POSES[pose]
    G = ARM.gravity(q)
    p = kit.Plant(
        native_unzipped,
        dict(model=IDEAL, integrator=EULER, **FREE, **{f"q0[{i + 1}]": q[i] for i in range(5)}),
    )
    p.set_array("tau", G)
    p.step(H)
    qd = p.get_array("qd", 5)
    v = np.r_[p.get_array("base_vel", 2), p.get("base_lateral_velocity")]
    p.free()
    # the combined Pinocchio model (planar base + arm + door) of the Pinocchio plant
    pl = DoorRobotPlant()
    pl.params.update({f"q0[{i + 1}]": q[i] for i in range(5)})
    pl.initialize()
    qp = np.r_[0.0, 0.0, 1.0, 0.0, q, 0.0, 0.0]
    M = pin.crba(pl.model, pl.data, qp)
    M = np.triu(M) + np.triu(M, 1).T
    dv = np.r_[v[0], v[2], v[1], qd, 0.0, 0.0] / H
    residual = (M @ dv)[3:8]
    print(
        f"pose {pose}: |G_pin - G_mujoco| = {np.abs(residual).max():.2e} N m (G up to {np.abs(G).max():.1f})"
    )
    assert np.abs(residual).max() < 1e-6
    assert np.abs(G).max() > 1.0


def _door_axes(p_world, hinge_world):
    r = p_world[:2] - hinge_world
    er = np.array([r[0], r[1], 0.0]) / np.hypot(*r)
    return er, np.array([er[1], -er[0], 0.0])


def _tangent_world(theta):
    return np.array([0.0, -math.sin(theta), math.cos(theta)])


def hold_still(unzipped, kit, theta, f_world, params, seconds=0.5, finger_mass=0.0):
    """The Pinocchio plant tests' static hold (tests/door/test_plant_grasp.py) on the native plant:
    tau = G + J^T f (+ the fingers' weight), wheel torques cancelling the base load."""
    gp, q = kit.grasp_params(theta)
    gp.update(FREE, **params)
    p = kit.Plant(unzipped, gp)
    p.set("grasp", True)
    p_grip = M_IN_WORLD + ARM.position(q)
    tau, tw = kit.static_inputs(ARM, q, f_world, 0.0, p_grip, np.zeros(3))
    if finger_mass:
        tau = tau + ARM.position_jacobian(q).T @ np.array([0.0, 0.0, finger_mass * 9.81])
    p.set_array("tau", tau)
    p.set_array("tau_wheel", tw)
    hist = []
    for _ in range(int(seconds / H)):
        p.step(H)
        er, et = _door_axes(M_IN_WORLD + p.get_array("ee_pos", 3), HINGE_WORLD)
        f_expect = np.array([f_world @ er, f_world @ et, f_world[2]])
        hist.append(
            (
                p.get_array("contact_force", 3) - f_expect,
                p.get("constraint_residual"),
                p.get_array("tau_contact", 5) - (ARM.gravity(p.get_array("q", 5)) - tau),
            )
        )
    return p, q, tau, hist


def test_ideal_static_grasp_force(native_unzipped, kit):
    """Pressing on the latched door's handle while holding still: the contact force (MuJoCo's
    connect-constraint force, in the door frame) is the applied force and J^T lambda = G - tau.

    A legitimate difference, stated: the Pinocchio weld is an exact holonomic constraint (force
    exact to 1e-13 from the first step); MuJoCo's is soft (solref 2 ms, a few um of residual): the
    force builds up over the first ~20 ms instead of at once, and the impulse of that transient sets
    the undamped system (friction off; the base's forward motion is a free mode) drifting slowly.
    After 0.5 s the force is within 2e-3 N of the static value (measured 1.7e-3 N, 3e-4 of 5.8 N),
    the balance J^T lambda = G - tau within 1e-4 N m, the residual 3.7 um, the arm within 2e-5 rad."""
    f = np.array([5.0, -3.0, 0.0])
    p, q, tau, hist = hold_still(native_unzipped, kit, 0.0, f, {"model": IDEAL, "integrator": RK4})
    ferr = np.abs(hist[-1][0]).max()
    berr = np.abs(hist[-1][2]).max()
    res = max(h[1] for h in hist)
    print(
        f"after 0.5 s: contact-force error {ferr:.2e} N, |J^T lambda - (G - tau)| {berr:.2e} N m, "
        f"max weld residual {res * 1e3:.3f} mm"
    )
    assert p.get("grasped") and p.get("latch_closed")
    assert ferr < 5e-3 and berr < 5e-4
    assert res < 1e-5
    assert np.abs(p.get_array("q", 5) - q).max() < 1e-4
    # the force really built up (the weld carries the push)
    assert abs(p.get("contact_force_norm") - np.linalg.norm(f)) < 5e-3
    p.free()


@pytest.mark.parametrize("deg", [30.0, 60.0])
def test_ideal_handle_spring_reaction(native_unzipped, kit, deg):
    """The handle turned against its spring pushes back with k theta / lever (the Pinocchio plant:
    to 1e-9; the soft weld: to 1e-4 relative after 0.5 s, see test_ideal_static_grasp_force)."""
    theta = -math.radians(deg)
    f = K_HANDLE * theta / robot.HANDLE_LEVER * _tangent_world(theta)
    p, q, tau, hist = hold_still(native_unzipped, kit, theta, f, {"model": IDEAL, "integrator": RK4})
    expected = K_HANDLE * abs(theta) / robot.HANDLE_LEVER
    norm = p.get("contact_force_norm")
    print(f"-{deg} deg: |F| = {norm:.9f} N, k theta / lever = {expected:.9f} N")
    assert abs(norm - expected) < 1e-4 * expected
    assert abs(p.get("handle_angle") - theta) < 1e-4
    assert p.get("latch_closed") == (deg < 45.0)
    p.free()
