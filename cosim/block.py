"""The protocol for Python components: declare ports and parameters, implement ``step``.

A block is a plain class::

    from cosim.block import Block, Input, Output, Parameter

    class Gain(Block):
        \"\"\"y = k u\"\"\"
        u = Input(unit="V")
        y = Output(unit="V")
        k = Parameter(2.0, unit="1", description="gain")
        direct_feedthrough = True          # y depends on u within the same step

        def setup(self, t0):                # optional: initial outputs from initial inputs
            self.y = self.k * self.u

        def step(self, t, dt):              # advance from t to t + dt
            self.y = self.k * self.u

Reading an input or writing an output goes straight to the orchestrator's buffers, so no
per-step allocation or name lookup happens. Scalar ports read as ``float`` (or ``int`` /
``bool``); array ports (``Input(size=5)``) read as a numpy view of the live buffer --
copy its values if you keep them past the step. Parameters are plain attributes, set from the
scenario's ``parameters:`` before ``setup`` and changeable by scenario events.

The ports are bound before ``setup`` and stay bound to the same buffers until ``finish``, so
the views of ``_gather_index`` (the inputs as positions in one buffer, read with one ``take``)
and ``_output_span`` (outputs tiling one slice, written in one assignment) may be prepared in
``setup`` and used in every ``step``. A block used stand-alone (no system) keeps its inputs in
one private buffer and its outputs in another, in declaration order.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.ports import BOOLEAN, REAL, canonical_type


class _PortDecl:
    """A class-level declaration of an input or output port (a data descriptor)."""

    causality = ""

    def __init__(self, size: int = 1, unit: str = "", description: str = "", type: str = REAL, start=0.0):
        if int(size) < 1:
            raise ValueError(f"port size must be >= 1, got {size}")
        self.size = int(size)
        self.unit = unit
        self.description = description
        self.dtype = canonical_type(type)
        self.start = start
        self.name = ""
        self.is_array = self.size > 1

    def __set_name__(self, owner, name):
        self.name = name

    # ``Block._bind`` fills, per block, ``_cosim_slots`` (name -> buffer, start, stop) and
    # ``_cosim_ports`` (name -> the live view of an array port, or (buffer, index) of a scalar):
    # the per-access work is one dict look-up (these run tens of times per step and block).
    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            return self
        if self.is_array:
            return obj._cosim_ports[self.name]
        buf, a = obj._cosim_ports[self.name]
        if self.dtype == REAL:
            return float(buf[a])
        if self.dtype == BOOLEAN:
            return bool(buf[a])
        return int(buf[a])

    def __set__(self, obj: Any, value: Any) -> None:
        if self.is_array:
            obj._cosim_ports[self.name][:] = value
        else:
            buf, a = obj._cosim_ports[self.name]
            buf[a] = value


class Input(_PortDecl):
    """An input port: read it in ``step``; the orchestrator fills it from a connection."""

    causality = "input"


class Output(_PortDecl):
    """An output port: assign it in ``setup`` / ``step``; others read it after the step."""

    causality = "output"


class Parameter:
    """A named constant with a default, set from the scenario's ``parameters:`` mapping."""

    def __init__(self, default, unit: str = "", description: str = "", tunable: bool = True):
        self.default = default
        self.unit = unit
        self.description = description
        self.tunable = tunable
        self.name = ""

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        """The declaration on the class; the block's value (its default until set) on an instance.
        A non-data descriptor: the value a block holds in its ``__dict__`` is read directly."""
        if obj is None:
            return self
        return obj.__dict__.get(self.name, self.default)


class Block:
    """Base class for Python components (see the module docstring for the protocol).

    ``direct_feedthrough``: ``True`` when some output depends on the inputs of the same
    step (a gain, a sum); the orchestrator then orders the block after its sources in
    Gauss-Seidel, and reports a loop made only of such blocks.
    """

    direct_feedthrough: bool = False

    def __init__(self, **parameters):
        declared = self.parameter_declarations()
        unknown = sorted(set(parameters) - set(declared))
        if unknown:
            raise KeyError(", ".join(unknown))
        for name, decl in declared.items():
            value = parameters.get(name, decl.default)
            if isinstance(value, (list, tuple)):
                value = np.asarray(value, dtype=float)
            setattr(self, name, value)
        # Until the orchestrator binds the block, ports live in private buffers so the
        # block can also be used stand-alone (in unit tests, say).
        self._bind_private()

    # -- declarations -------------------------------------------------------------------
    @classmethod
    def _declared(cls, kind: type) -> dict:
        """Class attributes of ``kind`` in declaration order, base classes first."""
        found: dict = {}
        for klass in reversed(cls.__mro__):
            for name, value in vars(klass).items():
                if isinstance(value, kind):
                    found[name] = value
        return found

    @classmethod
    def port_declarations(cls) -> dict[str, _PortDecl]:
        """Inputs and outputs in declaration order (base classes first)."""
        return cls._declared(_PortDecl)

    @classmethod
    def parameter_declarations(cls) -> dict[str, Parameter]:
        return cls._declared(Parameter)

    # -- protocol -------------------------------------------------------------------------
    def setup(self, t0: float) -> None:
        """Called once before the first step, after parameters and initial inputs are set."""

    def step(self, t: float, dt: float) -> None:
        """Advance from ``t`` to ``t + dt``; outputs written here are read after the step."""
        raise NotImplementedError(f"{type(self).__name__} must implement step(t, dt)")

    def finish(self) -> None:
        """Called once after the last step (also after a failed run)."""

    # -- binding to buffers -----------------------------------------------------------------
    def _bind_private(self):
        """Inputs in one private buffer, outputs in another (declaration order), as a system
        lays out each side of a block."""
        slots = {}
        for causality in ("input", "output"):
            decls = [d for d in self.port_declarations().values() if d.causality == causality]
            buf = np.zeros(sum(d.size for d in decls), dtype=float)
            a = 0
            for decl in decls:
                buf[a : a + decl.size] = decl.start
                slots[decl.name] = (buf, a, a + decl.size)
                a += decl.size
        self._bind(slots)

    def _bind(self, slots: dict[str, tuple[np.ndarray, int, int]]):
        """Point every port at a slice of the orchestrator's buffers (done once at build)."""
        self._cosim_slots = slots
        decls = self.port_declarations()
        self._cosim_ports = {
            name: buf[a:b] if decls[name].is_array else (buf, a) for name, (buf, a, b) in slots.items()
        }

    def _gather_index(self, names) -> tuple[np.ndarray, np.ndarray] | None:
        """(buffer, positions) of the elements of the ports ``names`` in order, when they all live
        in one buffer, so that a block can read them with one ``take``; else None."""
        slots = [self._cosim_slots[n] for n in names]
        if not slots or any(buf is not slots[0][0] for buf, _, _ in slots):
            return None
        return slots[0][0], np.concatenate([np.arange(a, b) for _, a, b in slots])

    def _output_span(self, names) -> tuple[np.ndarray, int, dict[str, int]] | None:
        """(buffer, start, name -> offset from start) when the ports ``names`` tile one contiguous
        slice of one buffer, so that a block can write them all in one assignment; else None."""
        slots = [self._cosim_slots[n] for n in names]
        if not slots or any(buf is not slots[0][0] for buf, _, _ in slots):
            return None
        lo = min(a for _, a, _ in slots)
        hi = max(b for _, _, b in slots)
        if sum(b - a for _, a, b in slots) != hi - lo:
            return None
        return slots[0][0], lo, {n: a - lo for n, (_, a, _) in zip(names, slots)}
