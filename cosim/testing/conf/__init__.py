"""FMI conformance test FMUs, built at test time (like the mass-spring-damper).

* :func:`build_feedthrough_fmu` -- ``FeedThrough`` (FMI 2.0) / ``FeedThrough3`` (FMI 3.0),
  C, compiled with gcc against fmpy's FMI headers: ``y = k u + b`` (direct feedthrough,
  declared in ModelStructure), ``integral`` of ``u`` (not feedthrough), and ``stop_at``:
  the step reaching it completes and the FMU ends the simulation itself (FMI 2: Discard +
  ``fmi2Terminated``; FMI 3: ``terminateSimulation``).
* :func:`build_setup_reset_fmu` -- ``SetupReset`` (FMI 2.0): FeedThrough whose
  ``fmi2SetupExperiment`` resets ``k`` and ``b`` to their defaults, as 20-sim exports do.
* :func:`build_refused_fmu` -- archives cosim must refuse with a clear message: Scheduled
  Execution only, Model Exchange only, no interface, binaries for other platforms only,
  C sources only, a binary not named after the modelIdentifier.
* :func:`build_broken_python_fmu` -- a pythonfmu FMU whose code imports a module that
  exists when it is built but not where it runs: instantiation fails inside the FMU.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import zlib
from pathlib import Path
from xml.etree import ElementTree as ET

from ..cfmu import STUBS, Var, _fmt, _is_fresh, add_variables, compile_library, pack_fmu

CONF_DIR = Path(__file__).parent

FT_VARIABLES: tuple[Var, ...] = (
    Var("u", 1, "real", "input", "continuous", start=0.0, description="input"),
    Var(
        "y",
        2,
        "real",
        "output",
        "continuous",
        description="k u + b (direct feedthrough)",
        depends_on=("u",),
        initial_depends_on=("u", "k", "b"),
    ),
    Var("integral", 3, "real", "output", "continuous", description="integral of u dt"),
    Var("k", 4, "real", "parameter", "tunable", "exact", 2.0, description="gain"),
    Var("b", 5, "real", "parameter", "tunable", "exact", 0.0, description="offset"),
    Var(
        "stop_at",
        6,
        "real",
        "parameter",
        "fixed",
        "exact",
        -1.0,
        description="the FMU ends the simulation after the step reaching this time (< 0: never)",
    ),
    Var("steps", 7, "int", "output", "discrete", description="doStep calls"),
    Var("stopped", 8, "bool", "output", "discrete", description="the FMU has ended the simulation"),
)

FT_TOKENS = {2: "{8d2c6a51-3f0e-4b7a-9c1d-5e2f7a9b0c21}", 3: "{8d2c6a51-3f0e-4b7a-9c1d-5e2f7a9b0c31}"}
SR_TOKEN = "{8d2c6a51-3f0e-4b7a-9c1d-5e2f7a9b0c41}"
PLATFORMS = {2: "linux64", 3: "x86_64-linux"}


def model_description(
    fmi_version: int,
    name: str,
    token: str,
    variables=FT_VARIABLES,
    interfaces=("CoSimulation",),
    stop: float = 2.0,
    step: float = 0.1,
) -> bytes:
    """modelDescription.xml for a variable table, with ModelStructure dependencies."""
    fmi3 = fmi_version == 3
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": {1: "1.0", 2: "2.0", 3: "3.0"}[fmi_version],
            "modelName": name,
            ("instantiationToken" if fmi3 else "guid"): token,
            "description": f"{name}: cosim FMI conformance test FMU",
            "generationTool": "cosim.testing.conf",
            "variableNamingConvention": "structured",
        },
    )
    for kind in interfaces:
        ET.SubElement(
            root,
            kind,
            {
                "modelIdentifier": name,
                **({"canHandleVariableCommunicationStepSize": "true"} if kind == "CoSimulation" else {}),
            },
        )
    ET.SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0.0", "stopTime": _fmt(float(stop)), "stepSize": _fmt(float(step))},
    )
    add_variables(root, variables, fmi3)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_feedthrough_fmu(fmi_version: int, out_dir) -> Path:
    """Compile and pack ``FeedThrough.fmu`` (FMI 2.0) or ``FeedThrough3.fmu`` (FMI 3.0)."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, not {fmi_version!r}")
    name = "FeedThrough" if fmi_version == 2 else "FeedThrough3"
    return _build_ft(fmi_version, name, f"ft{fmi_version}.c", FT_TOKENS[fmi_version], out_dir)


