"""The interface every component adapter implements, and the order of its calls.

Call order, once per run (owned by the master):

1. ``bind(bus, out_slot, in_buf)`` -- the system gives the component a slice of the shared
   signal bus for its outputs and a buffer for its inputs (both preallocated float64).
2. ``initialize(t0, t_stop)`` -- parameters applied, initialization done, outputs at t0
   written into the bus.
3. ``start(t0)`` -- after every component is initialized and the inputs hold the values
   at t0 (Python blocks compute initial outputs here).
4. Per step: ``push_inputs()`` (inputs -> component), ``do_step(t, dt)``,
   ``pull_outputs()`` (component -> bus).
5. ``terminate()`` -- always, also after a failure.
"""

from __future__ import annotations

import numpy as np

from ..ports import BOOLEAN, INTEGER, REAL, Port

TYPE_ORDER = {REAL: 0, INTEGER: 1, BOOLEAN: 2}


class Component:
    """Base class of the adapters; holds ports and the buffer layout."""

    kind = ""

    def __init__(self, name: str, every: int = 1):
        self.name = name
        self.every = every
        self.inputs: dict[str, Port] = {}
        self.outputs: dict[str, Port] = {}
        self.parameters: dict[str, Port] = {}
        self.direct_feedthrough = False
        self.bus: np.ndarray | None = None
        self.out_start = 0
        self.in_buf: np.ndarray | None = None
        self.in_offsets: dict[str, int] = {}
        self.out_offsets: dict[str, int] = {}

    # -- layout: outputs and inputs ordered by type (Real, Integer, Boolean) -----------
    @staticmethod
    def _ordered(ports: dict[str, Port]) -> list[Port]:
        return sorted(ports.values(), key=lambda p: TYPE_ORDER[p.dtype])

    def output_layout(self) -> list[Port]:
        return self._ordered(self.outputs)

    def input_layout(self) -> list[Port]:
        return self._ordered(self.inputs)

    @property
    def n_out(self) -> int:
        return sum(p.size for p in self.outputs.values())

    @property
    def n_in(self) -> int:
        return sum(p.size for p in self.inputs.values())

    def assign_offsets(self, out_start: int) -> None:
        """Lay out outputs from ``out_start`` in the bus and inputs from 0 in the input buffer."""
        self.out_start = out_start
        offset = out_start
        for port in self.output_layout():
            self.out_offsets[port.name] = offset
            offset += port.size
        offset = 0
        for port in self.input_layout():
            self.in_offsets[port.name] = offset
            offset += port.size

    def bind(self, bus: np.ndarray, out_start: int, in_buf: np.ndarray) -> None:
        """Remember where outputs go in the bus and where inputs arrive."""
        self.assign_offsets(out_start)
        self.bus, self.in_buf = bus, in_buf

    def port(self, name: str) -> Port | None:
        return self.inputs.get(name) or self.outputs.get(name) or self.parameters.get(name)

    def all_ports(self) -> dict[str, Port]:
        return {**self.parameters, **self.inputs, **self.outputs}

    # -- protocol ----------------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        raise NotImplementedError

    def start(self, t0: float) -> None:
        """Hook after all components are initialized and inputs hold their t0 values."""

    def push_inputs(self) -> None:
        raise NotImplementedError

    def do_step(self, t: float, dt: float) -> None:
        raise NotImplementedError

    def pull_outputs(self) -> None:
        raise NotImplementedError

    def set_value(self, name: str, value) -> None:
        """Change a tunable parameter during the run (scenario events)."""
        raise NotImplementedError

    def terminate(self) -> None:
        pass

    def metadata(self) -> dict:
        return {"name": self.name, "kind": self.kind}
