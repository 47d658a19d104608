"""Preallocated recording of selected bus slots, one row per communication point."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .observers import Observer

if TYPE_CHECKING:
    from .system import System


class Recorder(Observer):
    """Rows are written by index into one preallocated array: no per-step allocation."""

    def __init__(self, names: list[str], index: np.ndarray, n_rows: int):
        self.names = list(names)
        self.index = np.asarray(index, dtype=np.intp)
        self.data = np.full((n_rows, len(self.names)), np.nan)
        self.ticks = np.zeros(n_rows, dtype=np.int64)
        self.rows = 0

    @classmethod
    def for_system(cls, system: System) -> Recorder:
        """A recorder of the system's ``record:`` selection, one row per communication point."""
        return cls(system.record_names, system.record_index, system.n_steps + 1)

    def record(self, tick: int, bus: np.ndarray) -> None:
        row = self.rows
        np.take(bus, self.index, out=self.data[row])
        self.ticks[row] = tick
        self.rows = row + 1

    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        self.record(k, bus)

    def filled(self) -> tuple[np.ndarray, np.ndarray]:
        """(ticks, data) of the rows written so far."""
        return self.ticks[: self.rows], self.data[: self.rows]
