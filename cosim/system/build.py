"""Build a runnable System from a merged scenario: the pipeline of the system's stages.

Everything name-based happens here, once: connections are resolved to integer slots of
one shared float64 signal bus, recorded signals to a slot index array, events to ticks.
The master then only moves numbers. The stages, in order:

1. components -- an adapter per scenario entry (``factory``; no FMU instantiated yet);
2. connections -- the scenario's ``a.y -> b.u`` resolved to ports and checked (``connections``);
3. bus layout -- output slots, constant slots for unconnected inputs, the buses (``layout``);
4. wiring -- every component bound to the buses, with its gathers (``wiring``);
5. records -- every signal by name, the recorded ones, the outputs read (``records``);
6. event plan -- events as typed actions at ticks (``events``);
7. order -- the dependency order, algebraic loops refused (``order``);
8. warnings -- what the run will say but not refuse;
9. transforms -- unit conversion and factor/offset on the inputs, part of each component's
   gather (``transforms``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cosim.components import Component
from cosim.scenario.schema import LoadedScenario, Scenario
from cosim.system.connections import Connection, Endpoint, PortNotFound, resolve_connections
from cosim.system.events import Event, SetValue, WriteInput, plan_events, show_event_inputs
from cosim.system.factory import build_component
from cosim.system.layout import lay_out_bus
from cosim.system.order import dependency_order
from cosim.system.records import Records, choose_records, list_signals, mark_read_outputs
from cosim.system.transforms import input_transforms
from cosim.system.wiring import Gather, bind_components

__all__ = [
    "Connection",
    "Endpoint",
    "Event",
    "Gather",
    "PortNotFound",
    "SetValue",
    "System",
    "WriteInput",
    "build_system",
]


@dataclass
class System:
    scenario: Scenario
    components: list[Component]
    order: list[Component]
    connections: list[Connection]
    bus: np.ndarray
    gathers: list[Gather]  # per component, in ``components`` order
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

    def gather_of(self, name: str) -> Gather:
        """The gather (bus slots, transform) filling component ``name``'s input buffer."""
        return next(g for g in self.gathers if g.component.name == name)

    def slot_name(self, slot: int) -> str:
        """The signal (component.port[i]) living in a bus slot, for error messages."""
        return self.slot_names[slot]

    def signal_slot(self, name: str) -> int:
        """The bus slot of a signal (``component.port`` or ``component.port[i]``), for observers."""
        try:
            return self.slot_names.index(name)
        except ValueError:
            raise KeyError(f"no signal {name!r} on the bus") from None


def build_system(loaded: LoadedScenario, variant: str | None = None) -> System:
    """Instantiate adapters (no FMU instantiated yet), resolve wiring, allocate buffers:
    the stages of the module docstring, in order."""
    sc = loaded.get(variant)
    comps = {name: build_component(name, spec, loaded) for name, spec in sc.components.items()}
    components = list(comps.values())
    connections = resolve_connections(sc, comps, loaded)
    layout = lay_out_bus(components, connections)
    gathers = bind_components(components, layout)
    signals = list_signals(components, layout)
    records = choose_records(sc, loaded, signals)
    mark_read_outputs(components, connections, records)
    events = plan_events(sc, comps, layout, loaded)
    show_event_inputs(components, layout)
    order = dependency_order(components, connections, loaded)
    not_carried = {c.name: list(c.not_carried) for c in components if c.not_carried}
    system = System(
        scenario=sc,
        components=components,
        order=order,
        connections=connections,
        bus=layout.bus,
        gathers=gathers,
        record_names=records.names,
        record_index=records.index,
        record_units=records.units,
        events=events,
        n_steps=sc.time.n_steps,
        slot_names=signals.slot_names,
        wide_bus=layout.wide_bus,
        object_bus=layout.object_bus,
        record_bus=records.bus,
        record_types=records.types,
        not_carried=not_carried,
        warnings=build_warnings(records, not_carried),
    )
    transforms = input_transforms(connections)
    for g in gathers:
        g.transform = transforms.get(g.component.name)
    return system


def build_warnings(records: Records, not_carried: dict[str, list[str]]) -> list[str]:
    """What the run reports but does not refuse: nothing recorded; variables not carried (one
    line per component, the first three of them)."""
    warnings = []
    if not records.names:
        warnings.append(
            "nothing is recorded: the components have no outputs and record: names "
            "nothing; the run's results will be empty"
        )
    for name, lines in not_carried.items():
        more = f"; and {len(lines) - 3} more (cosim inspect lists them)" if len(lines) > 3 else ""
        warnings.append(f"{name}: not carried: {'; '.join(lines[:3])}{more}")
    return warnings
