"""Planner: segment geometry, Hermite joins, orientation law, IK consistency and limits, schedules."""

import math

import numpy as np
import pytest

from cosim.door import robot as R
from cosim.door.planner import ArmIK, DoorPath, DoorPlanner, hermite

PAPER = dict(t_approach=[0.0, 4.0], t_rotate=[5.0, 11.0], t_pull=[12.0, 22.0])
DOOR = dict(t_approach=[0.0, 8.0], t_rotate=[9.0, 24.0], t_clench=25.0, t_pull=[26.0, 39.0])


def planner(**kw):
    p = DoorPlanner(**kw)
    p.setup(0.0)
    return p


def test_hermite_is_rest_to_rest():
    assert hermite(-1, 0, 2) == (0.0, 0.0, 0.0)
    assert hermite(3, 0, 2) == (1.0, 0.0, 0.0)
    s, sd, _ = hermite(1.0, 0, 2)
    assert s == pytest.approx(0.5) and sd == pytest.approx(0.75)


def test_segments_match_the_paper_geometry():
    p = planner(**PAPER)
    ref = p.references
    assert np.allclose(ref(0.0)["x_d"], [0.5, -0.09, 0.76])
    assert np.allclose(ref(4.0)["x_d"], [0.66, -0.09, 0.76])
    assert np.allclose(ref(11.0)["x_d"], [0.66, -0.14, 0.6734], atol=1e-4)  # end of b)
    th = math.radians(-135.0)  # end of c), hinge y = +0.55
    assert np.allclose(
        ref(22.0)["x_d"], [0.66 + 0.69 * math.cos(th), 0.55 + 0.69 * math.sin(th), 0.6734], atol=1e-4
    )
    assert p.path.pull_radius == pytest.approx(R.GRASP_RADIUS, abs=1e-4)
    # the door arc keeps the grasp radius about the hinge and the handle height
    for t in np.linspace(12, 22, 11):
        x = ref(float(t))["x_d"]
        assert math.hypot(x[0] - 0.66, x[1] - 0.55) == pytest.approx(0.69, abs=1e-4)
        assert x[2] == pytest.approx(0.6734, abs=1e-4)


@pytest.mark.parametrize("sched", [PAPER, DOOR])
def test_position_and_velocity_are_continuous_across_joins(sched):
    p = planner(**sched)
    joins = [
        sched["t_approach"][1],
        sched["t_rotate"][0],
        sched["t_rotate"][1],
        sched["t_pull"][0],
        sched["t_pull"][1],
    ]
    for t in joins:
        a, b = p.references(t - 1e-7), p.references(t + 1e-7)
        assert np.allclose(a["x_d"], b["x_d"], atol=1e-6)
        assert np.allclose(a["xd_d"], b["xd_d"], atol=1e-5)
        assert np.allclose(a["q_d"], b["q_d"], atol=1e-5)
        assert np.allclose(a["qd_d"], b["qd_d"], atol=1e-4)
    # velocity is zero at every join (rest-to-rest Hermite segments)
    for t in joins:
        assert np.linalg.norm(p.references(t)["xd_d"]) < 1e-9


@pytest.mark.parametrize("t", [1.3, 6.7, 9.2, 15.5, 20.1])
def test_joint_references_are_consistent(t):
    p = planner(**PAPER)
    arm = R.ArmModel()
    r = p.references(t)
    assert np.allclose(arm.position(r["q_d"]), r["x_d"], atol=1e-9)
    assert np.allclose(arm.euler(r["q_d"]), r["euler_d"], atol=1e-9)
    h = 1e-5
    rm, rp = p.references(t - h), p.references(t + h)
    assert np.allclose((rp["q_d"] - rm["q_d"]) / (2 * h), r["qd_d"], atol=1e-6)
    assert np.allclose((rp["qd_d"] - rm["qd_d"]) / (2 * h), r["qdd_d"], atol=1e-5)
    assert np.allclose(arm.position_jacobian(r["q_d"]) @ r["qd_d"], r["xd_d"], atol=1e-8)


