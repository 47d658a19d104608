"""The files of one variant's run, written by an observer: ``run.log``, ``run.json``, ``signals.csv``.

``run.json`` exists from the start with ``status: running``, and is rewritten at the end with
how the run ended; ``signals.csv`` holds every row recorded up to the end (or the failure).
"""

from __future__ import annotations

import logging
import time as _time
from pathlib import Path
from typing import TYPE_CHECKING

from .observers import Observer
from .results import Results, write_json, write_signals
from .scenario import scenario_fingerprint

if TYPE_CHECKING:
    from .master import Outcome
    from .recorder import Recorder
    from .scenario import LoadedScenario
    from .system import System


class RunFiles(Observer):
    """Writes one variant's folder; ``results`` holds the recorded signals after ``finish``."""

    def __init__(self, folder: Path, loaded: LoadedScenario, variant: str | None, recorder: Recorder):
        self.folder = Path(folder)
        self.loaded, self.variant, self.recorder = loaded, variant, recorder
        self.name = variant or "base"
        self.handler: logging.Handler | None = None
        self.system: System | None = None
        self.meta: dict = {}
        self.results: Results | None = None

    def start(self, system: System) -> None:
        self.system = system
        self.folder.mkdir(parents=True, exist_ok=True)
        self.handler = logging.FileHandler(self.folder / "run.log", mode="w", encoding="utf-8")
        self.handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        logging.getLogger("cosim").addHandler(self.handler)
        self.meta = self._static_meta(system)
        write_json(self.folder / "run.json", {**self.meta, "status": "running"})

    def finish(self, outcome: Outcome) -> None:
        if self.handler is not None:
            logging.getLogger("cosim").removeHandler(self.handler)
            self.handler.close()
            self.handler = None
        sysm = self.system
        assert sysm is not None, "finish before start"
        tm = sysm.scenario.time
        ticks, data = self.recorder.filled()
        times = tm.start + ticks * tm.step
        if len(times) and ticks[-1] == sysm.n_steps:
            times[-1] = tm.stop
        write_signals(self.folder / "signals.csv", times, sysm.record_names, data)
        sim_time = outcome.stopped_at - tm.start
        self.meta.update(
            {
                "status": outcome.status,
                "stop_reason": outcome.stop_reason,
                "error_where": outcome.error_where,
                "stopped_at": outcome.stopped_at,
                "steps": outcome.steps,
                "wall_time_s": outcome.wall_time_s,
                "real_time_factor": sim_time / outcome.wall_time_s if outcome.wall_time_s > 0 else None,
                "written_at": _time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            }
        )
        write_json(self.folder / "run.json", self.meta)
        self.results = Results(times, sysm.record_names, data, self.meta)

    def _static_meta(self, system: System) -> dict:
        """What is known before the run: scenario, variant, wiring, recorded signals."""
        loaded, sc = self.loaded, system.scenario
        return {
            "scenario": {
                "name": loaded.name,
                "description": loaded.base.description,
                "variant_description": sc.description,
                "file": str(loaded.path),
                "hash": loaded.hash,
                "fingerprint": scenario_fingerprint(sc),
            },
            "variant": self.name,
            "overrides": loaded.overrides(self.variant),
            "algorithm": sc.algorithm,
            "time": sc.time.model_dump(),
            "components": [c.metadata() | {"every": c.every} for c in system.components],
            "order": [c.name for c in system.order],
            "connections": list(sc.connections),
            "signals": {n: {"unit": system.record_units.get(n, "")} for n in system.record_names},
            "phases": [p.model_dump() for p in sc.phases],
            "events": [e.model_dump() for e in sc.events],
            "report": sc.report.model_dump(),
        }
