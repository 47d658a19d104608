"""Controllers against an independent Pinocchio simulation of the free robot, and the force law
against the constrained dynamics (KKT) of the true model. No FMU here (see test_scenarios.py)."""

import math
import time

import numpy as np
import pytest

from cosim.door import robot as R
from cosim.door.controllers import ModelBased, RobustAdaptive
from cosim.door.nominal import (
    DoorGeometry,
    NominalModel,
    null_space_basis,
    reduced_dynamics,
    weighted_inverse,
)
from cosim.door.planner import DoorPlanner

APPROACH = dict(
    t_approach=[0.0, 4.0],
    t_rotate=[5.0, 11.0],
    t_pull=[12.0, 22.0],
    base_excursion=0.03,
    base_excursion_time=[0.0, 3.5],
)


class FreeRobot:
    """The true (URDF) mobile manipulator in free motion, semi-implicit Euler at dt/4, with the
    paper's joint friction cv qd + cc sgn(qd) and disturbance A sin(3 t)."""

    def __init__(self, q0, cv=1.0, cc=0.5, A=1.0, mass_scale=1.0):
        self.m = NominalModel(model_error=1.0 - mass_scale)
        self.pose = np.zeros(3)
        self.q = np.array(q0, float)
        self.zd = np.zeros(7)
        self.cv, self.cc, self.A = cv, cc, A

    def step(self, t, dt, tau, tau_wheel, n=4):
        r, b = R.WHEEL_RADIUS, R.TRACK_WIDTH
        u = np.zeros(7)
        u[0] = (tau_wheel[0] + tau_wheel[1]) / r
        u[1] = (tau_wheel[1] - tau_wheel[0]) * 0.5 * b / r
        h = dt / n
        for k in range(n):
            m = self.m.update(self.pose, self.q, self.zd[:2], self.zd[2:])
            qd = self.zd[2:]
            u[2:] = tau - self.cv * qd - self.cc * np.sign(qd) - self.A * math.sin(3.0 * (t + k * h))
            acc = np.linalg.solve(m.M, u - m.C @ self.zd - m.G)
            self.zd += h * acc
            th = self.pose[2]
            self.pose += h * np.array([self.zd[0] * math.cos(th), self.zd[0] * math.sin(th), self.zd[1]])
            self.q += h * self.zd[2:]

    def ee(self):
        m = self.m.update(self.pose, self.q, self.zd[:2], self.zd[2:])
        return m.gripper_in_M()


def feed(ctl, robot, planner):
    ctl.q, ctl.qd = robot.q, robot.zd[2:]
    ctl.base_pose, ctl.base_vel = robot.pose, robot.zd[:2]
    for n in ("q_d", "qd_d", "qdd_d", "base_d", "base_vel_d", "base_acc_d", "lambda_d", "phase"):
        setattr(ctl, n, getattr(planner, n))


def simulate(ctl, T=3.5, dt=1e-3, **robot_kw):
    planner = DoorPlanner(**APPROACH)
    planner.setup(0.0)
    robot = FreeRobot(planner.q_d, **robot_kw)
    feed(ctl, robot, planner)
    ctl.setup(0.0)
    errs = []
    for k in range(int(round(T / dt))):
        t = k * dt
        planner.step(t, dt)
        robot.step(t, dt, np.array(ctl.tau), np.array(ctl.tau_wheel))
        feed(ctl, robot, planner)
        ctl.step(t, dt)
        if k % 10 == 9:
            errs.append(
                (t + dt, np.linalg.norm(robot.ee() - planner.x_d), abs(robot.pose[0] - planner.base_d[0]))
            )
    return np.array(errs)


def test_nominal_model_carries_the_model_error():
    true, nom = NominalModel(0.0), NominalModel(0.1)
    q = R.inverse_kinematics([0.6, -0.1, 0.7], math.pi / 2, 0.3)
    a = true.update([0.1, 0.2, 0.3], q, [0.1, 0.2], np.ones(5) * 0.3)
    Ma, Ga, Ca = a.M.copy(), a.G.copy(), a.C.copy()
    b = nom.update([0.1, 0.2, 0.3], q, [0.1, 0.2], np.ones(5) * 0.3)
    assert nom.mass_scale == pytest.approx(0.9)
    assert np.allclose(b.M, 0.9 * Ma) and np.allclose(b.G, 0.9 * Ga) and np.allclose(b.C, 0.9 * Ca)
    assert np.allclose(b.gripper_in_M(), R.ArmModel().position(q), atol=1e-12)


def test_exact_model_without_disturbance_tracks_almost_exactly():
    errs = simulate(ModelBased(model_error=0.0), T=3.5, cv=0.0, cc=0.0, A=0.0)
    assert errs[:, 1].max() < 5e-5 and errs[:, 2].max() < 5e-5


