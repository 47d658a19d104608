"""Connection transforms: linear factor/offset (SSP's LinearTransformation) and unit conversion.

A connection ``{from: a.x, to: b.u, factor: 2.0, offset: 1.0}`` delivers
``u = factor * x' + offset``, where ``x'`` is ``x`` converted to ``b.u``'s unit when both
ends declare units that differ (``unit_conversion: false`` turns that off; the conversion
itself is :func:`cosim.units.unit_conversion`).

Nothing changes on the common path: a connection without a transform stays a plain
``np.take`` into the input buffer. For a component with transformed inputs, index, factor
and offset arrays are precomputed at build time and applied to its input buffer after the
take (``push_inputs`` and ``start`` are wrapped once, per component).
"""

from __future__ import annotations

import logging
from typing import Any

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


def install(connections: list[Connection]) -> None:
    """Apply every non-identity transform to its target's input buffer after each gather
    (the target then lists them in ``input_transforms``: (position, factor, offset))."""
    per: dict[str, tuple[Any, list[tuple[int, float, float]]]] = {}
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
            per.setdefault(comp.name, (comp, []))[1].append((pos, f, o))
    for target, items in per.values():  # ``Any``: the component's methods are wrapped
        idx = np.array([p for p, _, _ in items], dtype=np.intp)
        fac = np.array([f for _, f, _ in items])
        off = np.array([o for _, _, o in items])
        _wrap(target, idx, fac, off)
        target.input_transforms = list(zip(idx.tolist(), fac.tolist(), off.tolist()))


def _wrap(comp: Any, idx: np.ndarray, fac: np.ndarray, off: np.ndarray) -> None:
    """``push_inputs`` and ``start`` of ``comp`` wrapped: the transforms first."""
    buf = comp.in_buf
    push, start = comp.push_inputs, comp.start

    def push_inputs():
        buf[idx] = buf[idx] * fac + off
        push()

    def start_(t0):
        buf[idx] = buf[idx] * fac + off
        start(t0)

    comp.push_inputs = push_inputs
    comp.start = start_
