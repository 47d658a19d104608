"""An FMU that ends the simulation itself (FMI 2: Discard + fmi2Terminated; FMI 3:
terminateSimulation) ends the run as completed early: exit 0, last sample kept, run.json and
the report say "stopped by the FMU at t = ..."."""

import json

import numpy as np
import pytest
import yaml
from fmpy import simulate_fmu

from cosim.api import run_fmu, run_scenario
from cosim.cli.commands import main
from cosim.testing.conf import build_feedthrough_fmu


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def ft(request, tmp_path_factory):
    return build_feedthrough_fmu(request.param, tmp_path_factory.mktemp("ft"))


def test_fmu_requested_stop_is_completed_early(ft, tmp_path):
    name = ft.stem
    [run] = run_fmu(
        ft,
        out=tmp_path,
        progress=False,
        overrides={
            "components": {name: {"parameters": {"stop_at": 0.7}}},
            "events": [{"at": 0.0, "set": {f"{name}.u": 1.0}}],
        },
    )
    o = run.outcome
    assert run.ok and o.status == "completed"
    assert o.stop_reason.startswith("stopped by the FMU at t = 0.7 s")
    assert o.steps == 7 and o.stopped_at == pytest.approx(0.7)
    res = run.results
    assert res.time[-1] == pytest.approx(0.7)  # the completed step is kept
    assert res[f"{name}.stopped"][-1] == 1 and res[f"{name}.stopped"][-2] == 0
    assert res[f"{name}.integral"][-1] == pytest.approx(0.7)
    meta = json.loads((run.folder / "run.json").read_text())
    assert meta["status"] == "completed" and meta["stop_reason"].startswith("stopped by the FMU")
    html = (tmp_path / "report.html").read_text()
    assert (
        "completed early" in html and "stopped by the FMU at t = 0.7 s" in html and "Run failed" not in html
    )
    # fmpy stops at the same point with the same values
    ref = simulate_fmu(
        str(ft),
        stop_time=2.0,
        output_interval=0.1,
        start_values={"stop_at": 0.7, "u": 1.0},
        output=["integral", "steps"],
    )
    assert ref["time"][-1] == pytest.approx(0.7)
    np.testing.assert_allclose(res[f"{name}.integral"], ref["integral"], atol=1e-12)


def test_cli_exit_code_is_zero(ft, tmp_path, capsys):
    code = main(
        [
            "run",
            str(ft),
            "--out",
            str(tmp_path),
            "--no-progress",
            "--set",
            f"components.{ft.stem}.parameters.stop_at=0.3",
        ]
    )
    assert code == 0
    assert "stopped by the FMU at t = 0.3 s" in capsys.readouterr().out


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_stop_in_a_coupled_run_records_everyone_at_that_step(ft, tmp_path, algorithm):
    data = {
        "name": "coupled",
        "time": {"start": 0.0, "stop": 2.0, "step": 0.1},
        "algorithm": algorithm,
        "components": {
            "src": {"python": "cosim.blocks:Sine", "parameters": {"frequency": 0.5}},
            "ft": {"fmu": str(ft), "parameters": {"stop_at": 1.0}},
        },
        "connections": ["src.y -> ft.u"],
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    [run] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert run.ok and run.outcome.steps == 10
    assert len(run.results.time) == 11 and run.results.time[-1] == pytest.approx(1.0)
    assert run.results["src.y"][-1] == pytest.approx(np.sin(2 * np.pi * 0.5 * 1.0), abs=1e-12)
