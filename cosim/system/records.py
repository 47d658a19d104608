"""Records selection: every signal by name, the ones the scenario records, what is read.

Every output element and every input element has a name (``comp.port`` or ``comp.port[i]``,
``Port.element_names``) and a bus slot. ``record:`` patterns choose among them (all outputs
if it is absent); an output is read from its component after each step only if it is
connected or recorded (``Component.read_outputs``).
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field

import numpy as np

from cosim.components import Component
from cosim.errors import ScenarioError
from cosim.fmi.description import closest
from cosim.ports import FLOAT_BUS
from cosim.scenario.schema import LoadedScenario, Scenario
from cosim.system.connections import Connection
from cosim.system.layout import BusLayout

#: (element name, "component.port", (bus, slot))
Signal = tuple[str, str, tuple[str, int]]


@dataclass
class Signals:
    """Every signal of the system: outputs, then inputs; their units and types by element name;
    the signal living in each float-bus slot (an output, else the first input reading it)."""

    outputs: list[Signal] = field(default_factory=list)
    inputs: list[Signal] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    slot_names: list[str] = field(default_factory=list)


@dataclass
class Records:
    """The recorded columns: names, bus slots, the bus of each, units and types."""

    names: list[str]
    index: np.ndarray
    bus: list[str]
    units: dict[str, str]
    types: list[str]
    outputs: list[tuple[str, str]]  # the recorded outputs as (component, port)


def list_signals(components: list[Component], layout: BusLayout) -> Signals:
    """Every output and input element by name, with its bus slot, unit and type."""
    sig = Signals(slot_names=[""] * len(layout.bus))
    for c in components:
        for port in c.output_layout():
            a = c.out_offsets[port.name]
            for k, el in enumerate(port.element_names(c.name)):
                sig.outputs.append((el, f"{c.name}.{port.name}", (port.bus, a + k)))
                if port.bus == FLOAT_BUS:
                    sig.slot_names[a + k] = el
                sig.units[el], sig.types[el] = port.unit, port.type_name
        for port in c.input_layout():
            for k, el in enumerate(port.element_names(c.name)):
                b, slot = layout.input_slots[(c.name, port.name)][k]
                sig.inputs.append((el, f"{c.name}.{port.name}", (b, slot)))
                sig.units[el], sig.types[el] = port.unit, port.type_name
                if b == FLOAT_BUS and not sig.slot_names[slot]:
                    sig.slot_names[slot] = el
    return sig


def choose_records(sc: Scenario, loaded: LoadedScenario, signals: Signals) -> Records:
    """The columns ``record:`` asks for, in its order (ScenarioError for a pattern matching nothing)."""
    outputs = signals.outputs
    chosen = _select_records(sc, loaded, outputs, signals.inputs)
    both = outputs + signals.inputs
    names = [both[k][0] for k in chosen]
    recorded = []
    for k in chosen:
        if k < len(outputs):
            comp_name, _, port_name = outputs[k][1].partition(".")
            recorded.append((comp_name, port_name))
    return Records(
        names=names,
        index=np.asarray([both[k][2][1] for k in chosen], dtype=np.intp),
        bus=[both[k][2][0] for k in chosen],
        units={n: signals.units.get(n, "") for n in names},
        types=[signals.types.get(n, "") for n in names],
        outputs=recorded,
    )


def mark_read_outputs(components: list[Component], connections: list[Connection], records: Records) -> None:
    """Each component reads after each step only its outputs that are connected or recorded."""
    read: dict[str, set[str]] = {c.name: set() for c in components}
    for conn in connections:
        read[conn.src.component.name].add(conn.src.port.name)
    for comp_name, port_name in records.outputs:
        read[comp_name].add(port_name)
    for c in components:
        c.read_outputs = read[c.name]


def _select_records(
    sc: Scenario, loaded: LoadedScenario, outputs: list[Signal], inputs: list[Signal]
) -> list[int]:
    """Indices into ``outputs + inputs`` (element name, port name, slot) for the record list."""
    if sc.record is None:
        return list(range(len(outputs)))
    chosen: list[int] = []
    seen = set()
    both = outputs + inputs
    for i, pattern in enumerate(sc.record):
        where = loaded.source.where(("record", i))
        hits = [k for k, (el, port, _) in enumerate(outputs) if pattern in (el, port)]
        if not hits:
            hits = [k for k, (el, port, _) in enumerate(both) if pattern in (el, port)]
        if not hits and any(ch in pattern for ch in "*?["):
            if pattern.count("[") != pattern.count("]"):
                raise ScenarioError(
                    f"record pattern {pattern!r} is not a valid glob (unbalanced '[')", where=where
                )
            hits = [
                k
                for k, (el, port, _) in enumerate(outputs)
                if fnmatch.fnmatchcase(port, pattern) or fnmatch.fnmatchcase(el, pattern)
            ]
        if not hits:
            names = sorted({port for _, port, _ in outputs})
            raise ScenarioError(
                f"record pattern {pattern!r} matches no signal{closest(pattern, names)}; "
                f"outputs: {', '.join(names[:30])}{' ...' if len(names) > 30 else ''}",
                where=where,
            )
        for k in hits:
            if k not in seen:
                seen.add(k)
                chosen.append(k)
    return chosen
