"""Connections resolved from the scenario's text: ``a.y -> b.u`` to the two ports it joins.

Each end is checked against its component (a port it has, of the right direction, an element
in range), the pair against each other (types, sizes) and every input element against being
driven twice. Every missing port is reported at once (a swapped plant shows every misfit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cosim.components import Component
from cosim.errors import ScenarioError
from cosim.fmi.description import closest
from cosim.ports import Port, connection_problem, split_element
from cosim.scenario.schema import CONNECTION, ConnectionSpec, LoadedScenario, Scenario


@dataclass
class Endpoint:
    """One end of a connection: a port of a component, or one element of an array port."""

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
    """An output (``src``) driving an input (``dst``) of the same size and a compatible type."""

    src: Endpoint
    dst: Endpoint
    where: str
    factor: float = 1.0  # dst = factor * convert_units(src) + offset (cosim/system/transforms.py)
    offset: float = 0.0
    unit_conversion: bool = True


class PortNotFound(ScenarioError):
    """A connection names a port its component does not have."""

    def __init__(self, message: str, where: str, component: Component, direction: str, port: str):
        super().__init__(message, where)
        self.component, self.direction, self.port = component, direction, port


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
        lacks = {k: sorted({e.port for e in excs if e.direction == k}) for k in ("input", "output")}
        wanted = "; ".join(f"{k}s {', '.join(v)}" for k, v in lacks.items() if v)
        lines.append(
            f"{name}: the scenario connects ports that {name} does not have ({wanted}).\n"
            f"  {name} has inputs: {', '.join(comp.inputs) or '(none)'}\n"
            f"  {name} has outputs: {', '.join(comp.outputs) or '(none)'}\n"
            f"  first use: {excs[0].where}"
        )
    return "\n".join(lines)


def parse_endpoint(text: str, comps: dict[str, Component], role: str, where: str) -> Endpoint:
    """``component.port`` or ``component.port[i]`` as the ``role`` ("source": an output,
    "target": an input) of a connection; PortNotFound for a port the component lacks,
    ScenarioError for any other misfit."""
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
    direction = "output" if role == "source" else "input"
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
            f"{comp_name} has no {direction} {port_text!r}{closest(port_text, wanted)}; "
            f"{direction}s of {comp_name}: {', '.join(wanted) or '(none)'}",
            where=where,
            component=comp,
            direction=direction,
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


#: (where, source, target, the scenario's entry)
Parsed = tuple[str, Endpoint, Endpoint, str | ConnectionSpec]


def resolve_connections(
    sc: Scenario, comps: dict[str, Component], loaded: LoadedScenario
) -> list[Connection]:
    """The scenario's ``connections:``, in order, each end parsed and the pair checked (types,
    sizes, an input element driven once); every missing port is reported in one error."""
    driven: dict[tuple[str, str, int], Connection] = {}
    return [_connect(*entry, driven) for entry in _parse_all(sc, comps, loaded)]


def _parse_all(sc: Scenario, comps: dict[str, Component], loaded: LoadedScenario) -> list[Parsed]:
    """Both ends of every connection; the ports missing anywhere in one ScenarioError."""
    problems: list[PortNotFound] = []  # all at once: a swapped plant shows every misfit
    parsed: list[Parsed] = []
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
                ends.append(parse_endpoint(m[side], comps, role, where))
            except PortNotFound as exc:
                problems.append(exc)
        if len(ends) == 2:
            parsed.append((where, ends[0], ends[1], item))
    if problems:
        raise ScenarioError(_missing_ports_message(problems))
    return parsed


def _connect(
    where: str,
    src: Endpoint,
    dst: Endpoint,
    item: str | ConnectionSpec,
    driven: dict[tuple[str, str, int], Connection],
) -> Connection:
    """One connection, its ends checked against each other and its input elements against
    being driven already (``driven``: input element -> its connection, updated)."""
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
    return conn