@pytest.mark.parametrize("cls", [ModelBased, RobustAdaptive])
def test_errors_stay_a_few_mm_under_model_error_friction_and_disturbance(cls):
    errs = simulate(cls(model_error=0.1), T=3.5)
    settled = errs[errs[:, 0] > 1.0]
    # gravity error ~3 N m on the elbow, 1.5 N m friction + disturbance, K_p Lambda ~ 4000 N m/rad:
    # about a milliradian per joint, i.e. a few millimetres at the tool
    assert settled[:, 1].max() < 4e-3
    assert errs[:, 2].max() < 2e-3  # the base excursion (3 cm back and forth) is tracked


def test_switching_off_the_effects_reduces_the_error_in_the_controller_loop():
    full = simulate(ModelBased(model_error=0.1), T=2.0)[:, 1].max()
    no_model_error = simulate(ModelBased(model_error=0.0), T=2.0)[:, 1].max()
    no_friction = simulate(ModelBased(model_error=0.1), T=2.0, cv=0.0, cc=0.0)[:, 1].max()
    no_dist = simulate(ModelBased(model_error=0.1), T=2.0, A=0.0)[:, 1].max()
    assert no_model_error < 0.8 * full and no_friction < full and no_dist < full


def grasped_controller(cls=ModelBased, **kw):
    """A controller at the handle (phase 1, grasped), slightly off the reference, at rest."""
    ctl = cls(model_error=0.0, **kw)
    q = R.inverse_kinematics(R.HANDLE_TIP_REST_IN_M, math.pi / 2, math.pi / 2)
    ctl.q, ctl.qd = q, np.zeros(5)
    ctl.base_pose, ctl.base_vel = np.zeros(3), np.zeros(2)
    ctl.q_d, ctl.qd_d, ctl.qdd_d = q + 0.002, np.full(5, 0.01), np.full(5, 0.1)
    ctl.base_d, ctl.base_vel_d, ctl.base_acc_d = np.zeros(3), np.zeros(2), np.zeros(2)
    ctl.lambda_d = [0.5, 0.5]
    ctl.phase = 1
    ctl.grasped = True
    ctl.door_angle = 0.0
    ctl.contact_force = [2.0, -1.0, 3.0]  # measured (radial, tangential, vertical)
    return ctl, q


def zeta_torque(ctl):
    r, b = ctl.wheel_radius, ctl.track_width
    tl, tr = ctl.tau_wheel
    return np.concatenate([[(tl + tr) / r, (tr - tl) * b / (2 * r)], ctl.tau])


def test_force_law_closed_loop_with_the_exact_model():
    """lambda_a - lambda_d = -K_lambda e_lambda (t = 0, no integral yet): paper eq. 13 with d = 0."""
    ctl, q = grasped_controller()
    ctl.setup(0.0)
    assert ctl.n_constraints == 2
    m = NominalModel(0.0).update(np.zeros(3), q, np.zeros(2), np.zeros(5))
    door = DoorGeometry()
    N = door.normals(m.p, 0.0, np.zeros((2, 3)))
    J1 = N @ m.Jp
    tau = zeta_torque(ctl)
    Z = weighted_inverse(m.M, J1)
    lam = Z @ (tau - m.G)  # constrained dynamics: M zeta'' + G = tau - J1^T lambda
    lam_meas = N @ door.force_world(np.array([2.0, -1.0, 3.0]), m.p)
    assert np.allclose(ctl.lambda_a, lam_meas)
    assert np.allclose(lam, 0.5 - ctl.K_lambda * (lam_meas - 0.5), atol=1e-8)


def test_force_reference_does_not_disturb_the_motion():
    """Changing lambda_d changes the torque only by J1^T (...): no acceleration along the free directions."""
    accs = []
    for lam_d in ([0.5, 0.5], [10.0, -3.0]):
        ctl, q = grasped_controller()
        ctl.lambda_d = lam_d
        ctl.setup(0.0)
        m = NominalModel(0.0).update(np.zeros(3), q, np.zeros(2), np.zeros(5))
        N = DoorGeometry().normals(m.p, 0.0, np.zeros((2, 3)))
        J1 = N @ m.Jp
        tau = zeta_torque(ctl)
        Z = weighted_inverse(m.M, J1)
        lam = Z @ (tau - m.G)
        accs.append(np.linalg.solve(m.M, tau - m.G - J1.T @ lam))
        L = null_space_basis(J1)
        assert np.allclose(J1 @ L, 0.0, atol=1e-12) and L.shape == (7, 5)
        ML, CL, GL = reduced_dynamics(m.M, m.C, m.G, L)
        assert np.allclose(ML, ML.T) and np.all(np.linalg.eigvalsh(ML) > 0)
    assert np.allclose(accs[0], accs[1], atol=1e-9)


