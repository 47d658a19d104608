"""Build the native (MuJoCo, C) door-and-robot plant FMUs: ``DoorRobotNative.fmu`` (FMI 2.0
co-simulation) and ``DoorRobotNative3.fmu`` (FMI 3.0), from one C core (``src/dr_core.c``) and two
thin entry files (``src/dr_fmi2.c``, ``src/dr_fmi3.c``).

``build_native_fmus(out_dir="fmus", force=False)`` rebuilds an FMU only when it is missing or older
than its sources. Build-time needs: gcc (or ``$CC``), the ``mujoco`` wheel (pinned in
pyproject.toml; it ships ``libmujoco.so.X`` and ``include/mujoco``), fmpy's FMI headers. The FMU
carries ``binaries/<platform>/DoorRobotNative(3).so`` linked against the bundled
``libmujoco.so.X`` beside it (rpath ``$ORIGIN``), the MJCF files in ``resources/`` and nothing of
Python.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile

from ..units import UNIT_DEFS
from . import mjcf, variables

HERE = pathlib.Path(__file__).resolve().parent
SRC = HERE / "src"
FMUS = {
    2: ("DoorRobotNative", "dr_fmi2.c", "linux64", "{6f0d2c4e-9a1b-4c3d-8e5f-7a6b5c4d3e21}"),
    3: ("DoorRobotNative3", "dr_fmi3.c", "x86_64-linux", "{6f0d2c4e-9a1b-4c3d-8e5f-7a6b5c4d3e31}"),
}
DESCRIPTION = (
    "Differential-drive mobile manipulator (5-DOF arm) opening a latched door with a sprung "
    "lever handle; MuJoCo 3 multibody dynamics with contact (native C, no Python at run time)"
)


def mujoco_dist() -> tuple[pathlib.Path, pathlib.Path, str]:
    """(include dir, libmujoco.so.X path, version) of the installed mujoco wheel."""
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - dependency of the project
        raise RuntimeError(
            "building the native plant needs the 'mujoco' package (pip install mujoco)"
        ) from exc
    root = pathlib.Path(mujoco.__file__).resolve().parent
    libs = sorted(root.glob("libmujoco.so.*"))
    inc = root / "include"
    if not libs or not (inc / "mujoco" / "mujoco.h").exists():
        raise RuntimeError(
            f"mujoco {mujoco.__version__} at {root} ships no libmujoco.so.* + include/mujoco "
            "(use the version pinned in pyproject.toml)"
        )
    return inc, libs[0], mujoco.__version__


def sources() -> list[pathlib.Path]:
    files = sorted(SRC.glob("*.c")) + sorted(SRC.glob("*.h"))
    files += [
        HERE / "mjcf.py",
        HERE / "variables.py",
        pathlib.Path(__file__).resolve(),
        HERE.parent / "plant.py",
        HERE.parent / "units.py",
    ]
    files += sorted((HERE.parent / "urdf").glob("*.urdf"))
    return files


def is_stale(fmu: pathlib.Path) -> bool:
    if not fmu.exists():
        return True
    t = fmu.stat().st_mtime
    return any(src.stat().st_mtime > t for src in sources())


def _header() -> str:
    g = mjcf.GEOMETRY_DEFAULTS
    extra = [
        f"#define DR_WHEEL_RADIUS {g['wheel_radius']!r}",
        f"#define DR_TRACK_WIDTH {g['track_width']!r}",
        f"#define DR_FINGER_OPEN {mjcf.FINGER_OPEN!r}",
        f"#define DR_LEVER_RADIUS {mjcf.LEVER_RADIUS!r}",
    ]
    h = variables.c_header()
    return h.replace("#define DR_NVARS", "\n".join(extra) + "\n#define DR_NVARS", 1)


def _fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else str(v)


def model_description(fmi_version: int, mujoco_version: str) -> bytes:
    ident, _, _, token = FMUS[fmi_version]
    fmi3 = fmi_version == 3
    vs = variables.variables()
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "3.0" if fmi3 else "2.0",
            "modelName": "DoorRobotNative",
            ("instantiationToken" if fmi3 else "guid"): token,
            "description": DESCRIPTION,
            "generationTool": f"cosim.door.native (MuJoCo {mujoco_version})",
            "variableNamingConvention": "structured",
        },
    )
    _md_header(root, ident, fmi3, vs)
    mv = ET.SubElement(root, "ModelVariables")
    if fmi3:
        ET.SubElement(
            mv,
            "Float64",
            name="time",
            valueReference=str(len(vs)),
            causality="independent",
            variability="continuous",
            description="simulation time",
        )
    index = {}
    for pos, v in enumerate(vs, start=1):
        index[v.name] = pos
        _md_variable(mv, v, fmi3)
    _md_structure(root, vs, index, fmi3)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _md_header(root: ET.Element, ident: str, fmi3: bool, vs: list[variables.Var]) -> None:
    """The description's elements before ModelVariables: CoSimulation, UnitDefinitions,
    LogCategories, DefaultExperiment."""
    ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": ident,
            "canHandleVariableCommunicationStepSize": "true",
            **({"canNotUseMemoryManagementFunctions": "true"} if not fmi3 else {}),
            **({"hasEventMode": "false"} if fmi3 else {}),
        },
    )
    used = sorted({v.unit for v in vs if v.unit})
    ud = ET.SubElement(root, "UnitDefinitions")
    for u in used:
        ue = ET.SubElement(ud, "Unit", name=u)
        ET.SubElement(ue, "BaseUnit", {k: str(e) for k, e in UNIT_DEFS[u].items()})
    cats = ET.SubElement(root, "LogCategories")
    for name, text in (
        ("logEvents", "grasp, latch and contact events"),
        ("logStatusWarning", "warnings"),
        ("logStatusError", "errors"),
    ):
        ET.SubElement(cats, "Category", name=name, description=text)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="10.0", stepSize="0.001")


def _md_variable(mv: ET.Element, v: variables.Var, fmi3: bool) -> None:
    """One variable (``variables.Var``) in ModelVariables."""
    a = {
        "name": v.name,
        "valueReference": str(v.vr),
        "description": v.description,
        "causality": v.causality,
        "variability": v.variability,
    }
    if v.causality == "parameter":
        a["initial"] = "exact"
    elif v.causality == "output":
        a["initial"] = "calculated"
    t = {}
    if v.start is not None:
        t["start"] = _fmt(v.start)
    if v.unit and v.kind == "real":
        t["unit"] = v.unit
    if fmi3:
        tag = {"real": "Float64", "bool": "Boolean", "str": "String", "int": "Int32"}[v.kind]
        if tag == "String":
            el = ET.SubElement(mv, tag, a)
            ET.SubElement(el, "Start", value=str(v.start))
        else:
            ET.SubElement(mv, tag, {**a, **t})
    else:
        sv = ET.SubElement(mv, "ScalarVariable", a)
        ET.SubElement(sv, {"real": "Real", "bool": "Boolean", "str": "String", "int": "Integer"}[v.kind], t)


def _md_structure(root: ET.Element, vs: list[variables.Var], index: dict[str, int], fmi3: bool) -> None:
    """ModelStructure: every output is an output and an initial unknown (``index``: FMI 2's
    1-based position of each variable)."""
    ms = ET.SubElement(root, "ModelStructure")
    outs = [v for v in vs if v.causality == "output"]
    if fmi3:
        for v in outs:
            ET.SubElement(ms, "Output", valueReference=str(v.vr))
        for v in outs:
            ET.SubElement(ms, "InitialUnknown", valueReference=str(v.vr))
    else:
        o = ET.SubElement(ms, "Outputs")
        for v in outs:
            ET.SubElement(o, "Unknown", index=str(index[v.name]))
        iu = ET.SubElement(ms, "InitialUnknowns")
        for v in outs:
            ET.SubElement(iu, "Unknown", index=str(index[v.name]))


def _compile(fmi_version: int, tmp: pathlib.Path) -> pathlib.Path:
    from cosim.testing.cfmu import fmi_headers_dir

    ident, entry, _, token = FMUS[fmi_version]
    inc, lib, _ = mujoco_dist()
    cc = shutil.which(os.environ.get("CC", "gcc"))
    if cc is None:
        raise RuntimeError("building the native plant FMU needs gcc (or $CC) on PATH")
    gen = tmp / "gen"
    gen.mkdir(exist_ok=True)
    (gen / "dr_vars.h").write_text(_header())
    libdir = tmp / "lib"
    libdir.mkdir(exist_ok=True)
    shutil.copy2(lib, libdir / lib.name)
    out = tmp / f"{ident}.so"
    define = "DR_TOKEN" if fmi_version == 3 else "DR_GUID"
    cmd = [
        cc,
        "-shared",
        "-fPIC",
        "-O2",
        "-Wall",
        "-fvisibility=hidden",
        "-std=gnu11",
        f"-I{fmi_headers_dir()}",
        f"-I{inc}",
        f"-I{gen}",
        f"-I{SRC}",
        f'-D{define}="{token}"',
        str(SRC / "dr_core.c"),
        str(SRC / entry),
        "-o",
        str(out),
        str(libdir / lib.name),
        "-Wl,-rpath,$ORIGIN",
        "-Wl,--no-undefined",
        "-lm",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the native plant failed:\n{' '.join(cmd)}\n{proc.stderr}")
    return out


def build_one(fmi_version: int, fmu: pathlib.Path) -> pathlib.Path:
    ident, _, platform, _ = FMUS[fmi_version]
    _, lib, version = mujoco_dist()
    with tempfile.TemporaryDirectory(prefix="doorrobot_native_") as td:
        tmp = pathlib.Path(td)
        so = _compile(fmi_version, tmp)
        res = tmp / "resources"
        mjcf.write(res)
        part = tmp / fmu.name
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", model_description(fmi_version, version))
            z.write(so, f"binaries/{platform}/{ident}.so")
            z.write(lib, f"binaries/{platform}/{lib.name}")
            for f in sorted(res.iterdir()):
                z.write(f, f"resources/{f.name}")
        tmpf = fmu.with_name(fmu.name + f".tmp{os.getpid()}")
        shutil.copy2(part, tmpf)
        os.replace(tmpf, fmu)
    return fmu


def build_native_fmus(out_dir="fmus", force: bool = False) -> list[pathlib.Path]:
    """Build ``DoorRobotNative.fmu`` (FMI 2.0) and ``DoorRobotNative3.fmu`` (FMI 3.0) into out_dir
    when missing or stale; returns both paths."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = []
    for ver in sorted(FMUS):
        if not (SRC / FMUS[ver][1]).exists():
            continue
        fmu = out_dir / f"{FMUS[ver][0]}.fmu"
        if force or is_stale(fmu):
            build_one(ver, fmu)
        result.append(fmu)
    return result


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default="fmus")
    ap.add_argument("--force", action="store_true")
    a = ap.parse_args(argv)
    for p in build_native_fmus(a.out_dir, a.force):
        print(p)


if __name__ == "__main__":
    main()
