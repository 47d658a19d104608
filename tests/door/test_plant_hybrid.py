"""The realistic plant options of issue #14 (plain plant, no FMI layer, short runs):

* stick/slip friction as located events keeps RK4's fourth order (the sgn model is first order);
* the unilateral door stop: plastic impact (energy lost = 1/2 dv^T M dv), a multiplier that only
  pushes, J^T lambda = G - tau when the gripper pushes the unlatched door into its stop;
* the compliant grasp: no contact unless pressing before the clench, slip beyond mu x grip;
* the force sensor: noise and first-order filter.
"""

import math

import numpy as np
import pytest

from cosim.door import robot
from cosim.door.plant import DoorRobotPlant

ARM = robot.ArmModel()
M_IN_WORLD = robot.ARM_BASE_IN_BASE


def _plant(**params):
    p = DoorRobotPlant()
    p.params.update(params)
    p.initialize()
    return p


def _run_free(stick_slip, substeps, T=0.3, h=1e-2):
    p = _plant(friction_stick_slip=stick_slip, substep=h / substeps, disturbance_frequency=6.0)
    p.tau[:] = ARM.gravity(p.y[3:8]) + np.array([0.3, 0.2, -0.2, 0.1, 0.05])
    for k in range(int(round(T / h))):
        assert p.do_step(k * h, h)
    return p


def _orders(stick_slip):
    ref = _run_free(stick_slip, 64).y[3:8]
    errs = [np.abs(_run_free(stick_slip, n).y[3:8] - ref).max() for n in (4, 8, 16)]
    return errs, [math.log2(errs[i] / errs[i + 1]) for i in range(2)]


def test_stick_slip_events_keep_rk4_fourth_order():
    """Joints driven through stick and slip by a disturbance larger than the Coulomb level: the
    event-located model converges at order ~4, the paper's sgn(qd) model at order ~1."""
    errs, orders = _orders(True)
    p = _run_free(True, 4)
    assert p.n_events >= 3  # it really sticks and slips
    assert min(orders) > 3.3, (errs, orders)
    errs_s, orders_s = _orders(False)
    assert max(orders_s) < 1.8, (errs_s, orders_s)
    assert errs[-1] < 1e-3 * errs_s[-1]


def test_door_stop_impact_loses_exactly_the_projected_energy():
    """A free door swinging shut hits the unilateral stop: the energy drops by the impact's
    1/2 dv^T M dv, the door then rests on the stop held by a pushing multiplier (the closer)."""
    p = _plant(
        door_stop_unilateral=True,
        latch_enabled=False,
        door_angle0=0.05,
        door_closer_preload=10.0,
        friction_viscous=0.0,
        friction_coulomb=0.0,
        disturbance_amplitude=0.0,
        door_damping=0.0,
        handle_damping=0.0,
    )
    # hold the arm: gravity torques (the arm is not touching the door)
    e0 = p.refresh().energy
    energies = []
    for k in range(600):
        p.tau[:] = ARM.gravity(p.y[3:8])
        assert p.do_step(k * 1e-3, 1e-3)
        energies.append(p.refresh().energy)
        assert p.door_angle >= 0.0
    assert len(p.impulses) == 1
    t_imp, coord, impulse, lost = p.impulses[0]
    assert coord == 8 and impulse > 0 and lost > 0
    # the closer's work: the door fell 0.05 rad under 10 N m; the arm's motion conserves energy
    # (no dissipation) up to RK4's error, so the only loss is the impact's
    drop = e0 - energies[-1]
    assert abs(drop - lost) < 1e-6 * max(1.0, lost), (drop, lost)
    assert p.door_angle == 0.0 and abs(p.y[17]) < 1e-12
    assert abs(p.door_stop_torque - 10.0) < 1e-9  # holds the closer's torque, pushing


