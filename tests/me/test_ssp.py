"""SSP import: an SSP built here from the C test FMUs, against the equivalent YAML and fmpy."""

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from me_helpers import write_scenario

import cosim
from cosim.errors import ScenarioError
from cosim.scenario.loader import load_scenario, read_ssp

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="coupled">
  <ssd:System name="root" description="msd drives a second msd and an ME lag">
    <ssd:Connectors>
      <ssd:Connector name="x_out" kind="output"><ssc:Real unit="m"/></ssd:Connector>
    </ssd:Connectors>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="root-set">
            <ssv:Parameters>
              <ssv:Parameter name="m1.k"><ssv:Real value="4.0"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="m1" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="v" kind="output"><ssc:Real unit="m/s"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="m1-set">
                <ssv:Parameters>
                  <ssv:Parameter name="x0"><ssv:Real value="500" unit="mm"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="m2" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="F" kind="input"><ssc:Real unit="N"/></ssd:Connector>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/m2.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="lag" source="resources/StairME.fmu" implementation="ModelExchange">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="km/h"/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="m1" startConnector="x" endElement="m2" endConnector="F"
                      suppressUnitConversion="true">
        <ssc:LinearTransformation factor="5.0" offset="0.5"/>
      </ssd:Connection>
      <ssd:Connection startElement="m1" startConnector="v" endElement="lag" endConnector="u"/>
      <ssd:Connection startElement="m2" startConnector="x" endConnector="x_out"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="2.0"/>
