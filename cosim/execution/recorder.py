"""Recording of selected bus slots, one row per communication point, into a row buffer.

A row is ``1 + n_float + n_wide + n_object`` cells of 8 bytes: the row's time (float64), the
float-bus columns (float64), the wide-bus columns (int64 bits; UInt64 as its two's complement)
and the object-bus columns (int64: a reference into the buffer's heap of String / Binary values,
-1 for None). Rows are written into *segments* of ``seg_rows`` rows that the buffer hands out one
at a time (no whole-run allocation), and the buffer's row counter is stored after each row.

The buffer is :class:`MemoryRows` (segments in memory) unless one is attached before the first
row: a run's files attach a memory-mapped file with the same layout
(``cosim.results.rows.RowFile``; ``docs/results_reports.md`` gives the byte layout, which
compiled code may append to). Reading rows back (:meth:`Recorder.columns`) decodes the cells
into one typed array per recorded name.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from cosim.execution.observers import Observer
from cosim.ports import FLOAT_BUS, OBJECT_BUS, TYPES, WIDE_BUS

if TYPE_CHECKING:
    from cosim.system.build import System

#: rows per segment of the in-memory buffer (a whole number of 4 kB pages for any row width)
MEMORY_SEGMENT_BYTES = 2**20
#: heap value kinds (the file's heap entries carry the same tags)
KIND_STR, KIND_BYTES = 0, 1


def column_dtype(type_name: str):
    """The numpy dtype results use for a recorded column of this type."""
    info = TYPES.get(type_name)
    if info is None or info.dtype in ("Real", "Boolean"):
        return np.float64
    if info.dtype == "Integer":
        return np.uint64 if type_name == "UInt64" else np.int64
    return object


def segment_rows(row_bytes: int, target_bytes: int, n_rows_hint: int | None = None) -> int:
    """Rows per segment: a multiple of 512 (so that a segment is whole 4 kB pages whatever the
    row width), about ``target_bytes``, no more than the run needs (rounded up to 512)."""
    rows = max(512, (target_bytes // max(row_bytes, 8)) // 512 * 512)
    if n_rows_hint is not None and n_rows_hint > 0:
        rows = min(rows, -(-n_rows_hint // 512) * 512)
    return rows


class RowSink(Protocol):
    """Where a recorder's rows go (:class:`MemoryRows`, ``cosim.results.rows.RowFile``)."""

    seg_rows: int
    #: one uint64: rows committed; the recorder stores it after each row
    counter: np.ndarray

    def segment(self, k: int) -> np.ndarray:
        """Storage for rows ``k*seg_rows .. (k+1)*seg_rows``: a (seg_rows, n_cells) float64 array."""
        ...

    def put(self, value: object) -> int:
        """A String / Binary value into the heap; its reference."""
        ...

    def get(self, ref: int) -> object: ...

    def block(self, lo: int, hi: int) -> np.ndarray:
        """Rows lo:hi, as a (hi - lo, n_cells) float64 array."""
        ...


