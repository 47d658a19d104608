"""What the three FMU adapters share: one :class:`cosim.fmi.model.FmuModel` and its ports.

``FmuAdapter`` (every FMU adapter: co-simulation, Model Exchange, isolated) holds the model,
the component's :class:`cosim.fmi.model.FmuPorts` (the same dicts as ``inputs``, ``outputs``,
``parameters``, so that port aliases renaming them in place rename both) and lays the ports
out by FMI type, finds the buffer of each port (float, wide or object bus), gives the
inputs' values before the run and keeps the bus slots that show an event's new input value
(every FMU sets an unconnected input once, when an event fires). ``CoSimulationAdapter`` adds
what the system builder asks of a co-simulation FMU, in process or isolated: the declared
feedthrough, event value checks and the variables it does not carry.
"""

from __future__ import annotations

import numpy as np

from cosim.components.base import TYPE_ORDER, Component
from cosim.errors import ComponentError, ScenarioError
from cosim.fmi.model import FmuModel, FmuPorts
from cosim.fmi.status import FATAL, FmuLog
from cosim.ports import FLOAT_BUS, WIDE_BUS, Port


def show_event_value(const_slots: dict, port_name: str, values: list) -> None:
    """An event set an unconnected input: write its new value into the bus slots that record it."""
    if port_name in const_slots:
        target, slots = const_slots[port_name]
        for slot, v in zip(slots, values):
            target[slot] = float(v) if target.dtype == np.float64 else v


class FmuAdapter(Component):
    """A component whose ports come from an FMU model."""

    model: FmuModel
    fmu_ports: FmuPorts
    sets_event_inputs = True  # an event sets an unconnected input once (never every step)

    def _use_model(self, model: FmuModel, where: str, ports: FmuPorts | None = None) -> None:
        """Take the model (and the ports another adapter already checked, if given)."""
        self.model, self.where = model, where
        self.path, self.md, self.calls, self.fmi3 = model.path, model.md, model.calls, model.fmi3
        self.fmu_ports = ports if ports is not None else model.ports(where)
        fp = self.fmu_ports
        self.inputs, self.outputs, self.parameters = fp.inputs, fp.outputs, fp.parameters
        self._settable = fp.settable  # read (and extended) by port aliases
        self._flog = FmuLog(self.name, f"component {self.name!r} ({self.path.name})")
        self.log = self._flog.log
        self._t = 0.0  # the time of the call in progress, for messages
        self._state = "none"  # none | instantiated | initialization | step | stopped | failed | fatal
        #: unconnected input -> (bus, slots) recording it; filled by the system builder
        self._const_slots: dict[str, tuple[np.ndarray, list[int]]] = {}

    # -- status handling (cosim.fmi.status) -------------------------------------------------
    @property
    def _last_message(self) -> str:
        return self._flog.last_message

    def _check(self, status: int, call: str) -> None:
        """The status of a raw call: OK passes, Warning is logged, anything worse raised."""
        error = self._flog.returned(status, call, self._t)
        if error is not None:
            self._state = "fatal" if status == FATAL else "failed"
            raise error

    def _guard(self, call: str, fn, *args):
        """Run an fmpy high-level call, turning its exceptions into ComponentError."""
        try:
            return fn(*args)
        except ComponentError:
            raise
        except Exception as exc:  # fmpy raises on status Error or worse
            raise self._flog.failed(call, exc, self._t) from None

    def output_layout(self) -> list[Port]:
        # contiguous per FMI type so each type is one batched get call
        return sorted(self.outputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    def input_layout(self) -> list[Port]:
        return sorted(self.inputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    def metadata(self) -> dict:
        return self.model.metadata(self.name)

    def _target(self, port: Port, output: bool) -> np.ndarray:
        """The buffer a port's elements live in: bus (outputs) or input buffer, of its bus."""
        if port.bus == FLOAT_BUS:
            buf = self.bus if output else self.in_buf
        elif port.bus == WIDE_BUS:
            buf = self.wide_bus if output else self.wide_in
            if port.fmi_type == "UInt64" and buf is not None:
                buf = buf.view(np.uint64)
        else:
            buf = self.object_bus if output else self.object_in
        assert buf is not None  # bound before initialize
        return buf

    def initial_value(self, name: str) -> list:
        """The value an input holds before the run: its ``parameters:`` value, else its start."""
        return self.fmu_ports.initial_value(name)

    def show_event_inputs(self, port: Port, target: np.ndarray, slots: list[int]) -> None:
        """An event that sets unconnected input ``port`` also writes ``slots`` of ``target``."""
        self._const_slots[port.name] = (target, slots)


class CoSimulationAdapter(FmuAdapter):
    """A co-simulation FMU as the system builder sees it (in process or isolated)."""

    kind = "fmu"

    def _use_model(self, model: FmuModel, where: str, ports: FmuPorts | None = None) -> None:
        super()._use_model(model, where, ports)
        fp = self.fmu_ports
        self.not_carried = fp.not_carried
        self.not_carried_by_name = fp.not_carried_by_name
        self.direct_feedthrough = any(deps for deps, _ in fp.dependencies.values())

    def feedthrough(self) -> dict[str, tuple[set[str], bool]]:
        """From the model description's ModelStructure (an output it omits may depend on all)."""
        return self.fmu_ports.feedthrough()

    def check_value(self, name: str, value, where: str) -> None:
        """Build-time check of an event's value for a parameter or input (ScenarioError if bad)."""
        if name in self.parameters and self.parameters[name].variability != "tunable":
            raise ScenarioError(
                f"event target {f'{self.name}.{name}'!r} is a {self.parameters[name].variability} "
                "parameter; only tunable parameters can change during a run",
                where=where,
            )
        port = self._settable.get(name)
        kind = f" ({port.dtype})" if port is not None else ""
        self.fmu_ports.resolve(name, value, where, label=f"event target '{self.name}.{name}'{kind}")
