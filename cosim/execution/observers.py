"""Observers: what watches a run. The master calls them; they never change the system.

Call order, once per run (owned by the master)::

    start(system)                  before any component is initialized
    step_complete(k, t, bus)       after initialization (k = 0, t = start) and after every
                                   communication step (k = 1 .. n); ``bus`` holds every
                                   output and input at t (read it, do not keep it)
    failure(error)                 the run is stopping on ``error`` (a ComponentError), if so
    stepping_done()                no more steps; the components are about to terminate
    finish(outcome)                always, last -- also after a failure or an interrupt

The recorder, the progress bar and a run's files are observers; a user adds their own with
``cosim.run_scenario(..., observers=[...])``. An exception raised by an observer stops the
run as failed, naming the observer. Every method is optional: subclass :class:`Observer`
and override what you need.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from cosim.errors import ComponentError
    from cosim.system.build import System


@dataclass
class Outcome:
    """How a run ended."""

    status: str  # "completed" | "failed" | "interrupted"
    stop_reason: str  # "reached stop time", "stopped by the FMU at t = ..." (completed early), ...
    steps: int  # communication steps completed
    stopped_at: float  # simulated time reached
    wall_time_s: float
    error_where: str | None = None
    refused: bool = False  # failed because a component cannot run here (bad input: exit 2)


class Observer:
    """Base class with no-op hooks. ``step_every`` > 1 asks for every n-th step only."""

    #: call ``step_complete`` only on ticks that are multiples of this (and on the last one)
    step_every = 1

    def start(self, system: System) -> None:
        """Before initialization; ``system`` has the layout (``signal_slot``, ``record_names``)."""

    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        """Tick ``k`` (time ``t``) is complete; every signal's value is in ``bus``."""

    def failure(self, error: ComponentError) -> None:
        """The run is stopping because of ``error``."""

    def stepping_done(self) -> None:
        """No more steps (the run completed, failed or was interrupted); next the components
        terminate -- and an FMU can crash there: make what was recorded durable now."""

    def finish(self, outcome: Outcome) -> None:
        """The run has ended (completed, failed or interrupted); components are terminated."""


class Progress(Observer):
    """A tqdm bar on a terminal, shown only for runs longer than about a second."""

    def __init__(self, label: str, enabled: bool = True):
        self.label, self.enabled = label, enabled
        self.bar = None
        self.done = 0

    def start(self, system: System) -> None:
        total = system.n_steps
        self.step_every = max(1, total // 200)
        if self.enabled:
            from tqdm import tqdm

            # disable=None: no bar when stderr is not a terminal (CI logs, pipes)
            self.bar = tqdm(
                total=total,
                desc=self.label,
                unit="step",
                delay=1.0,
                leave=False,
                dynamic_ncols=True,
                disable=None,
            )

    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        if self.bar is not None:
            self.bar.update(k - self.done)  # tqdm honours ``delay`` and its refresh rate
            self.done = k

    def finish(self, outcome: Outcome) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
