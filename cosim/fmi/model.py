"""The FMU model: what every FMU adapter (co-simulation, Model Exchange, isolated) knows of its file.

:class:`FmuModel` is one FMU file as cosim runs it: its model description (read once per
file version by :func:`cosim.fmi.description.read_description`, the one cached reader), the
interface checks, the FMI version's calls (:mod:`cosim.fmi.calls`), its metadata and its
extraction (:mod:`cosim.fmi.cache`: once per file and simultaneous instance).

:class:`FmuPorts` is one component's view of that model: its ports (which port aliases may
rename in place), the settable variables with the values they hold before the run, and the
resolution of scenario names (``k``, ``q[2]``) and values against them, with a "did you mean"
hint for an unknown name. The adapters share it instead of deriving it each on its own.

Layer: imports only the base layer (errors, ports, checks) and ``cosim.fmi``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cosim.checks import value_problem
from cosim.errors import ScenarioError
from cosim.fmi import cache
from cosim.fmi.calls import FmiCalls, calls_for
from cosim.fmi.description import (
    closest,
    fmu_interface,
    fmu_metadata,
    output_dependencies,
    peek_description,
    read_description,
)
from cosim.ports import BINARY, BOOLEAN, INTEGER, REAL, STRING, Port, coerce_value, split_element

_DEFAULTS = {REAL: 0.0, INTEGER: 0, BOOLEAN: False, STRING: "", BINARY: b""}


class FmuModel:
    """One FMU file: description, FMI calls, metadata, extraction (no library loaded)."""

    def __init__(self, path: Path, md: Any, interface: str):
        self.path = Path(path).resolve()
        self.md = md
        #: "co-simulation" or "model-exchange": the interface the adapter drives
        self.interface = interface
        self.calls: FmiCalls = calls_for(md.fmiVersion)
        self.fmi3 = self.calls.fmi3

    @classmethod
    def co_simulation(cls, path: Path, where: str, interface: str | None = None) -> FmuModel:
        """A co-simulation FMU that can run here (ScenarioError naming what is wrong)."""
        path = Path(path).resolve()
        return cls(path, read_description(path, where, interface), "co-simulation")

    @classmethod
    def model_exchange(cls, path: Path, where: str) -> FmuModel:
        """An FMU run through its Model Exchange interface."""
        path = Path(path).resolve()
        md = peek_description(path)
        if md is None:
            read_description(path, where, runnable=False)  # says why it cannot be read
            raise ScenarioError(f"cannot read the model description of {path}", where=where)
        if md.modelExchange is None:
            raise ScenarioError(f"{path} has no Model Exchange interface", where=where)
        return cls(path, md, "model-exchange")

    @property
    def model_identifier(self) -> str:
        """The shared library's name, of the interface driven."""
        kind = self.md.modelExchange if self.interface == "model-exchange" else self.md.coSimulation
        return kind.modelIdentifier

    def instance_kwargs(self, unzipdir: str, instance_name: str) -> dict:
        """The keyword arguments of fmpy's instance wrappers (``calls.slave`` / ``calls.model``)."""
        return dict(
            guid=self.md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=self.model_identifier,
            instanceName=instance_name,
        )

    def extract(self, owner) -> str:
        """A folder with the FMU extracted, held by ``owner`` while ``owner.fmu`` is set."""
        return cache.extract(self.path, owner)

    @property
    def python_hosted(self) -> bool:
        """An FMU that embeds a Python interpreter (pythonfmu, pythonfmu3)."""
        return "pythonfmu" in (self.md.generationTool or "").lower()

    @property
    def may_unload(self) -> bool:
        """FMUs that embed Python stay loaded: unloading their library leaves Python objects
        pointing into freed code, which can crash the host at exit. The cost is one loaded
        library per instance for the life of the process."""
        return not self.python_hosted

    def metadata(self, name: str) -> dict:
        """What run.json records of the component (the adapters add their own keys)."""
        return fmu_metadata(name, self.path, self.md)

    def ports(self, where: str) -> FmuPorts:
        """A fresh view of the ports for one component (its own dicts: aliases rename them)."""
        return FmuPorts(self, where)


