"""Fixtures and helpers of the native (MuJoCo) plant tests, imported by tests/door/test_native_*.py
(tests/ is not a package; pytest puts this folder on sys.path)."""
from __future__ import annotations

import pathlib

import pytest

from cosim.door.native.build import build_native_fmus

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def native_fmus():
    """fmus/DoorRobotNative.fmu and DoorRobotNative3.fmu, built when missing or stale."""
    fmu2, fmu3 = build_native_fmus(REPO / "fmus")
    return {"fmi2": fmu2, "fmi3": fmu3}


@pytest.fixture(scope="session")
def native_unzipped(native_fmus, tmp_path_factory):
    from fmpy import extract
    return pathlib.Path(extract(str(native_fmus["fmi2"]), str(tmp_path_factory.mktemp("doorrobotnative"))))