</ssd:SystemStructureDescription>
"""

SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="m2">
  <ssv:Parameters>
    <ssv:Parameter name="m"><ssv:Real value="2000" unit="g"/></ssv:Parameter>
    <ssv:Parameter name="c"><ssv:Real value="0.3"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def make_ssp(folder: Path, fmus: dict, ssd: str = SSD, name="coupled.ssp") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.writestr("resources/m2.ssv", SSV)
        for arc, fmu in fmus.items():
            zf.write(fmu, f"resources/{arc}")
    return path


@pytest.fixture
def ssp(tmp_path, msd2_fmu, me_fmus):
    return make_ssp(tmp_path, {"MassSpringDamper.fmu": msd2_fmu, "StairME.fmu": me_fmus[("stair", 2)]})


def test_read_ssp(ssp):
    d = read_ssp(ssp)
    assert d["name"] == "coupled" and d["time"]["stop"] == 2.0 and d["time"]["step"] == pytest.approx(0.01)
    assert d["components"]["m1"]["parameters"] == {"k": 4.0, "x0": pytest.approx(0.5)}
    assert d["components"]["m2"]["parameters"] == {"m": pytest.approx(2.0), "c": 0.3}
    assert d["components"]["lag"]["interface"] == "model-exchange"
    c1, c2 = d["connections"]
    assert c1 == {"from": "m1.x", "to": "m2.F", "unit_conversion": False, "factor": 5.0, "offset": 0.5}
    assert c2["from"] == "m1.v" and c2["factor"] == pytest.approx(3.6) and c2["unit_conversion"] is False


def test_ssp_run_equals_yaml(tmp_path, ssp, msd2_fmu, me_fmus):
    [a] = cosim.run_scenario(ssp, out=tmp_path / "a", progress=False, report=False)
    assert a.ok, a.outcome.stop_reason
    d = read_ssp(ssp)  # the converted values, to the last bit (CVode's step choice is sensitive)
    x0, m, kmh = (
        d["components"]["m1"]["parameters"]["x0"],
        d["components"]["m2"]["parameters"]["m"],
        d["connections"][1]["factor"],
    )
    assert (x0, m, kmh) == pytest.approx((0.5, 2.0, 3.6))
    yml = write_scenario(
        tmp_path / "y",
        {
            "name": "coupled",
            "time": {"start": 0.0, "stop": 2.0, "step": 0.01},
            "components": {
                "m1": {"fmu": str(msd2_fmu), "parameters": {"k": 4.0, "x0": x0}},
                "m2": {"fmu": str(msd2_fmu), "parameters": {"m": m, "c": 0.3}},
                "lag": {"fmu": str(me_fmus[("stair", 2)]), "interface": "model-exchange"},
            },
            "connections": [
                {"from": "m1.x", "to": "m2.F", "factor": 5.0, "offset": 0.5, "unit_conversion": False},
                {"from": "m1.v", "to": "lag.u", "factor": kmh},
            ],
        },
    )
    [b] = cosim.run_scenario(yml, out=tmp_path / "b", progress=False, report=False)
    assert b.ok
    assert a.results.names == b.results.names
    np.testing.assert_array_equal(a.results.data, b.results.data)


def test_yaml_on_top_of_ssp(tmp_path, ssp):
    """ssp: brings the system in; the YAML adds a Python block, a connection, records, a variant."""
    sc = write_scenario(
        tmp_path,
        {
            "name": "on_top",
            "ssp": ssp.name,
            "time": {"stop": 1.0},
            "components": {
                "g": {"python": "cosim.blocks:Gain", "parameters": {"k": 2.0}},
                "m2": {"parameters": {"c": 0.5}},
            },
            "connections": ["m2.x -> g.u"],
            "record": ["m2.x", "g.y", "lag.x"],
            "variants": {"stiff": {"components": {"m1": {"parameters": {"k": 9.0}}}}},
        },
    )
    loaded = load_scenario(sc)
    assert loaded.get("stiff").components["m1"].parameters["k"] == 9.0
    assert loaded.base.components["m2"].parameters == {"m": pytest.approx(2.0), "c": 0.5}
    runs = cosim.run_scenario(sc, out=tmp_path / "out", progress=False, report=False)
    assert all(r.ok for r in runs)
    r = runs[0]
    np.testing.assert_allclose(r.results["g.y"][1:], 2.0 * r.results["m2.x"][:-1])


def test_cli_runs_ssp(tmp_path, ssp):
    repo = Path(__file__).resolve().parents[2]
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "cosim.cli",
            "run",
            str(ssp),
            "--step",
            "0.02",
            "--out",
            str(tmp_path / "o"),
            "--no-progress",
            "--no-report",
        ],
        capture_output=True,
        text=True,
        cwd=repo,
    )
    assert proc.returncode == 0, proc.stderr
    assert "100 steps" in proc.stdout


def test_ssd_errors_name_file_line_and_element(tmp_path, msd2_fmu, me_fmus):
    fmus = {"MassSpringDamper.fmu": msd2_fmu, "StairME.fmu": me_fmus[("stair", 2)]}
    bad = make_ssp(
        tmp_path,
        fmus,
        SSD.replace('endElement="m2" endConnector="F"', 'endElement="m3" endConnector="F"'),
        "bad1.ssp",
    )
    with pytest.raises(ScenarioError) as exc:
        read_ssp(bad)
    msg = str(exc.value)
    assert "bad1.ssp!SystemStructure.ssd:" in msg and "<Connection>" in msg and "'m3'" in msg
    bad = make_ssp(
        tmp_path, fmus, SSD.replace('<ssv:Real value="4.0"/>', '<ssv:Real value="four"/>'), "bad2.ssp"
    )
    with pytest.raises(ScenarioError, match=r"bad2.ssp!SystemStructure.ssd:\d+ <Real>.*'four'"):
        read_ssp(bad)
    bad = make_ssp(tmp_path, fmus, SSD.replace("</ssd:System>", "</ssd:Systm>"), "bad3.ssp")
    with pytest.raises(ScenarioError, match="not well-formed"):
        read_ssp(bad)
    bad = make_ssp(
        tmp_path,
        fmus,
        SSD.replace('unit="N"/></ssd:Connector>', 'unit="N"/></ssd:Connector>', 1).replace(
            'suppressUnitConversion="true"', ""
        ),
        "bad4.ssp",
    )
    with pytest.raises(ScenarioError, match="'m' cannot be converted to 'N'"):
        read_ssp(bad)


PLAIN = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="plain">
  <ssd:System name="root">
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p">
            <ssv:Parameters>
              <ssv:Parameter name="m1.x0"><ssv:Real value="0.0"/></ssv:Parameter>
              <ssv:Parameter name="m1.v0"><ssv:Real value="1.0"/></ssv:Parameter>
              <ssv:Parameter name="m2.m"><ssv:Real value="2.0"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="m1" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors><ssd:Connector name="x" kind="output"/></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="m2" source="resources/MassSpringDamper.fmu">
        <ssd:Connectors><ssd:Connector name="F" kind="input"/><ssd:Connector name="x" kind="output"/></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="m1" startConnector="x" endElement="m2" endConnector="F" suppressUnitConversion="true"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="2.0"/>
</ssd:SystemStructureDescription>
"""


