"""Wiring: each component bound to the buses, with the gathers that fill its inputs.

A component's float-bus inputs are gathered per step with one ``np.take`` of the bus slots
its input elements read (the layout's ``input_slots``) into its input buffer; its wide and
object inputs likewise from their buses (``Component.bind_side``). An integer input on the
wide bus driven by a float-bus output (Int32 -> Int64) is a "cross" element, copied from the
float bus. The component also learns which of its input elements a connection drives
(``driven_inputs``).

A :class:`Gather` is that take for one component, with the connection transforms of its
inputs (``cosim.system.transforms``): whoever gathers applies them, once per gather.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.components import Component
from cosim.ports import BUSES, FLOAT_BUS, OBJECT_BUS, WIDE_BUS
from cosim.system.layout import BusLayout
from cosim.system.transforms import InputTransform


@dataclass
class Gather:
    """Bus -> one component's float input buffer: ``buf[:] = bus[slots]``, then the transform
    of its transformed inputs (None for most components: a plain take)."""

    component: Component
    slots: np.ndarray  # intp: the bus slot each element of the input buffer reads
    buf: np.ndarray  # the component's ``in_buf``
    transform: InputTransform | None = None

    def fill(self, bus: np.ndarray) -> None:
        """One gather: the take, then the transform (exactly once)."""
        bus.take(self.slots, out=self.buf)
        if self.transform is not None:
            self.transform.apply(self.buf)


#: per bus, the slot each input element reads (0 for a cross element), and the cross
#: elements as (position among the wide inputs, float bus slot)
GatherPlan = tuple[dict[str, list[int]], list[tuple[int, int]]]


def bind_components(components: list[Component], layout: BusLayout) -> list[Gather]:
    """Bind every component to the buses (``bind``, and ``bind_side`` if it has a port off the
    float bus); the float-bus gather of each (without transforms: ``build_system`` adds them)."""
    plans = []
    for c in components:
        plan, driven = _gather_plan(c, layout)
        c.driven_inputs = driven
        plans.append(plan)
    gathers = []
    for c, (idx, cross) in zip(components, plans):
        in_buf = np.zeros(c.n_in, dtype=np.float64)
        c.bind(layout.bus, layout.out_starts[c.name][FLOAT_BUS], in_buf)
        if idx[WIDE_BUS] or idx[OBJECT_BUS] or any(p.bus != FLOAT_BUS for p in c.outputs.values()):
            c.bind_side(layout.wide_bus, layout.object_bus, idx[WIDE_BUS], idx[OBJECT_BUS], cross)
        # the buffer the component bound (an isolated FMU's is its shared memory)
        assert c.in_buf is not None
        gathers.append(Gather(c, np.asarray(idx[FLOAT_BUS], dtype=np.intp), c.in_buf))
    return gathers


def _gather_plan(c: Component, layout: BusLayout) -> tuple[GatherPlan, dict[str, set[int]]]:
    """What a component's gathers read, and its driven inputs (port -> 0-based elements)."""
    idx: dict[str, list[int]] = {b: [] for b in BUSES}
    cross: list[tuple[int, int]] = []
    driven: dict[str, set[int]] = {}
    for port in c.input_layout():
        for e, (bus, slot) in enumerate(layout.input_slots[(c.name, port.name)]):
            if (c.name, port.name, e + 1) in layout.sources:
                driven.setdefault(port.name, set()).add(e)
            if bus != port.bus:  # a float-bus integer drives a wide input
                cross.append((len(idx[port.bus]), slot))
                idx[port.bus].append(0)
            else:
                idx[port.bus].append(slot)
    return (idx, cross), driven
