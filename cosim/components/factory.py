"""Build the right adapter for a scenario's component entry."""

from __future__ import annotations

import os

from ..scenario import ComponentSpec, LoadedScenario
from .base import Component
from .fmu import FmuComponent
from .python import PythonComponent

#: ``cosim run --isolate``: every FMU without an explicit ``isolation:`` runs in its own process
ISOLATE_ALL = False


def build_component(name: str, spec: ComponentSpec, loaded: LoadedScenario) -> Component:
    where = f"{loaded.path}: components.{name}"
    isolation = spec.isolation or ("process" if ISOLATE_ALL else os.environ.get("COSIM_ISOLATION", "auto"))
    if spec.fmu is not None:
        comp = FmuComponent(
            name, loaded.resolve(spec.fmu), spec.parameters, spec.every, where, interface=spec.interface
        )
        # auto: FMUs that embed Python (pythonfmu) run in a host process -- their crashes are
        # segfaults, their library cannot be unloaded and leaks per instance
        if isolation == "process" or (isolation == "auto" and not comp._may_unload()):
            from .isolated import IsolatedFmu

            return IsolatedFmu(
                name, comp.path, spec.parameters, spec.every, where, timeout=spec.timeout, desc=comp
            )
        return comp
    assert spec.python is not None  # the schema demands exactly one of fmu / python
    return PythonComponent(name, spec.python, loaded.folder, spec.parameters, spec.every, where)
