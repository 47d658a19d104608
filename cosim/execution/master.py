"""The fixed-step master: owns time, events and observers; the stepping rule is an object.

Time is an integer tick count; the communication point of tick k is ``start + k * step``
and the last one is exactly ``stop``. Per step (compare libcosim's ``execution::step``):
apply the tick's events, let the algorithm step the components, tell the observers, check
the bus for NaN/inf. Every name was resolved by ``system.build_system``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Iterable

import numpy as np

from cosim.errors import ComponentError, FmuRefused
from cosim.execution.algorithms import Algorithm, make_algorithm
from cosim.execution.observers import Observer, Outcome, Progress
from cosim.execution.recorder import Recorder
from cosim.system.build import Event, System


class Master:
    """Runs a built System to its stop time (or to the first failure).

    ``recorder`` (always present) and ``progress`` are observers like any in ``observers``.
    """

    def __init__(
        self,
        system: System,
        progress: bool = True,
        label: str = "",
        observers: Iterable[Observer] = (),
        algorithm: Algorithm | None = None,
    ):
        self.system = system
        self.recorder = Recorder.for_system(system)
        self.algorithm = algorithm or make_algorithm(system)
        self.observers: list[Observer] = [self.recorder, *observers]
        if progress:
            self.observers.append(Progress(label or system.scenario.name))
        self.k = 0
        self.outcome: Outcome | None = None
        self._ending: tuple[str, str, str | None] = ("completed", "reached stop time", None)
        self._events = {e.tick: e for e in system.events if e.tick > 0}
        self._t0_wall = _time.perf_counter()
        self.stopped_by: str | None = None  # a component ended the simulation itself
        self._refused = False

    # -- one run ---------------------------------------------------------------------------
    def run(self) -> Outcome:
        """Initialize, step to the stop time (or the first failure), terminate, report."""
        try:
            self.begin()
            self.advance(self.system.n_steps - self.k)
        except ComponentError as exc:
            self.fail(exc)
        except KeyboardInterrupt:
            self.interrupt()
        return self.end()

    def begin(self) -> None:
        """Tell observers the run starts, then initialize every component (tick 0)."""
        self._t0_wall = _time.perf_counter()
        self._notify("start", self.system)
        self._initialize()

    def advance(self, steps: int = 1) -> None:
        """Step ``steps`` communication steps (fewer at the stop time, or when a component ends
        the simulation itself: then the run is completed early); raises ComponentError."""
        if self.stopped_by is not None:
            return
        self.stopped_by = self._loop(min(self.system.n_steps, self.k + steps))
        if self.stopped_by is not None:
            self._ending = ("completed", self.stopped_by, None)

    def fail(self, error: ComponentError) -> None:
        """Record that the run stops on ``error`` and tell the observers."""
        self._ending = ("failed", str(error), error.where)
        self._refused = isinstance(error, FmuRefused)
        self._notify_failure(error)

    def interrupt(self) -> None:
        self._ending = ("interrupted", f"interrupted by the user at t={self.time(self.k):g}", None)

    def end(self) -> Outcome:
        """Terminate every component (also after a failure), then observers' ``finish``."""
        if self.outcome is not None:
            return self.outcome
        self._notify_quietly("stepping_done")
        for c in self.system.components:
            c.terminate()
        status, reason, where = self._ending
        wall = _time.perf_counter() - self._t0_wall
        self.outcome = Outcome(status, reason, self.k, self.time(self.k), wall, where, self._refused)
        self._notify_finish(self.outcome)
        return self.outcome

    def time(self, k: int) -> float:
        """Communication point of tick ``k``; the last one is exactly ``stop``."""
        tm = self.system.scenario.time
        return tm.stop if k == self.system.n_steps else tm.start + k * tm.step

    def _initialize(self) -> None:
        """Every component enters initialization (FMUs: instantiated, parameters set,
        initialization mode), t0 events apply, then one after the other in dependency order
        each gets its inputs at t0 (one gather, transforms included) and starts (FMUs leave
        initialization mode), so a direct-feedthrough output at t0 reflects its connected input."""
        sysm = self.system
        tm = sysm.scenario.time
        gather = {g.component.name: g for g in sysm.gathers}
        for c in sysm.order:
            c.initialize(tm.start, tm.stop)
        for ev in sysm.events:
            if ev.tick == 0:
                self._apply(ev)
        for c in sysm.order:  # initial outputs, sources before their targets
            gather[c.name].fill(sysm.bus)  # the t0 gather, its transforms applied once
            c.start(tm.start)
        self._after_step(0, tm.start)

    def _loop(self, until: int) -> str | None:
        """Step from tick ``self.k`` to tick ``until``, or until a component ends the simulation
        itself (its reason is returned; the step it completed is recorded)."""
        tm, n = self.system.scenario.time, self.system.n_steps
        events, step, comps = self._events, self.algorithm.step, self.system.components
        while self.k < until:
            k = self.k
            if k in events:
                self._apply(events[k])
            step(k, tm.start + k * tm.step)
            # the row is recorded before k counts it (an interrupt in between must not count a
            # row that was never written); a NaN row is recorded and counted, then refused
            t = self.time(k + 1)
            self._notify_step(k + 1, t)
            self.k = k + 1
            self._check_finite(t)
            for c in comps:
                if c.stop_request and self.k < n:  # at the stop time it changes nothing
                    return c.stop_request
        return None

    def _after_step(self, k: int, t: float) -> None:
        """Observers see the values at tick ``k`` (a NaN row is recorded before the check)."""
        self._notify_step(k, t)
        self._check_finite(t)

    def _notify_step(self, k: int, t: float) -> None:
        bus, last = self.system.bus, k == self.system.n_steps
        for ob in self.observers:
            if ob.step_every == 1 or k % ob.step_every == 0 or last:
                try:
                    ob.step_complete(k, t, bus)
                except Exception as exc:
                    raise self._observer_error(ob, "step_complete", exc, t) from None

    # -- helpers ---------------------------------------------------------------------------
    def _apply(self, event: Event) -> None:
        """The event's actions, in the scenario's order (``cosim.system.events``)."""
        bus = self.system.bus
        for action in event.actions:
            action.apply(bus)

    def _check_finite(self, t: float) -> None:
        bus = self.system.bus
        if math.isfinite(bus.sum()):
            return
        bad = np.flatnonzero(~np.isfinite(bus))
        if not len(bad):  # the sum overflowed but every value is finite
            return
        slot = int(bad[0])
        name = self.system.slot_name(slot)
        comp = name.partition(".")[0]
        raise ComponentError(f"output {name} is {bus[slot]} at t={t:g}", where=f"component {comp!r}", time=t)

    @staticmethod
    def _observer_error(ob: Observer, hook: str, exc: Exception, t: float) -> ComponentError:
        return ComponentError(
            f"{hook} raised {type(exc).__name__}: {exc}", where=f"observer {type(ob).__name__}", time=t
        )

    def _notify(self, hook: str, *args) -> None:
        for ob in self.observers:
            try:
                getattr(ob, hook)(*args)
            except Exception as exc:
                raise self._observer_error(ob, hook, exc, self.time(self.k)) from None

    def _notify_failure(self, error: ComponentError) -> None:
        self._notify_quietly("failure", error)

    def _notify_quietly(self, hook: str, *args) -> None:
        """A hook on the way out: an observer's error is logged (the run's own outcome and
        error stand; ``finish`` still reports a failing observer)."""
        try:
            self._notify(hook, *args)
        except ComponentError as exc:
            import logging

            logging.getLogger("cosim").error("%s", exc)

    def _notify_finish(self, outcome: Outcome) -> None:
        """Every observer's ``finish`` runs, even if one raises (the run's files must be written);
        then the first such error propagates (a full disk must not pass as a finished run)."""
        first: Exception | None = None
        for ob in self.observers:
            try:
                ob.finish(outcome)
            except Exception as exc:
                import logging

                logging.getLogger("cosim").error(
                    "observer %s finish failed: %s: %s", type(ob).__name__, type(exc).__name__, exc
                )
                first = first or exc
        if first is not None:
            raise first