class FmuPorts:
    """One component's ports, settable variables and their current values."""

    def __init__(self, model: FmuModel, where: str):
        iface = fmu_interface(model.md)
        self.model_name = model.md.modelName
        self.where = where
        self.inputs, self.outputs, self.parameters = iface.inputs, iface.outputs, iface.parameters
        #: parameters and inputs that can be set (port names; aliases add their own names)
        self.settable: dict[str, Port] = iface.settable
        self.not_carried = [f"{n.name} ({n.type}, {n.causality}): {n.reason}" for n in iface.not_carried]
        self.not_carried_by_name = {n.name: line for n, line in zip(iface.not_carried, self.not_carried)}
        #: port name -> the typed value of every element, before the run (start, then parameters:)
        self.current: dict[str, list] = {
            n: [(_DEFAULTS[p.dtype] if v is None else v) for v in (p.start or [None] * p.size)]
            for n, p in self.settable.items()
        }
        self.dependencies = output_dependencies(model.md, self.inputs, self.outputs)

    def feedthrough(self) -> dict[str, tuple[set[str], bool]]:
        """From the model description's ModelStructure (an output it omits may depend on all)."""
        return {name: self.dependencies.get(name, (set(self.inputs), False)) for name in self.outputs}

    def resolve(self, key: str, value, where: str, label: str = "") -> tuple[Port, list]:
        """``key`` (a port, or one element ``q[2]`` of one) and a scenario value -> (port, values
        of the whole port, typed). Raises KeyError for an unknown key, ScenarioError for a bad value."""
        port, index = self.settable.get(key), None
        if port is None:
            base, index = split_element(key)
            port = self.settable.get(base) if index is not None else None
            if port is None or index is None or not (1 <= index <= port.size):
                raise KeyError(key)
        whole = index is None
        flat = value
        if isinstance(value, (list, tuple)) and any(isinstance(v, (list, tuple)) for v in value):
            flat = np.asarray(value, dtype=object).ravel().tolist()  # a 2-D array, row-major
        problem = value_problem(
            flat, port.fmi_type or port.dtype, port.size if whole else 1, port.is_array and whole
        )
        if problem:
            raise ScenarioError(f"{label or f'parameter {key!r}'}: {problem}", where=where)
        try:
            values = self._typed(port, index, value)
        except (ValueError, TypeError) as exc:
            raise ScenarioError(f"{key!r} is {port.type_name}: {exc}", where=where) from None
        return port, values

    def _typed(self, port: Port, index: int | None, value) -> list:
        """The whole port's typed values after setting element ``index`` (or all) to ``value``."""
        if index is not None:
            values = list(self.current[port.name])
            values[index - 1] = coerce_value(port.fmi_type, value)
            return values
        if isinstance(value, (list, tuple, np.ndarray)):
            flat = np.asarray(value, dtype=object).ravel().tolist()
        else:
            flat = [value] * port.size
        if len(flat) != port.size:
            raise ValueError(f"{port.name} has {port.size} elements, got {len(flat)}")
        return [coerce_value(port.fmi_type, v) for v in flat]

    def assign(self, key: str, value, where: str) -> tuple[Port, list]:
        """:meth:`resolve`, and the port holds the new values from now on."""
        port, values = self.resolve(key, value, where)
        self.current[port.name] = values
        return port, values

    def check_parameters(self, parameters: dict) -> list[tuple[Port, list]]:
        """Resolve ``parameters:`` to (port, typed values of every element) pairs; an unknown
        name is a ScenarioError listing the valid ones (and the nearest)."""
        resolved, unknown = [], []
        where = f"{self.where}.parameters"
        for key, value in parameters.items():
            try:
                resolved.append(self.assign(key, value, where))
            except KeyError:
                unknown.append(key)
        if unknown:
            valid = sorted(self.settable)
            names = ", ".join(repr(k) for k in unknown)
            hint = closest(unknown[0], valid) if len(unknown) == 1 else ""
            why = "".join(
                f"; not carried: {self.not_carried_by_name[k]}"
                for k in unknown
                if k in self.not_carried_by_name
            )
            raise ScenarioError(
                f"{self.model_name} has no parameter or input {names}{hint}{why}; "
                f"valid: {', '.join(valid) or '(none)'}",
                where=where,
            )
        return resolved

    def initial_value(self, name: str) -> list:
        """The value an input holds before the run: its ``parameters:`` value, else its start."""
        return list(self.current.get(name) or self.inputs[name].start or [])
