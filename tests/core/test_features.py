"""Variants, events, multi-rate, array/Integer/Boolean ports, failures and what they leave."""

import json
import logging

import numpy as np
import pytest

from cosim.api import run_scenario
from cosim.cli.commands import main
from cosim.testing import msd_exact

from helpers import write_scenario

HERE = __import__("pathlib").Path(__file__).parent
BLOCKS = str(HERE / "blocks_for_tests.py")


def msd_only(step=0.01, stop=1.0, **extra):
    data = {
        "name": "msd",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "components": {
            "m1": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": {"k": 4.0, "c": 0.0, "x0": 1.0}}
        },
    }
    data.update(extra)
    return data


@pytest.fixture
def fmus(msd2_fmu, msd3_fmu, vdp_fmu):
    return {"MassSpringDamper.fmu": msd2_fmu, "MassSpringDamper3.fmu": msd3_fmu, "VanDerPol.fmu": vdp_fmu}


def run(tmp_path, data, fmus, **kw):
    path = write_scenario(tmp_path, data, fmus)
    return run_scenario(path, out=tmp_path / "out", progress=False, report=False, **kw)


def test_free_response_matches_analytic(tmp_path, fmus):
    [r] = run(tmp_path, msd_only(), fmus)
    exact = msd_exact(r.results.time, m=1.0, k=4.0, c=0.0, x0=1.0, v0=0.0, F=0.0)
    np.testing.assert_allclose(r.results["m1.x"], exact[:, 0], atol=1e-10)


def test_event_changes_tunable_parameter_at_its_tick(tmp_path, fmus):
    data = msd_only(events=[{"at": 0.5, "set": {"m1.k": 16.0}}])
    [r] = run(tmp_path, data, fmus)
    t, x, v = r.results.time, r.results["m1.x"], r.results["m1.v"]
    i = int(np.argmin(abs(t - 0.5)))
    before = msd_exact(t[: i + 1], m=1.0, k=4.0, c=0.0, x0=1.0, v0=0.0, F=0.0)
    np.testing.assert_allclose(x[: i + 1], before[:, 0], atol=1e-10)
    after = msd_exact(t[i:] - 0.5, m=1.0, k=16.0, c=0.0, x0=x[i], v0=v[i], F=0.0)
    np.testing.assert_allclose(x[i:], after[:, 0], atol=1e-9)


def test_event_on_unconnected_input(tmp_path, fmus):
    data = msd_only(events=[{"at": 0.2, "set": {"m1.F": 3.0}}])
    data["components"]["m1"]["parameters"] = {"k": 1.0, "c": 0.0, "x0": 0.0}
    [r] = run(tmp_path, data, fmus)
    t, x = r.results.time, r.results["m1.x"]
    assert np.all(x[t <= 0.2] == 0.0)
    late = t > 0.2
    exact = msd_exact(t[late] - 0.2, m=1.0, k=1.0, c=0.0, x0=0.0, v0=0.0, F=3.0)
    np.testing.assert_allclose(x[late], exact[:, 0], atol=1e-10)


def test_variants_run_one_after_another_with_overrides(tmp_path, fmus):
    data = msd_only(variants={"soft": {}, "stiff": {"components": {"m1": {"parameters": {"k": 100.0}}}}})
    runs = run(tmp_path, data, fmus)
    assert [r.variant for r in runs] == ["soft", "stiff"]
    soft, stiff = (r.results["m1.x"] for r in runs)
    assert not np.allclose(soft, stiff)
    meta = json.loads((tmp_path / "out" / "stiff" / "run.json").read_text())
    assert meta["overrides"] == {"components": {"m1": {"parameters": {"k": 100.0}}}}
    assert meta["components"][0]["fmi_version"] == "2.0" and meta["components"][0]["guid"]
    assert set(json.loads((tmp_path / "out" / "metrics.json").read_text())) == {"soft", "stiff"}
    [only] = run_scenario(
        tmp_path / "scenario.yaml", variant="stiff", out=tmp_path / "o2", progress=False, report=False
    )
    np.testing.assert_array_equal(only.results["m1.x"], stiff)