def test_fmpy_simulate_ssp_agrees(tmp_path, msd2_fmu):
    """A plain SSP run by fmpy.ssp.simulate_ssp and by cosim (Jacobi, 10 ms)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    path = make_ssp(tmp_path, {"MassSpringDamper.fmu": msd2_fmu}, PLAIN, "plain.ssp")
    [run] = cosim.run_scenario(path, out=tmp_path / "o", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    # fmpy applies no parameter bindings of the file itself: hand it the same values
    ps = ParameterSet(name="p")
    ps.parameters = [Parameter(name=n, value=v) for n, v in (("m1.x0", 0.0), ("m1.v0", 1.0), ("m2.m", 2.0))]
    ref = simulate_ssp(str(path), stop_time=2.0, step_size=0.01, parameter_set=ps)
    # fmpy's row k holds the values after the step from t_k (cosim's row k + 1)
    n = len(ref)
    for name in ("m1.x", "m2.x"):
        np.testing.assert_allclose(
            run.results[name][1 : n + 1], ref[name], rtol=1e-12, atol=1e-14, err_msg=name
        )


NESTED = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="nested">
  <ssd:System name="root">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="sub.m2.c"><ssv:Real value="0.7"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="m1" source="resources/MassSpringDamper.fmu"/>
      <ssd:System name="sub">
        <ssd:Connectors><ssd:Connector name="F_in" kind="input"/><ssd:Connector name="x_out" kind="output"/></ssd:Connectors>
        <ssd:Elements><ssd:Component name="m2" source="resources/MassSpringDamper.fmu"/></ssd:Elements>
        <ssd:Connections>
          <ssd:Connection startConnector="F_in" endElement="m2" endConnector="F">
            <ssc:LinearTransformation factor="2.0"/>
          </ssd:Connection>
          <ssd:Connection startElement="m2" startConnector="x" endConnector="x_out"/>
        </ssd:Connections>
      </ssd:System>
      <ssd:Component name="m3" source="resources/MassSpringDamper.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="m1" startConnector="x" endElement="sub" endConnector="F_in" suppressUnitConversion="true">
        <ssc:LinearTransformation factor="3.0" offset="1.0"/>
      </ssd:Connection>
      <ssd:Connection startElement="sub" startConnector="x_out" endElement="m3" endConnector="F" suppressUnitConversion="true"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""


def test_nested_systems_are_flattened(tmp_path, msd2_fmu):
    d = read_ssp(make_ssp(tmp_path, {"MassSpringDamper.fmu": msd2_fmu}, NESTED, "nested.ssp"))
    assert set(d["components"]) == {"m1", "sub_m2", "m3"}
    assert d["components"]["sub_m2"]["parameters"] == {"c": 0.7}
    conns = sorted(d["connections"], key=str)
    # m1.x -> (3 x + 1) -> sub.F_in -> (2 u) -> m2.F: factor 6, offset 2
    assert {"from": "m1.x", "to": "sub_m2.F", "unit_conversion": False, "factor": 6.0, "offset": 2.0} in conns
    assert {"from": "sub_m2.x", "to": "m3.F", "unit_conversion": False} in conns
