"""The Python API as an fmpy or libcosim user meets it: reprs of results in a console and in
Jupyter, ``open_system`` on everything ``run_scenario`` takes (an FMU, an SSP, a dict),
``Simulation.set`` refusing what ``events:`` refuses with the same message, and the fmpy-style
arguments of ``run_scenario``."""

from __future__ import annotations

import shutil
import zipfile

import numpy as np
import pytest

import cosim
from cosim.api import run_scenario
from cosim.errors import CosimError, ScenarioError
from cosim.results.store import load_results, load_run

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="one">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="m1" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.5"/>
</ssd:SystemStructureDescription>
"""


def plant_and_gain(msd2_fmu, **extra) -> dict:
    return {
        "name": "pg",
        "time": {"start": 0.0, "stop": 0.5, "step": 0.01},
        "components": {
            "plant": {"fmu": str(msd2_fmu)},
            "gain": {"python": "cosim.blocks:Gain", "parameters": {"k": -0.5}},
        },
        "connections": ["plant.v -> gain.u", "gain.y -> plant.F"],
        **extra,
    }


@pytest.fixture
def folder(tmp_path, msd2_fmu):
    """A results folder of two variants."""
    data = plant_and_gain(
        msd2_fmu, variants={"soft": {}, "hard": {"components": {"gain": {"parameters": {"k": -3}}}}}
    )
    run_scenario(data, out=tmp_path / "out", progress=False, report=False)
    return tmp_path / "out"


# -- reprs --------------------------------------------------------------------------------------


def test_results_repr_and_html(folder):
    res = load_run(folder / "soft")
    text = repr(res)
    assert text.startswith("<Results soft: completed, 51 rows, t=0..0.5 s, ")
    assert "plant.x" in text and str(folder / "soft") in text
    html = res._repr_html_()
    assert "<table>" in html and "completed" in html
    for name in res.names:
        assert f"<td>{name}</td>" in html
    assert "<td>m</td>" in html  # plant.x's unit
    assert f"<td>{res['plant.x'][0]:.6g}</td>" in html  # its first value


def test_results_folder_repr_and_html(folder):
    rf = load_results(folder)
    text = repr(rf)
    assert text.startswith(f"<ResultsFolder {folder}: 2 variants (")
    assert "soft: completed" in text and "hard: completed" in text
    html = rf._repr_html_()
    assert html.count("<tr>") == 3  # the header and one row per variant
    assert "<td>hard</td>" in html and "<td>0.5 s</td>" in html


def test_a_failed_or_unreadable_run_says_so(folder):
    for signals in (folder / "hard").glob("signals.*"):  # the results store and the CSV beside it
        signals.unlink()
    rf = load_results(folder)
    hard = next(v for v in rf.variants if v.name == "hard")
    assert "no rows" in repr(hard) and "signals.csv is missing" in repr(hard)
    assert "signals.csv is missing" in hard._repr_html_()


# -- open_system on everything run_scenario takes ---------------------------------------------


def test_open_system_on_an_fmu(msd2_fmu, tmp_path):
    with cosim.open_system(msd2_fmu, start_values={"x0": 0.5}) as sim:
        assert sim["MassSpringDamper.x"] == 0.5
        sim.step(10)
        assert sim.time == pytest.approx(0.1)
    [run] = run_scenario(
        msd2_fmu, out=tmp_path / "batch", progress=False, report=False, start_values={"x0": 0.5}
    )
    np.testing.assert_allclose(sim.results["MassSpringDamper.x"], run.results["MassSpringDamper.x"][:11])
    assert not (tmp_path / "scenario.yaml").exists()


def test_open_system_on_an_ssp(msd2_fmu, tmp_path):
    path = tmp_path / "one.ssp"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", SSD)
        zf.write(msd2_fmu, "resources/MassSpringDamper.fmu")
    with cosim.open_system(path) as sim:
        sim.run_until(0.5)
        assert sim.time == 0.5
        assert sim["m1.x"] < 1.0


def test_open_system_on_a_dict_with_the_fmpy_style_arguments(msd2_fmu):
    with cosim.open_system(
        plant_and_gain(msd2_fmu), start_values={"x0": 2.0}, output_variables=["plant.x"], output_interval=0.1
    ) as sim:
        sim.run_until(0.5)
        res = sim.results
    assert res.names == ["plant.x"] and res["plant.x"][0] == 2.0
    np.testing.assert_allclose(res.time, [0, 0.1, 0.2, 0.3, 0.4, 0.5], atol=1e-12)


# -- Simulation.set refuses what events: refuses ----------------------------------------------


@pytest.mark.parametrize(
    "target, value",
    [
        ("plant.x0", 2.0),  # a fixed parameter
        ("plant.F", 1.0),  # a connected input
        ("plant.k", "stiff"),  # not a number
    ],
)
def test_simulation_set_refuses_what_an_event_refuses_with_the_same_message(
    msd2_fmu, tmp_path, target, value
):
    data = plant_and_gain(msd2_fmu, events=[{"at": 0.1, "set": {target: value}}])
    with pytest.raises(ScenarioError) as event:
        run_scenario(data, out=tmp_path / "x", progress=False, report=False)
    with cosim.open_system(plant_and_gain(msd2_fmu)) as sim:
        sim.step(10)
        with pytest.raises(ScenarioError) as by_hand:
            sim.set(target, value)
        sim.step(1)  # still usable
    said = str(event.value).split(": ", 1)[1]  # without the file and line
    assert said in str(by_hand.value), (str(event.value), str(by_hand.value))


def test_simulation_set_of_an_unconnected_fmu_input_reaches_the_fmu(msd2_fmu):
    """A co-simulation FMU sets event inputs itself: the bus slot alone would not reach it."""
    data = plant_and_gain(msd2_fmu)
    data["connections"] = ["plant.v -> gain.u"]
    with cosim.open_system(data) as sim:
        sim.step(5)
        sim.set("plant.F", 10.0)
        sim.step(5)
        assert sim["plant.F"] == 10.0
        assert sim["plant.a"] > 5.0  # (F - k x - c v) / m with F = 10


def test_run_scenario_refuses_a_foreign_folder_unless_forced(msd2_fmu, tmp_path):
    (tmp_path / "mine.txt").write_text("x")
    with pytest.raises(CosimError, match="was not written by cosim"):
        run_scenario(plant_and_gain(msd2_fmu), out=tmp_path, progress=False, report=False)
    run_scenario(plant_and_gain(msd2_fmu), out=tmp_path, progress=False, report=False, force=True)
    assert (tmp_path / "mine.txt").exists() and (tmp_path / "base" / "run.json").exists()
    shutil.rmtree(tmp_path / "base")
