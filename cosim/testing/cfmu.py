"""Build the C mass-spring-damper test FMUs (FMI 2.0 and FMI 3.0) at test time.

Why build at test time: the FMUs are meant to be "foreign" binaries that the
orchestrator was never tuned for, but we do not want binaries in git.  All a
fresh machine needs is gcc plus the pip packages: the FMI headers come from
the fmpy wheel (``fmpy/c-code``) and modelDescription.xml is generated here
from one variable table, so the two FMI versions cannot disagree.

Model: ``m x'' = -k x - c x' + F``, advanced in ``doStep`` with the exact
matrix exponential for ``F`` held constant over the step, i.e. the FMU is
exact for piecewise-constant input.  See :func:`msd_exact` for the matching
reference solution.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

MSD_DIR = Path(__file__).parent / "msd"
#: the FMI functions the C test FMUs do not provide, one header per FMI version
STUBS = {2: Path(__file__).parent / "fmi2_unsupported.h", 3: Path(__file__).parent / "fmi3_unsupported.h"}


@dataclass(frozen=True)
class Var:
    """One model variable; ``kind`` is 'real', 'int' or 'bool'."""

    name: str
    vr: int
    kind: str
    causality: str
    variability: str
    initial: str | None = None
    start: float | int | bool | None = None
    unit: str | None = None
    description: str = ""
    depends_on: tuple[str, ...] = ()  # direct (output) dependencies on inputs
    initial_depends_on: tuple[str, ...] = ()  # dependencies of initial unknowns


# Value references are shared by both FMI versions (they match msd_model.h).
# FMI 3.0 additionally has the independent variable `time` with VR 0.
MSD_VARIABLES: tuple[Var, ...] = (
    Var(
        "F",
        1,
        "real",
        "input",
        "continuous",
        start=0.0,
        unit="N",
        description="external force (held constant over a communication step)",
    ),
    Var("x", 2, "real", "output", "continuous", unit="m", description="position", initial_depends_on=("x0",)),
    Var(
        "v", 3, "real", "output", "continuous", unit="m/s", description="velocity", initial_depends_on=("v0",)
    ),
    Var(
        "a",
        4,
        "real",
        "output",
        "continuous",
        unit="m/s2",
        description="acceleration (F - k x - c v)/m, direct feedthrough from F",
        depends_on=("F",),
        initial_depends_on=("F", "m", "k", "c", "x0", "v0"),
    ),
    Var("m", 5, "real", "parameter", "tunable", "exact", 1.0, "kg", "mass (> 0)"),
    Var("k", 6, "real", "parameter", "tunable", "exact", 1.0, "N/m", "spring stiffness"),
    Var("c", 7, "real", "parameter", "tunable", "exact", 0.1, "N.s/m", "damping coefficient"),
    Var("x0", 8, "real", "parameter", "fixed", "exact", 1.0, "m", "initial position"),
    Var("v0", 9, "real", "parameter", "fixed", "exact", 0.0, "m/s", "initial velocity"),
    Var(
        "fail_at",
        10,
        "real",
        "parameter",
        "fixed",
        "exact",
        -1.0,
        "s",
        "doStep returns Error once the step end reaches this time (< 0: never)",
    ),
    Var(
        "nan_at",
        11,
        "real",
        "parameter",
        "fixed",
        "exact",
        -1.0,
        "s",
        "output x is NaN from this time on (< 0: never)",
    ),
    Var(
        "warn_at",
        12,
        "real",
        "parameter",
        "fixed",
        "exact",
        -1.0,
        "s",
        "the first doStep reaching this time returns Warning (< 0: never)",
    ),
    Var("steps", 13, "int", "output", "discrete", description="number of successful doStep calls"),
    Var("moving", 14, "bool", "output", "discrete", description="|v| > 1e-3", initial_depends_on=("v0",)),
)

MSD_VALUE_REFERENCES: dict[str, int] = {v.name: v.vr for v in MSD_VARIABLES}

_UNITS = {  # name -> SI base-unit exponents
    "N": {"kg": 1, "m": 1, "s": -2},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "s": {"s": 1},
}

_LOG_CATEGORIES = {
    "logStatusWarning": "messages with status Warning",
    "logStatusError": "messages with status Error",
}


@dataclass(frozen=True)
class _Spec:
    model_identifier: str
    token: str
    source: str
    platform: str


_SPECS = {
    2: _Spec("MassSpringDamper", "{3c6b2a9e-5f1d-4e7a-9b0c-2d8e4f6a1b20}", "msd2.c", "linux64"),
    3: _Spec("MassSpringDamper3", "{3c6b2a9e-5f1d-4e7a-9b0c-2d8e4f6a1b30}", "msd3.c", "x86_64-linux"),
}


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(float(value)) if isinstance(value, float) else str(value)


def _model_description(fmi_version: int) -> bytes:
    """Generate modelDescription.xml for FMI 2.0 or 3.0 from MSD_VARIABLES."""
    spec = _SPECS[fmi_version]
    fmi3 = fmi_version == 3
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0" if fmi3 else "2.0",
            "modelName": spec.model_identifier,
            ("instantiationToken" if fmi3 else "guid"): spec.token,
            "description": "Mass-spring-damper m x'' = -k x - c x' + F (cosim test FMU)",
            "generationTool": "cosim.testing.cfmu",
            "variableNamingConvention": "structured",
        },
    )
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": spec.model_identifier,
            "canHandleVariableCommunicationStepSize": "true",
            ("canGetAndSetFMUState" if fmi3 else "canGetAndSetFMUstate"): "true",
            ("canSerializeFMUState" if fmi3 else "canSerializeFMUstate"): "true",
            **({} if fmi3 else {"canNotUseMemoryManagementFunctions": "true"}),
        },
    )
    units = ET.SubElement(root, "UnitDefinitions")
    for name, exponents in _UNITS.items():
        unit = ET.SubElement(units, "Unit", {"name": name})
        ET.SubElement(unit, "BaseUnit", {k: str(e) for k, e in exponents.items()})
    cats = ET.SubElement(root, "LogCategories")
    for name, text in _LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", {"name": name, "description": text})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "stopTime": "10.0", "stepSize": "0.01"})

    index = add_variables(root, MSD_VARIABLES, fmi3)
    assert all(index[v.name] == v.vr for v in MSD_VARIABLES)  # FMI2: index == VR, keep it so
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def add_variables(root: ET.Element, variables, fmi3: bool) -> dict[str, int]:
    """ModelVariables (FMI 3: after the independent ``time``, VR 0) and ModelStructure with
    each output's dependencies; returns the FMI 2 1-based index of each variable."""
    mv = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(
            mv,
            "Float64",
            {
                "name": "time",
                "valueReference": "0",
                "causality": "independent",
                "variability": "continuous",
                "description": "simulation time",
            },
        )
    index = {}  # FMI 2.0 ModelStructure refers to 1-based positions
    for pos, v in enumerate(variables, start=1):
        index[v.name] = pos
        attrs = {
            "name": v.name,
            "valueReference": str(v.vr),
            "description": v.description,
            "causality": v.causality,
            "variability": v.variability,
        }
        if v.initial:
            attrs["initial"] = v.initial
        type_attrs = {}
        if v.start is not None:
            type_attrs["start"] = _fmt(v.start)
        if v.unit:
            type_attrs["unit"] = v.unit
        if fmi3:
            tag = {"real": "Float64", "int": "Int32", "bool": "Boolean"}[v.kind]
            ET.SubElement(mv, tag, {**attrs, **type_attrs})
        else:
            sv = ET.SubElement(mv, "ScalarVariable", attrs)
            ET.SubElement(sv, {"real": "Real", "int": "Integer", "bool": "Boolean"}[v.kind], type_attrs)
    vrs = {v.name: v.vr for v in variables}

    def deps(names) -> str:
        return " ".join(str(r) for r in sorted((vrs if fmi3 else index)[n] for n in names))

    outputs = [v for v in variables if v.causality == "output"]
    ms = ET.SubElement(root, "ModelStructure")
    if fmi3:
        for v in outputs:
            ET.SubElement(ms, "Output", {"valueReference": str(v.vr), "dependencies": deps(v.depends_on)})
        for v in outputs:
            ET.SubElement(
                ms,
                "InitialUnknown",
                {"valueReference": str(v.vr), "dependencies": deps(v.initial_depends_on)},
            )
    else:
        outs = ET.SubElement(ms, "Outputs")
        for v in outputs:
            ET.SubElement(outs, "Unknown", {"index": str(index[v.name]), "dependencies": deps(v.depends_on)})
        inits = ET.SubElement(ms, "InitialUnknowns")
        for v in outputs:
            ET.SubElement(
                inits, "Unknown", {"index": str(index[v.name]), "dependencies": deps(v.initial_depends_on)}
            )
    return index


