"""Build the door-and-robot plant FMUs: ``DoorRobot.fmu`` (FMI 2.0) and ``DoorRobot3.fmu`` (FMI 3.0).

``build_door_fmus(out_dir="fmus", force=False)`` rebuilds an FMU only when it is missing or older
than any of its sources (the wrappers, ``MODEL_FILES``, the URDFs, this file). The model and the
wrappers' shared part (``fmu_common.py``) travel inside each FMU as the package ``doorrobot_model``
in ``resources/`` so the FMU never imports ``cosim``; the host Python needs numpy, scipy and
pinocchio (``pin``). The plant's native core (``libplant_core.so``, ``plant_core_build``) is
compiled once per build (cached by source hash) and shipped in the same package; without a
compiler or headers the FMUs are built without it and run the plant's Python path.
"""

from __future__ import annotations

import importlib
import os
import pathlib
import shutil
import sys
import tempfile

from cosim.builders import produces

HERE = pathlib.Path(__file__).resolve().parent
MODEL_FILES = (
    "plant.py",
    "plant_core.py",
    "robot.py",
    "fmu_common.py",
    "units.py",
)  # copied into doorrobot_model/
FMUS = (("DoorRobot.fmu", "plant_fmu.py", "pythonfmu"), ("DoorRobot3.fmu", "plant_fmu3.py", "pythonfmu3"))


def sources() -> list[pathlib.Path]:
    """Every file whose change makes the FMUs stale."""
    files = [HERE / f for f in MODEL_FILES] + [
        HERE / "plant_fmu.py",
        HERE / "plant_fmu3.py",
        HERE / "plant_core.cpp",
        HERE / "plant_core_build.py",
        pathlib.Path(__file__).resolve(),
    ]
    files += sorted((HERE / "urdf").glob("*.urdf"))
    return files


def is_stale(fmu: pathlib.Path) -> bool:
    if not fmu.exists():
        return True
    t = fmu.stat().st_mtime
    return any(src.stat().st_mtime > t for src in sources())


def _stage(tmp: pathlib.Path, script: str, core: pathlib.Path | None) -> pathlib.Path:
    pkg = tmp / "doorrobot_model"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        '"""Door-and-robot plant model (copied from cosim.door at FMU build time)."""\n'
    )
    for f in MODEL_FILES:
        shutil.copy2(HERE / f, pkg / f)
    shutil.copytree(HERE / "urdf", pkg / "urdf", ignore=shutil.ignore_patterns("READY"))
    if core is not None:
        shutil.copy2(core, pkg / core.name)  # loaded by doorrobot_model.plant_core
    shutil.copy2(HERE / script, tmp / script)
    return pkg


def _build_one(fmu: pathlib.Path, script: str, tool: str, core: pathlib.Path | None) -> pathlib.Path:
    builder_mod = importlib.import_module(f"{tool}.builder")
    with tempfile.TemporaryDirectory(prefix="doorrobot_build_") as td:
        tmp = pathlib.Path(td)
        pkg = _stage(tmp, script, core)
        saved_modules = {
            k: v
            for k, v in sys.modules.items()
            if k == "doorrobot_model" or k.startswith("doorrobot_model.") or k == pathlib.Path(script).stem
        }
        for k in saved_modules:
            del sys.modules[k]
        saved_path = list(sys.path)
        try:
            sys.path.insert(0, str(tmp))
            out = builder_mod.FmuBuilder.build_FMU(tmp / script, dest=tmp / "out", project_files=[pkg])
            out = pathlib.Path(out)
            if out.is_dir():
                out = next(out.glob("*.fmu"))
            shutil.move(str(out), str(fmu))
        finally:
            sys.path[:] = saved_path
            for k in [
                k
                for k in sys.modules
                if k == "doorrobot_model"
                or k.startswith("doorrobot_model.")
                or k == pathlib.Path(script).stem
            ]:
                del sys.modules[k]
            sys.modules.update(saved_modules)
    return fmu