def build_setup_reset_fmu(out_dir) -> Path:
    """Compile and pack ``SetupReset.fmu`` (FMI 2.0): FeedThrough whose ``fmi2SetupExperiment``
    puts ``k`` and ``b`` back to their defaults, as 20-sim exports do; a parameter set before
    ``fmi2SetupExperiment`` is lost (``y`` = 2 u instead of k u + b)."""
    return _build_ft(2, "SetupReset", "sr2.c", SR_TOKEN, out_dir, headers=("sr_model.h",))


def _build_ft(fmi_version: int, name: str, source_name: str, token: str, out_dir, headers=()) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{name}.fmu"
    source = CONF_DIR / source_name
    wrapper = CONF_DIR.parent / "msd" / f"msd{fmi_version}.c"  # ft*.c, sr2.c include it
    deps = [source, wrapper, CONF_DIR / "ft_model.h", *(CONF_DIR / h for h in headers)]
    if _is_fresh(fmu, [*deps, STUBS[fmi_version], Path(__file__)]):
        return fmu
    define = "MSD_TOKEN" if fmi_version == 3 else "MSD_GUID"
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        lib = Path(tmp) / f"{name}.so"
        compile_library(
            source,
            lib,
            ("-O2", "-Wall", "-fvisibility=hidden"),
            includes=[CONF_DIR],
            defines={define: token},
        )
        return pack_fmu(
            fmu,
            Path(tmp),
            {
                "modelDescription.xml": model_description(fmi_version, name, token),
                f"binaries/{PLATFORMS[fmi_version]}/{lib.name}": lib,
            },
        )


#: name -> (FMI version, interfaces, files besides modelDescription.xml)
REFUSED = {
    "ScheduledOnly": (3, ("ScheduledExecution",), {"binaries/x86_64-linux/ScheduledOnly.so": b"\0"}),
    "ModelExchangeOnly": (2, ("ModelExchange",), {"binaries/linux64/ModelExchangeOnly.so": b"\0"}),
    "NoInterface": (2, (), {}),
    "Fmi1": (1, (), {"binaries/linux64/Fmi1.so": b"\0"}),
    "OtherPlatforms": (
        2,
        ("CoSimulation",),
        {"binaries/win64/OtherPlatforms.dll": b"\0", "binaries/darwin64/OtherPlatforms.dylib": b"\0"},
    ),
    "OtherPlatforms3": (
        3,
        ("CoSimulation",),
        {
            "binaries/x86_64-windows/OtherPlatforms3.dll": b"\0",
            "binaries/aarch64-darwin/OtherPlatforms3.dylib": b"\0",
        },
    ),
    "SourcesOnly": (2, ("CoSimulation",), {"sources/model.c": b"/* source code FMU */\n"}),
    "WrongBinaryName": (2, ("CoSimulation",), {"binaries/linux64/SomethingElse.so": b"\0"}),
}


def build_refused_fmu(kind: str, out_dir) -> Path:
    """An archive cosim must refuse (see :data:`REFUSED`); never loaded, so no real binary."""
    version, interfaces, files = REFUSED[kind]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{kind}.fmu"
    token = f"{{00000000-0000-0000-0000-{zlib.crc32(kind.encode()):012d}}}"
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        return pack_fmu(
            fmu,
            Path(tmp),
            {"modelDescription.xml": model_description(version, kind, token, interfaces=interfaces), **files},
        )


BROKEN_SCRIPTS = {2: CONF_DIR / "broken_python_fmu.py", 3: CONF_DIR / "broken_python_fmu3.py"}
MISSING_MODULE = "cosim_conf_vanishing_helper"


def build_broken_python_fmu(out_dir, fmi_version: int = 2) -> Path:
    """``BrokenPython.fmu`` (pythonfmu, FMI 2.0) or ``BrokenPython3.fmu`` (pythonfmu3, FMI 3.0):
    its class imports ``MISSING_MODULE``, which exists only while it is built, so
    instantiating it in a test process fails inside the FMU."""
    if fmi_version == 3:
        from pythonfmu3 import FmuBuilder
    else:
        from pythonfmu import FmuBuilder

    script_src = BROKEN_SCRIPTS[fmi_version]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / ("BrokenPython3.fmu" if fmi_version == 3 else "BrokenPython.fmu")
    if _is_fresh(fmu, [script_src, Path(__file__)]):
        return fmu
    saved_path = list(sys.path)
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        helper_dir = Path(tmp) / "helper"
        helper_dir.mkdir()
        (helper_dir / f"{MISSING_MODULE}.py").write_text("GAIN = 1.0\n")
        script = Path(shutil.copy2(script_src, tmp))
        sys.path.insert(0, str(helper_dir))
        try:
            built = FmuBuilder.build_FMU(script, dest=tmp)
        finally:
            sys.path[:] = saved_path
            sys.modules.pop(MISSING_MODULE, None)
            sys.modules.pop(script_src.stem, None)
        os.replace(built, fmu)
    return fmu
