"""The fixed-step master: initialization, Jacobi or Gauss-Seidel stepping, events, recording.

Time is an integer tick count; the communication point of tick k is ``start + k * step``
and the last one is exactly ``stop``. Per step the master only moves numbers between
preallocated buffers (``np.take`` into each component's input buffer) and calls the
components; every name was resolved by ``system.build_system``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from .errors import ComponentError
from .recorder import Recorder
from .system import System


@dataclass
class Outcome:
    """How a run ended."""

    status: str  # "completed" | "failed" | "interrupted"
    stop_reason: str
    steps: int  # communication steps completed
    stopped_at: float  # simulated time reached
    wall_time_s: float
    error_where: str | None = None


class _Progress:
    """A tqdm bar that appears only for runs longer than about a second."""

    def __init__(self, total: int, label: str, enabled: bool):
        self.bar = None
        self.done = 0
        self.every = max(1, total // 200)
        if enabled:
            try:
                from tqdm import tqdm

                # disable=None: no bar when stderr is not a terminal (CI logs, pipes)
                self.bar = tqdm(
                    total=total,
                    desc=label,
                    unit="step",
                    delay=1.0,
                    leave=False,
                    dynamic_ncols=True,
                    disable=None,
                )
            except ImportError:  # pragma: no cover - tqdm is a dependency
                self.bar = None

    def update(self, k: int):
        if self.bar is not None and k % self.every == 0:
            self.bar.update(k - self.done)  # tqdm honours ``delay`` and its refresh rate
            self.done = k

    def close(self):
        if self.bar is not None:
            self.bar.close()


class Master:
    """Runs a built System to its stop time (or to the first failure)."""

    def __init__(self, system: System, progress: bool = True, label: str = ""):
        self.system = system
        self.recorder = Recorder(system.record_names, system.record_index, system.n_steps + 1)
        self.progress = progress
        self.label = label

    # -- helpers ------------------------------------------------------------------------
    def _apply(self, event):
        for kind, comp, name, value, slots in event.actions:
            if kind == "input":
                self.system.bus[slots] = value
            else:
                comp.set_value(name, value)

    def _check_finite(self, t: float):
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

    # -- the run ---------------------------------------------------------------------------
    def run(self) -> Outcome:
        sysm = self.system
        sc = sysm.scenario
        start, step, stop, n = sc.time.start, sc.time.step, sc.time.stop, sysm.n_steps
        bus = sysm.bus
        gather = {c.name: idx for c, idx in sysm.gathers}
        events = {e.tick: e for e in sysm.events}
        order = sysm.order if sc.algorithm == "gauss-seidel" else sysm.components
        plan = [(c, gather[c.name], c.in_buf, c.every) for c in order]
        rec = self.recorder
        progress = _Progress(n, self.label or sc.name, self.progress)
        t0_wall = _time.perf_counter()
        k = 0
        t = start
        status, reason, where = "completed", "reached stop time", None
        try:
            for c in sysm.order:
                c.initialize(start, stop)
            if 0 in events:
                self._apply(events[0])
            for c in sysm.order:  # initial outputs, sources before their targets
                np.take(bus, gather[c.name], out=c.in_buf)
                c.start(start)
            rec.record(0, bus)  # recorded before the check, so a NaN row is kept
            self._check_finite(start)
            jacobi = sc.algorithm == "jacobi"
            while k < n:
                t = start + k * step
                if k and k in events:
                    self._apply(events[k])
                if jacobi:
                    active = []
                    for c, idx, buf, every in plan:
                        if every == 1 or k % every == 0:
                            np.take(bus, idx, out=buf)
                            c.push_inputs()
                            active.append((c, every))
                    for c, every in active:
                        c.do_step(t, step if every == 1 else min(every, n - k) * step)
                        c.pull_outputs()
                else:
                    for c, idx, buf, every in plan:
                        if every == 1 or k % every == 0:
                            np.take(bus, idx, out=buf)
                            c.push_inputs()
                            c.do_step(t, step if every == 1 else min(every, n - k) * step)
                            c.pull_outputs()
                k += 1
                t = stop if k == n else start + k * step
                rec.record(k, bus)
                self._check_finite(t)
                progress.update(k)
        except ComponentError as exc:
            status, reason, where = "failed", str(exc), exc.where
        except KeyboardInterrupt:
            status, reason = "interrupted", f"interrupted by the user at t={t:g}"
        finally:
            for c in sysm.components:
                c.terminate()
            progress.close()
        wall = _time.perf_counter() - t0_wall
        reached = stop if k == n else start + k * step
        return Outcome(status, reason, k, reached, wall, where)
