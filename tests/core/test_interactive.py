"""The notebook API: an interactive handle on the same System and Master, DataFrames, HTML."""

import json

import numpy as np
import pytest

import cosim
from cosim.api import run_scenario
from cosim.errors import CosimError, ScenarioError

from helpers import write_scenario

BLOCKS = str(__import__("pathlib").Path(__file__).parent / "blocks_for_tests.py")


def coupled(stop=0.5):
    return {
        "name": "coupled",
        "time": {"start": 0.0, "stop": stop, "step": 0.01},
        "components": {
            "m1": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": {"k": 1.0, "x0": 1.0}},
            "m2": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": {"k": 2.0}},
            "spring": {"python": "cosim.blocks:Spring", "parameters": {"k": 5.0, "c": 0.5}},
        },
        "connections": [
            "m1.x -> spring.x1",
            "m1.v -> spring.v1",
            "m2.x -> spring.x2",
            "m2.v -> spring.v2",
            "spring.f1 -> m1.F",
            "spring.f2 -> m2.F",
        ],
    }


@pytest.fixture
def scenario(tmp_path, msd2_fmu):
    return write_scenario(tmp_path, coupled(), {"MassSpringDamper.fmu": msd2_fmu})


def test_stepping_by_hand_matches_a_batch_run(scenario, tmp_path):
    [batch] = run_scenario(scenario, out=tmp_path / "out", progress=False, report=False)
    with cosim.open_system(scenario) as sim:
        xs = [sim["m1.x"]]
        while sim.steps_left:
            sim.step()
            xs.append(sim["m1.x"])
        assert sim.time == 0.5
        np.testing.assert_array_equal(sim.results["m1.x"], batch.results["m1.x"])
    np.testing.assert_array_equal(xs, batch.results["m1.x"])
    assert sim.master.outcome.status == "completed"


def test_set_a_parameter_between_steps_changes_the_trajectory(scenario):
    with cosim.open_system(scenario) as a, cosim.open_system(scenario) as b:
        a.run_until(0.2)
        b.run_until(0.2)
        b.set("spring.k", 50.0)
        a.run_until(0.4)
        b.run_until(0.4)
        assert a.time == b.time == pytest.approx(0.4)
        assert abs(a["m2.x"] - b["m2.x"]) > 1e-3


def test_inputs_and_ports_read_by_name(scenario):
    with cosim.open_system(scenario) as sim:
        sim.step(3)
        assert sim["m1.F"] == sim["spring.f1"]  # a connected input reads its source
        with pytest.raises(ScenarioError, match="connected input"):
            sim.set("m1.F", 2.0)
        with pytest.raises(ScenarioError, match="no signal 'nope'"):
            sim["m1.nope"]
        with pytest.raises(CosimError, match="only 47 left"):
            sim.step(48)


def test_closing_early_says_so_and_a_closed_simulation_refuses_to_step(scenario, tmp_path):
    sim = cosim.open_system(scenario, out=tmp_path / "live")
    sim.step(10)
    outcome = sim.close()
    assert outcome.status == "interrupted" and "closed at t=0.1" in outcome.stop_reason
    assert (tmp_path / "live" / "base" / "signals.csv").exists()
    assert len(cosim.load_run(tmp_path / "live" / "base").time) == 11
    with pytest.raises(CosimError, match="closed"):
        sim.step()


def test_a_failing_component_ends_the_interactive_run(tmp_path, msd2_fmu):
    data = coupled()
    data["components"]["m1"]["parameters"]["fail_at"] = 0.05
    path = write_scenario(tmp_path, data, {"MassSpringDamper.fmu": msd2_fmu})
    with cosim.open_system(path) as sim:
        # m2 is instantiated after m1 from the same FMU: the log message is still m1's own
        with pytest.raises(CosimError, match="component .m1.*fail_at reached"):
            sim.step(10)
        assert sim.master.outcome.status == "failed"


def test_results_as_dataframe_and_run_as_html(scenario, tmp_path):
    [run] = run_scenario(scenario, out=tmp_path / "out", progress=False, report=False)
    frame = run.results.to_pandas()
    assert frame.index.name == "time" and list(frame.columns) == run.results.names
    np.testing.assert_array_equal(frame["m1.x"].to_numpy(), run.results["m1.x"])
    html = run._repr_html_()
    assert "completed" in html and "base" in html and "50 steps" in html


def test_a_scenario_built_in_code_runs_like_its_file(scenario, tmp_path, msd2_fmu):
    import yaml

    data = yaml.safe_load(scenario.read_text())  # the same scenario, as a dict
    data["components"]["m1"]["fmu"] = data["components"]["m2"]["fmu"] = str(msd2_fmu)
    [from_dict] = run_scenario(data, out=tmp_path / "d", progress=False, report=False)
    [from_file] = run_scenario(scenario, out=tmp_path / "f", progress=False, report=False)
    np.testing.assert_array_equal(from_dict.results["m2.x"], from_file.results["m2.x"])
    assert json.loads((from_dict.folder / "run.json").read_text())["scenario"]["file"].endswith(
        "<scenario dict>"
    )
    with cosim.open_system(data) as sim:
        sim.step(5)
        assert sim["m1.x"] == from_file.results["m1.x"][5]
    data["components"]["m1"]["parameters"]["k"] = "stiff"
    with pytest.raises(ScenarioError, match="scenario dict.*parameter 'k': expected a number"):
        run_scenario(data, out=tmp_path / "bad", progress=False, report=False)
