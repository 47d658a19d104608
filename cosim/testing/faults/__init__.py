"""A C FMU (FMI 2.0 Co-Simulation) that fails on purpose: segfault, abort, exit(3), hang, Error,
NaN, leak -- at a chosen time and in a chosen call. Built with gcc at test time, like the
mass-spring-damper (see ``cosim.testing.cfmu``).

Parameters: ``fault`` (0 none, 1 segfault, 2 abort, 3 exit(3), 4 hang, 5 Error, 6 NaN,
7 leak ``leak_mb`` MB per step, 8 busy hang, 9 Fatal, 10 Discard), ``fault_at`` (s, default
0.5), ``fault_in`` (0 doStep, 1 getReal, 2 exitInitializationMode, 3 setReal of ``u``,
4 terminate, 5 freeInstance). Input ``u``, output ``y`` (y' = u + 1),
Integer output ``steps``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

HERE = Path(__file__).parent
GUID = "{7f3c1e2a-9b4d-4c8e-a1f0-5d6e7f8a9b01}"
FAULTS = {
    "none": 0,
    "segfault": 1,
    "abort": 2,
    "exit": 3,
    "hang": 4,
    "error": 5,
    "nan": 6,
    "leak": 7,
    "busy": 8,
    "fatal": 9,
    "discard": 10,
}
#: where the fault happens (the ``fault_in`` parameter)
CALLS = {
    "doStep": 0,
    "getReal": 1,
    "exitInitializationMode": 2,
    "setReal": 3,
    "terminate": 4,
    "freeInstance": 5,
}

_MD = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Faulty" guid="{GUID}"
    description="fails on purpose (cosim fault tests)" generationTool="cosim.testing.faults"
    variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Faulty" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault" valueReference="3" causality="parameter" variability="fixed">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="fault_at" valueReference="4" causality="parameter" variability="fixed">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="leak_mb" valueReference="5" causality="parameter" variability="fixed">
      <Real start="10"/>
    </ScalarVariable>
    <ScalarVariable name="fault_in" valueReference="6" causality="parameter" variability="fixed">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="steps" valueReference="7" causality="output" variability="discrete" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/><Unknown index="7" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def build_fault_fmu(out_dir) -> Path:
    """Compile and pack ``Faulty.fmu`` into ``out_dir`` (cached; appears atomically)."""
    from ..cfmu import compile_library, pack_fmu

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / "Faulty.fmu"
    src = HERE / "faulty2.c"
    if fmu.exists() and fmu.stat().st_mtime > max(src.stat().st_mtime, Path(__file__).stat().st_mtime):
        return fmu
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        lib = Path(tmp) / "Faulty.so"
        compile_library(src, lib, ("-O1", "-Wall"), defines={"FAULTY_GUID": GUID})
        pack_fmu(fmu, Path(tmp), {"modelDescription.xml": _MD, "binaries/linux64/Faulty.so": lib})
    return fmu
