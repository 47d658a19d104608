"""Build a runnable System from a merged scenario: components, wiring, layout, order.

Everything name-based happens here, once: connections are resolved to integer slots of
one shared float64 signal bus, recorded signals to a slot index array, events to ticks.
The master then only moves numbers.
"""

from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.components import Component
from cosim.errors import ScenarioError
from cosim.fmi.description import closest
from cosim.ports import FLOAT_BUS, OBJECT_BUS, WIDE_BUS, Port, connection_problem, split_element
from cosim.scenario.schema import CONNECTION, ConnectionSpec, LoadedScenario, Scenario
from cosim.system.factory import build_component
from cosim.system.transforms import install as install_transforms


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
    factor: float = 1.0  # dst = factor * convert_units(src) + offset (cosim/transforms.py)
    offset: float = 0.0
    unit_conversion: bool = True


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
    #: Int64 / UInt64 values (UInt64 as bit patterns), exact beyond 2^53
    wide_bus: np.ndarray = field(default_factory=lambda: np.zeros(1, dtype=np.int64))
    #: String (str) and Binary (bytes) values
    object_bus: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=object))
    record_bus: list[str] = field(default_factory=list)  # per recorded column: its bus
    record_types: list[str] = field(default_factory=list)  # per recorded column: its type name
    not_carried: dict[str, list[str]] = field(default_factory=dict)  # component -> variables
    warnings: list[str] = field(default_factory=list)

    def component(self, name: str) -> Component:
        return next(c for c in self.components if c.name == name)

    def slot_name(self, slot: int) -> str:
        """The signal (component.port[i]) living in a bus slot, for error messages."""
        return self.slot_names[slot]

    def signal_slot(self, name: str) -> int:
        """The bus slot of a signal (``component.port`` or ``component.port[i]``), for observers."""
        try:
            return self.slot_names.index(name)
        except ValueError:
            raise KeyError(f"no signal {name!r} on the bus") from None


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
    carried = comp.not_carried_by_name
    if port is None and (port_text in carried or base in carried):
        raise ScenarioError(
            f"{comp_name}.{port_text} is not carried by cosim: {carried.get(port_text) or carried[base]}",
            where=where,
        )
    if port is None:
        raise PortNotFound(
            f"{comp_name} has no {kind} {port_text!r}{closest(port_text, wanted)}; "
            f"{kind}s of {comp_name}: {', '.join(wanted) or '(none)'}",
            where=where,
            component=comp,
            kind=kind,
            port=port_text,
        )
    if index is not None and not port.is_array:
        raise ScenarioError(
            f"{comp_name}.{base} is a scalar port, not an array: write {comp_name}.{base} without [{index}]",
            where=where,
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
    parsed: list[tuple[str, Endpoint, Endpoint, str | ConnectionSpec]] = []
    item: str | dict[str, Any] | ConnectionSpec
    for i, item in enumerate(sc.connections):
        where = loaded.source.where(("connections", i))
        if not isinstance(item, str):
            item = ConnectionSpec.model_validate(item)
        text = item if isinstance(item, str) else item.text()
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
            parsed.append((where, ends[0], ends[1], item))
    if problems:
        raise ScenarioError(_missing_ports_message(problems))
    for where, src, dst, item in parsed:
        problem = connection_problem(src.port, dst.port)
        if problem:
            raise ScenarioError(
                f"type mismatch: {src.text} is {src.port.type_name} but {dst.text} is "
                f"{dst.port.type_name}: {problem}",
                where=where,
            )
        if src.size != dst.size:
            raise ScenarioError(
                f"size mismatch: {src.text} has {src.size} element(s) but {dst.text} has {dst.size}",
                where=where,
            )
        conn = Connection(src, dst, where)
        if not isinstance(item, str):
            conn.factor, conn.offset, conn.unit_conversion = item.factor, item.offset, item.unit_conversion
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


def _through(conn_in: Connection, conn_out: Connection, feedthrough: dict) -> bool | None:
    """Does ``conn_out``'s source output depend on ``conn_in``'s target input (same component)
    within a step? True if declared, None if only assumed (no ModelStructure dependencies),
    False if not."""
    deps, declared = feedthrough[conn_out.src.component.name].get(conn_out.src.port.name, (set(), True))
    if conn_in.dst.port.name not in deps:
        return False
    return True if declared else None


def _order(components: list[Component], connections: list[Connection], loaded) -> list[Component]:
    """Dependency order: sources before their targets. Loops are broken at a component none
    of whose connected outputs depends on its connected inputs; else at one whose dependency
    is only assumed (an FMU without ModelStructure dependencies, e.g. pythonfmu); a loop of
    declared direct-feedthrough paths is an algebraic loop and refused."""
    feedthrough = {c.name: c.feedthrough() for c in components}
    preds: dict[str, set[str]] = {c.name: set() for c in components}
    leaving: dict[str, list[Connection]] = {c.name: [] for c in components}
    for conn in connections:
        src, dst = conn.src.component, conn.dst.component
        if src is not dst:
            preds[dst.name].add(src.name)
        leaving[src.name].append(conn)
    level = {c.name: 0 for c in components}  # 0 none, 1 assumed, 2 declared feedthrough
    declared_next: dict[int, list[Connection]] = {}
    for conn in connections:
        target = conn.dst.component.name
        declared_next[id(conn)] = []
        for out in leaving[target]:
            kind = _through(conn, out, feedthrough)
            if kind is not False:
                level[target] = max(level[target], 2 if kind else 1)
            if kind:
                declared_next[id(conn)].append(out)
    _check_algebraic_loops(connections, declared_next, loaded)
    remaining = list(components)
    order = []
    while remaining:
        names = {c.name for c in remaining}
        ready = [c for c in remaining if not (preds[c.name] & names)]
        if not ready:  # a loop: break it at the least feedthrough component
            ready = sorted(remaining, key=lambda c: level[c.name])
        pick = ready[0]
        order.append(pick)
        remaining.remove(pick)
    return order


def _check_algebraic_loops(connections: list[Connection], declared_next: dict, loaded) -> None:
    """A cycle of connections joined by declared direct feedthrough (a Python block with
    ``direct_feedthrough = True``, an FMU output whose ModelStructure lists the input) has no
    solution order: report it."""
    state: dict[int, int] = {}
    stack: list[Connection] = []

    def visit(conn):
        state[id(conn)] = 1
        stack.append(conn)
        for nxt in declared_next[id(conn)]:
            if state.get(id(nxt)) == 1:
                cycle = stack[next(i for i, c in enumerate(stack) if c is nxt) :]
                spelled = " -> ".join(f"{c.src.text} -> {c.dst.text}" for c in cycle)
                raise ScenarioError(
                    "algebraic loop: these direct-feedthrough connections form a cycle: "
                    + spelled
                    + ". Break it with a component that is not direct feedthrough (a delay, an FMU "
                    "whose outputs do not depend on its inputs), or declare direct_feedthrough = "
                    "False where an output does not depend on the inputs of the same step",
                    where=str(loaded.path),
                )
            if state.get(id(nxt)) is None:
                visit(nxt)
        stack.pop()
        state[id(conn)] = 2

    for conn in connections:
        if state.get(id(conn)) is None:
            visit(conn)


def _select_records(
    sc: Scenario,
    loaded,
    outputs: list[tuple[str, str, tuple[str, int]]],
    inputs: list[tuple[str, str, tuple[str, int]]],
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
                comp.check_value(name, value, where)
                if comp.sets_event_inputs:  # set once, when the event fires (never every step)
                    event.actions.append(("parameter", comp, name, value, None))
                    continue
                values = np.broadcast_to(np.asarray(value, dtype=float), port.size)
                event.actions.append(
                    ("input", comp, name, values, [s for _, s in input_slots[(comp_name, name)]])
                )
            elif name in comp.parameters:
                comp.check_value(name, value, where)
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


def _bus_value(port: Port, value):
    """A start or parameter value as stored in the port's bus slot."""
    if port.bus == FLOAT_BUS:
        return 0.0 if value is None else float(value)
    if port.bus == WIDE_BUS:
        v = 0 if value is None else int(value)
        return v - (1 << 64) if v >= (1 << 63) else v  # UInt64: the same 64 bits
    if value is None:
        return b"" if port.dtype == "Binary" else ""
    return value


def build_system(loaded: LoadedScenario, variant: str | None = None) -> System:
    """Instantiate adapters (no FMU instantiated yet), resolve wiring, allocate buffers.

    Three buses (see ``cosim.ports``): float64 for every type a float holds exactly, int64
    ("wide") for Int64/UInt64, objects for String/Binary. Each bus holds every output, then
    one constant slot per unconnected input element (its start or ``parameters:`` value).
    """
    sc = loaded.get(variant)
    comps: dict[str, Component] = {}
    for name, spec in sc.components.items():
        comps[name] = build_component(name, spec, loaded)
    components = list(comps.values())
    connections = _connections(sc, comps, loaded)

    # Bus layout: every output, then one constant slot per unconnected input element.
    offset = {FLOAT_BUS: 0, WIDE_BUS: 0, OBJECT_BUS: 0}
    out_starts: dict[str, dict[str, int]] = {}
    for c in components:
        out_starts[c.name] = dict(offset)
        for b in offset:
            offset[b] += c.n_out_on(b)
    for c in components:
        st = out_starts[c.name]
        c.assign_offsets(st[FLOAT_BUS], {WIDE_BUS: st[WIDE_BUS], OBJECT_BUS: st[OBJECT_BUS]})
    src_of: dict[tuple[str, str, int], tuple[str, int]] = {}
    for conn in connections:
        s_off = conn.src.component.out_offsets[conn.src.port.name]
        src_slots = conn.src.offsets(s_off)
        dst_elems = [conn.dst.index] if conn.dst.index is not None else range(1, conn.dst.port.size + 1)
        for e, slot in zip(dst_elems, src_slots):
            src_of[(conn.dst.component.name, conn.dst.port.name, e)] = (conn.src.port.bus, slot)
    constants: dict[str, list] = {FLOAT_BUS: [], WIDE_BUS: [], OBJECT_BUS: []}
    gathers_idx: dict[str, dict[str, list[int]]] = {}
    cross: dict[str, list[tuple[int, int]]] = {}
    input_slots: dict[tuple[str, str], list[tuple[str, int]]] = {}
    for c in components:
        idx: dict[str, list[int]] = {FLOAT_BUS: [], WIDE_BUS: [], OBJECT_BUS: []}
        cross[c.name] = []
        driven: dict[str, set[int]] = {}
        for port in c.input_layout():
            slots = []
            initial = c.initial_value(port.name)
            for e in range(1, port.size + 1):
                src = src_of.get((c.name, port.name, e))
                if src is None:
                    slot = offset[port.bus]
                    v = initial[e - 1] if e - 1 < len(initial) else None
                    constants[port.bus].append((slot, _bus_value(port, v)))
                    offset[port.bus] += 1
                    src = (port.bus, slot)
                else:
                    driven.setdefault(port.name, set()).add(e - 1)
                if src[0] != port.bus:  # a float-bus integer drives a wide input
                    cross[c.name].append((len(idx[port.bus]), src[1]))
                    idx[port.bus].append(0)
                else:
                    idx[port.bus].append(src[1])
                slots.append(src)
            input_slots[(c.name, port.name)] = slots
        gathers_idx[c.name] = idx
        c.driven_inputs = driven
    bus = np.zeros(offset[FLOAT_BUS], dtype=np.float64)
    wide_bus = np.zeros(max(offset[WIDE_BUS], 1), dtype=np.int64)
    object_bus = np.empty(offset[OBJECT_BUS], dtype=object)
    object_bus[:] = ""
    buses = {FLOAT_BUS: bus, WIDE_BUS: wide_bus, OBJECT_BUS: object_bus}
    for b, values in constants.items():
        for slot, value in values:
            buses[b][slot] = value
    gathers = []
    for c in components:
        in_buf = np.zeros(c.n_in, dtype=np.float64)
        c.bind(bus, out_starts[c.name][FLOAT_BUS], in_buf)
        idx = gathers_idx[c.name]
        if idx[WIDE_BUS] or idx[OBJECT_BUS] or any(p.bus != FLOAT_BUS for p in c.outputs.values()):
            c.bind_side(wide_bus, object_bus, idx[WIDE_BUS], idx[OBJECT_BUS], cross[c.name])
        gathers.append((c, np.asarray(idx[FLOAT_BUS], dtype=np.intp)))

    slot_names = [""] * offset[FLOAT_BUS]
    outputs, inputs, units, types = [], [], {}, {}
    for c in components:
        for port in c.output_layout():
            a = c.out_offsets[port.name]
            for k, el in enumerate(port.element_names(c.name)):
                outputs.append((el, f"{c.name}.{port.name}", (port.bus, a + k)))
                if port.bus == FLOAT_BUS:
                    slot_names[a + k] = el
                units[el], types[el] = port.unit, port.type_name
        for port in c.input_layout():
            for k, el in enumerate(port.element_names(c.name)):
                b, slot = input_slots[(c.name, port.name)][k]
                inputs.append((el, f"{c.name}.{port.name}", (b, slot)))
                units[el], types[el] = port.unit, port.type_name
                if b == FLOAT_BUS and not slot_names[slot]:
                    slot_names[slot] = el
    chosen = _select_records(sc, loaded, outputs, inputs)
    both = outputs + inputs
    record_names = [both[k][0] for k in chosen]
    record_index = np.asarray([both[k][2][1] for k in chosen], dtype=np.intp)
    record_bus = [both[k][2][0] for k in chosen]
    # read after each step only the outputs that are connected or recorded
    read: dict[str, set[str]] = {c.name: set() for c in components}
    for conn in connections:
        read[conn.src.component.name].add(conn.src.port.name)
    for k in chosen:
        if k < len(outputs):
            comp_name, _, port_name = outputs[k][1].partition(".")
            read[comp_name].add(port_name)
    for c in components:
        c.read_outputs = read[c.name]
    connected_inputs = {(k[0], k[1]) for k in src_of}
    events = _events(sc, comps, connected_inputs, input_slots, loaded)
    for c in components:  # inputs that events may set: where their values are shown
        for port in c.inputs.values():
            if (c.name, port.name) not in connected_inputs:
                target = buses[port.bus]
                if port.fmi_type == "UInt64":
                    target = wide_bus.view(np.uint64)
                c.show_event_inputs(port, target, [s for _, s in input_slots[(c.name, port.name)]])
    not_carried = {c.name: list(c.not_carried) for c in components if c.not_carried}
    warnings = []
    if not record_names:
        warnings.append(
            "nothing is recorded: the components have no outputs and record: names "
            "nothing; the run's results will be empty"
        )
    for name, lines in not_carried.items():  # one line per component
        more = f"; and {len(lines) - 3} more (cosim inspect lists them)" if len(lines) > 3 else ""
        warnings.append(f"{name}: not carried: {'; '.join(lines[:3])}{more}")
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
        wide_bus=wide_bus,
        object_bus=object_bus,
        record_bus=record_bus,
        record_types=[types.get(n, "") for n in record_names],
        not_carried=not_carried,
        warnings=warnings,
    )

    install_transforms(system)
    return system
