"""Fixtures and helpers of the native (MuJoCo) plant tests, imported by tests/door/test_native_*.py
(tests/ is not a package; pytest puts this folder on sys.path)."""

from __future__ import annotations

import pathlib
from ctypes import byref

import pytest

from cosim.door.native.build import build_native_fmus

REPO = pathlib.Path(__file__).resolve().parents[2]


def _printer():
    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE

    return fmi2CallbackLoggerTYPE(printLogMessage)


_LOGGER = _printer()  # alive for the whole session


@pytest.fixture(autouse=True)
def live_fmpy_logger():
    """fmpy's native logging proxy forwards every FMU's log message to ONE process-wide Python
    logger (the last one registered with fmpy.logging.addLoggerProxy). cosim's FMU component
    registers its own callbacks, which are freed with the component, so after a cosim run an FMU
    driven through fmpy's default callbacks crashes the process at its first log message (a
    cosim/fmpy problem, cosim/components/fmu.py, not of the FMU). Point the proxy at a logger
    that lives as long as the session before each native test."""
    from fmpy.fmi2 import fmi2CallbackFunctions
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    addLoggerProxy(byref(cb))
    yield


@pytest.fixture(scope="session")
def native_fmus():
    """fmus/DoorRobotNative.fmu and DoorRobotNative3.fmu, built when missing or stale."""
    fmu2, fmu3 = build_native_fmus(REPO / "fmus")
    return {"fmi2": fmu2, "fmi3": fmu3}


@pytest.fixture(scope="session")
def native_unzipped(native_fmus, tmp_path_factory):
    from fmpy import extract

    return pathlib.Path(extract(str(native_fmus["fmi2"]), str(tmp_path_factory.mktemp("doorrobotnative"))))