@pytest.mark.parametrize("sched", [PAPER, DOOR])
def test_joint_limits_respected_along_the_whole_path(sched):
    p = planner(**sched)
    qs = p.check_limits(0.0, sched["t_pull"][1] + 1.0, dt=0.05)
    assert np.all(qs >= R.JOINT_LOWER) and np.all(qs <= R.JOINT_UPPER)


def test_limits_violation_is_reported():
    p = DoorPlanner(approach_start=[1.5, -0.09, 0.76], **PAPER)
    with pytest.raises(ValueError, match="out of reach"):
        p.setup(0.0)


def test_dls_fallback_clamps_to_limits():
    ik = ArmIK()
    q = ik.position([2.0, 0.0, 0.8], math.pi / 2, 0.0)  # out of reach: closed form fails
    assert ik.within_limits(q)
    q_ok = ik.dls_position(
        [0.6, -0.1, 0.7],
        math.pi / 2,
        0.3,
        q_guess=R.inverse_kinematics([0.6, -0.1, 0.7], math.pi / 2, 0.3) + 0.05,
    )
    assert np.allclose(ik.arm.position(q_ok), [0.6, -0.1, 0.7], atol=1e-6)


def test_orientation_laws():
    p = planner(**PAPER)
    for t in (0.0, 4.0, 8.0, 11.0, 20.0):
        r = p.references(t)
        assert r["euler_d"][1] == pytest.approx(math.pi / 2)
        assert r["euler_d"][2] == pytest.approx(math.pi / 2 + r["handle_angle_d"])  # gamma follows the handle
    assert p.references(20.0)["euler_d"][2] == pytest.approx(math.radians(30.0))
    q = planner(gamma_law="paper", **PAPER)
    assert q.references(8.0)["euler_d"][2] == pytest.approx(math.pi / 2)
    assert q.references(10.0)["euler_d"][2] == pytest.approx(math.pi / 4)
    assert q.references(12.0)["euler_d"][2] == pytest.approx(0.0)


def test_grasp_force_and_phase_schedule():
    p = planner(**DOOR)
    r = p.references
    assert not r(7.99)["grasp"] and r(8.0)["grasp"] and r(39.0)["grasp"]
    assert [r(t)["phase"] for t in (1.0, 8.0, 20.0, 25.5, 30.0)] == [0, 1, 1, 2, 3]
    assert np.allclose(r(7.0)["lambda_d"], 0.0)
    assert np.allclose(r(8.25)["lambda_d"], [0.25, 0.25])  # Hermite ramp midway
    assert np.allclose(r(20.0)["lambda_d"], [0.5, 0.5])
    assert np.allclose(r(30.0)["lambda_d"], [0.5, 0.0])  # pull: the door swings freely
    assert r(25.0)["force_d"] == pytest.approx(math.hypot(16.5, math.hypot(0.5, 0.5)), abs=1e-6)
    assert r(5.0)["force_d"] == 0.0


def test_base_excursion_returns_before_the_grasp():
    p = planner(base_excursion=0.03, base_excursion_time=[0.0, 3.5], **PAPER)
    xs = [p.references(t)["base_d"][0] for t in np.linspace(0, 3.5, 35)]
    assert min(xs) == pytest.approx(-0.03) and xs[-1] == pytest.approx(0.0)
    r = p.references(3.5)
    assert r["base_vel_d"][0] == pytest.approx(0.0)
    assert np.allclose(p.references(10.0)["base_d"], 0.0)


def test_bad_schedule_is_rejected():
    with pytest.raises(ValueError, match="schedule"):
        DoorPath(t_approach=(0, 6), t_rotate=(5, 11))


def test_block_outputs_are_references_at_t_plus_dt():
    p = planner(**PAPER)
    p.step(1.0, 0.001)
    assert np.allclose(p.x_d, p.references(1.001)["x_d"])
    assert p.phase == 0 and p.grasp is False
