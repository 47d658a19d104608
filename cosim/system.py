"""Build a runnable System from a merged scenario: components, wiring, layout, order.

Everything name-based happens here, once: connections are resolved to integer slots of
one shared float64 signal bus, recorded signals to a slot index array, events to ticks.
The master then only moves numbers.
"""

from __future__ import annotations

import fnmatch
import math
import re
from dataclasses import dataclass, field

import numpy as np

from .components import Component, build_component
from .components.fmu_description import closest
from .errors import ScenarioError
from .ports import Port, split_element
from .scenario import CONNECTION, LoadedScenario, Scenario


@dataclass
class Endpoint:
    component: Component
    port: Port
    index: int | None  # 1-based element, or None for the whole port
    text: str

    @property
    def size(self) -> int:
        return 1 if self.index is not None else self.port.size

    def offsets(self, base: int) -> list[int]:
        """Buffer offsets of the addressed elements, given the port's first offset."""
        if self.index is not None:
            return [base + self.index - 1]
        return list(range(base, base + self.port.size))


@dataclass
class Connection:
    src: Endpoint
    dst: Endpoint
    where: str


@dataclass
class Event:
    tick: int
    time: float
    actions: list = field(default_factory=list)  # (kind, component, name, value, bus slots)


@dataclass
class System:
    scenario: Scenario
    components: list[Component]
    order: list[Component]
    connections: list[Connection]
    bus: np.ndarray
    gathers: list[tuple[Component, np.ndarray]]
    record_names: list[str]
    record_index: np.ndarray
    record_units: dict[str, str]
    events: list[Event]
    n_steps: int
    slot_names: list[str] = field(default_factory=list)  # bus slot -> signal, for messages

    def component(self, name: str) -> Component:
        return next(c for c in self.components if c.name == name)

    def slot_name(self, slot: int) -> str:
        """The signal (component.port[i]) living in a bus slot, for error messages."""
        return self.slot_names[slot]


class PortNotFound(ScenarioError):
    """A connection names a port its component does not have."""

    def __init__(self, message, where, component, kind, port):
        super().__init__(message, where)
        self.component, self.kind, self.port = component, kind, port


def _missing_ports_message(missing: list[PortNotFound]) -> str:
    """One paragraph per component: which connected ports it lacks, and which it has."""
    by_comp: dict[str, list[PortNotFound]] = {}
    for exc in missing:
        by_comp.setdefault(exc.component.name, []).append(exc)
    lines = []
    for name, excs in by_comp.items():
        comp = excs[0].component
        if len(excs) == 1:
            lines.append(str(excs[0]))
            continue
        lacks = {k: sorted({e.port for e in excs if e.kind == k}) for k in ("input", "output")}
        wanted = "; ".join(f"{k}s {', '.join(v)}" for k, v in lacks.items() if v)
        lines.append(
            f"{name}: the scenario connects ports that {name} does not have ({wanted}).\n"
            f"  {name} has inputs: {', '.join(comp.inputs) or '(none)'}\n"
            f"  {name} has outputs: {', '.join(comp.outputs) or '(none)'}\n"
            f"  first use: {excs[0].where}"
        )
    return "\n".join(lines)


def _parse_endpoint(text: str, comps: dict[str, Component], role: str, where: str) -> Endpoint:
    comp_name, dot, port_text = text.partition(".")
    if not dot or not port_text:
        raise ScenarioError(f"{text!r} must be 'component.port'", where=where)
    comp = comps.get(comp_name)
    if comp is None:
        raise ScenarioError(
            f"unknown component {comp_name!r}{closest(comp_name, comps)}; components: {', '.join(comps)}",
            where=where,
        )
    wanted, other = (comp.outputs, comp.inputs) if role == "source" else (comp.inputs, comp.outputs)
    kind = "output" if role == "source" else "input"
    base, index = port_text, None
    if port_text not in wanted and port_text not in other:
        b, i = split_element(port_text)
        if i is not None and (b in wanted or b in other):
            base, index = b, i
    if port_text in comp.parameters and port_text not in wanted and port_text not in other:
        raise ScenarioError(
            f"{comp_name}.{port_text} is a parameter, not a port; set it under "
            f"components.{comp_name}.parameters (or change it with an event)",
            where=where,
        )
    if base in other and base not in wanted:
        if role == "source":
            msg = (
                f"{comp_name}.{base} is an input; a connection's source must be an output "
                f"(outputs of {comp_name}: {', '.join(comp.outputs) or '(none)'})"
            )
        else:
            msg = (
                f"{comp_name}.{base} is an output and cannot be connected as a sink; "
                f"the target must be an input (inputs of {comp_name}: {', '.join(comp.inputs) or '(none)'})"
            )
        raise ScenarioError(msg, where=where)
    port = wanted.get(base)
    if port is None:
        raise PortNotFound(
            f"{comp_name} has no {kind} {port_text!r}{closest(port_text, wanted)}; "
            f"{kind}s of {comp_name}: {', '.join(wanted) or '(none)'}",
            where=where,
            component=comp,
            kind=kind,
            port=port_text,
        )
    if index is not None and not (1 <= index <= port.size):
        raise ScenarioError(
            f"{comp_name}.{base} has elements 1..{port.size}; [{index}] is out of range", where=where
        )
    return Endpoint(comp, port, index, text)


