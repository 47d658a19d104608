"""Build the right adapter for a scenario's component entry."""

from __future__ import annotations

from ..scenario import ComponentSpec, LoadedScenario
from .base import Component
from .fmu import FmuComponent
from .python import PythonComponent


def build_component(name: str, spec: ComponentSpec, loaded: LoadedScenario) -> Component:
    where = f"{loaded.path}: components.{name}"
    parameters = spec.parameters
    if spec.ports:
        from ..aliases import alias_parameters

        parameters = alias_parameters(spec.ports, parameters)
    if spec.fmu is not None:
        from .fmu_me import FmuMEComponent, wants_model_exchange

        path = loaded.resolve(spec.fmu)
        wants_me = wants_model_exchange(path, spec.interface, where)
        if not wants_me and (spec.solver or spec.tolerance or spec.solver_step):
            from ..errors import ScenarioError

            raise ScenarioError(
                f"{path.name} runs as co-simulation; solver/tolerance/solver_step "
                "need interface: model-exchange",
                where=where,
            )
        if wants_me:
            comp = FmuMEComponent(
                name,
                path,
                parameters,
                spec.every,
                where,
                solver=spec.solver,
                tolerance=spec.tolerance,
                solver_step=spec.solver_step,
            )
        else:
            comp = FmuComponent(name, path, parameters, spec.every, where)
    else:
        comp = PythonComponent(name, spec.python, loaded.folder, parameters, spec.every, where)
    if spec.ports:
        from ..aliases import apply_aliases

        apply_aliases(comp, spec.ports, where)
    return comp
