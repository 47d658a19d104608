"""Two FMUs coupled through a Python spring, checked against scipy's solve_ivp.

Both masses are the C test FMU (FMI 2.0 and FMI 3.0 instances), exact for a force held
over a communication step; the coupling is a Python block. The co-simulation error then
comes only from the coupling, and theory says: first order in the step for both Jacobi
(force from x(t - h)) and Gauss-Seidel (force from x(t)), Gauss-Seidel the smaller.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.api import run_scenario
from helpers import write_scenario

M1 = dict(m=1.0, k=1.0, c=0.1, x0=1.0, v0=0.0)
M2 = dict(m=2.0, k=2.0, c=0.2, x0=0.0, v0=0.0)
KC, CC = 5.0, 0.5
STOP = 5.0


def reference(t_eval):
    def rhs(t, s):
        x1, v1, x2, v2 = s
        f = KC * (x2 - x1) + CC * (v2 - v1)
        return [
            v1,
            (-M1["k"] * x1 - M1["c"] * v1 + f) / M1["m"],
            v2,
            (-M2["k"] * x2 - M2["c"] * v2 - f) / M2["m"],
        ]

    sol = solve_ivp(
        rhs,
        (0, STOP),
        [M1["x0"], M1["v0"], M2["x0"], M2["v0"]],
        t_eval=t_eval,
        rtol=1e-12,
        atol=1e-12,
        method="DOP853",
    )
    return sol.y


def coupled(tmp_path, msd2_fmu, msd3_fmu, step, algorithm):
    data = {
        "name": "two-masses",
        "time": {"start": 0.0, "stop": STOP, "step": step},
        "algorithm": algorithm,
        "components": {
            "m1": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": M1},
            "m2": {"fmu": "fmus/MassSpringDamper3.fmu", "parameters": M2},
            "spring": {"python": "cosim.blocks:Spring", "parameters": {"k": KC, "c": CC}},
        },
        "connections": [
            "m1.x -> spring.x1",
            "m1.v -> spring.v1",
            "m2.x -> spring.x2",
            "m2.v -> spring.v2",
            "spring.f1 -> m1.F",
            "spring.f2 -> m2.F",
        ],
        "record": ["m1.x", "m1.v", "m2.x", "m2.v"],
    }
    folder = tmp_path / f"{algorithm}-{step}"
    path = write_scenario(folder, data, {"MassSpringDamper.fmu": msd2_fmu, "MassSpringDamper3.fmu": msd3_fmu})
    [run] = run_scenario(path, out=folder / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    res = run.results
    ref = reference(res.time)
    sim = np.vstack([res["m1.x"], res["m1.v"], res["m2.x"], res["m2.v"]])
    return res, float(np.max(np.abs(sim - ref)))


@pytest.fixture(scope="module")
def errors(tmp_path_factory, msd2_fmu, msd3_fmu):
    tmp = tmp_path_factory.mktemp("coupling")
    steps = [0.01, 0.005, 0.0025]
    return steps, {
        alg: [coupled(tmp, msd2_fmu, msd3_fmu, h, alg)[1] for h in steps]
        for alg in ("jacobi", "gauss-seidel")
    }


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_first_order_convergence(errors, algorithm):
    steps, errs = errors
    e = errs[algorithm]
    assert e[-1] < 0.05 * M1["x0"]  # within 5 % of the 1 m amplitude at 2.5 ms
    for coarse, fine in zip(e, e[1:]):
        assert 1.8 < coarse / fine < 2.2  # halving the step halves the error


def test_gauss_seidel_beats_jacobi(errors):
    _, errs = errors
    for j, g in zip(errs["jacobi"], errs["gauss-seidel"]):
        assert g < j


def test_exact_stop_time_and_ticks(tmp_path, msd2_fmu, msd3_fmu):
    res, _ = coupled(tmp_path, msd2_fmu, msd3_fmu, 0.001, "jacobi")
    assert len(res.time) == 5001
    assert res.time[-1] == STOP
    np.testing.assert_array_equal(res.time[:-1], np.arange(5000) * 0.001)
