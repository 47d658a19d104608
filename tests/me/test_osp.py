"""OSP system structure import (libcosim's OspSystemStructure.xml) against the equivalent YAML."""

import shutil

import numpy as np
import pytest
from me_helpers import write_scenario

import cosim
from cosim.errors import ScenarioError
from cosim.scenario.loader import read_ssp

OSP = """<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
   <StartTime>0.0</StartTime>
   <BaseStepSize>0.01</BaseStepSize>
   <Algorithm>fixedStep</Algorithm>
   <Simulators>
      <Simulator name="m1" source="MassSpringDamper.fmu" stepSize="0.01">
         <InitialValues>
            <InitialValue variable="k"><Real value="4.0"/></InitialValue>
         </InitialValues>
      </Simulator>
      <Simulator name="m2" source="MassSpringDamper.fmu" stepSize="0.02"/>
      <Simulator name="m3" source="MassSpringDamper.fmu"/>
   </Simulators>
   <Functions>
      <LinearTransformation name="spring" factor="-3.0" offset="0.25"/>
   </Functions>
   <Connections>
      <VariableConnection>
         <Variable simulator="m2" name="F"/>
         <Variable simulator="m1" name="x"/>
      </VariableConnection>
      <SignalConnection>
         <Signal function="spring" name="in"/>
         <Variable simulator="m1" name="v"/>
      </SignalConnection>
      <SignalConnection>
         <Signal function="spring" name="out"/>
         <Variable simulator="m3" name="F"/>
      </SignalConnection>
   </Connections>
</OspSystemStructure>
"""


def test_osp_equals_yaml(tmp_path, msd2_fmu):
    shutil.copy(msd2_fmu, tmp_path / "MassSpringDamper.fmu")
    osp = tmp_path / "OspSystemStructure.xml"
    osp.write_text(OSP)
    d = read_ssp(osp)
    assert d["components"]["m2"]["every"] == 2 and d["components"]["m1"]["parameters"] == {"k": 4.0}
    assert d["connections"][0] == {
        "from": "m1.x",
        "to": "m2.F",
        "unit_conversion": False,
    }  # direction from causality
    assert d["time"] == {"start": 0.0, "stop": 10.0, "step": 0.01}
    sc = write_scenario(tmp_path / "y", {"name": "on_osp", "ssp": str(osp), "time": {"stop": 1.0}})
    [a] = cosim.run_scenario(sc, out=tmp_path / "a", progress=False, report=False)
    assert a.ok, a.outcome.stop_reason
    fmu = str(msd2_fmu)
    ref = write_scenario(
        tmp_path / "r",
        {
            "name": "ref",
            "time": {"start": 0.0, "stop": 1.0, "step": 0.01},
            "components": {
                "m1": {"fmu": fmu, "parameters": {"k": 4.0}},
                "m2": {"fmu": fmu, "every": 2},
                "m3": {"fmu": fmu},
            },
            "connections": [
                {"from": "m1.x", "to": "m2.F", "unit_conversion": False},
                {"from": "m1.v", "to": "m3.F", "factor": -3.0, "offset": 0.25, "unit_conversion": False},
            ],
        },
    )
    [b] = cosim.run_scenario(ref, out=tmp_path / "b", progress=False, report=False)
    np.testing.assert_array_equal(a.results.data, b.results.data)


def test_osp_errors(tmp_path, msd2_fmu):
    shutil.copy(msd2_fmu, tmp_path / "MassSpringDamper.fmu")
    osp = tmp_path / "bad.xml"
    osp.write_text(OSP.replace('simulator="m3"', 'simulator="m9"'))
    with pytest.raises(ScenarioError, match=r"bad.xml:\d+ <Variable name='F'>.*'m9'"):
        read_ssp(osp)


def test_step_size_not_a_multiple_is_floored_with_a_warning(tmp_path, msd2_fmu, caplog):
    """As libcosim: 0.035 s on a 0.01 s base steps every 3 base steps (0.03 s), and says so."""
    shutil.copy(msd2_fmu, tmp_path / "MassSpringDamper.fmu")
    osp = tmp_path / "OspSystemStructure.xml"
    osp.write_text(
        OSP.replace('stepSize="0.02"', 'stepSize="0.035"').replace('stepSize="0.01"', 'stepSize="0.005"')
    )
    with caplog.at_level("WARNING", logger="cosim.scenario"):
        d = read_ssp(osp)
    assert d["components"]["m2"]["every"] == 3
    assert "every" not in d["components"]["m1"]  # below the base step: every base step
    text = caplog.text
    assert "m2: step size 0.035 s is not a whole multiple of the base step 0.01 s" in text
    assert "m1: step size 0.005 s" in text
