"""The event plan: the scenario's ``events:`` as typed actions at integer ticks.

An event applies at the first communication point at or after its time. Each target is a
tunable parameter or an unconnected input, checked now (``Component.check_value``) so that a
bad value fails before the run. What it becomes depends on the component: a parameter, or
an input of a component that sets event inputs itself (``Component.sets_event_inputs``: a
co-simulation FMU, set once), is a :class:`SetValue`; any other input is read from its bus
slots every step, so the event writes the new value there (:class:`WriteInput`). The master
applies the actions of a tick before stepping it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.components import Component
from cosim.errors import ScenarioError
from cosim.fmi.description import closest
from cosim.scenario.schema import EventSpec, LoadedScenario, Scenario
from cosim.system.layout import BusLayout


@dataclass(frozen=True, eq=False)
class SetValue:
    """``component.set_value(name, value)``: a parameter, or an input the component sets itself."""

    component: Component
    name: str
    value: Any

    def apply(self, bus: np.ndarray) -> None:
        self.component.set_value(self.name, self.value)


@dataclass(frozen=True, eq=False)
class WriteInput:
    """An unconnected input read from its bus slots every step: the new values written there."""

    component: Component
    name: str
    values: np.ndarray  # one float per element
    slots: list[int]  # the input's slots on the float bus

    def apply(self, bus: np.ndarray) -> None:
        bus[self.slots] = self.values


EventAction = SetValue | WriteInput


@dataclass
class Event:
    """The actions applied at one tick (before the step that starts there)."""

    tick: int
    time: float
    actions: list[EventAction] = field(default_factory=list)


def plan_events(
    sc: Scenario, comps: dict[str, Component], layout: BusLayout, loaded: LoadedScenario
) -> list[Event]:
    """One Event per tick that has any, in time order (ScenarioError for a bad time or target)."""
    events: dict[int, Event] = {}
    connected = layout.connected_inputs()
    for i, ev in enumerate(sc.events):
        where = loaded.source.where(("events", i))
        tick = _tick(sc, ev, where)
        event = events.setdefault(tick, Event(tick, sc.time.start + tick * sc.time.step))
        for target, value in ev.set.items():
            event.actions.append(_action(target, value, comps, connected, layout, where))
    return [events[k] for k in sorted(events)]


def _tick(sc: Scenario, ev: EventSpec, where: str) -> int:
    """The first communication point at or after the event's time."""
    if not (sc.time.start <= ev.at <= sc.time.stop):
        raise ScenarioError(
            f"event at t={ev.at} lies outside the run [{sc.time.start}, {sc.time.stop}]", where=where
        )
    return math.ceil((ev.at - sc.time.start) / sc.time.step - 1e-9)


def _action(
    target: str,
    value: Any,
    comps: dict[str, Component],
    connected: set[tuple[str, str]],
    layout: BusLayout,
    where: str,
) -> EventAction:
    """What setting ``target`` (``component.name``) to ``value`` does, checked."""
    comp_name, _, name = target.partition(".")
    comp = comps.get(comp_name)
    if comp is None:
        raise ScenarioError(
            f"event target {target!r}: unknown component {comp_name!r}{closest(comp_name, comps)}",
            where=where,
        )
    if name in comp.inputs:
        if (comp_name, name) in connected:
            raise ScenarioError(
                f"event target {target!r} is a connected input; the connection "
                "would overwrite it. Set a parameter or an unconnected input",
                where=where,
            )
        comp.check_value(name, value, where)
        if comp.sets_event_inputs:  # set once, when the event fires (never every step)
            return SetValue(comp, name, value)
        values = np.broadcast_to(np.asarray(value, dtype=float), comp.inputs[name].size)
        return WriteInput(comp, name, values, layout.slots_of(comp_name, name))
    if name in comp.parameters:
        comp.check_value(name, value, where)
        return SetValue(comp, name, value)
    valid = sorted(set(comp.parameters) | {n for n in comp.inputs if (comp_name, n) not in connected})
    raise ScenarioError(
        f"event target {target!r}: {comp_name} has no tunable parameter or "
        f"unconnected input {name!r}{closest(name, valid)}; valid: "
        f"{', '.join(valid) or '(none)'}",
        where=where,
    )


def show_event_inputs(components: list[Component], layout: BusLayout) -> None:
    """Tell each component the slots of its unconnected inputs (``show_event_inputs``): one
    that sets event inputs itself writes their new values there, so that they are recorded."""
    connected = layout.connected_inputs()
    for c in components:
        for port in c.inputs.values():
            if (c.name, port.name) in connected:
                continue
            target = layout.buses[port.bus]
            if port.fmi_type == "UInt64":
                target = layout.wide_bus.view(np.uint64)
            c.show_event_inputs(port, target, layout.slots_of(c.name, port.name))
