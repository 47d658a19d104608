"""Sweep files: schema errors and checks against the scenario, with file:line, before anything runs."""

import pytest
import yaml

from cosim.cli.commands import main
from cosim.errors import ScenarioError
from cosim.sweep.plan import make_plan
from cosim.sweep.spec import load_sweep

from sweep_helpers import small_sweep, tracking_scenario, write


def plan_of(tmp_path, sweep, scenario=None):
    path = write(tmp_path, scenario or tracking_scenario(), sweep)
    return make_plan(load_sweep(path))


def error_of(tmp_path, sweep, scenario=None) -> str:
    with pytest.raises(ScenarioError) as info:
        plan_of(tmp_path, sweep, scenario)
    return str(info.value)


def test_unknown_top_level_key_names_line_and_valid_keys(tmp_path):
    msg = error_of(tmp_path, small_sweep(gird={"time.step": [0.001]}))
    assert "sweep.yaml:" in msg and "unknown key 'gird'" in msg and "grid" in msg and "monte_carlo" in msg


@pytest.mark.parametrize(
    "dist, words",
    [
        ({"uniform": [3, 1]}, "must not be above"),
        ({"normal": [0, -1]}, "std must be >= 0"),
        ({"uniform": [1, 2], "normal": [0, 1]}, "exactly one distribution"),
        ({"gauss": [0, 1]}, "unknown key 'gauss'"),
        ({"uniform": [1]}, "two finite numbers"),
        ({"loguniform": [0, 1]}, "low must be > 0"),
    ],
)
def test_bad_distribution(tmp_path, dist, words):
    sweep = small_sweep()
    sweep["monte_carlo"]["parameters"]["components.plant.parameters.mu"] = dist
    msg = error_of(tmp_path, sweep)
    assert words in msg and "components.plant.parameters.mu" in msg


def test_path_not_in_scenario(tmp_path):
    msg = error_of(tmp_path, small_sweep(grid={"components.ctlr.parameters.kp": [1, 2]}))
    assert "'components.ctlr.parameters.kp' is not in the scenario" in msg
    assert "no key 'ctlr' under components (there: ref, ctrl, plant)" in msg
    assert "sweep.yaml:" in msg
    msg = error_of(tmp_path, small_sweep(grid={"time.stpe": [0.001]}))
    assert "no key 'stpe' under time" in msg


def test_unknown_parameter_name_is_caught_by_building(tmp_path):
    msg = error_of(tmp_path, small_sweep(grid={"components.ctrl.parameters.kpp": [1.0, 2.0]}))
    assert "Controller has no parameter 'kpp'" in msg


def test_other_bad_sweeps(tmp_path):
    assert "variant 'nope' is not in scenario.yaml" in error_of(tmp_path, small_sweep(variants=["nope"]))
    assert "listed twice" in error_of(tmp_path, small_sweep(grid={"time.step": [0.001, 0.001]}))
    both = small_sweep(grid={"components.plant.parameters.mu": [0.1]})
    assert "both in grid and monte_carlo" in error_of(tmp_path, both)
    assert "not in grid" in error_of(tmp_path, small_sweep(grid={"variant": ["a"]}))
    assert "cannot change the scenario's 'name'" in error_of(tmp_path, small_sweep(grid={"name": ["x"]}))
    sweep = small_sweep()
    sweep["monte_carlo"]["parameters"]["algorithm"] = {"scale_uniform": [-0.1, 0.1]}
    assert "not a number" in error_of(tmp_path, sweep)
    # a value the scenario schema rejects
    assert "step must be a positive number" in error_of(tmp_path, small_sweep(grid={"time.step": [-1.0]}))


def test_cli_bad_sweep_exit_code_2_without_traceback(tmp_path, capsys):
    path = write(tmp_path, tracking_scenario(), small_sweep(grid={"time.nope": [1]}))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err and "time.nope" in err
    missing = tmp_path / "missing.yaml"
    assert main(["sweep", str(missing), "--no-progress"]) == 2
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"name": "x", "scenario": "nope.yaml"}))
    assert main(["sweep", str(tmp_path / "bad.yaml"), "--no-progress"]) == 2
    assert "file not found" in capsys.readouterr().err


def test_a_scenario_file_given_as_sweep_says_so(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(tracking_scenario()))
    with pytest.raises(ScenarioError) as info:
        load_sweep(path)
    assert "this is a scenario file, not a sweep file" in str(info.value)
    assert "scenario: path/to/scenario.yaml" in str(info.value)
