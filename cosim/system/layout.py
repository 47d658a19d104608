"""The bus layout: where every signal lives on the three buses.

Three buses (see ``cosim.ports``): float64 for every type a float holds exactly, int64
("wide") for Int64/UInt64, objects for String/Binary. Each bus holds every component's
outputs (in component order, each component's in its ``output_layout``), then one constant
slot per unconnected input element, set to the input's initial value (its start or
``parameters:`` value, ``Component.initial_value``). A connected input element reads the
slot of the output that drives it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.components import Component
from cosim.ports import BUSES, FLOAT_BUS, OBJECT_BUS, WIDE_BUS, Port
from cosim.system.connections import Connection

#: (component, input port, 1-based element) -> (bus, slot) it reads
Sources = dict[tuple[str, str, int], tuple[str, int]]


@dataclass
class BusLayout:
    """The buses, allocated and holding their constants, and which slot each signal uses."""

    buses: dict[str, np.ndarray]  # FLOAT_BUS / WIDE_BUS / OBJECT_BUS -> the bus
    out_starts: dict[str, dict[str, int]]  # component -> bus -> its first output slot there
    sources: Sources  # connected input elements -> the output slot driving them
    input_slots: dict[tuple[str, str], list[tuple[str, int]]]  # (component, input) -> per element

    @property
    def bus(self) -> np.ndarray:
        return self.buses[FLOAT_BUS]

    @property
    def wide_bus(self) -> np.ndarray:
        return self.buses[WIDE_BUS]

    @property
    def object_bus(self) -> np.ndarray:
        return self.buses[OBJECT_BUS]

    def connected_inputs(self) -> set[tuple[str, str]]:
        """(component, input) pairs of which a connection drives at least one element."""
        return {(comp, port) for comp, port, _ in self.sources}

    def slots_of(self, component: str, port: str) -> list[int]:
        """The bus slots an input's elements read (on their own buses)."""
        return [slot for _, slot in self.input_slots[(component, port)]]


def lay_out_bus(components: list[Component], connections: list[Connection]) -> BusLayout:
    """Output slots for every component (``assign_offsets``), the output slot behind each
    connected input element, a constant slot for each unconnected one; the buses allocated
    with the constants in place."""
    offset = dict.fromkeys(BUSES, 0)
    out_starts = _output_starts(components, offset)
    sources = _sources(connections)
    constants: dict[str, list[tuple[int, object]]] = {b: [] for b in BUSES}
    input_slots: dict[tuple[str, str], list[tuple[str, int]]] = {}
    for c in components:
        for port in c.input_layout():
            input_slots[(c.name, port.name)] = _input_slots(c, port, sources, offset, constants)
    return BusLayout(_allocate(offset, constants), out_starts, sources, input_slots)


def _output_starts(components: list[Component], offset: dict[str, int]) -> dict[str, dict[str, int]]:
    """Every component's outputs, one after the other on each bus (``offset`` advances past them)."""
    out_starts: dict[str, dict[str, int]] = {}
    for c in components:
        out_starts[c.name] = dict(offset)
        for b in offset:
            offset[b] += c.n_out_on(b)
    for c in components:
        st = out_starts[c.name]
        c.assign_offsets(st[FLOAT_BUS], {WIDE_BUS: st[WIDE_BUS], OBJECT_BUS: st[OBJECT_BUS]})
    return out_starts


def _sources(connections: list[Connection]) -> Sources:
    """Connections to slots: each connected input element -> (bus, slot) of its source output."""
    src_of: Sources = {}
    for conn in connections:
        s_off = conn.src.component.out_offsets[conn.src.port.name]
        src_slots = conn.src.offsets(s_off)
        dst_elems = [conn.dst.index] if conn.dst.index is not None else range(1, conn.dst.port.size + 1)
        for e, slot in zip(dst_elems, src_slots):
            src_of[(conn.dst.component.name, conn.dst.port.name, e)] = (conn.src.port.bus, slot)
    return src_of


def _input_slots(
    c: Component,
    port: Port,
    sources: Sources,
    offset: dict[str, int],
    constants: dict[str, list[tuple[int, object]]],
) -> list[tuple[str, int]]:
    """(bus, slot) per element of an input: its source's, else a new constant slot."""
    slots = []
    initial = c.initial_value(port.name)
    for e in range(1, port.size + 1):
        src = sources.get((c.name, port.name, e))
        if src is None:
            slot = offset[port.bus]
            v = initial[e - 1] if e - 1 < len(initial) else None
            constants[port.bus].append((slot, _bus_value(port, v)))
            offset[port.bus] += 1
            src = (port.bus, slot)
        slots.append(src)
    return slots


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


def _allocate(size: dict[str, int], constants: dict[str, list[tuple[int, object]]]) -> dict[str, np.ndarray]:
    """The three buses, of the sizes laid out, holding the constants."""
    bus = np.zeros(size[FLOAT_BUS], dtype=np.float64)
    wide_bus = np.zeros(max(size[WIDE_BUS], 1), dtype=np.int64)
    object_bus = np.empty(size[OBJECT_BUS], dtype=object)
    object_bus[:] = ""
    buses = {FLOAT_BUS: bus, WIDE_BUS: wide_bus, OBJECT_BUS: object_bus}
    for b, values in constants.items():
        for slot, value in values:
            buses[b][slot] = value
    return buses
