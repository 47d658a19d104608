"""The native plant's contact model (``model = "contact"``, the default): what a contact engine does
that the Pinocchio plant's ideal constraints do not, and by how much the two differ.

* Grasp: two pads (geared fingers, ``pad_grip_force`` each) close on the lever (a capsule) with Coulomb
  friction ``grip_friction``. Holding the handle against its spring at 30 / 60 deg the contact force
  matches k theta / lever to 1 % (measured 0.08-0.13 %): the pads press on the lever's surface over
  a patch near the tip rather than at the tip point, and the contact is compliant (solref 3 ms).
  The Pinocchio weld transmits any force; the pads let go when the pull along the lever exceeds
  the friction (2 mu F_grip): slip is possible, and ``constraint_residual`` reports how far the
  gripper slid from where it closed.
* Wheels: spheres rolling on the floor with friction (plus two frictionless casters): driving
  straight the base follows the Pinocchio plant's within 5 % over 1 s (measured -3.1 % in speed: the
  wheels' spin inertia, 2 x 0.01 kg m^2 that the Pinocchio plant neglects, is +2 kg of effective
  mass on 93 kg, -2.2 %; the rest is the contact compliance); turning, the lateral slip is reported,
  not forbidden.
* Stops: the door stop and the handle stops are joint limits (``handle_stop_lower``/``_upper``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from native_kit import live_fmpy_logger, native_fmus, native_unzipped  # noqa: F401  (fixtures)

from cosim.door import robot
from cosim.door.plant import DoorRobotPlant

H = 1e-3
FREE = dict(friction_viscous=0.0, friction_coulomb=0.0, disturbance_amplitude=0.0)
K_HANDLE = 16.5 * 0.1 / math.radians(60.0)
ARM = robot.ArmModel()
M_IN_WORLD = robot.ARM_BASE_IN_BASE
HINGE_WORLD = M_IN_WORLD[:2] + robot.HINGE_IN_M
FINGERS = 0.1  # kg: the two fingers at the tool tip (not in the Pinocchio plant)
KP = np.array([2000.0, 2000.0, 1000.0, 300.0, 5.0])
KD = np.array([60.0, 60.0, 30.0, 10.0, 0.1])


def _grasp_pose(kit, theta):
    """Arm at the lever tip turned to theta, the pads across the lever (gamma = pi/2 + theta)."""
    return robot.inverse_kinematics(kit.handle_tip_in_M(theta), math.pi / 2, math.pi / 2 + theta, elbow=1)


def _start(unzipped, kit, theta, extra=None):
    q = _grasp_pose(kit, theta)
    pr = {f"q0[{i + 1}]": q[i] for i in range(5)}
    pr.update(FREE, handle_angle0=theta, grasp0=True, **(extra or {}))
    p = kit.Plant(unzipped, pr)
    p.set("grasp", True)
    return p, q


def _door_axes(p_world):
    r = p_world[:2] - HINGE_WORLD
    er = np.array([r[0], r[1], 0.0]) / np.hypot(*r)
    return er, np.array([er[1], -er[0], 0.0])


@pytest.mark.parametrize("deg", [30.0, 60.0])
def test_pads_hold_the_handle_against_its_spring(native_unzipped, kit, deg):
    theta = -math.radians(deg)
    p, q = _start(native_unzipped, kit, theta)
    f = K_HANDLE * theta / robot.HANDLE_LEVER * np.array([0.0, -math.sin(theta), math.cos(theta)])
    tau0, tw = kit.static_inputs(ARM, q, f, 0.0, M_IN_WORLD + ARM.position(q), np.zeros(3))
    tau0 = tau0 + ARM.position_jacobian(q).T @ np.array([0.0, 0.0, FINGERS * 9.81])
    p.set_array("tau_wheel", tw)
    hist = []
    for _ in range(1000):
        p.set_array("tau", tau0 + KP * (q - p.get_array("q", 5)) - KD * p.get_array("qd", 5))
        p.step(H)
        hist.append((p.get("grasped"), p.get("constraint_residual"), p.get("handle_angle")))
    grasped, res, handle = map(np.array, zip(*hist))
    expected = K_HANDLE * abs(theta) / robot.HANDLE_LEVER
    norm = p.get("contact_force_norm")
    er, et = _door_axes(M_IN_WORLD + p.get_array("ee_pos", 3))
    f_frame = np.array([f @ er, f @ et, f[2]])
    cf = p.get_array("contact_force", 3)
    print(
        f"-{deg} deg: |F| = {norm:.4f} N (k theta / lever {expected:.4f} N, {100 * (norm / expected - 1):+.2f} %), "
        f"force in the door frame {np.round(cf, 3)} vs {np.round(f_frame, 3)}; slip {res.max() * 1e3:.3f} mm; "
        f"handle {np.degrees(handle.min()):.2f}..{np.degrees(handle.max()):.2f} deg"
    )
    assert grasped.all()
    assert abs(norm - expected) < 0.01 * expected
    assert np.abs(cf - f_frame).max() < 0.02 * expected  # same frame and sign as the Pinocchio plant
    assert res.max() < 1e-3
    assert np.abs(handle - theta).max() < math.radians(0.5)
    assert p.get("latch_closed") == (deg < 45.0)
    p.free()


@pytest.mark.parametrize("mu,grip,holds", [(1.0, 60.0, True), (0.1, 10.0, False)])
def test_grip_friction_limits_the_pull(native_unzipped, kit, mu, grip, holds):
    """Pulling 30 N along the lever (towards its tip): 2 mu F_grip = 120 N holds it (the pads creep
    a few mm: MuJoCo's friction is soft), 2 N does not: the pads slide off the end of the lever."""
    p, q = _start(native_unzipped, kit, 0.0, {"grip_friction": mu, "pad_grip_force": grip})
    f = np.array([0.0, 30.0, 0.0])  # gripper on the handle
    tau, tw = kit.static_inputs(ARM, q, -f, 0.0, M_IN_WORLD + ARM.position(q), np.zeros(3))
    tau = ARM.gravity(q) + ARM.position_jacobian(q).T @ (np.array([0.0, 0.0, FINGERS * 9.81]) - f)
    p.set_array("tau", tau)
    p.set_array("tau_wheel", tw)
    res = []
    for _ in range(300):
        p.step(H)
        res.append(p.get("constraint_residual"))
    print(
        f"mu {mu}, grip {grip} N: grasped {p.get('grasped')}, max slip {max(res) * 1e3:.1f} mm, "
        f"|F| {p.get('contact_force_norm'):.2f} N"
    )
    if holds:
        assert p.get("grasped")
        assert max(res) < 10e-3
        assert abs(p.get("contact_force_norm") - 30.0) < 3.0
    else:
        assert not p.get("grasped")
        assert p.get("contact_force_norm") == 0.0
    p.free()


def test_grasp_refused_when_nothing_between_the_pads(native_unzipped, kit):
    p = kit.Plant(native_unzipped, dict(FREE))
    q0 = p.get_array("q", 5)
    p.set("grasp", True)
    for _ in range(200):
        p.set_array("tau", ARM.gravity(q0) + KP * (q0 - p.get_array("q", 5)) - KD * p.get_array("qd", 5))
        p.step(H)
    assert p.get("grasp_refused") and not p.get("grasped")
    p.set("grasp", False)
    p.step(H)
    assert not p.get("grasp_refused")
    p.free()


def _drive(unzipped, kit, tw, seconds):
    pin_plant = DoorRobotPlant()
    pin_plant.params.update(FREE)
    pin_plant.initialize()
    q0 = np.array(pin_plant.q)
    pin_plant.tau_wheel[:] = tw
    nat = kit.Plant(unzipped, dict(FREE))
    nat.set_array("tau_wheel", tw)
    lat = 0.0
    for k in range(int(seconds / H)):
        # both arms held at the start pose by the same joint PD on their own state
        pin_plant.tau[:] = ARM.gravity(q0) + KP * (q0 - pin_plant.q) - KD * pin_plant.qd
        pin_plant.do_step(k * H, H)
        nat.set_array(
            "tau",
            ARM.gravity(q0)
            + ARM.position_jacobian(q0).T @ [0, 0, FINGERS * 9.81]
            + KP * (q0 - nat.get_array("q", 5))
            - KD * nat.get_array("qd", 5),
        )
        nat.step(H)
        lat = max(lat, abs(nat.get("base_lateral_velocity")))
    pin_plant.refresh()
    out = (
        np.array(pin_plant.base_pose),
        np.array(pin_plant.base_vel),
        nat.get_array("base_pose", 3),
        nat.get_array("base_vel", 2),
        lat,
    )
    nat.free()
    return out


def test_wheels_roll_straight_like_the_pinocchio_base(native_unzipped, kit):
    pin_pose, pin_vel, pose, vel, lat = _drive(native_unzipped, kit, [2.0, 2.0], 1.0)
    print(
        f"1 s at 2 + 2 N m: Pinocchio x = {pin_pose[0]:.4f} m, v = {pin_vel[0]:.4f} m/s; MuJoCo "
        f"x = {pose[0]:.4f} m, v = {vel[0]:.4f} m/s ({100 * (vel[0] / pin_vel[0] - 1):+.2f} %); "
        f"max lateral slip {lat:.1e} m/s"
    )
    assert pin_vel[0] > 0.3
    assert -0.05 < vel[0] / pin_vel[0] - 1.0 < 0.0  # slower: the wheels' spin inertia
    assert abs(pose[0] / pin_pose[0] - 1.0) < 0.05
    print(
        f"   y: Pinocchio {pin_pose[1]:.4f} m, MuJoCo {pose[1]:.4f} m; heading {pin_pose[2]:.4f} vs {pose[2]:.4f} rad"
    )
    assert lat < 2e-3
    assert abs(pose[1] - pin_pose[1]) < 5e-3 and abs(pose[2] - pin_pose[2]) < 0.02


def test_turning_reports_lateral_slip(native_unzipped, kit):
    """Turning on the spot and then some: the Pinocchio base cannot slip sideways (0 by
    construction); the wheels can, and base_lateral_velocity says how much."""
    pin_pose, pin_vel, pose, vel, lat = _drive(native_unzipped, kit, [-1.0, 3.0], 1.5)
    print(
        f"1.5 s at -1 / 3 N m: yaw rate Pinocchio {pin_vel[1]:.3f}, MuJoCo {vel[1]:.3f} rad/s; "
        f"heading {pin_pose[2]:.3f} vs {pose[2]:.3f} rad; max lateral slip {lat:.2e} m/s"
    )
    assert pin_vel[1] > 1.0 and vel[1] > 0.5
    assert abs(pose[2] / pin_pose[2] - 1.0) < 0.2
    assert lat > 1e-5  # it is reported, not forced to zero


def _hold_arm_run(unzipped, kit, params, steps, names):
    p = kit.Plant(unzipped, dict(FREE, **params))
    q0 = p.get_array("q", 5)
    out = []
    for _ in range(steps):
        p.set_array("tau", ARM.gravity(q0) + KP * (q0 - p.get_array("q", 5)) - KD * p.get_array("qd", 5))
        p.step(H)
        out.append([p.get(n) for n in names])
    p.free()
    return np.array(out, dtype=float)


@pytest.mark.parametrize("upper", [0.1, 1.5])
def test_handle_up_stop(native_unzipped, kit, upper):
    """Released from -60 deg with no damping, the handle springs up past 0; the up-stop
    (handle_stop_upper, a joint limit) stops it there."""
    h = _hold_arm_run(
        native_unzipped,
        kit,
        dict(handle_angle0=-math.radians(60.0), handle_damping=0.0, handle_stop_upper=upper),
        200,
        ["handle_angle"],
    )[:, 0]
    print(f"up-stop {upper} rad: max handle angle {h.max():.4f} rad")
    if upper < 1.0:  # a soft limit (solref 2 ms): ~30 mrad of overshoot at a 40 rad/s impact
        assert upper - 5e-3 < h.max() < upper + 0.05
    else:
        assert h.max() > 0.5  # undamped: it overshoots far past 0 without the stop


def test_door_stop_and_latch(native_unzipped, kit):
    """A 20 N m closer slams the unlatched door shut: the stop at 0 (a joint limit) holds it; with
    the latch enabled it latches when it arrives with the handle released."""
    d = _hold_arm_run(
        native_unzipped,
        kit,
        dict(
            door_angle0=0.2,
            handle_angle0=0.0,
            latch_enabled=False,
            door_closer_preload=20.0,
            door_damping=0.0,
        ),
        1500,
        ["door_angle", "latch_closed"],
    )
    print(f"closer 20 N m: min door angle {d[:, 0].min():.2e} rad, end {d[-1, 0]:.2e} rad")
    assert d[:, 0].min() > -5e-3 and abs(d[-1, 0]) < 5e-3 and d[:, 0].max() > 0.19
    assert not d[:, 1].any()
    d = _hold_arm_run(
        native_unzipped,
        kit,
        dict(door_angle0=0.2, handle_angle0=0.0, door_closer_preload=20.0),
        1500,
        ["door_angle", "latch_closed"],
    )
    assert not d[0, 1] and d[-1, 1]
    assert abs(d[-1, 0]) < 5e-3


# ---------------------------------------------------------------- the study outputs
# The outputs the Pinocchio plant gained for the realistic study (grip_force, grasp_slip,
# grasp_contact, handle_reaction, door_stop_torque, hybrid_events, contact_force_measured), computed
# by the native plant from MuJoCo's contacts and constraint forces.


def test_study_outputs_while_the_pads_hold_the_handle(native_unzipped, kit):
    theta = -math.radians(60.0)
    p, q = _start(native_unzipped, kit, theta)
    f = K_HANDLE * theta / robot.HANDLE_LEVER * np.array([0.0, -math.sin(theta), math.cos(theta)])
    tau0, tw = kit.static_inputs(ARM, q, f, 0.0, M_IN_WORLD + ARM.position(q), np.zeros(3))
    tau0 = tau0 + ARM.position_jacobian(q).T @ np.array([0.0, 0.0, FINGERS * 9.81])
    p.set_array("tau_wheel", tw)
    events0 = p.get("hybrid_events")
    grip, contact = [], []
    for _ in range(500):
        p.set_array("tau", tau0 + KP * (q - p.get_array("q", 5)) - KD * p.get_array("qd", 5))
        p.step(H)
        grip.append(p.get("grip_force"))
        contact.append(p.get("grasp_contact"))
        assert np.array_equal(p.get_array("contact_force_measured", 3), p.get_array("contact_force", 3))
    k_h, lever = p.get("handle_spring"), robot.HANDLE_LEVER
    print(
        f"grip force {min(grip):.2f}..{max(grip):.2f} N (pad_grip_force {p.get('pad_grip_force')} N), "
        f"slip path {p.get('grasp_slip') * 1e3:.3f} mm, events {events0:g} -> {p.get('hybrid_events'):g}, "
        f"handle_reaction {p.get('handle_reaction'):.4f} N"
    )
    # the squeeze is the fingers' force: the pads' normal forces differ by the load they carry
    # across the lever, their mean is the grip force to the solver's softness (< 2 %)
    assert all(contact) and abs(np.mean(grip) - 60.0) < 1.2
    assert p.get("grasp_slip") < 1e-3
    assert abs(p.get("handle_reaction") - (-k_h * p.get("handle_angle") / lever)) < 1e-12
    assert events0 == 1.0 and p.get("hybrid_events") == 1.0  # the pads closing; nothing since
    assert p.get("door_stop_torque") == 0.0  # unlatched (handle down), door free of its stop
    p.free()


def test_door_stop_torque_holds_the_closer(native_unzipped, kit):
    """A 10 N m closer pushes the door (unlatched) onto its stop at 0: the stop's torque on the
    hinge is the closer's, and the arrival is one event (the stop's row flickering at rest is
    not). Latched, the closer is off (the Pinocchio plant's rule: it acts while the latch is open)
    and nothing loads the stop."""
    d = _hold_arm_run(
        native_unzipped,
        kit,
        dict(door_angle0=0.05, latch_enabled=False, door_closer_preload=10.0),
        1000,
        ["door_angle", "door_stop_torque", "hybrid_events"],
    )
    print(f"door {d[-1, 0]:.2e} rad, stop torque {d[-1, 1]:.4f} N m, events {d[-1, 2]:g}")
    assert abs(d[-1, 1] - 10.0) < 0.05 and d[0, 1] == 0.0
    assert d[-1, 2] == 1.0
    d = _hold_arm_run(
        native_unzipped, kit, dict(door_closer_preload=10.0), 300, ["door_stop_torque", "latch_closed"]
    )
    assert d[:, 1].all() and abs(d[-1, 0]) < 0.05


def test_force_sensor_noise_and_filter(native_unzipped, kit):
    """contact_force_measured: white noise of std force_sensor_noise (seeded by force_sensor_seed),
    then a first-order low-pass of cut-off force_sensor_cutoff sampled every step; nothing
    touches the handle here, so the reading is the sensor's alone."""

    def run(extra, n=3000):
        d = _hold_arm_run(native_unzipped, kit, extra, n, [f"contact_force_measured[{i}]" for i in (1, 2, 3)])
        return d[200:]

    a = run(dict(force_sensor_noise=1.0, force_sensor_seed=3))
    b = run(dict(force_sensor_noise=1.0, force_sensor_seed=3))
    c = run(dict(force_sensor_noise=1.0, force_sensor_seed=4))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert abs(a.std() - 1.0) < 0.05 and abs(a.mean()) < 0.05
    alpha = 1.0 - math.exp(-2.0 * math.pi * 5.0 * H)
    f = run(dict(force_sensor_noise=1.0, force_sensor_cutoff=5.0))
    expected = math.sqrt(alpha / (2.0 - alpha))  # stationary std of the filtered white noise
    print(f"noise std {a.std():.4f}; filtered at 5 Hz {f.std():.4f} (expected {expected:.4f})")
    assert abs(f.std() / expected - 1.0) < 0.25


def test_ideal_model_study_outputs(native_unzipped, kit):
    """The ideal model's weld: grasp_contact is the weld being closed, no grip force (the weld
    holds by a constraint, not by friction), no slip."""
    theta = -math.radians(30.0)
    q = robot.inverse_kinematics(kit.handle_tip_in_M(theta), math.pi / 2, 0.0, elbow=1)
    pr = {f"q0[{i + 1}]": q[i] for i in range(5)}
    p = kit.Plant(native_unzipped, dict(FREE, model=1, handle_angle0=theta, grasp0=True, **pr))
    p.set("grasp", True)
    for _ in range(100):
        p.set_array("tau", ARM.gravity(q) + KP * (q - p.get_array("q", 5)) - KD * p.get_array("qd", 5))
        p.step(H)
    assert p.get("grasped") and p.get("grasp_contact")
    assert p.get("grip_force") == 0.0 and p.get("grasp_slip") == 0.0
    assert (
        abs(p.get("handle_reaction") - (-p.get("handle_spring") * p.get("handle_angle") / robot.HANDLE_LEVER))
        < 1e-12
    )
    assert p.get("hybrid_events") == 1.0  # the weld closing (latched: the handle is above -45 deg)
    assert p.get("door_stop_torque") != 0.0  # the latch holds the door against the handle load
    p.set("grasp", False)
    p.step(H)
    assert not p.get("grasp_contact") and p.get("hybrid_events") == 2.0
    p.free()
