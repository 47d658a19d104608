"""Build the right adapter for a scenario's component entry."""

from __future__ import annotations

from ..scenario import ComponentSpec, LoadedScenario
from .base import Component
from .fmu import FmuComponent
from .python import PythonComponent


def build_component(name: str, spec: ComponentSpec, loaded: LoadedScenario) -> Component:
    where = f"{loaded.path}: components.{name}"
    if spec.fmu is not None:
        return FmuComponent(name, loaded.resolve(spec.fmu), spec.parameters, spec.every, where)
    return PythonComponent(name, spec.python, loaded.folder, spec.parameters, spec.every, where)
