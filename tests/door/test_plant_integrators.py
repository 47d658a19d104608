"""The solve_ivp option agrees with the default RK4 sub-steps (plain plant, no FMI layer)."""

import numpy as np

from cosim.door.plant import DoorRobotPlant


def test_solve_ivp_matches_rk4():
    states = {}
    for integ in ("rk4", "solve_ivp"):
        p = DoorRobotPlant()
        p.params.update(integrator=integ, friction_coulomb=0.0)  # smooth right-hand side
        p.initialize()
        p.tau[:] = [0.5, -10.0, -2.0, 0.1, 0.0]
        p.tau_wheel[:] = [0.5, 1.0]
        for k in range(200):
            assert p.do_step(k * 1e-3, 1e-3)
        states[integ] = p.y.copy()
    assert np.abs(states["rk4"] - states["solve_ivp"]).max() < 1e-5


def test_substeps_split_the_communication_step():
    ys = []
    for substep in (1e-3, 2.5e-4):
        p = DoorRobotPlant()
        p.params.update(substep=substep, friction_coulomb=0.0)
        p.initialize()
        for k in range(50):
            p.do_step(k * 4e-3, 4e-3)  # 4 ms steps: 4 or 16 RK4 sub-steps
        ys.append(p.y.copy())
    assert np.abs(ys[0] - ys[1]).max() < 1e-6
