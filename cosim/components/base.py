"""The interface every component adapter implements, and the order of its calls.

Call order, once per run (owned by the master):

1. ``bind(bus, out_slot, in_buf)`` -- the system gives the component a slice of the shared
   signal bus for its outputs and a buffer for its inputs (both preallocated float64);
   components with Int64/UInt64 or String/Binary ports also get ``bind_side`` (the wide and
   object buses), and ``driven_inputs`` / ``read_outputs`` say what the scenario uses.
2. ``initialize(t0, t_stop)`` -- for every component: parameters applied, initialization
   started (an FMU is in initialization mode), outputs known so far written into the bus.
3. ``start(t0)`` -- one component after the other in dependency order (sources first), once
   its inputs hold their t0 values: an FMU sets them and leaves initialization mode, a Python
   block runs ``setup``; then its outputs at t0 are in the bus.
4. Per step: ``push_inputs()`` (inputs -> component), ``do_step(t, dt)``,
   ``pull_outputs()`` (component -> bus). A component that ends the simulation itself (an
   FMU's terminate request) sets ``stop_request`` to the reason; the master ends the run
   after that step, as completed.
5. ``terminate()`` -- always, also after a failure.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.checks import value_problem
from cosim.errors import ScenarioError
from cosim.ports import BINARY, BOOLEAN, BUSES, FLOAT_BUS, INTEGER, OBJECT_BUS, REAL, STRING, WIDE_BUS, Port

TYPE_ORDER = {REAL: 0, INTEGER: 1, BOOLEAN: 2, STRING: 3, BINARY: 4}


class Component:
    """Base class of the adapters; holds ports and the buffer layout."""

    kind = ""
    #: the reason, once the component asked to end the simulation (checked after every step)
    stop_request: str | None = None
    #: how a scenario event reaches an unconnected input. False: its new value is written into
    #: the input's bus slots, which the component reads every step (Python blocks, Model
    #: Exchange FMUs). True: ``set_value`` sets it once, when the event fires (co-simulation
    #: FMUs, which push only their connected inputs); ``show_event_inputs`` says where the
    #: component then shows the value so that it is recorded
    sets_event_inputs = False

    def __init__(self, name: str, every: int = 1):
        self.name = name
        self.every = every
        self.inputs: dict[str, Port] = {}
        self.outputs: dict[str, Port] = {}
        self.parameters: dict[str, Port] = {}
        self.direct_feedthrough = False
        #: problems that did not stop the run (e.g. an FMU that failed or crashed while it was
        #: terminated, after its last step): they go to run.json's ``warnings``
        self.warnings: list[str] = []
        self.bus: np.ndarray | None = None
        self.out_start = 0
        self.in_buf: np.ndarray | None = None
        self.in_offsets: dict[str, int] = {}  # in the input buffer of the port's bus
        self.out_offsets: dict[str, int] = {}  # in the port's bus
        # side buses (None unless the component has Int64/UInt64 or String/Binary ports)
        self.wide_bus: np.ndarray | None = None
        self.object_bus: np.ndarray | None = None
        self.wide_in: np.ndarray | None = None
        self.object_in: np.ndarray | None = None
        self._wide_gather: np.ndarray | None = None
        self._object_gather: np.ndarray | None = None
        self._cross_pos: np.ndarray | None = None
        self._cross_src: np.ndarray | None = None
        #: port name -> 0-based elements driven by a connection (None: every input, every step)
        self.driven_inputs: dict[str, set[int]] | None = None
        #: outputs to read after each step (None: all)
        self.read_outputs: set[str] | None = None
        #: variables of the model that cosim does not carry, one line each ("name (type,
        #: causality): reason"), and the same lines by variable name (for messages)
        self.not_carried: list[str] = []
        self.not_carried_by_name: dict[str, str] = {}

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
        """Output elements on the float bus."""
        return self.n_out_on(FLOAT_BUS)

    @property
    def n_in(self) -> int:
        """Input elements on the float bus (the size of ``in_buf``)."""
        return self.n_in_on(FLOAT_BUS)

    def n_out_on(self, bus: str) -> int:
        return sum(p.size for p in self.outputs.values() if p.bus == bus)

    def n_in_on(self, bus: str) -> int:
        return sum(p.size for p in self.inputs.values() if p.bus == bus)

    def assign_offsets(self, out_start: int, side_starts: dict | None = None) -> None:
        """Lay out outputs from ``out_start`` in the float bus (and from ``side_starts[bus]``
        in the wide and object buses), inputs from 0 in each bus's input buffer."""
        self.out_start = out_start
        if side_starts is None:
            side_starts = getattr(self, "_side_starts", {})
        self._side_starts = dict(side_starts)
        offset = {
            FLOAT_BUS: out_start,
            WIDE_BUS: side_starts.get(WIDE_BUS, 0),
            OBJECT_BUS: side_starts.get(OBJECT_BUS, 0),
        }
        for port in self.output_layout():
            self.out_offsets[port.name] = offset[port.bus]
            offset[port.bus] += port.size
        offset = dict.fromkeys(BUSES, 0)
        for port in self.input_layout():
            self.in_offsets[port.name] = offset[port.bus]
            offset[port.bus] += port.size

    def bind_side(self, wide_bus, object_bus, wide_gather, object_gather, cross=()) -> None:
        """The wide (int64) and object buses, and for each wide / object input element the bus
        slot it reads; ``cross`` lists (wide input position, float bus slot) for integer inputs
        wider than the float-bus output that drives them (Int32 -> Int64)."""
        self.wide_bus, self.object_bus = wide_bus, object_bus
        self._wide_gather = np.asarray(wide_gather, dtype=np.intp)
        self._object_gather = np.asarray(object_gather, dtype=np.intp)
        self.wide_in = np.zeros(len(self._wide_gather), dtype=np.int64)
        self.object_in = np.empty(len(self._object_gather), dtype=object)
        cross = list(cross)
        self._cross_pos = np.asarray([c[0] for c in cross], dtype=np.intp) if cross else None
        self._cross_src = np.asarray([c[1] for c in cross], dtype=np.intp) if cross else None

    def gather_side_inputs(self) -> None:
        """Wide and object inputs from their buses (the float inputs are gathered by the algorithm)."""
        assert self._wide_gather is not None and self._object_gather is not None  # set by bind_side
        if len(self._wide_gather):
            assert self.wide_bus is not None and self.wide_in is not None
            self.wide_bus.take(self._wide_gather, out=self.wide_in)
            if self._cross_pos is not None:
                assert self.bus is not None
                self.wide_in[self._cross_pos] = self.bus[self._cross_src]
        if len(self._object_gather):
            assert self.object_bus is not None and self.object_in is not None
            self.object_bus.take(self._object_gather, out=self.object_in)

    def bind(self, bus: np.ndarray, out_start: int, in_buf: np.ndarray) -> None:
        """Remember where outputs go in the bus and where inputs arrive."""
        self.assign_offsets(out_start)
        self.bus, self.in_buf = bus, in_buf

    def port(self, name: str) -> Port | None:
        return self.inputs.get(name) or self.outputs.get(name) or self.parameters.get(name)

    def all_ports(self) -> dict[str, Port]:
        return {**self.parameters, **self.inputs, **self.outputs}

    def feedthrough(self) -> dict[str, tuple[set[str], bool]]:
        """Output port -> (input ports it depends on within a step, declared?). A Python block
        declares it with ``direct_feedthrough``: every output on every input, or none."""
        deps = set(self.inputs) if self.direct_feedthrough else set()
        return {name: (deps, True) for name in self.outputs}

    # -- what the system builder asks ---------------------------------------------------
    def initial_value(self, name: str) -> list:
        """The values an input holds before the run (one per element; fewer: the rest are 0):
        what its unconnected bus slots are set to. By default the port's start values."""
        return list(self.inputs[name].start or [])

    def check_value(self, name: str, value: Any, where: str) -> None:
        """Build-time check of a scenario event's value for the parameter or unconnected input
        ``name`` (ScenarioError if it cannot be set). By default an input's value must fit its
        port; a parameter is not checked."""
        port = self.inputs.get(name)
        if port is None:
            return
        problem = value_problem(value, port.fmi_type or port.dtype, port.size, port.is_array)
        if problem:
            raise ScenarioError(
                f"event target {f'{self.name}.{name}'!r} ({port.dtype}): {problem}", where=where
            )

    def show_event_inputs(self, port: Port, target: np.ndarray, slots: list[int]) -> None:
        """``port`` is an unconnected input that events may set: its elements are recorded from
        ``target[slots]``. A component whose ``set_value`` applies such events
        (``sets_event_inputs``) writes the new values there; by default nothing to do (the
        event writes the slots itself)."""

    @property
    def gathers_inputs(self) -> bool:
        """Does the algorithm gather this component's float-bus inputs every step? Yes, unless
        events set its unconnected inputs itself (``sets_event_inputs``) and no float-bus
        input is driven by a connection: then nothing it reads from the bus ever changes."""
        if not self.sets_event_inputs:
            return True
        driven = self.driven_inputs
        return any(p.bus == FLOAT_BUS for p in self.inputs.values() if driven is None or p.name in driven)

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

    #: True when ``start_step`` only hands the step to another process and returns (the
    #: Jacobi rule starts those first, so that they compute while the others step)
    steps_elsewhere = False

    def start_step(self, t: float, dt: float) -> None:
        """Begin the step ``t -> t + dt``; ``finish_step`` completes it. In one process both
        together are ``do_step``; an isolated FMU returns at once and finishes later."""
        self.do_step(t, dt)

    def finish_step(self) -> None:
        """Wait for the step begun by ``start_step`` (nothing to wait for in one process)."""

    def set_value(self, name: str, value: Any) -> None:
        """Change a tunable parameter during the run (scenario events)."""
        raise NotImplementedError

    def terminate(self) -> None:
        pass

    def metadata(self) -> dict:
        return {"name": self.name, "kind": self.kind}