class MemoryRows:
    """The in-memory row buffer: segments allocated as the run goes."""

    def __init__(self, n_cells: int, n_rows_hint: int | None = None):
        self.n_cells = n_cells
        self.seg_rows = segment_rows(8 * n_cells, MEMORY_SEGMENT_BYTES, n_rows_hint)
        self.counter = np.zeros(1, dtype=np.uint64)
        self._segments: list[np.ndarray] = []
        self._heap: list[object] = []

    def segment(self, k: int) -> np.ndarray:
        seg = np.full((self.seg_rows, self.n_cells), np.nan)
        self._segments.append(seg)
        return seg

    def put(self, value: object) -> int:
        self._heap.append(value)
        return len(self._heap) - 1

    def get(self, ref: int) -> object:
        return self._heap[ref]

    def block(self, lo: int, hi: int) -> np.ndarray:
        s = self.seg_rows
        parts = [
            self._segments[k][max(lo - k * s, 0) : min(hi - k * s, s)]
            for k in range(lo // s, -(-hi // s))
            if k < len(self._segments)
        ]
        if len(parts) == 1:
            return parts[0]
        return np.concatenate(parts) if parts else np.empty((0, self.n_cells))


def decode_block(block: np.ndarray, cells: list[tuple[str, int, str]], get) -> list[np.ndarray]:
    """One typed array per (bus, cell, type name) from rows of cells: float64 (reals, Booleans
    as 0/1; an integer on the float bus as int64 when every value is finite), int64 / uint64
    (wide bus), object (str for String, bytes for Binary; ``get`` resolves heap references)."""
    cols: list[np.ndarray] = []
    ints = block.view(np.int64) if block.size else np.empty(block.shape, dtype=np.int64)
    for bus, cell, type_name in cells:
        dtype = column_dtype(type_name)
        if bus == FLOAT_BUS:
            col = block[:, cell]
            if dtype is not np.float64 and np.isfinite(col).all():  # NaN stays a float
                col = col.astype(dtype)
            cols.append(col)
        elif bus == WIDE_BUS:
            col = ints[:, cell]
            cols.append(col.view(np.uint64) if dtype is np.uint64 else col)
        else:
            refs = ints[:, cell]
            uniq, inverse = np.unique(refs, return_inverse=True)
            values = np.empty(len(uniq), dtype=object)
            values[:] = [None if r < 0 else get(int(r)) for r in uniq]
            out = np.empty(len(refs), dtype=object)
            out[:] = values[inverse.reshape(-1)] if len(refs) else []
            cols.append(out)
    return cols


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
    """Rows gathered straight into the row buffer's current segment: no per-step allocation."""

    def __init__(
        self,
        names: list[str],
        index: np.ndarray,
        n_rows: int | None = None,
        buses: list[str] | None = None,
        types: list[str] | None = None,
        wide_bus: np.ndarray | None = None,
        object_bus: np.ndarray | None = None,
    ):
        """``n_rows`` is a hint (the run's communication points): it bounds the first segment."""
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
        self.n_float, self.n_wide, self.n_object = (
            len(self.index),
            len(self._wide_index),
            len(self._object_index),
        )
        self.n_cells = 1 + self.n_float + self.n_wide + self.n_object
        first = {FLOAT_BUS: 1, WIDE_BUS: 1 + self.n_float, OBJECT_BUS: 1 + self.n_float + self.n_wide}
        #: (bus, cell, type name) of each recorded column, in ``names`` order
        self.cells = [(bus, first[bus] + j, t) for (bus, j), t in zip(self._where, self.types)]
        self._has_wide, self._has_object = self.n_wide > 0, self.n_object > 0
        self.n_rows_hint = n_rows
        self.sink: RowSink | None = None
        self._i = self._cap = 0  # row in the current segment, rows per segment (0: none yet)
        self._k = -1  # the current segment
        self._counter = np.zeros(1, dtype=np.uint64)
        self._count: Any = self._counter.data
        self._last: list[tuple[object, int]] = [(object(), -1)] * self.n_object  # (value, heap ref)
        if not (self._has_wide or self._has_object):
            self.step_complete = self._floats_step()  # type: ignore[method-assign]  # the common case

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

    @property
    def rows(self) -> int:
        """Rows written (the buffer's counter)."""
        return int(self._counter[0])

    def attach(self, sink: RowSink) -> None:
        """Write the rows into ``sink`` (before the first row)."""
        if self.rows:
            raise RuntimeError("a row buffer is attached before the first row")
        self.sink = sink
        self._counter = sink.counter
        self._count = sink.counter.data
        self._i = self._cap = 0
        self._k = -1

    def _next_segment(self) -> None:
        if self.sink is None:
            self.attach(MemoryRows(self.n_cells, self.n_rows_hint))
        sink = self.sink
        assert sink is not None
        self._k += 1
        seg = sink.segment(self._k)
        ints = seg.view(np.int64)
        nf, nw = self.n_float, self.n_wide
        self._seg = seg
        self._times: Any = seg[:, 0].data  # cell 0 of each row (a strided memoryview: a cheap store)
        self._fseg = seg[:, 1 : 1 + nf]
        self._wseg = ints[:, 1 + nf : 1 + nf + nw]
        self._oseg = ints[:, 1 + nf + nw :]
        self._cap, self._i = sink.seg_rows, 0

    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        i = self._i
        if i == self._cap:
            self._next_segment()
            i = 0
        bus.take(self.index, out=self._fseg[i])
        if self._has_wide:
            assert self.wide_bus is not None  # given with any wide column
            self.wide_bus.take(self._wide_index, out=self._wseg[i])
        if self._has_object:
            self._put_objects(i)
        self._times[i] = t
        self._i = i + 1
        self._count[0] += 1  # the row is whole: count it (one aligned 8-byte store)

    def _floats_step(self):
        """``step_complete`` when every recorded column is on the float bus: a closure over the
        current segment (this runs every step; cell variables are cheaper than attributes)."""
        rec, index = self, self.index
        i = cap = n = 0
        fseg: Any = None
        times: Any = None
        count: Any = None

        def step_complete(k: int, t: float, bus: np.ndarray) -> None:
            nonlocal i, cap, n, fseg, times, count
            if i == cap:
                rec._next_segment()
                fseg, times, cap, count, i, n = rec._fseg, rec._times, rec._cap, rec._count, 0, rec.rows
            bus.take(index, out=fseg[i])
            times[i] = t
            i += 1
            n += 1
            count[0] = n  # the row is whole: count it

        return step_complete

    def _put_objects(self, i: int) -> None:
        assert self.object_bus is not None and self.sink is not None  # given with any object column
        row, last = self._oseg[i], self._last
        for j, value in enumerate(self.object_bus.take(self._object_index)):
            prev, ref = last[j]
            if value is not prev and not (type(value) is type(prev) and value == prev):
                ref = -1 if value is None else self.sink.put(value)
                last[j] = (value, ref)
            row[j] = ref

    def block(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Rows ``start:stop`` as cells (a (rows, n_cells) float64 array)."""
        stop = self.rows if stop is None else min(stop, self.rows)
        if self.sink is None or stop <= start:
            return np.empty((0, self.n_cells))
        return self.sink.block(start, stop)

    def times(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """The time of rows ``start:stop``."""
        return np.array(self.block(start, stop)[:, 0])

    def columns(self, start: int = 0, stop: int | None = None) -> RecordedColumns:
        """Rows ``start:stop`` (default: every row written so far) as one array per recorded
        name, typed: float64 (reals, Booleans as 0/1), int64 / uint64 (integers), object (str
        for String, bytes for Binary)."""
        block = self.block(start, stop)
        get = self.sink.get if self.sink is not None else None
        return RecordedColumns(np.array(c) for c in decode_block(block, self.cells, get))

    def filled(self) -> tuple[np.ndarray, RecordedColumns]:
        """(times, columns) of the rows written so far; see :meth:`columns`."""
        return self.times(), self.columns()
