"""Validation 1: without friction, damping and disturbance, and with zero inputs, the total
mechanical energy is conserved by the RK4 sub-steps to 1e-6 (relative) over 10 s at 1 ms."""

import numpy as np


def test_energy_conserved_without_dissipation(plant_factory, kit):
    # start moving: waist and elbow velocities, base rolling and turning; the arm falls freely
    params = dict(kit.NO_DISSIPATION)
    params.update({"qd0[1]": 0.5, "qd0[3]": -0.3, "base_v0": 0.2, "base_omega0": 0.3})
    p = plant_factory(params)
    E0 = p.get("energy")
    vr = p.vr(["energy", "q[2]", "base_pose[3]"])
    E = np.empty(10000)
    for k in range(10000):
        p.step(1e-3)
        E[k] = p.fmu.getReal(vr)[0]
    drift = np.max(np.abs(E - E0)) / abs(E0)
    print(f"energy E0 = {E0:.6f} J, max relative drift over 10 s = {drift:.3e}")
    assert drift < 1e-6
    # the run was not trivial: the arm fell and swung, the base moved
    assert abs(p.get("q[2]") - params.get("q0[2]", p.get("q0[2]"))) > 0.3
    assert abs(p.get("base_pose[1]")) > 0.1
