"""Validation 2: the differential-drive base never slips sideways while driving and turning."""

import numpy as np


def test_no_lateral_slip_while_driving_and_turning(plant_factory):
    p = plant_factory({"disturbance_amplitude": 1.0})
    h = 1e-3
    n = 3000
    names = [
        "base_lateral_velocity",
        "base_pose[1]",
        "base_pose[2]",
        "base_pose[3]",
        "base_vel[1]",
        "base_vel[2]",
    ]
    vr = p.vr(names)
    rec = np.empty((n, len(names)))
    for k in range(n):
        # forward, then a turn, then reverse with opposite turn; the arm flails under gravity
        t = k * h
        if t < 1.0:
            tw = (4.0, 4.0)
        elif t < 2.0:
            tw = (-3.0, 5.0)
        else:
            tw = (-4.0, -1.0)
        p.set_array("tau_wheel", tw)
        p.step(h)
        rec[k] = p.fmu.getReal(vr)
    lat = np.abs(rec[:, 0]).max()
    print(
        f"max |lateral velocity| = {lat:.3e} m/s; final pose {rec[-1, 1:4]}, "
        f"max speed {np.abs(rec[:, 4]).max():.3f} m/s, max yaw rate {np.abs(rec[:, 5]).max():.3f} rad/s"
    )
    assert lat < 1e-9
    assert np.abs(rec[:, 4]).max() > 0.05 and np.abs(rec[:, 5]).max() > 0.1
    # independent check: the path's direction (central differences of x, y) follows the heading
    x, y, th = rec[:, 1], rec[:, 2], rec[:, 3]
    vx = (x[2:] - x[:-2]) / (2 * h)
    vy = (y[2:] - y[:-2]) / (2 * h)
    lateral_fd = -np.sin(th[1:-1]) * vx + np.cos(th[1:-1]) * vy
    forward_fd = np.cos(th[1:-1]) * vx + np.sin(th[1:-1]) * vy
    assert np.abs(lateral_fd).max() < 1e-5  # O(h^2) differencing error only
    # (away from the torque switches at 1 s and 2 s, where the acceleration jumps)
    t_mid = (np.arange(1, n - 1) + 1) * h
    smooth = (np.abs(t_mid - 1.0) > 0.004) & (np.abs(t_mid - 2.0) > 0.004)
    fwd_err = np.abs(forward_fd - rec[1:-1, 4])[smooth]
    assert fwd_err.max() < 1e-3  # Coulomb sign flips in the arm also make the speed kink
