"""Model Exchange FMUs integrated by the master, against fmpy's own ME simulation."""

import fmpy
import numpy as np
import pytest
from me_helpers import write_scenario

import cosim
from cosim.errors import ScenarioError
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system

STOP, STEP = 3.0, 0.01
OUT = {"vdp": ["x0", "x1"], "ball": ["h", "v"], "stair": ["x", "s"]}


def _run(tmp_path, fmu, **spec):
    sc = write_scenario(
        tmp_path,
        {
            "name": "me",
            "time": {"start": 0, "stop": STOP, "step": STEP},
            "components": {"m": {"fmu": str(fmu), **spec}},
        },
    )
    loaded = load_scenario(sc)
    [run] = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    return run, loaded


def _fmpy(fmu, rtol, record_events=False):
    return fmpy.simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        stop_time=STOP,
        relative_tolerance=rtol,
        output_interval=STEP,
        record_events=record_events,
    )


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", ["vdp", "ball", "stair"])
def test_cvode_matches_fmpy(tmp_path, me_fmus, model, fmi):
    fmu = me_fmus[(model, fmi)]
    run, _ = _run(tmp_path, fmu, interface="model-exchange", tolerance=1e-8)
    ref = _fmpy(fmu, 1e-8)
    assert len(run.results.time) == len(ref)
    np.testing.assert_allclose(run.results.time, ref["time"], atol=1e-12)
    for name in OUT[model]:
        y, r = run.results[f"m.{name}"], ref[name]
        scale = max(1.0, np.max(np.abs(r)))
        assert np.max(np.abs(y - r)) <= 1e-6 * scale, name


@pytest.mark.parametrize("fmi", [2, 3])
def test_bouncing_ball_event_times(tmp_path, me_fmus, fmi):
    """State events located within 1e-6 s of fmpy's, and of the analytic first bounce."""
    fmu = me_fmus[("ball", fmi)]
    sc = write_scenario(
        tmp_path,
        {
            "name": "ball",
            "time": {"start": 0, "stop": STOP, "step": STEP},
            "components": {"m": {"fmu": str(fmu), "tolerance": 1e-10}},
        },
    )
    system = build_system(load_scenario(sc))
    comp = system.component("m")
    assert type(comp).__name__ == "FmuMEComponent"  # ME only: chosen without asking
    from cosim.execution.master import Master

    assert Master(system, progress=False).run().status == "completed"
    ref = _fmpy(fmu, 1e-10, record_events=True)
    t = ref["time"]
    fmpy_events = sorted(set(t[1:][np.diff(t) == 0]) - set(np.round(np.arange(0, STOP + STEP, STEP), 12)))
    ours = [e for e in comp.event_times if e > 0]
    assert len(ours) == len(fmpy_events) >= 5
    assert np.max(np.abs(np.array(ours) - fmpy_events)) < 1e-6
    assert abs(ours[0] - np.sqrt(2 * 1.0 / 9.81)) < 1e-6


@pytest.mark.parametrize("fmi", [2, 3])
def test_time_events(tmp_path, me_fmus, fmi):
    """The square wave toggles at phase + k period (not on the communication grid)."""
    run, _ = _run(tmp_path, me_fmus[("stair", fmi)], solver="rk4", solver_step=1e-3)
    s, t = run.results["m.s"], run.results.time
    toggles = 0.123 + 0.37 * np.arange(10)
    expected = np.floor((t - 0.123) / 0.37 + 1 + 1e-9).clip(min=0) % 2
    assert np.array_equal(s, expected)
    ref = _fmpy(me_fmus[("stair", fmi)], 1e-10)
    assert np.max(np.abs(run.results["m.x"] - ref["x"])) < 1e-6  # RK4 at 1 ms is that good here
    assert run.results["m.toggles"][-1] == np.sum(toggles <= STOP)


@pytest.mark.parametrize("solver,tol", [("rk4", 1e-6), ("euler", 2e-2)])
def test_fixed_step_solvers(tmp_path, me_fmus, solver, tol):
    run, _ = _run(tmp_path, me_fmus[("ball", 2)], solver=solver, solver_step=1e-3)
    ref = _fmpy(me_fmus[("ball", 2)], 1e-10)
    assert np.max(np.abs(run.results["m.h"] - ref["h"])) < tol