def fmi_headers_dir() -> Path:
    """Directory of the FMI 1/2/3 C headers that ship inside the fmpy wheel."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compile_library(source: Path, lib: Path, flags, includes=(), defines=None, libs=("-lm",)) -> None:
    """``$CC`` (default gcc) ``-shared -fPIC`` a test FMU's C source against fmpy's FMI headers
    and the shared stubs of this folder (``fmi2_unsupported.h``, ``fmi3_unsupported.h``); a
    RuntimeError with the command and the compiler's messages when it fails."""
    cc = shutil.which(os.environ.get("CC", "gcc"))
    if cc is None:
        raise RuntimeError("building the C test FMUs needs gcc (or $CC) on PATH")
    cmd = [
        cc,
        "-shared",
        "-fPIC",
        *flags,
        f"-I{fmi_headers_dir()}",
        f"-I{Path(__file__).parent}",
        *(f"-I{d}" for d in includes),
        *(f'-D{k}="{v}"' for k, v in (defines or {}).items()),
        str(source),
        "-o",
        str(lib),
        *libs,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {Path(source).name} failed:\n{' '.join(cmd)}\n{proc.stderr}")


def pack_fmu(fmu: Path, tmp: Path, files: dict[str, str | bytes | Path]) -> Path:
    """Zip ``files`` (archive name -> bytes, or a file to copy) into ``fmu``, atomically: the
    archive is written in ``tmp`` and renamed, so a concurrent reader never sees half of it."""
    part = Path(tmp) / fmu.name
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
        for arcname, content in files.items():
            if isinstance(content, Path):
                zf.write(content, arcname)
            else:
                zf.writestr(arcname, content)
    os.replace(part, fmu)
    return fmu


def _is_fresh(target: Path, sources) -> bool:
    return target.exists() and target.stat().st_mtime > max(Path(s).stat().st_mtime for s in sources)


def build_msd_fmu(fmi_version: int, out_dir: str | Path) -> Path:
    """Compile and pack the mass-spring-damper FMU; return the ``.fmu`` path.

    ``fmi_version`` is 2 (``MassSpringDamper.fmu``) or 3 (``MassSpringDamper3.fmu``).
    The result is cached: nothing is rebuilt if the .fmu in ``out_dir`` is newer
    than the C sources and this file.  The .fmu appears atomically, so
    concurrent builders (e.g. pytest-xdist workers) never see a half-written zip.
    """
    if fmi_version not in _SPECS:
        raise ValueError(f"fmi_version must be 2 or 3, not {fmi_version!r}")
    spec = _SPECS[fmi_version]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{spec.model_identifier}.fmu"
    sources = [MSD_DIR / spec.source, MSD_DIR / "msd_model.h", STUBS[fmi_version], Path(__file__)]
    if _is_fresh(fmu, sources):
        return fmu

    define = "MSD_TOKEN" if fmi_version == 3 else "MSD_GUID"
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        lib = Path(tmp) / f"{spec.model_identifier}.so"
        compile_library(
            MSD_DIR / spec.source,
            lib,
            ("-O2", "-Wall", "-Wextra", "-fvisibility=hidden"),
            includes=[MSD_DIR],
            defines={define: spec.token},
        )
        return pack_fmu(
            fmu,
            Path(tmp),
            {
                "modelDescription.xml": _model_description(fmi_version),
                f"binaries/{spec.platform}/{lib.name}": lib,
            },
        )


def msd_exact(
    t: np.ndarray,
    *,
    m: float = 1.0,
    k: float = 1.0,
    c: float = 0.1,
    x0: float = 1.0,
    v0: float = 0.0,
    F: float = 0.0,
) -> np.ndarray:
    """Exact ``[x, v]`` at times ``t`` (array, shape (len(t), 2)) for constant ``F``.

    Independent of the C code (uses scipy's Pade ``expm``), for checking the
    FMU and coupled simulations that contain it.
    """
    from scipy.linalg import expm

    A = np.array([[0.0, 1.0, 0.0], [-k / m, -c / m, F / m], [0.0, 0.0, 0.0]])
    z0 = np.array([x0, v0, 1.0])
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return np.array([(expm(A * ti) @ z0)[:2] for ti in t])
