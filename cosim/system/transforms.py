"""Connection transforms: linear factor/offset (SSP's LinearTransformation) and unit conversion.

A connection ``{from: a.x, to: b.u, factor: 2.0, offset: 1.0}`` delivers
``u = factor * x' + offset``, where ``x'`` is ``x`` converted to ``b.u``'s unit when both
ends declare units that differ (``unit_conversion: false`` turns that off; the conversion
itself is :func:`cosim.units.unit_conversion`).

A transform belongs to the gather that fills a component's input buffer from the bus
(:class:`cosim.system.wiring.Gather`): whoever gathers (the master at t0, the algorithm
every step) applies it exactly once, right after the take. Nothing changes on the common
path: a connection without a transform stays a plain ``np.take`` into the input buffer; for
a component with transformed inputs, index, factor and offset arrays are precomputed at
build time and applied in one numpy expression. Components are not modified.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from cosim.errors import ScenarioError
from cosim.system.connections import Connection
from cosim.units import unit_conversion

log = logging.getLogger("cosim.system.transforms")


def connection_transform(conn: Connection) -> tuple[float, float]:
    """Effective (factor, offset) of a connection: its linear transform after unit conversion."""
    f, o = 1.0, 0.0
    if conn.unit_conversion:
        f, o = unit_conversion(
            conn.src.component, conn.src.port.unit, conn.dst.component, conn.dst.port.unit, conn.where
        )
    F, O = conn.factor, conn.offset
    return F * f, F * o + O


@dataclass(frozen=True)
class InputTransform:
    """The transformed elements of one component's input buffer: ``buf[positions] =
    buf[positions] * factor + offset`` after every gather."""

    positions: np.ndarray  # intp, positions in the input buffer
    factor: np.ndarray
    offset: np.ndarray

    def apply(self, buf: np.ndarray) -> None:
        idx = self.positions
        buf[idx] = buf[idx] * self.factor + self.offset

    def items(self) -> list[tuple[int, float, float]]:
        """(position, factor, offset) per transformed element, for messages and tests."""
        return list(zip(self.positions.tolist(), self.factor.tolist(), self.offset.tolist()))


def input_transforms(connections: list[Connection]) -> dict[str, InputTransform]:
    """Component name -> the transform of its input buffer, for every component with a
    non-identity transform on one of its connected inputs (ScenarioError on a non-Real target)."""
    per: dict[str, list[tuple[int, float, float]]] = {}
    for conn in connections:
        f, o = connection_transform(conn)
        if f == 1.0 and o == 0.0:
            continue
        if conn.dst.port.dtype != "Real":
            raise ScenarioError(
                f"{conn.src.text} -> {conn.dst.text}: a factor, offset or unit conversion "
                f"needs Real ports; {conn.dst.text} is {conn.dst.port.dtype}",
                where=conn.where,
            )
        comp = conn.dst.component
        base = comp.in_offsets[conn.dst.port.name]
        for pos in conn.dst.offsets(base):
            per.setdefault(comp.name, []).append((pos, f, o))
    return {
        name: InputTransform(
            np.array([p for p, _, _ in items], dtype=np.intp),
            np.array([f for _, f, _ in items], dtype=np.float64),
            np.array([o for _, _, o in items], dtype=np.float64),
        )
        for name, items in per.items()
    }