def _patch_fmi2_description(fmu: pathlib.Path) -> None:
    """pythonfmu 0.7 writes no ModelStructure/InitialUnknowns and no units: add both.

    Every output is calculated during initialisation (from the parameters), so all of them are
    initial unknowns; units come from the ``[unit]`` prefix of each description."""
    import re
    import xml.etree.ElementTree as ET
    import zipfile

    from .fmu_common import UNIT_DEFS  # the table the FMI 3 wrapper declares its units from

    with zipfile.ZipFile(fmu) as z:
        items = {n: z.read(n) for n in z.namelist()}
    root = ET.fromstring(items["modelDescription.xml"])
    variables, cs, ms = root.find("ModelVariables"), root.find("CoSimulation"), root.find("ModelStructure")
    # elements every FMI 2 co-simulation description has (pythonfmu writes them)
    assert variables is not None and cs is not None and ms is not None
    used = []
    for sv in variables:
        m = re.match(r"\[([^\]]+)\] ", sv.get("description", ""))
        real = sv.find("Real")
        if m and real is not None and m.group(1) in UNIT_DEFS:
            real.set("unit", m.group(1))
            if m.group(1) not in used:
                used.append(m.group(1))
    if used and root.find("UnitDefinitions") is None:
        ud = ET.Element("UnitDefinitions")
        for u in used:
            ue = ET.SubElement(ud, "Unit", name=u)
            ET.SubElement(ue, "BaseUnit", {k: str(v) for k, v in UNIT_DEFS[u].items()})
        pos = list(root).index(cs) + 1
        root.insert(pos, ud)
    outs = ms.find("Outputs")
    if outs is not None and ms.find("InitialUnknowns") is None:
        iu = ET.SubElement(ms, "InitialUnknowns")
        for u in outs:
            ET.SubElement(iu, "Unknown", index=u.attrib["index"])  # required on every Unknown
    items["modelDescription.xml"] = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    tmp = fmu.with_suffix(".patch")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for n, data in items.items():
            z.writestr(n, data)
    os.replace(tmp, fmu)


@produces(
    *(name for name, _, _ in FMUS),
    "ThirdPartyDoorRobot.fmu",
    "DoorRobotNative.fmu",
    "DoorRobotNative3.fmu",
)
def build_door_fmus(out_dir: str | pathlib.Path = "fmus", force: bool = False) -> list[pathlib.Path]:
    """Build ``DoorRobot.fmu`` and ``DoorRobot3.fmu`` into out_dir when missing or stale (and the
    native ``DoorRobotNative.fmu`` / ``DoorRobotNative3.fmu``, see ``cosim.door.native.build``,
    and the renamed ``ThirdPartyDoorRobot.fmu`` of scenarios/swap_plant.yaml).

    The door application's one FMU builder (entry point ``door`` in the group
    ``cosim.fmu_builders``; ``produces`` lists the files it writes).
    Returns the paths of both FMUs (built or already up to date)."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    result = []
    core: pathlib.Path | None = None  # compiled on the first FMU that needs building (None: failed)
    compiled = False
    for name, script, tool in FMUS:
        fmu = out_dir / name
        if force or is_stale(fmu):
            if not compiled:
                from .plant_core_build import compile_core

                core, compiled = compile_core(), True
            tmp_fmu = out_dir / (name + f".tmp{os.getpid()}.fmu")
            _build_one(tmp_fmu, script, tool, core)
            if tool == "pythonfmu":
                _patch_fmi2_description(tmp_fmu)
            os.replace(tmp_fmu, fmu)  # atomic: a half-written FMU is never seen under its name
        result.append(fmu)
    from .thirdparty import build_thirdparty_plant  # scenarios/swap_plant.yaml's renamed plant

    build_thirdparty_plant(result[0], out_dir / "ThirdPartyDoorRobot.fmu")
    # the native (MuJoCo, C) plant, DoorRobotNative(3).fmu: built beside them, not in the result
    # (callers unpack the two pythonfmu FMUs); cosim.door.native.build.build_native_fmus returns it
    from .native.build import build_native_fmus

    build_native_fmus(out_dir, force)
    return result


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default="fmus")
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    for p in build_door_fmus(args.out_dir, args.force):
        print(p)


if __name__ == "__main__":
    main()