def test_multirate_every(tmp_path, fmus):
    data = {
        "name": "mr",
        "time": {"start": 0.0, "stop": 0.1, "step": 0.01},
        "components": {
            "fast": {"python": f"{BLOCKS}:StepCounter"},
            "slow": {"python": f"{BLOCKS}:StepCounter", "every": 3},
        },
    }
    [r] = run(tmp_path, data, fmus)
    np.testing.assert_array_equal(r.results["fast.n"], np.arange(11))
    # slow steps at ticks 0, 3, 6, 9 with dt = 3 steps (the last one clipped to 1 step)
    np.testing.assert_array_equal(r.results["slow.n"], [0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4])
    np.testing.assert_allclose(r.results["slow.last_t"][-1], 0.09)


def test_array_integer_boolean_ports_and_fmi3(tmp_path, fmus):
    data = {
        "name": "ports",
        "time": {"start": 0.0, "stop": 1.0, "step": 0.01},
        "algorithm": "gauss-seidel",
        "components": {
            "osc": {"fmu": "fmus/VanDerPol.fmu", "parameters": {"mu": 1.5}},
            "sum": {"python": f"{BLOCKS}:VectorSum"},
            "m3": {"fmu": "fmus/MassSpringDamper3.fmu"},
        },
        "connections": ["osc.xs -> sum.u"],
    }
    [r] = run(tmp_path, data, fmus)
    res = r.results
    np.testing.assert_allclose(res["sum.s"], res["osc.x0"] + res["osc.x1"], atol=1e-12)
    np.testing.assert_allclose(res.port("sum.y"), res.port("osc.xs"), atol=0)
    np.testing.assert_array_equal(res["m3.steps"], np.arange(101))  # Int32 output
    assert set(np.unique(res["m3.moving"])) <= {0.0, 1.0} and res["m3.moving"][-1] == 1.0