def test_both_interfaces_default_to_cosimulation(tmp_path, me_fmus):
    fmu = me_fmus[("vdp", 2)]
    sc = write_scenario(
        tmp_path,
        {
            "name": "vdp",
            "time": {"start": 0, "stop": 1, "step": 0.01},
            "components": {"cs": {"fmu": str(fmu)}, "me": {"fmu": str(fmu), "interface": "model-exchange"}},
        },
    )
    system = build_system(load_scenario(sc))
    assert system.component("cs").metadata().get("interface") != "model-exchange"
    assert system.component("me").metadata()["interface"] == "model-exchange"


def test_solver_needs_model_exchange(tmp_path, me_fmus):
    sc = write_scenario(
        tmp_path,
        {
            "name": "vdp",
            "time": {"start": 0, "stop": 1, "step": 0.01},
            "components": {"cs": {"fmu": str(me_fmus[("vdp", 2)]), "solver": "rk4"}},
        },
    )
    with pytest.raises(ScenarioError, match="model-exchange"):
        build_system(load_scenario(sc))


@pytest.mark.parametrize("fmi", [2, 3])
def test_coupled_input_held_over_the_step(tmp_path, me_fmus, fmi):
    """An ME Van der Pol forced by a Python sine: same as fmpy with the input held per step."""
    fmu = me_fmus[("vdp", fmi)]
    sc = write_scenario(
        tmp_path,
        {
            "name": "forced",
            "time": {"start": 0, "stop": 1.0, "step": 0.01},
            "components": {
                "src": {"python": "cosim.blocks:Sine", "parameters": {"amplitude": 1.0, "frequency": 1.0}},
                "m": {"fmu": str(fmu), "interface": "model-exchange", "tolerance": 1e-9},
            },
            "connections": ["src.y -> m.u"],
        },
    )
    [run] = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    u = run.results["src.y"]
    t = run.results.time
    # the same piecewise-constant input through fmpy: u(t_k) applied on [t_k, t_k+1)
    from scipy.integrate import solve_ivp

    x = np.array([2.0, 0.0])
    xs = [x]
    for k in range(len(t) - 1):
        sol = solve_ivp(
            lambda _, z, uk=u[k]: [z[1], (1 - z[0] ** 2) * z[1] - z[0] + uk],
            (t[k], t[k + 1]),
            x,
            rtol=1e-11,
            atol=1e-12,
        )
        x = sol.y[:, -1]
        xs.append(x)
    np.testing.assert_allclose(run.results["m.x0"], np.array(xs)[:, 0], atol=1e-6)


@pytest.mark.parametrize("fmi", [2, 3])
def test_parameters_and_parameter_events(tmp_path, me_fmus, fmi):
    """``parameters:`` and a parameter event reach a Model Exchange FMU, checked and set the
    way the co-simulation adapter does (the shared FMU model); an unknown name is refused."""
    fmu = me_fmus[("ball", fmi)]
    data = {
        "name": "me",
        "time": {"start": 0, "stop": 2.0, "step": STEP},
        "components": {"m": {"fmu": str(fmu), "interface": "model-exchange", "parameters": {"g": 20.0}}},
        "events": [{"at": 1.0, "set": {"m.e": 0.5}}],
    }
    [run] = cosim.run_scenario(
        write_scenario(tmp_path, data), out=tmp_path / "out", progress=False, report=False
    )
    assert run.ok, run.outcome.stop_reason
    ref = fmpy.simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        stop_time=0.2,
        output_interval=STEP,
        start_values={"g": 20.0},
        record_events=False,
    )
    np.testing.assert_allclose(run.results["m.h"][:21], ref["h"], rtol=1e-3, atol=1e-4)
    data["components"]["m"]["parameters"] = {"gg": 1.0}
    with pytest.raises(ScenarioError, match="has no parameter or input 'gg'; did you mean 'g'"):
        build_system(load_scenario(write_scenario(tmp_path / "bad", data)))
