"""Writing and reading a run's results: ``signals.csv`` and ``run.json`` per variant."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


class Results:
    """Recorded signals of one run, indexable by name: ``res['plant.q[1]']``, ``res.port('plant.q')``.

    Columns are typed: float64 for reals and Booleans (0/1), int64 for integers (uint64 for
    UInt64), object arrays of ``str`` for String and ``bytes`` for Binary.
    """

    def __init__(self, time: np.ndarray, names: list[str], data, meta: dict | None = None):
        self.time = time
        self.names = list(names)
        self.meta = meta or {}
        self._col = {n: i for i, n in enumerate(self.names)}
        if isinstance(data, np.ndarray) and data.ndim == 2:
            self.columns = [data[:, i] for i in range(data.shape[1])]
        else:
            self.columns = list(data)
        if len(self.columns) != len(self.names):
            raise ValueError(f"{len(self.names)} names but {len(self.columns)} columns")

    @property
    def data(self) -> np.ndarray:
        """Every column as one 2-D array: float64 when all columns are numeric, else object."""
        n = len(self.time)
        if not self.columns:
            return np.zeros((n, 0))
        if all(c.dtype != object for c in self.columns):
            return np.column_stack(
                [c.astype(np.float64) if c.dtype != np.float64 else c for c in self.columns]
            )
        return np.column_stack([c.astype(object) for c in self.columns])

    def __contains__(self, name: str) -> bool:
        return name in self._col or f"{name}[1]" in self._col

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[self._col[name]]
        except KeyError:
            raise KeyError(f"no recorded signal {name!r}") from None

    def port(self, name: str) -> np.ndarray:
        """An array port as a (rows, size) array; a scalar port as (rows, 1)."""
        if name in self._col:
            return self.columns[self._col[name]][:, None]
        cols = []
        i = 1
        while f"{name}[{i}]" in self._col:
            cols.append(self.columns[self._col[f"{name}[{i}]"]])
            i += 1
        if not cols:
            raise KeyError(f"no recorded port {name!r}")
        return np.column_stack(cols)

    def as_dict(self) -> dict[str, np.ndarray]:
        return dict(zip(self.names, self.columns))


def _arrow_column(col: np.ndarray):
    import pyarrow as pa

    col = np.asarray(col)
    if col.dtype == object:
        if any(isinstance(v, (bytes, bytearray)) for v in col):  # Binary: hex text
            return pa.array([bytes(v).hex() if v is not None else None for v in col], type=pa.string())
        return pa.array([None if v is None else str(v) for v in col], type=pa.string())
    return pa.array(col)


def write_signals(path: Path, time: np.ndarray, names: list[str], data, append: bool = False) -> None:
    """Write these rows to a CSV with a ``time`` column (pyarrow: fast for 40 000 x 60 values).

    ``data`` is a 2-D array (rows x names) or one 1-D array per name (as
    ``Recorder.columns(start, stop)`` returns them): floats as shortest round-trip text, integers
    as integers (exact beyond 2^53), String as text, Binary as hex. ``append=True`` adds the rows
    to an existing file without a header (for writing a run in chunks).
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    if isinstance(data, np.ndarray) and data.ndim == 2:
        cols = [data[:, i] for i in range(data.shape[1])]
    else:
        cols = list(data)
    columns = [pa.array(np.asarray(time, dtype=np.float64))] + [_arrow_column(c) for c in cols]
    table = pa.Table.from_arrays(columns, names=["time", *names])
    if append:
        with open(path, "ab") as f:
            pacsv.write_csv(table, f, write_options=pacsv.WriteOptions(include_header=False))
    else:
        pacsv.write_csv(table, str(path))


def read_signals(path: Path) -> tuple[np.ndarray, list[str], np.ndarray]:
    """(time, names, data) of a ``signals.csv`` as one 2-D array (rows x names): float64 when every
    column is numeric, else object. :func:`read_columns` keeps each column's own type."""
    time, names, cols = read_columns(path)
    if not cols:
        return time, names, np.zeros((len(time), 0))
    if all(c.dtype != object for c in cols):
        return time, names, np.column_stack([np.asarray(c, dtype=np.float64) for c in cols])
    return time, names, np.column_stack([np.asarray(c, dtype=object) for c in cols])


def read_columns(path: Path, types: dict[str, str] | None = None) -> tuple[np.ndarray, list[str], list]:
    """(time, names, columns) of a ``signals.csv``; ``types`` (column -> FMI type name, as in
    run.json's ``signals``) makes the columns exact: int64 / uint64 for integers, str for
    String, bytes for Binary, float64 otherwise. Without it numbers read as float64 (integers
    beyond 2^53 stay int64) and text as str."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    from .recorder import column_dtype

    types = types or {}
    column_types = {}
    for name, t in types.items():
        dtype = column_dtype(t)
        column_types[name] = (
            pa.string()
            if dtype is object
            else pa.uint64()
            if dtype is np.uint64
            else pa.int64()
            if dtype is np.int64
            else pa.float64()
        )
    column_types.setdefault("time", pa.float64())
    table = pacsv.read_csv(
        str(path), convert_options=pacsv.ConvertOptions(column_types=column_types, strings_can_be_null=False)
    )
    names = table.column_names
    if not names or names[0] != "time":
        raise ValueError(f"{path}: the first column must be 'time'")
    cols = []
    for name, col in zip(names, table.columns):
        t = types.get(name, "")
        if pa.types.is_string(col.type) or pa.types.is_large_string(col.type):
            values = col.to_pylist()
            if t == "Binary":
                values = [bytes.fromhex(v) if v is not None else b"" for v in values]
            else:
                values = ["" if v is None else v for v in values]
            arr = np.empty(len(values), dtype=object)
            arr[:] = values
        elif pa.types.is_integer(col.type) and (t or _beyond_float(col)):
            arr = col.to_numpy(zero_copy_only=False)
        else:
            arr = np.asarray(col.to_numpy(zero_copy_only=False), dtype=float)
        cols.append(arr)
    return cols[0], names[1:], cols[1:]


def _beyond_float(col) -> bool:
    """An untyped integer column whose values a float64 would round."""
    import pyarrow.compute as pc

    if len(col) == 0:
        return False
    mm = pc.min_max(col)
    lo, hi = mm["min"].as_py(), mm["max"].as_py()
    return lo is not None and (abs(lo) > 2**53 or abs(hi) > 2**53)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    return value


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n", encoding="utf-8")


def load_run(folder: Path) -> Results:
    """Read ``signals.csv`` and ``run.json`` of one variant folder."""
    folder = Path(folder)
    meta = json.loads((folder / "run.json").read_text()) if (folder / "run.json").exists() else {}
    types = {
        n: s.get("type", "")
        for n, s in (meta.get("signals") or {}).items()
        if isinstance(s, dict) and s.get("type")
    }
    time, names, columns = read_columns(folder / "signals.csv", types)
    return Results(time, names, columns, meta)


def update_metrics(out: Path, variant: str, metrics: dict, meta: dict | None = None) -> None:
    """Merge one variant's metrics into ``<out>/metrics.json`` (and units into metrics_meta.json)."""
    path = out / "metrics.json"
    current = json.loads(path.read_text()) if path.exists() else {}
    current[variant] = metrics
    write_json(path, current)
    if meta:
        mpath = out / "metrics_meta.json"
        known = json.loads(mpath.read_text()) if mpath.exists() else {}
        known.update(meta)
        write_json(mpath, known)
