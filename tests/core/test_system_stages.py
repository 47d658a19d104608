"""build_system is a pipeline of stages; what varies by component is asked of the component."""

import re
from pathlib import Path

import numpy as np

from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.system.events import SetValue, WriteInput

from helpers import write_scenario

SYSTEM = Path(__file__).resolve().parents[2] / "cosim" / "system"


def scenario(tmp_path, msd2_fmu, connections=("m1.x -> g.u",), events=None):
    data = {
        "name": "stages",
        "time": {"start": 0.0, "stop": 1.0, "step": 0.1},
        "components": {
            "m1": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": {"k": 4.0}},
            "g": {"python": "cosim.blocks:Gain", "parameters": {"k": 2.0}},
        },
        "connections": list(connections),
        "events": events or [{"at": 0.5, "set": {"m1.F": 3.0, "m1.k": 9.0, "g.k": 5.0}}],
    }
    return load_scenario(write_scenario(tmp_path, data, {"MassSpringDamper.fmu": msd2_fmu}))


def test_events_are_typed_actions_chosen_by_the_component(tmp_path, msd2_fmu):
    system = build_system(scenario(tmp_path, msd2_fmu))
    [event] = system.events
    assert event.tick == 5
    f, k, gk = event.actions
    # an FMU sets an unconnected input itself, once; a block's parameter is set the same way
    assert isinstance(f, SetValue) and (f.component.name, f.name, f.value) == ("m1", "F", 3.0)
    assert isinstance(k, SetValue) and isinstance(gk, SetValue)
    m1, g = system.component("m1"), system.component("g")
    assert m1.sets_event_inputs and not g.sets_event_inputs
    # the FMU's only input is unconnected: nothing to gather per step; the block gathers
    assert not m1.gathers_inputs and g.gathers_inputs


def test_an_event_on_a_block_input_writes_its_bus_slots(tmp_path, msd2_fmu):
    loaded = scenario(tmp_path, msd2_fmu, connections=(), events=[{"at": 0.0, "set": {"g.u": 1.5}}])
    system = build_system(loaded)
    [action] = system.events[0].actions
    assert isinstance(action, WriteInput)
    bus = system.bus.copy()
    action.apply(bus)
    assert bus[action.slots].tolist() == [1.5]
    assert system.slot_name(action.slots[0]) == "g.u"
    assert np.all(np.delete(bus, action.slots) == np.delete(system.bus, action.slots))


def test_system_code_does_not_probe_components():
    """No ``kind ==``, no hasattr/getattr on components, no private fields of other objects."""
    offenders = []
    for path in sorted(SYSTEM.glob("*.py")):
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#")[0]
            if re.search(r"\.kind\s*[!=]=|hasattr\(|getattr\(|\._const_slots", code):
                offenders.append(f"{path.name}:{n}: {line.strip()}")
    assert offenders == []
