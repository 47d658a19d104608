"""Build the right adapter for a scenario's component entry."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

from cosim.components.aliases import alias_parameters, apply_aliases
from cosim.components.base import Component
from cosim.components.fmu import FmuComponent
from cosim.components.fmu_me import FmuMEComponent, wants_model_exchange
from cosim.components.isolated import IsolatedFmu
from cosim.components.python import PythonComponent
from cosim.errors import ScenarioError
from cosim.fmi.model import FmuModel
from cosim.scenario.schema import ComponentSpec, LoadedScenario

ISOLATION_MODES = ("none", "auto", "process")
#: the isolation of FMUs without an ``isolation:`` key (``cosim run --isolate``: "process";
#: ``run_scenario(..., isolation=)``); None: ``COSIM_ISOLATION``, else "auto"
DEFAULT_ISOLATION: str | None = None


@contextmanager
def isolation_default(mode: str | None) -> Iterator[None]:
    """Components built inside take ``mode`` when their scenario entry names no isolation."""
    global DEFAULT_ISOLATION
    if mode not in (None, *ISOLATION_MODES):
        raise ValueError(f"isolation {mode!r}: use one of {', '.join(ISOLATION_MODES)}")
    saved = DEFAULT_ISOLATION
    DEFAULT_ISOLATION = mode or saved
    try:
        yield
    finally:
        DEFAULT_ISOLATION = saved


def build_component(name: str, spec: ComponentSpec, loaded: LoadedScenario) -> Component:
    where = f"{loaded.path}: components.{name}"
    isolation = spec.isolation or DEFAULT_ISOLATION or os.environ.get("COSIM_ISOLATION", "auto")
    parameters = spec.parameters
    if spec.ports:
        parameters = alias_parameters(spec.ports, parameters)
    comp: Component
    if spec.fmu is not None:
        path = loaded.resolve(spec.fmu)
        wants_me = wants_model_exchange(path, spec.interface, where)
        if not wants_me and (spec.solver or spec.tolerance or spec.solver_step):
            raise ScenarioError(
                f"{path.name} runs as co-simulation; solver/tolerance/solver_step "
                "need interface: model-exchange",
                where=where,
            )
        if wants_me and spec.isolation == "process":
            raise ScenarioError(
                f"isolation: process is not available for Model Exchange ({path.name} is "
                "integrated by cosim's solver in this process); use interface: co-simulation "
                "if the FMU has it, or isolation: none",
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
            model = FmuModel.co_simulation(path, where, spec.interface)
            # auto: FMUs that embed Python (pythonfmu) run in a host process -- their crashes are
            # segfaults, their library cannot be unloaded and leaks per instance
            if isolation == "process" or (isolation == "auto" and not model.may_unload):
                comp = IsolatedFmu(
                    name,
                    model.path,
                    parameters,
                    spec.every,
                    where,
                    timeout=spec.timeout,
                    ports=spec.ports,
                    model=model,
                )
            else:
                comp = FmuComponent(name, path, parameters, spec.every, where, model=model)
    else:
        assert spec.python is not None  # the schema demands exactly one of fmu / python
        comp = PythonComponent(name, spec.python, loaded.folder, parameters, spec.every, where)
    if spec.ports:
        apply_aliases(comp, spec.ports, where)
    return comp
