"""SSP and OSP system structures as libcosim (libcosimpy) and fmpy read them, run by cosim and
by them on the same files: the OSP annotations of an SSP (``osp:FixedStepAlgorithm`` as the
base step, ``osp:StepSizeHint`` as ``every:``), ``DefaultExperiment`` start and stop, several
``.ssd`` files in one archive, named parameter sets; OSP ``stepSize`` floored to the base step,
power-bond ``VariableConnection`` s whose ``causality`` attributes describe the bond, initial
values of every type, ``VariableGroupConnection`` s through ``*_OspModelDescription.xml``.

The schemes are the same when every FMU steps at the base step (fixed step, Jacobi: every FMU
steps from the values of the previous communication point), and the outputs agree to
round-off: 1e-12 relative. They differ for an FMU stepping every N > 1 base steps: cosim shows
its outputs from the next base step on, libcosim once its step is complete (N base steps
later), so its neighbours see them up to N - 1 base steps apart; those runs are compared
within 1e-3 of the signal's amplitude (the difference is O(base step)).
"""

import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.errors import ScenarioError
from cosim.scenario.loader import load_scenario, read_ssp

RTOL = 1e-12
#: multi-rate runs (every: 2): see the module docstring
MULTIRATE = 1e-3

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="{name}">
  <ssd:System name="sys">
    <ssd:Elements>
      <ssd:Component name="m1" source="MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="F" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="initial"><ssv:Parameters>
              <ssv:Parameter name="x0"><ssv:Real value="0.0"/></ssv:Parameter>
              <ssv:Parameter name="v0"><ssv:Real value="1.0"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="stiff"><ssv:Parameters>
              <ssv:Parameter name="k"><ssv:Real value="{k}"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="m2" source="MassSpringDamper.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="F" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding><ssd:ParameterValues>
            <ssv:ParameterSet version="1.0" name="initial"><ssv:Parameters>
              <ssv:Parameter name="m"><ssv:Real value="2.0"/></ssv:Parameter>
            </ssv:Parameters></ssv:ParameterSet>
          </ssd:ParameterValues></ssd:ParameterBinding>
        </ssd:ParameterBindings>
        <ssd:Annotations>
          <ssc:Annotation type="com.opensimulationplatform">
            <osp:StepSizeHint value="{hint}"/>
          </ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="m1" startConnector="x" endElement="m2" endConnector="F" suppressUnitConversion="true"/>
      <ssd:Connection startElement="m2" startConnector="x" endElement="m1" endConnector="F" suppressUnitConversion="true">
        <ssc:LinearTransformation factor="-0.5" offset="0.0"/>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="{start}" stopTime="{stop}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{base}"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def _ssd(name="osp_ssp", start=0.0, stop=1.0, base=0.005, hint=0.01, k=1.0) -> str:
    return SSD.format(name=name, start=start, stop=stop, base=base, hint=hint, k=k)


def _folder(tmp_path: Path, msd2_fmu, ssds: dict[str, str]) -> Path:
    folder = tmp_path / "ssp"
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(msd2_fmu, folder / "MassSpringDamper.fmu")
    for name, text in ssds.items():
        (folder / name).write_text(text)
    return folder


def _zip(folder: Path, path: Path) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        for f in folder.iterdir():
            zf.write(f, f.name)
    return path


def _libcosim(execution, n: int, names: list[str]) -> dict[str, np.ndarray]:
    """Step a libcosim execution n base steps; each name's value after every step."""
    from libcosimpy.CosimObserver import CosimObserver

    obs = CosimObserver.create_last_value()
    execution.add_observer(observer=obs)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {}
    for full in names:
        sim, var = full.split(".", 1)
        vrs = {v.name.decode(): v.reference for v in execution.slave_variables(index[sim])}
        refs[full] = (index[sim], vrs[var])
    out: dict[str, list] = {n_: [] for n_ in names}
    for _ in range(n):
        assert execution.step()
        for full, (i, vr) in refs.items():
            out[full].append(obs.last_real_values(i, [vr])[0])
    return {k: np.asarray(v) for k, v in out.items()}


