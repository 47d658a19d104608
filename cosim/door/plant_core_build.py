"""Compile the plant's native core (``plant_core.cpp`` -> ``libplant_core.so``) against the Pinocchio
of the installed ``pin`` wheel.

``compile_core()`` returns the library's path, or None (with one log line saying why) when the
compiler, the headers or the libraries are missing or the compile fails: the plant then runs its
Python path. The result is cached by a hash of the source, the flags, the compiler and the
Pinocchio version (``$XDG_CACHE_HOME/cosim/plant_core/`` or ``~/.cache/cosim/plant_core/``), so
one build of the FMUs compiles at most once (~30 s) and later builds reuse it.

Headers and libraries come from the cmeel prefix the wheels install: Pinocchio and Boost (``pin``,
``cmeel-boost``), Eigen (``cmeel-eigen``).
"""

from __future__ import annotations

import hashlib
import logging
import os
import pathlib
import shutil
import subprocess
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
SOURCE = HERE / "plant_core.cpp"
LIB_NAME = "libplant_core.so"
# Boost.MPL / Fusion limits as Pinocchio's own build sets them (its headers need them), and the
# explicit template instantiations of libpinocchio_default (shorter compile)
DEFINES = (
    "-DNDEBUG",
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
)
FLAGS = ("-O2", "-shared", "-fPIC", "-std=c++17")  # no -march: the same rounding on every x86-64

log = logging.getLogger(__name__)


def cmeel_prefix() -> pathlib.Path:
    """The prefix holding ``include/pinocchio`` and ``lib/libpinocchio_default.so``."""
    import pinocchio

    # .../cmeel.prefix/lib/python3.X/site-packages/pinocchio/__init__.py
    for parent in pathlib.Path(pinocchio.__file__).resolve().parents:
        if (parent / "include" / "pinocchio").is_dir() and (parent / "lib").is_dir():
            return parent
    raise FileNotFoundError(f"no include/pinocchio above {pinocchio.__file__} (not a cmeel wheel?)")


def pinocchio_version() -> str:
    import pinocchio

    return str(pinocchio.__version__)


def _compiler() -> str | None:
    return os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++")


def _command(cxx: str, prefix: pathlib.Path, src: pathlib.Path, out: pathlib.Path) -> list[str]:
    inc, lib = prefix / "include", prefix / "lib"
    return [
        cxx,
        *FLAGS,
        *DEFINES,
        f"-I{inc}",
        f"-I{inc / 'eigen3'}",
        str(src),
        "-o",
        str(out),
        f"-L{lib}",
        "-lpinocchio_default",
        "-lboost_serialization",
        f"-Wl,-rpath,{lib}",
    ]


def cache_dir() -> pathlib.Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(root) / "cosim" / "plant_core"


def compile_core(cache: pathlib.Path | None = None) -> pathlib.Path | None:
    """Path of the compiled core (cached), or None when it cannot be built (logged)."""
    cxx = _compiler()
    if cxx is None:
        log.warning("plant core: no C++ compiler (g++, c++ or $CXX); the plant FMUs use the Python path")
        return None
    try:
        prefix = cmeel_prefix()
        version = pinocchio_version()
    except (ImportError, FileNotFoundError) as exc:
        log.warning("plant core: Pinocchio headers not found (%s); the plant FMUs use the Python path", exc)
        return None
    if not (prefix / "include" / "eigen3" / "Eigen").is_dir():
        log.warning("plant core: no Eigen headers in %s (install cmeel-eigen); Python path", prefix)
        return None
    key = hashlib.sha256()
    key.update(SOURCE.read_bytes())
    key.update(repr((FLAGS, DEFINES, cxx, version, str(prefix))).encode())
    dest = (cache or cache_dir()) / key.hexdigest()[:16] / LIB_NAME
    if dest.exists():
        return dest
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="plant_core_", dir=dest.parent) as td:
        tmp = pathlib.Path(td) / LIB_NAME
        cmd = _command(cxx, prefix, SOURCE, tmp)
        log.info("plant core: compiling %s (once per source version, ~30-80 s)", dest)
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            tail = "\n".join(res.stderr.strip().splitlines()[-20:])
            log.warning("plant core: compile failed (the plant FMUs use the Python path):\n%s", tail)
            return None
        os.replace(tmp, dest)  # atomic: parallel builds never see half a library
    return dest
