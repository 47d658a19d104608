"""Build the pythonfmu Van der Pol test FMU (``VanDerPol.fmu``).

Uses pythonfmu's builder API in-process (no CLI, no cmake: the wheel ships
the prebuilt ``libpythonfmu-export`` binary).  The FMU runs the Python class
from :mod:`cosim.testing.vdp_fmu` inside whatever Python loads it.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

VDP_SCRIPT = Path(__file__).with_name("vdp_fmu.py")

# Build options passed to pythonfmu (names of FMI 2.0 CoSimulation attributes).
_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}


def build_vdp_fmu(out_dir) -> Path:
    """Build ``VanDerPol.fmu`` in ``out_dir`` and return its path.

    Cached: nothing is rebuilt if the .fmu is newer than ``vdp_fmu.py`` and
    this file.  The .fmu appears atomically (built in a temporary directory
    and renamed into place).
    """
    from pythonfmu import FmuBuilder

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / "VanDerPol.fmu"
    sources = [VDP_SCRIPT, Path(__file__)]
    if fmu.exists() and fmu.stat().st_mtime > max(s.stat().st_mtime for s in sources):
        return fmu

    # pythonfmu imports the script as a top-level module (reusing one already in
    # sys.modules, e.g. from a VanDerPol FMU loaded in this process) and leaves
    # its folder on sys.path.  Build from a private copy with a clean module
    # slot and undo both side effects afterwards.
    saved_path = list(sys.path)
    module = VDP_SCRIPT.stem
    saved_module = sys.modules.pop(module, None)
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        script = Path(shutil.copy2(VDP_SCRIPT, tmp))
        try:
            built = FmuBuilder.build_FMU(script, dest=tmp, **_OPTIONS)
        finally:
            sys.path[:] = saved_path
            sys.modules.pop(module, None)
            if saved_module is not None:
                sys.modules[module] = saved_module
        os.replace(built, fmu)
    return fmu