def _cosim(path, tmp_path, **keys):
    data = {"name": "on_ssp", "ssp": str(path), **keys}
    loaded = load_scenario(data)
    [run] = cosim.run_scenario(loaded, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    return run


def _agree(run, ref: dict, tol: float, every: int = 1) -> float:
    """cosim's rows 1..n against libcosim's values after each step: relative ``RTOL``; for
    multi-rate runs (an FMU stepping ``every`` base steps) at the points where every FMU has
    completed its step, within ``tol`` of the signal's amplitude. Returns the largest difference
    relative to the amplitude."""
    worst = 0.0
    for name, values in ref.items():
        ours = np.asarray(run.results[name][1 : len(values) + 1])
        if tol == RTOL:
            np.testing.assert_allclose(ours, values, rtol=RTOL, atol=1e-14, err_msg=name)
        rows = slice(every - 1, None, every)
        diff = np.max(np.abs(ours[rows] - values[rows])) / np.max(np.abs(values))
        assert diff <= tol, (name, diff)
        worst = max(worst, diff)
    return worst


# -- SSP -------------------------------------------------------------------------------------


def test_osp_annotations_and_default_experiment(tmp_path, msd2_fmu):
    from libcosimpy.CosimExecution import CosimExecution

    for hint, tol in ((0.005, RTOL), (0.01, MULTIRATE)):
        folder = _folder(
            tmp_path / str(hint), msd2_fmu, {"SystemStructure.ssd": _ssd(start=0.5, stop=1.5, hint=hint)}
        )
        ssp = _zip(folder, tmp_path / str(hint) / "sys.ssp")
        d = read_ssp(ssp)
        assert d["time"] == {"start": 0.5, "stop": 1.5, "step": 0.005}  # not the FMUs' 10 ms
        assert (
            d["components"]["m2"].get("every", 1) == round(hint / 0.005)
            and "every" not in d["components"]["m1"]
        )
        run = _cosim(ssp, tmp_path / str(hint))
        n = 200
        ref = _libcosim(
            CosimExecution.from_ssp_file(str(folder / "SystemStructure.ssd")), n, ["m1.x", "m2.x"]
        )
        assert run.results.time[0] == 0.5 and len(run.results.time) == n + 1
        _agree(run, ref, tol, round(hint / 0.005))


def test_short_experiment_gets_more_than_one_step(tmp_path, msd2_fmu):
    """stopTime 2e-4 without the OSP annotation: the FMUs' 10 ms default step would be one step
    as long as the experiment; the step is (stop - start) / 1000 then."""
    text = _ssd(stop=2e-4)
    text = text[
        : text.index(
            '    <ssd:Annotations>\n      <ssc:Annotation type="com.opensimulationplatform">\n        <osp:Algorithm>'
        )
    ]
    text += "  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n"
    folder = _folder(tmp_path, msd2_fmu, {"SystemStructure.ssd": text})
    d = read_ssp(folder / "SystemStructure.ssd")
    assert d["time"]["stop"] == 2e-4 and d["time"]["step"] == pytest.approx(2e-7)


def test_several_ssd_files_choose_by_name(tmp_path, msd2_fmu):
    folder = _folder(
        tmp_path,
        msd2_fmu,
        {"SystemStructure.ssd": _ssd(), "Fast.ssd": _ssd(name="fast", base=0.002, hint=0.006)},
    )
    ssp = _zip(folder, tmp_path / "sys.ssp")
    assert read_ssp(ssp)["time"]["step"] == 0.005  # the default: SystemStructure.ssd
    for key in ("Fast", "Fast.ssd"):
        d = read_ssp(ssp, ssd=key)
        assert d["name"] == "fast" and d["time"]["step"] == 0.002 and d["components"]["m2"]["every"] == 3
    with pytest.raises(
        ScenarioError, match=r"no Slow.ssd in the SSP; its system structures: Fast.ssd, SystemStructure.ssd"
    ):
        read_ssp(ssp, ssd="Slow")
    run = _cosim(ssp, tmp_path, ssd="Fast")
    from libcosimpy.CosimExecution import CosimExecution

    ref = _libcosim(CosimExecution.from_ssp_file(str(folder / "Fast.ssd")), 500, ["m1.x", "m2.x"])
    _agree(run, ref, MULTIRATE, 3)  # m2 steps every 3 base steps


def test_cli_ssd_flag(tmp_path, msd2_fmu):
    from cosim.cli.commands import main

    folder = _folder(
        tmp_path,
        msd2_fmu,
        {"SystemStructure.ssd": _ssd(), "Fast.ssd": _ssd(name="fast", base=0.002, hint=0.006)},
    )
    ssp = _zip(folder, tmp_path / "sys.ssp")
    out = tmp_path / "cli"
    assert main(["run", str(ssp), "--ssd", "Fast", "--out", str(out), "--no-progress", "--no-report"]) == 0
    from cosim.results.store import load_run

    res = load_run(out / "base")
    assert len(res.time) == 501


def test_named_parameter_set(tmp_path, msd2_fmu):
    """All bindings apply in order by default (SSP); ``parameter_set:`` applies only the sets of
    that name, as libcosim's named parameter sets."""
    folder = _folder(tmp_path, msd2_fmu, {"SystemStructure.ssd": _ssd(k=9.0, hint=0.005)})
    ssp = folder / "SystemStructure.ssd"
    d = read_ssp(ssp)
    assert d["components"]["m1"]["parameters"] == {"x0": 0.0, "v0": 1.0, "k": 9.0}
    d = read_ssp(ssp, parameter_set="stiff")
    assert d["components"]["m1"]["parameters"] == {"k": 9.0} and "parameters" not in d["components"]["m2"]
    d = read_ssp(ssp, parameter_set="initial")
    assert d["components"]["m1"]["parameters"] == {"x0": 0.0, "v0": 1.0}
    assert d["components"]["m2"]["parameters"] == {"m": 2.0}
    with pytest.raises(
        ScenarioError, match=r"no parameter set named 'soft'; the parameter sets: 'initial', 'stiff'"
    ):
        read_ssp(ssp, parameter_set="soft")
    # libcosim's default parameter set is each component's first: the "initial" sets here
    run = _cosim(ssp, tmp_path, parameter_set="initial")
    from libcosimpy.CosimExecution import CosimExecution

    ref = _libcosim(CosimExecution.from_ssp_file(str(ssp)), 200, ["m1.x", "m2.x"])
    _agree(run, ref, RTOL)


def test_fmpy_simulate_ssp_with_explicit_stop_and_step(tmp_path, msd2_fmu):
    """fmpy ignores DefaultExperiment, the OSP annotations, the file's parameter bindings and
    linear transformations: given the same stop, step and parameters, a system without
    transformation and without step size hint agrees with cosim."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    # fmpy's connectors hold 0 until the first step: m2 starts at x = 0, so that m1.F(t0) is 0 in both
    text = _ssd(hint=0.005).replace('<ssc:LinearTransformation factor="-0.5" offset="0.0"/>', "")
    text = text.replace(
        '<ssv:Parameter name="m"><ssv:Real value="2.0"/></ssv:Parameter>',
        '<ssv:Parameter name="m"><ssv:Real value="2.0"/></ssv:Parameter>'
        '<ssv:Parameter name="x0"><ssv:Real value="0.0"/></ssv:Parameter>',
    )
    folder = _folder(tmp_path, msd2_fmu, {"SystemStructure.ssd": text})
    ssp = _zip(folder, tmp_path / "sys.ssp")
    run = _cosim(ssp, tmp_path)
    ps = ParameterSet(name="p")
    ps.parameters = [
        Parameter(name=n, value=v)
        for n, v in (("m1.x0", 0.0), ("m1.v0", 1.0), ("m1.k", 1.0), ("m2.m", 2.0), ("m2.x0", 0.0))
    ]
    ref = simulate_ssp(str(ssp), stop_time=1.0, step_size=0.005, parameter_set=ps)
    n = len(ref)
    assert n >= 199
    # fmpy's row k holds the values after the step from t_k (cosim's row k + 1)
    for name in ("m1.x", "m2.x"):
        np.testing.assert_allclose(
            run.results[name][1 : n + 1], ref[name], rtol=RTOL, atol=1e-14, err_msg=name
        )


# -- OSP -------------------------------------------------------------------------------------

OSP = """<?xml version="1.0" encoding="UTF-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="m1" source="MassSpringDamper.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="x0"><Real value="0.0"/></InitialValue>
        <InitialValue variable="v0"><Real value="1.0"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="m2" source="MassSpringDamper.fmu" stepSize="0.0125">
      <InitialValues>
        <InitialValue variable="m"><Real value="2.0"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="m1" name="F" causality="output"/>
      <Variable simulator="m2" name="x" causality="input"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="m1" name="x"/>
      <Variable simulator="m2" name="F"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
"""


def _osp(tmp_path, msd2_fmu, text=OSP, extra: dict | None = None) -> Path:
    folder = tmp_path / "osp"
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(msd2_fmu, folder / "MassSpringDamper.fmu")
    for name, content in (extra or {}).items():
        (folder / name).write_text(content)
    path = folder / "OspSystemStructure.xml"
    path.write_text(text)
    return path


def test_osp_floored_step_and_bond_direction_as_libcosim(tmp_path, msd2_fmu):
    """stepSize 0.0125 on a 0.01 base: every base step (libcosim floors it and warns); the
    first connection's causality attributes describe a bond (F "output", x "input"), the model
    descriptions say m2.x is the output feeding m1.F."""
    osp = _osp(tmp_path, msd2_fmu)
    d = read_ssp(osp)
    assert "every" not in d["components"]["m2"]
    assert {"from": "m2.x", "to": "m1.F", "unit_conversion": False} in d["connections"]
    assert {"from": "m1.x", "to": "m2.F", "unit_conversion": False} in d["connections"]
    run = _cosim(osp, tmp_path, time={"stop": 1.0})
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_osp_config_file(str(osp))
    ref = _libcosim(ex, 100, ["m1.x", "m2.x"])
    _agree(run, ref, RTOL)
    # 0.025: every 2 base steps (floored), multi-rate
    osp2 = _osp(tmp_path / "two", msd2_fmu, OSP.replace('stepSize="0.0125"', 'stepSize="0.025"'))
    assert read_ssp(osp2)["components"]["m2"]["every"] == 2
    run = _cosim(osp2, tmp_path / "two", time={"stop": 1.0})
    _agree(
        run, _libcosim(CosimExecution.from_osp_config_file(str(osp2)), 100, ["m1.x", "m2.x"]), MULTIRATE, 2
    )


def test_osp_initial_values_of_every_type(tmp_path, msd2_fmu):
    text = OSP.replace(
        '<InitialValue variable="m"><Real value="2.0"/></InitialValue>',
        '<InitialValue variable="m"><Real value="2.0"/></InitialValue>'
        '<InitialValue variable="i"><Integer value="3"/></InitialValue>'
        '<InitialValue variable="e"><Enumeration value="2"/></InitialValue>'
        '<InitialValue variable="b1"><Boolean value="1"/></InitialValue>'
        '<InitialValue variable="b2"><Boolean value="false"/></InitialValue>'
        '<InitialValue variable="s"><String value="hello"/></InitialValue>',
    )
    d = read_ssp(_osp(tmp_path, msd2_fmu, text))
    assert d["components"]["m2"]["parameters"] == {
        "m": 2.0,
        "i": 3,
        "e": 2,
        "b1": True,
        "b2": False,
        "s": "hello",
    }
    bad = OSP.replace('<Real value="2.0"/>', '<Boolean value="yes"/>')
    with pytest.raises(ScenarioError, match="Boolean value 'yes' must be true, false, 1 or 0"):
        read_ssp(_osp(tmp_path / "b", msd2_fmu, bad))


OSP_MD = """<?xml version="1.0" encoding="UTF-8"?>
<OspModelDescription xmlns="http://opensimulationplatform.com/MSMI/OSPModelDescription" version="0.1">
  <UnitDefinitions/>
  <VariableGroups>
    <LinearMechanicalPort name="port">
      <Force name="force"><Variable ref="F"/></Force>
      <LinearVelocity name="velocity"><Variable ref="v"/></LinearVelocity>
    </LinearMechanicalPort>
    <Generic name="position"><Variable ref="x"/></Generic>
  </VariableGroups>
</OspModelDescription>
"""


def test_osp_variable_group_connection(tmp_path, msd2_fmu):
    """Groups from MassSpringDamper_OspModelDescription.xml beside the FMU; a nested group
    connection pairs its variables, each direction from the model descriptions."""
    text = OSP.replace(
        """    <VariableConnection>
      <Variable simulator="m1" name="x"/>
      <Variable simulator="m2" name="F"/>
    </VariableConnection>
""",
        """    <VariableGroupConnection>
      <VariableGroup simulator="m1" name="position"/>
      <VariableGroup simulator="m2" name="force"/>
    </VariableGroupConnection>
""",
    )
    osp = _osp(tmp_path, msd2_fmu, text, {"MassSpringDamper_OspModelDescription.xml": OSP_MD})
    d = read_ssp(osp)
    assert {"from": "m1.x", "to": "m2.F", "unit_conversion": False} in d["connections"]
    run = _cosim(osp, tmp_path, time={"stop": 1.0})
    from libcosimpy.CosimExecution import CosimExecution

    ref = _libcosim(CosimExecution.from_osp_config_file(str(osp)), 100, ["m1.x", "m2.x"])
    _agree(run, ref, RTOL)
    # groups of different sizes are refused, as libcosim
    bad = text.replace('name="force"/>', 'name="port"/>')
    with pytest.raises(ScenarioError, match="differ in size"):
        read_ssp(_osp(tmp_path / "b", msd2_fmu, bad, {"MassSpringDamper_OspModelDescription.xml": OSP_MD}))