def test_fmu_error_stops_run_keeps_data(tmp_path, fmus, capsys):
    data = msd_only(stop=2.0)
    data["components"]["m1"]["parameters"]["fail_at"] = 0.5
    path = write_scenario(tmp_path, data, fmus)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1
    assert "component 'm1'" in err and "fmi2DoStep returned Error at t=0.49" in err
    assert "fail_at" in err  # the FMU's own log message is forwarded
    meta = json.loads((tmp_path / "out" / "base" / "run.json").read_text())
    assert meta["status"] == "failed" and "fmi2DoStep" in meta["stop_reason"]
    rows = (tmp_path / "out" / "base" / "signals.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 50  # header + t = 0 .. 0.49
    assert "fail_at" in (tmp_path / "out" / "base" / "run.log").read_text()


def test_nan_output_stops_run(tmp_path, fmus):
    data = msd_only(stop=1.0)
    data["components"]["m1"]["parameters"]["nan_at"] = 0.3
    [r] = run(tmp_path, data, fmus)
    assert r.outcome.status == "failed"
    assert "output m1.x is nan at t=0.3" in r.outcome.stop_reason
    x = r.results["m1.x"]
    assert np.isnan(x[-1]) and np.all(np.isfinite(x[:-1]))  # the offending row is kept
    assert r.results.time[-1] == pytest.approx(0.3)


def test_fmu_warning_is_logged_and_run_goes_on(tmp_path, fmus, caplog):
    data = msd_only()
    data["components"]["m1"]["parameters"]["warn_at"] = 0.5
    with caplog.at_level(logging.WARNING, logger="cosim"):
        [r] = run(tmp_path, data, fmus)
    assert r.ok
    assert any("Warning" in rec.getMessage() and rec.levelno == logging.WARNING for rec in caplog.records)


def test_python_exception_names_component_and_line(tmp_path, fmus):
    data = {
        "name": "boom",
        "time": {"start": 0.0, "stop": 1.0, "step": 0.1},
        "components": {"ctrl": {"python": f"{BLOCKS}:Exploding", "parameters": {"at": 0.3}}},
    }
    [r] = run(tmp_path, data, fmus)
    assert r.outcome.status == "failed"
    reason = r.outcome.stop_reason
    assert "component 'ctrl'" in reason and "RuntimeError: controller diverged" in reason
    assert "blocks_for_tests.py:" in reason and "in step" in reason
    assert len(r.results.time) == 4  # t = 0, 0.1, 0.2, 0.3 recorded before the failure


def test_long_run_ends_exactly_at_stop(tmp_path, fmus):
    data = {
        "name": "long",
        "time": {"start": 0.0, "stop": 40.0, "step": 0.001},
        "components": {"c": {"python": f"{BLOCKS}:StepCounter"}},
    }
    [r] = run(tmp_path, data, fmus)
    assert r.results.time[-1] == 40.0 and len(r.results.time) == 40001
    assert r.results["c.n"][-1] == 40000


def test_package_level_api_runs_a_scenario(tmp_path, fmus):
    import cosim

    path = write_scenario(tmp_path, msd_only(), fmus)
    [r] = cosim.run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    again = cosim.load_run(tmp_path / "out" / "base")
    np.testing.assert_array_equal(again["m1.x"], r.results["m1.x"])
    assert again.meta["status"] == "completed"


def test_fmi3_error_and_log_message_are_forwarded(tmp_path, fmus):
    data = msd_only(stop=1.0)
    data["components"]["m1"]["fmu"] = "fmus/MassSpringDamper3.fmu"
    data["components"]["m1"]["parameters"]["fail_at"] = 0.25
    [r] = run(tmp_path, data, fmus)
    assert r.outcome.status == "failed"
    assert "fmi3DoStep returned Error at t=0.24" in r.outcome.stop_reason
    assert "fail_at" in r.outcome.stop_reason  # the FMU's own message, via the callback
    assert "fail_at" in (tmp_path / "out" / "base" / "run.log").read_text()
    assert len(r.results.time) == 25  # t = 0 .. 0.24


def test_parse_assignment_reads_yaml_values_and_keeps_parameter_names_whole():
    from cosim.scenario.schema import parse_assignment

    assert parse_assignment("time.stop=5") == {"time": {"stop": 5}}
    assert parse_assignment("components.plant.parameters.q0[1]=0.5") == {
        "components": {"plant": {"parameters": {"q0[1]": 0.5}}}
    }
    assert parse_assignment("components.m.parameters.body.mass=2") == {
        "components": {"m": {"parameters": {"body.mass": 2}}}
    }
    assert parse_assignment("algorithm=gauss-seidel") == {"algorithm": "gauss-seidel"}


def test_cli_set_overrides_every_variant_and_is_recorded(tmp_path, fmus, capsys):
    data = msd_only(variants={"a": {}, "b": {"components": {"m1": {"parameters": {"c": 0.5}}}}})
    path = write_scenario(tmp_path, data, fmus)
    code = main(
        [
            "run",
            str(path),
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
            "--no-report",
            "--set",
            "components.m1.parameters.k=16",
            "--set",
            "time.stop=0.5",
        ]
    )
    assert code == 0
    for variant in ("a", "b"):
        meta = json.loads((tmp_path / "out" / variant / "run.json").read_text())
        assert meta["time"]["stop"] == 0.5
        assert meta["overrides"]["components"]["m1"]["parameters"]["k"] == 16
    meta_b = json.loads((tmp_path / "out" / "b" / "run.json").read_text())
    assert meta_b["overrides"]["components"]["m1"]["parameters"]["c"] == 0.5  # the variant's own
    res = cosim_load(tmp_path / "out" / "a")
    exact = msd_exact(res.time, m=1.0, k=16.0, c=0.0, x0=1.0, v0=0.0, F=0.0)
    np.testing.assert_allclose(res["m1.x"], exact[:, 0], atol=1e-10)


def cosim_load(folder):
    from cosim.results.store import load_run

    return load_run(folder)


def test_cli_set_with_a_bad_path_is_reported(tmp_path, fmus, capsys):
    path = write_scenario(tmp_path, msd_only(), fmus)
    assert main(["run", str(path), "--set", "time.stopp=2"]) == 2
    assert "unknown key 'stopp'" in capsys.readouterr().err
    assert main(["run", str(path), "--set", "nothing"]) == 2
    assert "expected PATH=VALUE" in capsys.readouterr().err


def test_inspect_describes_fmus_and_python_blocks(msd3_fmu, capsys):
    assert main(["inspect", str(msd3_fmu)]) == 0
    out = capsys.readouterr().out
    assert "FMI version:  3.0" in out and "F: Float64 [N]" in out and "steps: Int32" in out
    assert main(["inspect", "cosim.blocks:Spring"]) == 0
    out = capsys.readouterr().out
    assert "direct feedthrough: True" in out and "x1: Real [m]" in out and "k = 1.0 [N/m]" in out
