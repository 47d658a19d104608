"""Preallocated recording of selected bus slots, one row per communication point.

Each recorded column lives on one bus (float, wide or object; see ``cosim.ports``); the
recorder keeps one preallocated array per bus and fills a row of each with ``np.take``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cosim.execution.observers import Observer
from cosim.ports import FLOAT_BUS, OBJECT_BUS, TYPES, WIDE_BUS

if TYPE_CHECKING:
    from cosim.system.build import System


def column_dtype(type_name: str):
    """The numpy dtype results use for a recorded column of this type."""
    info = TYPES.get(type_name)
    if info is None or info.dtype in ("Real", "Boolean"):
        return np.float64
    if info.dtype == "Integer":
        return np.uint64 if type_name == "UInt64" else np.int64
    return object


class RecordedColumns(list):
    """One typed 1-D array per recorded name (a list of columns), that also slices like the
    (rows x names) 2-D array it replaces: ``cols[a:b]`` are rows a..b (again as columns),
    ``cols[:, j]`` is column j, ``cols.shape`` is (rows, names). Iterating gives the columns."""

    def __getitem__(self, key):
        if isinstance(key, slice):
            return RecordedColumns(c[key] for c in self)
        if isinstance(key, tuple) and len(key) == 2:
            rows, col = key
            if isinstance(col, slice):
                return RecordedColumns(c[rows] for c in list.__getitem__(self, col))
            return list.__getitem__(self, col)[rows]
        return list.__getitem__(self, key)

    @property
    def shape(self) -> tuple[int, int]:
        return (len(list.__getitem__(self, 0)) if len(self) else 0, len(self))


class Recorder(Observer):
    """Rows are written by index into preallocated arrays: no per-step allocation."""

    def __init__(
        self,
        names: list[str],
        index: np.ndarray,
        n_rows: int,
        buses: list[str] | None = None,
        types: list[str] | None = None,
        wide_bus: np.ndarray | None = None,
        object_bus: np.ndarray | None = None,
    ):
        self.names = list(names)
        index = np.asarray(index, dtype=np.intp)
        self.buses = list(buses) if buses is not None else [FLOAT_BUS] * len(self.names)
        self.types = list(types) if types is not None else [""] * len(self.names)
        self.wide_bus, self.object_bus = wide_bus, object_bus
        self._where: list[tuple[str, int]] = []  # column -> (bus, column in that bus's data)
        per_bus: dict[str, list[int]] = {FLOAT_BUS: [], WIDE_BUS: [], OBJECT_BUS: []}
        for slot, bus in zip(index, self.buses):
            self._where.append((bus, len(per_bus[bus])))
            per_bus[bus].append(int(slot))
        self.index = np.asarray(per_bus[FLOAT_BUS], dtype=np.intp)
        self._wide_index = np.asarray(per_bus[WIDE_BUS], dtype=np.intp)
        self._object_index = np.asarray(per_bus[OBJECT_BUS], dtype=np.intp)
        self.data = np.full((n_rows, len(self.index)), np.nan)
        self.wide_data = np.zeros((n_rows, len(self._wide_index)), dtype=np.int64)
        self.object_data = np.empty((n_rows, len(self._object_index)), dtype=object)
        self._has_wide, self._has_object = len(self._wide_index) > 0, len(self._object_index) > 0
        self.ticks = np.zeros(n_rows, dtype=np.int64)
        self.rows = 0

    @classmethod
    def for_system(cls, system: System) -> Recorder:
        """A recorder of the system's ``record:`` selection, one row per communication point."""
        return cls(
            system.record_names,
            system.record_index,
            system.n_steps + 1,
            buses=system.record_bus or None,
            types=system.record_types or None,
            wide_bus=system.wide_bus,
            object_bus=system.object_bus,
        )

    def record(self, tick: int, bus: np.ndarray) -> None:
        row = self.rows
        bus.take(self.index, out=self.data[row])
        if self._has_wide:
            assert self.wide_bus is not None  # given with any wide column
            self.wide_bus.take(self._wide_index, out=self.wide_data[row])
        if self._has_object:
            assert self.object_bus is not None  # given with any object column
            self.object_bus.take(self._object_index, out=self.object_data[row])
        self.ticks[row] = tick
        self.rows = row + 1

    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        row = self.rows  # the body of ``record``, inlined: this runs every step
        bus.take(self.index, out=self.data[row])
        if self._has_wide:
            assert self.wide_bus is not None  # given with any wide column
            self.wide_bus.take(self._wide_index, out=self.wide_data[row])
        if self._has_object:
            assert self.object_bus is not None  # given with any object column
            self.object_bus.take(self._object_index, out=self.object_data[row])
        self.ticks[row] = k
        self.rows = row + 1

    def columns(self, start: int = 0, stop: int | None = None) -> RecordedColumns:
        """Rows ``start:stop`` (default: every row written so far) as one array per recorded
        name, typed: float64 (reals, Booleans as 0/1), int64 / uint64 (integers), object (str
        for String, bytes for Binary)."""
        stop = self.rows if stop is None else min(stop, self.rows)
        cols = RecordedColumns()
        for (bus, j), type_name in zip(self._where, self.types):
            dtype = column_dtype(type_name)
            if bus == FLOAT_BUS:
                col = self.data[start:stop, j]
                if dtype is not np.float64 and np.isfinite(col).all():  # NaN stays a float
                    col = col.astype(dtype)
                cols.append(col)
            elif bus == WIDE_BUS:
                col = self.wide_data[start:stop, j]
                cols.append(col.view(np.uint64) if dtype is np.uint64 else col)
            else:
                cols.append(self.object_data[start:stop, j])
        return cols

    def filled(self) -> tuple[np.ndarray, RecordedColumns]:
        """(ticks, columns) of the rows written so far; see :meth:`columns`. For writing a run in
        chunks: ``write_signals(path, times[a:b], names, recorder.columns(a, b), append=a > 0)``."""
        return self.ticks[: self.rows], self.columns()