def test_pushing_the_unlatched_door_into_its_stop_balances():
    """Handle at -60 deg (unlatched) held by the gripper, which pushes the door shut with 5 N: with
    the unilateral stop J^T lambda = G - tau holds (the clamp misses it), the door stays shut."""
    theta = math.radians(-60.0)
    hx, hy = robot.HINGE_IN_M
    py = robot.HANDLE_PIVOT_IN_M[1] - hy + robot.HANDLE_LEVER * math.cos(theta)
    pz = robot.HANDLE_PIVOT_IN_M[2] + robot.HANDLE_LEVER * math.sin(theta)
    tip = np.array([hx, hy + py, pz])
    q = robot.inverse_kinematics(tip, math.pi / 2, 0.0, elbow=1)
    k_h = 16.5 * 0.1 / math.radians(60.0)
    t_dir = np.array([0.0, -math.sin(theta), math.cos(theta)])
    f = (k_h * theta / robot.HANDLE_LEVER) * t_dir + np.array([5.0, 0.0, 0.0])  # spring + push shut
    tau = ARM.gravity(q) + ARM.position_jacobian(q).T @ f
    r = M_IN_WORLD + ARM.position(q)
    T = float(r[0] * f[1] - r[1] * f[0])
    rw, b = robot.WHEEL_RADIUS, robot.TRACK_WIDTH
    tw = np.array([(f[0] * rw - 2 * T * rw / b) / 2, (f[0] * rw + 2 * T * rw / b) / 2])
    worst = {}
    for unilateral in (False, True):
        p = _plant(
            **{f"q0[{i + 1}]": q[i] for i in range(5)},
            handle_angle0=theta,
            grasp0=True,
            disturbance_amplitude=0.0,
            door_stop_unilateral=unilateral,
        )
        p.tau[:] = tau
        p.tau_wheel[:] = tw
        bal = 0.0
        for k in range(200):
            assert p.do_step(k * 1e-3, 1e-3)
            bal = max(bal, np.abs(p.tau_contact - (ARM.gravity(p.y[3:8]) - tau)).max())
        worst[unilateral] = bal
        if unilateral:
            assert not p.latched and p.door_angle == 0.0 and p.door_stop_torque > 0.0
            assert p.constraint_residual < 1e-9
    assert worst[True] < 1e-6, worst
    assert worst[False] > 1e-2, worst  # the clamp's miss (the 1.7 N m)


def _compliant_hold(f_world, **extra):
    """Start grasped (compliant) at the resting handle, arm torques that apply f_world on it."""
    tip = robot.HANDLE_TIP_REST_IN_M
    q = robot.inverse_kinematics(tip, math.pi / 2, 0.0, elbow=1)
    params = {f"q0[{i + 1}]": q[i] for i in range(5)}
    params.update(grasp0=True, grasp_compliant=True, disturbance_amplitude=0.0, friction_coulomb=0.0)
    params.update(extra)
    p = _plant(**params)
    p.grasp = True
    p.tau[:] = ARM.gravity(q)
    p.tau_wheel[:] = 0.0
    p.f_tau = ARM.position_jacobian(q).T @ np.asarray(f_world, float)
    p.g_tau = ARM.gravity(q)
    return p


def _step_ramped(p, k, ramp=0.2):
    """Step k, the applied force ramped up over ``ramp`` seconds (no overshoot of the contact)."""
    p.tau[:] = p.g_tau + min(1.0, k * 1e-3 / ramp) * p.f_tau
    assert p.do_step(k * 1e-3, 1e-3)


@pytest.mark.parametrize("pull, slips", [(20.0, False), (45.0, True)])
def test_compliant_grasp_slips_beyond_mu_times_grip(pull, slips):
    """Clenched (40 N, mu = 0.8: 32 N of friction) and pulled along the door normal: 20 N holds,
    45 N slips; the transmitted tangential force never exceeds mu x grip."""
    p = _compliant_hold(
        [-pull, 0.0, 0.0], grasp_clench_delay=0.0, grasp_clench_time=0.0, base_mass_scale=100.0
    )
    fmax = 0.0
    for k in range(400):
        _step_ramped(p, k)
        fmax = max(fmax, p.contact_force_norm)
    assert p.grip_force == pytest.approx(40.0)
    assert fmax <= 0.8 * 40.0 * (1 + 1e-3)
    if slips:
        assert p.grasp_slip > 0.01
    else:
        assert p.grasp_slip < 1e-4
        assert p.contact_force_norm == pytest.approx(pull, rel=0.1)