def _connections(sc: Scenario, comps, loaded: LoadedScenario) -> list[Connection]:
    result: list[Connection] = []
    driven: dict[tuple[str, str, int], Connection] = {}
    problems: list[PortNotFound] = []  # all at once: a swapped plant shows every misfit
    parsed = []
    for i, text in enumerate(sc.connections):
        where = loaded.source.where(("connections", i))
        m = CONNECTION.match(text)
        if not m:
            raise ScenarioError(
                f"connection {text!r} must look like 'comp.output -> comp.input'", where=where
            )
        ends = []
        for side, role in (("src", "source"), ("dst", "target")):
            try:
                ends.append(_parse_endpoint(m[side], comps, role, where))
            except PortNotFound as exc:
                problems.append(exc)
        if len(ends) == 2:
            parsed.append((where, *ends))
    if problems:
        raise ScenarioError(_missing_ports_message(problems))
    for where, src, dst in parsed:
        if src.port.dtype != dst.port.dtype:
            raise ScenarioError(
                f"type mismatch: {src.text} is {src.port.dtype} but {dst.text} is {dst.port.dtype}",
                where=where,
            )
        if src.size != dst.size:
            raise ScenarioError(
                f"size mismatch: {src.text} has {src.size} element(s) but {dst.text} has {dst.size}",
                where=where,
            )
        conn = Connection(src, dst, where)
        elements = [dst.index] if dst.index is not None else range(1, dst.port.size + 1)
        for e in elements:
            key = (dst.component.name, dst.port.name, e)
            if key in driven:
                first = driven[key]
                raise ScenarioError(
                    f"input {dst.component.name}.{dst.port.name} is driven twice: "
                    f"by {first.src.text} ({first.where}) and by {src.text}",
                    where=where,
                )
            driven[key] = conn
        result.append(conn)
    return result


def _order(components: list[Component], connections: list[Connection], loaded) -> list[Component]:
    """Dependency order: sources before their targets; loops broken at non-feedthrough blocks."""
    preds = {c.name: set() for c in components}
    ft_edges: dict[str, list[Connection]] = {c.name: [] for c in components}
    for conn in connections:
        s, d = conn.src.component, conn.dst.component
        if s is not d:
            preds[d.name].add(s.name)
        if d.direct_feedthrough and s.direct_feedthrough or (s is d and d.direct_feedthrough):
            ft_edges[s.name].append(conn)
    _check_algebraic_loops(components, ft_edges, loaded)
    remaining = list(components)
    order = []
    while remaining:
        names = {c.name for c in remaining}
        ready = [c for c in remaining if not (preds[c.name] & names)]
        if not ready:
            ready = [c for c in remaining if not c.direct_feedthrough] or remaining
        pick = ready[0]
        order.append(pick)
        remaining.remove(pick)
    return order


def _check_algebraic_loops(components, ft_edges, loaded):
    """A cycle made only of direct-feedthrough connections has no solution order: report it."""
    state: dict[str, int] = {}
    stack: list[Connection] = []

    def visit(name):
        state[name] = 1
        for conn in ft_edges[name]:
            nxt = conn.dst.component.name
            stack.append(conn)
            if state.get(nxt) == 1:
                start = next(i for i, c in enumerate(stack) if c.src.component.name == nxt)
                cycle = stack[start:]
                spelled = " -> ".join(f"{c.src.text} -> {c.dst.text}" for c in cycle)
                raise ScenarioError(
                    "algebraic loop: these direct-feedthrough connections form a cycle: "
                    + spelled
                    + ". Break it with a component that is not direct feedthrough (a delay, an FMU), "
                    "or declare direct_feedthrough = False where an output does not depend on the "
                    "inputs of the same step",
                    where=str(loaded.path),
                )
            if state.get(nxt) is None:
                visit(nxt)
            stack.pop()
        state[name] = 2

    for c in components:
        if state.get(c.name) is None:
            visit(c.name)


def _glob_escape(name: str) -> str:
    return re.sub(r"([\[\]])", r"[\1]", name)


