"""Initialization as FMI describes it: values exchanged in dependency order during
initialization mode, so direct-feedthrough outputs at t0 reflect their connected inputs;
direct feedthrough read from ModelStructure for ordering and algebraic-loop detection."""

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from fmpy import simulate_fmu

from cosim.api import check_scenario, run_scenario
from cosim.components.fmu import FmuComponent
from cosim.errors import ScenarioError
from cosim.scenario.loader import load_scenario
from cosim.testing.conf import build_feedthrough_fmu

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def ft(request, tmp_path_factory):
    return build_feedthrough_fmu(request.param, tmp_path_factory.mktemp("ft"))


def _scenario(tmp_path, components, connections, algorithm="jacobi", stop=0.5):
    data = {
        "name": "init",
        "time": {"start": 0.0, "stop": stop, "step": 0.1},
        "algorithm": algorithm,
        "components": components,
        "connections": connections,
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_feedthrough_output_at_t0_reflects_connected_input(ft, tmp_path, algorithm):
    path = _scenario(
        tmp_path,
        {
            "src": {"python": "cosim.blocks:Constant", "parameters": {"value": 1.5}},
            "ft": {"fmu": str(ft), "parameters": {"k": 3.0}},
        },
        ["src.y -> ft.u"],
        algorithm,
    )
    [run] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert run.ok
    y = run.results["ft.y"]
    assert y[0] == pytest.approx(4.5)  # k * u at t0: u was set in initialization mode
    assert np.allclose(y, 4.5)
    # fmpy's own initialization feeds the input through the same way
    ref = simulate_fmu(
        str(ft),
        stop_time=0.5,
        output_interval=0.1,
        start_values={"k": 3.0, "u": 1.5},
        output=["y", "integral"],
    )
    assert ref["y"][0] == pytest.approx(y[0])
    np.testing.assert_allclose(run.results["ft.integral"], ref["integral"], atol=1e-12)


def test_chain_of_feedthrough_fmus_initializes_in_dependency_order(ft, tmp_path):
    # declared target first: the order comes from the wiring, not from the file
    path = _scenario(
        tmp_path,
        {
            "b": {"fmu": str(ft), "parameters": {"k": 10.0}},
            "a": {"fmu": str(ft), "parameters": {"k": 2.0, "b": 1.0}},
            "src": {"python": "cosim.blocks:Constant", "parameters": {"value": 0.5}},
        },
        ["src.y -> a.u", "a.y -> b.u"],
        "gauss-seidel",
    )
    loaded = load_scenario(path)
    [summary] = check_scenario(loaded)
    assert "order src -> a -> b" in summary
    [run] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert run.results["a.y"][0] == pytest.approx(2.0)  # 2 * 0.5 + 1
    assert run.results["b.y"][0] == pytest.approx(20.0)  # 10 * a.y, at t0 already


def test_loop_of_declared_feedthrough_is_an_algebraic_loop(ft, tmp_path):
    path = _scenario(tmp_path, {"a": {"fmu": str(ft)}, "b": {"fmu": str(ft)}}, ["a.y -> b.u", "b.y -> a.u"])
    with pytest.raises(ScenarioError, match=r"algebraic loop.*a\.y -> b\.u"):
        check_scenario(load_scenario(path))


def test_loop_through_an_output_without_feedthrough_is_ordered(ft, tmp_path):
    # a.integral does not depend on a.u within a step: the loop is broken at a
    path = _scenario(
        tmp_path,
        {"b": {"fmu": str(ft)}, "a": {"fmu": str(ft)}},
        ["a.integral -> b.u", "b.y -> a.u"],
        "gauss-seidel",
    )
    [summary] = check_scenario(load_scenario(path))
    assert "order a -> b" in summary


def test_feedthrough_read_from_model_structure(ft, tmp_path):
    comp = FmuComponent("ft", ft, {}, 1, "test")
    deps = comp.feedthrough()
    assert deps["y"] == ({"u"}, True)
    assert deps["integral"] == (set(), True)
    assert comp.direct_feedthrough


def test_missing_dependencies_attribute_means_may_depend_on_all(tmp_path):
    # no dependencies="..." (what the door plant's pythonfmu writes): depends on every input,
    # but only assumed, so a loop through it is broken there instead of refused
    from fmpy import read_model_description

    from cosim.fmi.description import fmu_ports, output_dependencies
    from cosim.testing.conf import model_description

    xml = re.sub(
        rb'<Unknown index="(\d+)" dependencies="[^"]*"',
        rb'<Unknown index="\1"',
        model_description(2, "NoDeps", "{x}"),
    )
    (tmp_path / "modelDescription.xml").write_bytes(xml)
    md = read_model_description(str(tmp_path / "modelDescription.xml"))
    inputs, outputs, _, _ = fmu_ports(md)
    deps = output_dependencies(md, inputs, outputs)
    assert deps["y"] == ({"u"}, False) and deps["integral"] == ({"u"}, False)


@pytest.mark.skipif(not (ROOT / "fmus" / "DoorRobot.fmu").exists(), reason="door FMUs not built")
def test_door_scenarios_keep_planner_plant_controller_order():
    # the pythonfmu plant declares no dependencies ("may depend on every input"): a loop with
    # the direct-feedthrough controller is broken at the plant, not refused
    for name in ("paper_numerical", "door_opening"):
        for summary in check_scenario(load_scenario(ROOT / "scenarios" / f"{name}.yaml")):
            assert "order planner -> plant -> controller" in summary