def test_compliant_grasp_touches_only_while_pressing_before_the_clench():
    """Before the clench lifting off while pulling transmits nothing; pressing the lever down does."""
    p = _compliant_hold([-10.0, 0.0, 10.0], grasp_clench_delay=100.0, base_mass_scale=100.0)
    for k in range(200):
        _step_ramped(p, k)
        if k > 50:
            assert p.contact_force_norm == 0.0 and not p.grasp_contact
    p2 = _compliant_hold([0.0, 0.0, -5.0], grasp_clench_delay=100.0, base_mass_scale=100.0)
    for k in range(300):
        _step_ramped(p2, k)
    assert p2.grasp_contact and p2.contact_force_norm > 1.0


def test_force_sensor_noise_and_filter():
    """White noise of the given std; a first-order filter at fc reduces it by sqrt(a / (2 - a))."""
    stds = {}
    for fc in (0.0, 50.0):
        p = _compliant_hold(
            [0.0, 0.0, -5.0],
            grasp_clench_delay=0.0,
            grasp_clench_time=0.0,
            force_sensor_noise=0.5,
            force_sensor_cutoff=fc,
            base_mass_scale=100.0,
        )
        d = []
        for k in range(600):
            _step_ramped(p, k)
            p.refresh()
            if k > 200:
                d.append(p.contact_force_measured - p.contact_force)
        stds[fc] = float(np.std(np.array(d)[:, 0]))
    a = 1 - math.exp(-2 * math.pi * 50.0 * 1e-3)
    assert stds[0.0] == pytest.approx(0.5, rel=0.15)
    assert stds[50.0] == pytest.approx(0.5 * math.sqrt(a / (2 - a)), rel=0.3)


def _door_axes(p_world, hinge_world):
    r = p_world[:2] - hinge_world
    er = np.array([r[0], r[1], 0.0]) / np.hypot(*r)
    return er, np.array([er[1], -er[0], 0.0])


@pytest.mark.parametrize("project", [True, False])
def test_grasp_residual_with_and_without_projection(project, kit):
    """The weld's residual during a pull that opens the door, with the projection (its threshold,
    1e-10 m, is what one reads) and with Baumgarte stabilisation alone (the integration's own drift)."""
    theta = -math.radians(60.0)
    params, q = kit.grasp_params(theta, {"constraint_projection": project, "door_stop_unilateral": True})
    p = _plant(**params)
    p.grasp = True
    k_h = 16.5 * 0.1 / math.radians(60.0)
    hinge = M_IN_WORLD[:2] + robot.HINGE_IN_M
    worst = 0.0
    rw, b = robot.WHEEL_RADIUS, robot.TRACK_WIDTH
    for k in range(1000):
        t = k * 1e-3
        p.refresh()
        qn, qd = p.y[3:8], p.y[12:17]
        th, door = p.y[9], p.y[8]
        p_grip = M_IN_WORLD + p.ee_pos
        _, et = _door_axes(p_grip, hinge)
        door_ref = math.radians(20.0) * min(t / 1.0, 1.0)
        f_pull = float(np.clip(2.0 + 80.0 * (door_ref - door), -5.0, 30.0))
        tt = np.array([0.0, -math.sin(th), math.cos(th)])
        c, s = math.cos(-door), math.sin(-door)
        tw = np.array([c * tt[0] - s * tt[1], s * tt[0] + c * tt[1], tt[2]])
        f = f_pull * et + (k_h * th / robot.HANDLE_LEVER - 30.0 * (th - theta)) * tw
        p.tau[:] = ARM.gravity(qn) + ARM.position_jacobian(qn).T @ f - 3.0 * qd
        F, T = -80.0 * p.y[10], -20.0 * p.y[11]
        p.tau_wheel[:] = [(F * rw - 2 * T * rw / b) / 2, (F * rw + 2 * T * rw / b) / 2]
        assert p.do_step(t, 1e-3)
        worst = max(worst, p.constraint_residual)
    print(
        f"projection {project}: max grasp residual {worst:.2e} m, door {math.degrees(p.door_angle):.1f} deg"
    )
    assert p.door_angle > math.radians(5.0)
    assert worst < (1e-9 if project else 1e-5)