def _select_records(
    sc: Scenario, loaded, outputs: list[tuple[str, str, int]], inputs: list[tuple[str, str, int]]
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


def _events(sc: Scenario, comps: dict[str, Component], connected_inputs, input_slots, loaded):
    events: dict[int, Event] = {}
    for i, ev in enumerate(sc.events):
        where = loaded.source.where(("events", i))
        if not (sc.time.start <= ev.at <= sc.time.stop):
            raise ScenarioError(
                f"event at t={ev.at} lies outside the run [{sc.time.start}, {sc.time.stop}]", where=where
            )
        # applied at the first communication point at or after ``at``
        tick = math.ceil((ev.at - sc.time.start) / sc.time.step - 1e-9)
        event = events.setdefault(tick, Event(tick, sc.time.start + tick * sc.time.step))
        for target, value in ev.set.items():
            comp_name, _, name = target.partition(".")
            comp = comps.get(comp_name)
            if comp is None:
                raise ScenarioError(
                    f"event target {target!r}: unknown component {comp_name!r}{closest(comp_name, comps)}",
                    where=where,
                )
            if name in comp.inputs:
                if (comp_name, name) in connected_inputs:
                    raise ScenarioError(
                        f"event target {target!r} is a connected input; the connection "
                        "would overwrite it. Set a parameter or an unconnected input",
                        where=where,
                    )
                port = comp.inputs[name]
                values = np.broadcast_to(np.asarray(value, dtype=float), port.size)
                event.actions.append(("input", comp, name, values, input_slots[(comp_name, name)]))
            elif name in comp.parameters:
                var = getattr(comp, "_settable", {}).get(name) if comp.kind == "fmu" else None
                if var is not None and var.variability != "tunable":
                    raise ScenarioError(
                        f"event target {target!r} is a {var.variability} parameter; only "
                        "tunable parameters can change during a run",
                        where=where,
                    )
                event.actions.append(("parameter", comp, name, value, None))
            else:
                valid = sorted(
                    set(comp.parameters) | {n for n in comp.inputs if (comp_name, n) not in connected_inputs}
                )
                raise ScenarioError(
                    f"event target {target!r}: {comp_name} has no tunable parameter or "
                    f"unconnected input {name!r}{closest(name, valid)}; valid: "
                    f"{', '.join(valid) or '(none)'}",
                    where=where,
                )
    return [events[k] for k in sorted(events)]


def build_system(loaded: LoadedScenario, variant: str | None = None) -> System:
    """Instantiate adapters (no FMU instantiated yet), resolve wiring, allocate buffers."""
    sc = loaded.get(variant)
    comps: dict[str, Component] = {}
    for name, spec in sc.components.items():
        comps[name] = build_component(name, spec, loaded)
    components = list(comps.values())
    connections = _connections(sc, comps, loaded)

    # Bus layout: every output, then one constant slot per unconnected input element.
    offset = 0
    out_starts = {}
    for c in components:
        out_starts[c.name] = offset
        offset += c.n_out
    for c in components:
        c.assign_offsets(out_starts[c.name])
    src_of: dict[tuple[str, str, int], int] = {}
    for conn in connections:
        s_off = conn.src.component.out_offsets[conn.src.port.name]
        src_slots = conn.src.offsets(s_off)
        dst_elems = [conn.dst.index] if conn.dst.index is not None else range(1, conn.dst.port.size + 1)
        for e, slot in zip(dst_elems, src_slots):
            src_of[(conn.dst.component.name, conn.dst.port.name, e)] = slot
    constants: list[tuple[int, float]] = []
    gathers_idx: dict[str, list[int]] = {}
    input_slots: dict[tuple[str, str], list[int]] = {}
    for c in components:
        idx = []
        for port in c.input_layout():
            slots = []
            for e in range(1, port.size + 1):
                slot = src_of.get((c.name, port.name, e))
                if slot is None:
                    slot = offset
                    start = port.start[e - 1] if port.start and port.start[e - 1] is not None else 0.0
                    constants.append((slot, float(start)))
                    offset += 1
                slots.append(slot)
            idx.extend(slots)
            input_slots[(c.name, port.name)] = slots
        gathers_idx[c.name] = idx
    bus = np.zeros(offset, dtype=np.float64)
    for slot, value in constants:
        bus[slot] = value
    gathers = []
    for c in components:
        in_buf = np.zeros(c.n_in, dtype=np.float64)
        c.bind(bus, out_starts[c.name], in_buf)
        gathers.append((c, np.asarray(gathers_idx[c.name], dtype=np.intp)))

    slot_names = [""] * offset
    outputs, inputs, units = [], [], {}
    for c in components:
        for port in c.output_layout():
            a = c.out_offsets[port.name]
            for k, el in enumerate(port.element_names(c.name)):
                outputs.append((el, f"{c.name}.{port.name}", a + k))
                slot_names[a + k] = el
                units[el] = port.unit
        for port in c.input_layout():
            for k, el in enumerate(port.element_names(c.name)):
                slot = input_slots[(c.name, port.name)][k]
                inputs.append((el, f"{c.name}.{port.name}", slot))
                units[el] = port.unit
                if not slot_names[slot]:
                    slot_names[slot] = el
    chosen = _select_records(sc, loaded, outputs, inputs)
    both = outputs + inputs
    record_names = [both[k][0] for k in chosen]
    record_index = np.asarray([both[k][2] for k in chosen], dtype=np.intp)
    connected_inputs = {(k[0], k[1]) for k in src_of}
    events = _events(sc, comps, connected_inputs, input_slots, loaded)
    system = System(
        scenario=sc,
        components=components,
        order=_order(components, connections, loaded),
        connections=connections,
        bus=bus,
        gathers=gathers,
        record_names=record_names,
        record_index=record_index,
        record_units={n: units.get(n, "") for n in record_names},
        events=events,
        n_steps=sc.time.n_steps,
        slot_names=slot_names,
    )
    return system
