"""Preallocated recording of selected bus slots, one row per communication point."""

from __future__ import annotations

import numpy as np


class Recorder:
    """Rows are written by index into one preallocated array: no per-step allocation."""

    def __init__(self, names: list[str], index: np.ndarray, n_rows: int):
        self.names = list(names)
        self.index = np.asarray(index, dtype=np.intp)
        self.data = np.full((n_rows, len(self.names)), np.nan)
        self.ticks = np.zeros(n_rows, dtype=np.int64)
        self.rows = 0

    def record(self, tick: int, bus: np.ndarray) -> None:
        row = self.rows
        np.take(bus, self.index, out=self.data[row])
        self.ticks[row] = tick
        self.rows = row + 1

    def filled(self) -> tuple[np.ndarray, np.ndarray]:
        """(ticks, data) of the rows written so far."""
        return self.ticks[: self.rows], self.data[: self.rows]
