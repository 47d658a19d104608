"""Build cosim's Model Exchange test FMUs (FMI 2.0 and 3.0) from C at test time.

Three models, written for the ME tests (sources in ``cosim/testing/me/``):

* ``vdp``   -- Van der Pol with a forcing input ``u``; smooth. Has both interfaces
  (Co-Simulation by fixed RK4 sub-steps inside the FMU, Model Exchange).
* ``ball``  -- bouncing ball, Model Exchange only; a state event at ``h = 0``.
* ``stair`` -- a first-order lag towards a square wave that toggles every ``period`` s
  (first at ``phase``); Model Exchange only; time events via nextEventTime.

Like :mod:`cosim.testing.cfmu`, modelDescription.xml is generated from one variable table
per model, the headers come from the fmpy wheel, and FMI functions that a model does not
implement are generated as stubs returning Error (so every symbol an importer looks up exists).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

from .cfmu import fmi_headers_dir

ME_DIR = Path(__file__).parent / "me"


@dataclass(frozen=True)
class MVar:
    name: str
    vr: int
    causality: str  # input / output / parameter / local
    variability: str  # continuous / discrete / fixed / tunable
    initial: str | None = None
    start: float | None = None
    unit: str | None = None
    derivative: str | None = None  # name of the state this is the derivative of


@dataclass(frozen=True)
class MModel:
    name: str
    header: str
    nz: int
    cs: bool
    variables: tuple[MVar, ...]
    description: str


MODELS = {
    "vdp": MModel(
        "VanDerPolME",
        "vdp.h",
        0,
        True,
        (
            MVar("x0", 1, "output", "continuous", "exact", 2.0, "m"),
            MVar("der(x0)", 2, "local", "continuous", "calculated", None, "m/s", "x0"),
            MVar("x1", 3, "output", "continuous", "exact", 0.0, "m/s"),
            MVar("der(x1)", 4, "local", "continuous", "calculated", None, "m/s2", "x1"),
            MVar("mu", 5, "parameter", "tunable", "exact", 1.0),
            MVar("u", 6, "input", "continuous", None, 0.0, "m/s2"),
        ),
        "Van der Pol oscillator with forcing u (cosim ME test FMU)",
    ),
    "ball": MModel(
        "BouncingBallME",
        "ball.h",
        1,
        False,
        (
            MVar("h", 1, "output", "continuous", "exact", 1.0, "m"),
            MVar("der(h)", 2, "local", "continuous", "calculated", None, "m/s", "h"),
            MVar("v", 3, "output", "continuous", "exact", 0.0, "m/s"),
            MVar("der(v)", 4, "local", "continuous", "calculated", None, "m/s2", "v"),
            MVar("g", 5, "parameter", "fixed", "exact", 9.81, "m/s2"),
            MVar("e", 6, "parameter", "tunable", "exact", 0.7),
            MVar("bounces", 7, "output", "discrete", "calculated"),
            MVar("v_min", 8, "parameter", "fixed", "exact", 0.1, "m/s"),
        ),
        "Bouncing ball, state event at h = 0 (cosim ME test FMU)",
    ),
    "stair": MModel(
        "StairME",
        "stair.h",
        0,
        False,
        (
            MVar("x", 1, "output", "continuous", "exact", 0.0),
            MVar("der(x)", 2, "local", "continuous", "calculated", None, None, "x"),
            MVar("s", 3, "output", "discrete", "calculated"),
            MVar("tau", 4, "parameter", "fixed", "exact", 0.2, "s"),
            MVar("period", 5, "parameter", "fixed", "exact", 0.37, "s"),
            MVar("phase", 6, "parameter", "fixed", "exact", 0.123, "s"),
            MVar("u", 7, "input", "continuous", None, 0.0),
            MVar("toggles", 9, "output", "discrete", "calculated"),
        ),
        "First-order lag towards a square wave; time events (cosim ME test FMU)",
    ),
}

_PLATFORM = {2: "linux64", 3: "x86_64-linux"}
_UNITS = {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2}, "s": {"s": 1}}


def _token(model: MModel, fmi_version: int) -> str:
    import hashlib

    h = hashlib.md5(f"{model.name}-{fmi_version}".encode()).hexdigest()
    return f"{{{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}}}"


def _identifier(model: MModel, fmi_version: int) -> str:
    return model.name + ("3" if fmi_version == 3 else "")


def model_description(key: str, fmi_version: int, cs: bool | None = None) -> bytes:
    """modelDescription.xml of a test model for FMI 2.0 or 3.0."""
    model = MODELS[key]
    cs = model.cs if cs is None else cs
    fmi3 = fmi_version == 3
    ident = _identifier(model, fmi_version)
    attrs = {
        "fmiVersion": "3.0" if fmi3 else "2.0",
        "modelName": ident,
        ("instantiationToken" if fmi3 else "guid"): _token(model, fmi_version),
        "description": model.description,
        "generationTool": "cosim.testing.mefmu",
        "variableNamingConvention": "structured",
    }
    if not fmi3:
        attrs["numberOfEventIndicators"] = str(model.nz)
    root = ET.Element("fmiModelDescription", attrs)
    _md_header(root, ident, cs)
    mv = ET.SubElement(root, "ModelVariables")
    index, zvrs = _md_variables(mv, model, fmi3)
    _md_structure(root, model, index, zvrs, fmi3)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _md_header(root: ET.Element, ident: str, cs: bool) -> None:
    """The interfaces, UnitDefinitions and DefaultExperiment."""
    ET.SubElement(root, "ModelExchange", {"modelIdentifier": ident})
    if cs:
        ET.SubElement(
            root, "CoSimulation", {"modelIdentifier": ident, "canHandleVariableCommunicationStepSize": "true"}
        )
    units = ET.SubElement(root, "UnitDefinitions")
    for name, exps in _UNITS.items():
        ET.SubElement(
            ET.SubElement(units, "Unit", {"name": name}), "BaseUnit", {k: str(v) for k, v in exps.items()}
        )
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "3.0", "stepSize": "0.01"})


def _md_variables(mv: ET.Element, model: MModel, fmi3: bool) -> tuple[dict[str, int], list[int]]:
    """The model's variables (and, for FMI 3, time and the event indicators) in ModelVariables;
    returns FMI 2's 1-based index of each variable and the event indicators' value references."""
    vr_of = {v.name: v.vr for v in model.variables}
    index = {}
    if fmi3:
        ET.SubElement(
            mv,
            "Float64",
            {"name": "time", "valueReference": "0", "causality": "independent", "variability": "continuous"},
        )
    for pos, v in enumerate(model.variables, start=1):
        index[v.name] = pos
        a = {
            "name": v.name,
            "valueReference": str(v.vr),
            "causality": v.causality,
            "variability": v.variability,
        }
        if v.initial and v.causality != "input":
            a["initial"] = v.initial
        t = {}
        if v.start is not None:
            t["start"] = repr(float(v.start))
        if v.unit:
            t["unit"] = v.unit
        if v.derivative:
            t["derivative"] = str(vr_of[v.derivative] if fmi3 else index[v.derivative])
        if fmi3:
            ET.SubElement(mv, "Float64", {**a, **t})
        else:
            ET.SubElement(ET.SubElement(mv, "ScalarVariable", a), "Real", t)
    zvrs = []
    if fmi3:
        for i in range(model.nz):
            zvrs.append(100 + i)
            ET.SubElement(
                mv,
                "Float64",
                {
                    "name": f"z[{i + 1}]" if False else f"z{i + 1}",
                    "valueReference": str(100 + i),
                    "causality": "local",
                    "variability": "continuous",
                },
            )
    return index, zvrs


def _md_structure(
    root: ET.Element, model: MModel, index: dict[str, int], zvrs: list[int], fmi3: bool
) -> None:
    """ModelStructure: outputs, derivatives, initial unknowns (and FMI 3's event indicators)."""
    outputs = [v for v in model.variables if v.causality == "output"]
    derivs = [v for v in model.variables if v.derivative]
    initial = [
        v
        for v in model.variables
        if v.causality in ("output", "local") and v.initial in ("calculated", "approx")
    ]
    ms = ET.SubElement(root, "ModelStructure")
    if fmi3:
        for v in outputs:
            ET.SubElement(ms, "Output", {"valueReference": str(v.vr)})
        for v in derivs:
            ET.SubElement(ms, "ContinuousStateDerivative", {"valueReference": str(v.vr)})
        for v in initial:
            ET.SubElement(ms, "InitialUnknown", {"valueReference": str(v.vr)})
        for vr in zvrs:
            ET.SubElement(ms, "EventIndicator", {"valueReference": str(vr)})
    else:
        outs = ET.SubElement(ms, "Outputs")
        for v in outputs:
            ET.SubElement(outs, "Unknown", {"index": str(index[v.name])})
        ders = ET.SubElement(ms, "Derivatives")
        for v in derivs:
            ET.SubElement(ders, "Unknown", {"index": str(index[v.name])})
        inits = ET.SubElement(ms, "InitialUnknowns")
        for v in initial:
            ET.SubElement(inits, "Unknown", {"index": str(index[v.name])})


def _exported_names(fmi_version: int) -> list[str]:
    header = (fmi_headers_dir() / f"fmi{fmi_version}Functions.h").read_text()
    return re.findall(rf"FMI{fmi_version}_Export\s+\w+TYPE\s+(\w+)\s*;", header)


def _defined_symbols(obj: Path) -> set[str]:
    out = subprocess.run(
        ["nm", "-g", "--defined-only", str(obj)], capture_output=True, text=True, check=True
    ).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def build_me_fmu(key: str, fmi_version: int, out_dir, cs: bool | None = None) -> Path:
    """Compile and pack test model ``key`` ('vdp', 'ball', 'stair') for FMI 2 or 3; cached.

    ``cs=False`` drops the Co-Simulation interface of a model that has one (ME only).
    """
    model = MODELS[key]
    cs = model.cs if cs is None else cs
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ident = _identifier(model, fmi_version)
    fmu = out_dir / f"{ident}{'' if cs == model.cs else ('-me' if not cs else '-cs')}.fmu"
    src = ME_DIR / f"me{fmi_version}.c"
    sources = [src, ME_DIR / "me_common.h", ME_DIR / model.header, Path(__file__)]
    if fmu.exists() and fmu.stat().st_mtime > max(s.stat().st_mtime for s in sources):
        return fmu
    cc = shutil.which(os.environ.get("CC", "gcc"))
    if cc is None:
        raise RuntimeError("building the C test FMUs needs gcc (or $CC) on PATH")
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp_name:
        tmp = Path(tmp_name)
        flags = [
            f"-I{fmi_headers_dir()}",
            f"-I{ME_DIR}",
            f'-DMODEL_H="{model.header}"',
            f'-DMODEL_GUID="{_token(model, fmi_version)}"',
        ] + (["-DMODEL_CS"] if cs else [])
        obj = tmp / "model.o"
        cmd = [cc, "-c", "-fPIC", "-O2", "-Wall", "-fvisibility=hidden", *flags, str(src), "-o", str(obj)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling {src.name} for {key} failed:\n{' '.join(cmd)}\n{proc.stderr}")
        defined = _defined_symbols(obj)
        stubs = [n for n in _exported_names(fmi_version) if n not in defined]
        stub_c = tmp / "stubs.c"
        stub_c.write_text(
            "".join(f'__attribute__((visibility("default"))) int {n}(void) {{ return 3; }}\n' for n in stubs)
        )
        lib = tmp / f"{ident}.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", str(obj), str(stub_c), "-o", str(lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"linking {key} failed:\n{' '.join(cmd)}\n{proc.stderr}")
        part = tmp / fmu.name
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", model_description(key, fmi_version, cs))
            zf.write(lib, f"binaries/{_PLATFORM[fmi_version]}/{ident}.so")
        os.replace(part, fmu)
    return fmu
