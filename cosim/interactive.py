"""Step a system by hand, as fmpy's ``FMU2Slave`` or libcosim's ``execution.step`` users do.

``open_system`` builds the same System and Master that ``cosim run`` uses, initializes it,
and hands back a :class:`Simulation`: step it, read any signal by name, change a parameter
or an unconnected input between steps, and close it (also on an exception, via ``with``)::

    with cosim.open_system("examples/two_masses.yaml", variant="jacobi") as sim:
        sim.step(100)
        sim["m1.x"], sim.time
        sim.set("spring.k", 10.0)
        sim.run_until(5.0)
        sim.results["m1.x"]          # everything recorded so far
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cosim.api import fmpy_style_overrides, load_any, record_every
from cosim.errors import ComponentError, CosimError, ScenarioError
from cosim.execution.master import Master
from cosim.execution.observers import Outcome
from cosim.ports import split_element
from cosim.results.run_files import RunFiles
from cosim.results.store import Results
from cosim.scenario.schema import LoadedScenario
from cosim.system.build import System, build_system
from cosim.system.factory import isolation_default


class Simulation:
    """One variant, initialized and ready to step. Use :func:`open_system` to make one."""

    def __init__(self, loaded: LoadedScenario, variant: str | None = None, out: str | Path | None = None):
        self.loaded = loaded
        self.variant = variant or "base"
        self.system: System = build_system(loaded, variant)
        self.master = Master(self.system, progress=False)
        self.master.recorder.step_every = record_every(self.system.scenario)  # record_interval:
        self.files = None
        if out is not None:
            self.files = RunFiles(Path(out) / (variant or "base"), loaded, variant, self.master.recorder)
            self.master.observers.insert(1, self.files)
        self._outputs = sum(c.n_out for c in self.system.components)
        self._guard(self.master.begin)

    # -- stepping ------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The current communication point."""
        return self.master.time(self.master.k)

    @property
    def steps_left(self) -> int:
        return self.system.n_steps - self.master.k

    def step(self, n: int = 1) -> float:
        """Advance ``n`` communication steps; returns the new time."""
        self._check_open()
        if n > self.steps_left:
            raise CosimError(
                f"cannot step {n} steps at t={self.time:g}: only {self.steps_left} "
                f"left before the stop time {self.system.scenario.time.stop:g}"
            )
        self._guard(self.master.advance, n)
        return self.time

    def run_until(self, t: float) -> float:
        """Step to the first communication point at or after ``t`` (at most the stop time)."""
        tm = self.system.scenario.time
        target = min(self.system.n_steps, int(np.ceil((t - tm.start) / tm.step - 1e-9)))
        if target > self.master.k:
            self.step(target - self.master.k)
        return self.time

    # -- values ----------------------------------------------------------------------------
    def __getitem__(self, name: str) -> float | np.ndarray:
        """A signal's current value: ``sim['m1.x']``, an element ``sim['q[2]']``, or a whole
        array port ``sim['plant.q']`` (a copy)."""
        values = self.system.bus[self._slots(name)]
        scalar = len(values) == 1 and (name.endswith("]") or not self._is_array(name))
        return float(values[0]) if scalar else values.copy()

    def set(self, name: str, value: Any) -> None:
        """Change a parameter or an unconnected input before the next step, as an event of the
        scenario does: refused (ScenarioError) with the message ``events:`` gives -- a fixed
        parameter, a connected input, a value of the wrong type or size."""
        self._check_open()
        comp_name, _, port = name.partition(".")
        comp = self._component(comp_name)
        where = f"Simulation.set({name!r})"
        if port in comp.inputs:
            if any(c.dst.component is comp and c.dst.port.name == port for c in self.system.connections):
                raise ScenarioError(
                    f"event target {name!r} is a connected input; the connection "
                    "would overwrite it. Set a parameter or an unconnected input",
                    where=where,
                )
            comp.check_value(port, value, where)
            if comp.sets_event_inputs:  # the component sets it (and shows it on the bus)
                self._guard(comp.set_value, port, value)
            else:
                slots = self._slots(name)
                self.system.bus[slots] = np.broadcast_to(np.asarray(value, dtype=float), len(slots))
        elif port in comp.parameters:
            comp.check_value(port, value, where)
            self._guard(comp.set_value, port, value)
        else:
            raise ScenarioError(
                f"{comp_name} has no parameter or input {port!r}; parameters: "
                f"{', '.join(comp.parameters) or '(none)'}; inputs: "
                f"{', '.join(comp.inputs) or '(none)'}"
            )

    @property
    def results(self) -> Results:
        """Every row recorded so far (the scenario's ``record:`` selection)."""
        times, data = self.master.recorder.filled()
        status = self.master.outcome.status if self.master.outcome else "running"
        names = self.system.record_names
        return Results(times, names, data.copy(), {"status": status}, name=self.variant)

    # -- ending ----------------------------------------------------------------------------
    def close(self) -> Outcome:
        """Terminate the components (and write the run's files, when ``out`` was given)."""
        if self.master.outcome is None and self.master.k < self.system.n_steps:
            self.master._ending = ("interrupted", f"closed at t={self.time:g}", None)
        return self.master.end()

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.master.outcome else f"t={self.time:g}"
        return f"<Simulation {self.loaded.name} {state}, {self.steps_left} steps left>"

    # -- helpers ---------------------------------------------------------------------------
    def _guard(self, fn, *args):
        """A component failure ends the run (components terminated), then propagates."""
        try:
            return fn(*args)
        except CosimError as exc:
            if isinstance(exc, ComponentError):
                self.master.fail(exc)
                self.master.end()
            raise

    def _is_array(self, name: str) -> bool:
        comp_name, _, port = name.partition(".")
        comp = self._component(comp_name)
        p = comp.outputs.get(port) or comp.inputs.get(port)
        return bool(p is not None and (p.is_array or p.size > 1))

    def _check_open(self) -> None:
        if self.master.outcome is not None:
            raise CosimError(
                f"the simulation is closed ({self.master.outcome.status}: {self.master.outcome.stop_reason})"
            )

    def _component(self, name: str):
        try:
            return self.system.component(name)
        except StopIteration:
            names = ", ".join(c.name for c in self.system.components)
            raise ScenarioError(f"unknown component {name!r}; components: {names}") from None

    def _slots(self, name: str) -> list[int]:
        """Bus slots of an output or input, a whole port or one element ``port[i]``."""
        comp_name, _, port_text = name.partition(".")
        comp = self._component(comp_name)
        base, index = split_element(port_text)
        if port_text in comp.outputs or port_text in comp.inputs:
            base, index = port_text, None
        port = comp.outputs.get(base) or comp.inputs.get(base)
        if port is None or (index is not None and not 1 <= index <= port.size):
            signals = ", ".join([*comp.outputs, *comp.inputs]) or "(none)"
            raise ScenarioError(f"{comp_name} has no signal {port_text!r}; outputs and inputs: {signals}")
        if base in comp.outputs:
            first = comp.out_offsets[base]
            slots = list(range(first, first + port.size))
        else:
            gather = self.system.gather_of(comp.name).slots
            first = comp.in_offsets[base]
            slots = [int(i) for i in gather[first : first + port.size]]
        return slots if index is None else [slots[index - 1]]


def open_system(
    scenario: str | Path | dict | LoadedScenario,
    variant: str | None = None,
    out: str | Path | None = None,
    overrides: dict | None = None,
    isolation: str | None = None,
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
) -> Simulation:
    """An initialized :class:`Simulation` of one variant; ``out`` also writes its run files.

    ``scenario`` is anything :func:`cosim.run_scenario` accepts: a scenario file or dict, an SSP
    (``.ssp``, ``.ssd``), an ``OspSystemStructure.xml`` or an ``.fmu`` (on its own); the other
    arguments are those of ``run_scenario``."""
    loaded = load_any(scenario)
    extra = fmpy_style_overrides(loaded, start_values, output_variables, output_interval)
    for more in (overrides, extra):
        if more:
            loaded = loaded.with_overrides(more)
    with isolation_default(isolation):
        return Simulation(loaded, variant, out)