def test_pull_phase_has_one_constraint_and_free_motion_none():
    ctl, _ = grasped_controller()
    ctl.phase = 3
    ctl.setup(0.0)
    assert ctl.n_constraints == 1 and ctl.lambda_ref[1] == 0.0
    ctl.grasped = False
    ctl.step(0.0, 1e-3)
    assert ctl.n_constraints == 0
    ctl2, _ = grasped_controller(force_control=False)
    ctl2.setup(0.0)
    assert ctl2.n_constraints == 0


def test_adaptive_estimates_stay_bounded_and_grow_with_the_error():
    ctl = RobustAdaptive(model_error=0.1)
    simulate(ctl, T=2.0)
    a = np.array(ctl.rho_hat)
    assert np.all(a >= 0) and np.all(a <= np.asarray(ctl.a_max)) and np.all(a > 0)
    assert np.abs(ctl._U).max() > 0 and np.isfinite(ctl._U).all()


def test_controller_step_is_cheap():
    ctl, _ = grasped_controller(RobustAdaptive)
    ctl.setup(0.0)
    n = 500
    t0 = time.perf_counter()
    for k in range(n):
        ctl.step(k * 1e-3, 1e-3)
    per_step = (time.perf_counter() - t0) / n
    assert per_step < 10e-3, (
        f"{per_step * 1e3:.2f} ms per step"
    )  # a guard against gross regressions only (shared, loaded machines)


def test_per_body_model_errors_and_door_geometry_errors():
    """link_*_spread draw seeded per-body errors (the same seed, the same model); the door geometry
    the controller believes in moves by the hinge and handle errors."""
    ms = []
    for kw in (
        dict(model_seed=3, link_mass_spread=0.1),
        dict(model_seed=3, link_mass_spread=0.1),
        dict(model_seed=4, link_mass_spread=0.1),
        dict(model_seed=3),
    ):
        ctl, _ = grasped_controller(ModelBased, **kw)
        ctl.setup(0.0)
        ms.append(np.array([ctl.nom.model.inertias[i].mass for i in range(1, ctl.nom.model.njoints)]))
    assert np.array_equal(ms[0], ms[1]) and not np.allclose(ms[0], ms[2])
    assert np.allclose(ms[0] / ms[3], 1.0, atol=0.1 + 1e-12) and not np.allclose(ms[0], ms[3])
    ctl, _ = grasped_controller(ModelBased, hinge_error_x=0.004, handle_error_z=-0.002)
    ctl.setup(0.0)
    ref, _ = grasped_controller(ModelBased)
    ref.setup(0.0)
    assert np.allclose(ctl.door.hinge - ref.door.hinge, [0.004, 0.0])
    assert ctl.door.z_spindle - ref.door.z_spindle == pytest.approx(-0.002)


def test_measurement_delay_and_contact_threshold():
    """measurement_delay = 1 computes the torques from the previous step's measurements; with a
    contact threshold the force loop is off until the measured force exceeds it."""
    ctl, q = grasped_controller(ModelBased, measurement_delay=1)
    ctl.setup(0.0)
    tau0 = np.array(ctl.tau)
    ctl.q = q + 0.01  # a new measurement: not used before the next step
    ctl.step(0.0, 1e-3)
    ref, _ = grasped_controller(ModelBased)
    ref.setup(0.0)
    ref.step(0.0, 1e-3)
    assert np.allclose(ctl.tau, ref.tau, atol=1e-9)
    ctl.step(1e-3, 1e-3)
    assert not np.allclose(ctl.tau, tau0)
    off, _ = grasped_controller(ModelBased, contact_threshold=5.0)
    off.contact_force = [0.5, 0.0, 0.5]
    off.setup(0.0)
    assert off.n_constraints == 0
    off.contact_force = [6.0, 0.0, 0.0]
    off.step(0.0, 1e-3)
    assert off.n_constraints == 2


@pytest.mark.parametrize("cls", [ModelBased, RobustAdaptive])
def test_port_layout_does_not_change_the_outputs(cls):
    """With its ports in one buffer per side (a system, or stand-alone) the controller reads its
    inputs with one take and writes its outputs with one take; with a buffer per port, port by
    port: the same numbers, through the constraint phases (m = 2, 1, 0)."""
    shared, q = grasped_controller(cls)
    apart, _ = grasped_controller(cls)
    apart._bind({name: (buf[a:b].copy(), 0, b - a) for name, (buf, a, b) in apart._cosim_slots.items()})
    for ctl in (shared, apart):
        ctl.setup(0.0)
    assert shared._gather is not None and shared._span is not None
    assert apart._gather is None and apart._span is None
    outs = [name for name, decl in cls.port_declarations().items() if decl.causality == "output"]
    for k in range(30):
        for ctl in (shared, apart):
            ctl.q = q + 0.001 * math.sin(k)
            ctl.phase = 1 if k < 10 else 3
            ctl.grasped = k < 20
            ctl.step(k * 1e-3, 1e-3)
        for name in outs:
            assert np.array_equal(getattr(shared, name), getattr(apart, name)), name
    assert shared.n_constraints == 0
