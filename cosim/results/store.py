"""A run's results on disk and in memory: one type per concept.

* :class:`Results` -- one run (one variant): ``time``, the recorded columns, and its
  ``run.json`` metadata; indexable by signal name: ``res['plant.q[1]']``, ``res.port('plant.q')``.
* :class:`ResultsFolder` -- every variant of one ``cosim run`` (``<out>/<variant>/``) plus the
  metrics computed on the full-resolution signals; what the report reads.

Layout: ``<out>/<variant>/signals.rows`` (the store, ``cosim.results.rows``; or, for folders
written otherwise, ``signals.csv``, ``signals.parquet`` or ``signals.mat``) and ``run.json`` per
variant, ``<out>/metrics.json`` and ``<out>/metrics_meta.json`` (both optional). Nothing here
is decimated.
"""

from __future__ import annotations

import json
import math
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import CosimError
from cosim.execution.recorder import column_dtype
from cosim.ports import split_element
from cosim.results.display import FolderDisplay, RunDisplay  # repr, _repr_html_
from cosim.results.readers import SIGNAL_FILES, read_mat, read_parquet, read_store


def _typed(col: np.ndarray) -> np.ndarray:
    """A column of a 2-D object array as numbers when every value is a number (else as is)."""
    if col.dtype != object or not all(
        isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in col
    ):
        return col
    return np.asarray(col.tolist())


class Results(RunDisplay):
    """Recorded signals of one run, indexable by name: ``res['plant.q[1]']``, ``res.port('plant.q')``.

    Columns are typed: float64 for reals and Booleans (0/1), int64 for integers (uint64 for
    UInt64), object arrays of ``str`` for String and ``bytes`` for Binary. ``meta`` is the run's
    ``run.json`` (empty until written); ``name``, ``path`` and ``problems`` are set when the run
    was read from a results folder (``problems``: what could not be read).
    """

    def __init__(
        self,
        time: np.ndarray,
        names: list[str],
        data: Any,
        meta: dict | None = None,
        *,
        name: str = "",
        path: Path | None = None,
        problems: list[str] | None = None,
    ):
        self.time = time
        self.names = list(names)
        self.meta = meta or {}
        self.name = name
        self.path = path
        self.problems = list(problems or [])
        self._col = {n: i for i, n in enumerate(self.names)}
        if isinstance(data, np.ndarray) and data.ndim == 2:
            self._cols = [_typed(data[:, i]) for i in range(data.shape[1])]
        else:
            self._cols = list(data)
        if len(self._cols) != len(self.names):
            raise ValueError(f"{len(self.names)} names but {len(self._cols)} columns")

    # -- signals ----------------------------------------------------------------------------

    @property
    def data(self) -> np.ndarray:
        """Every column as one 2-D array: float64 when all columns are numeric, else object."""
        n = len(self.time)
        if not self._cols:
            return np.zeros((n, 0))
        if all(c.dtype != object for c in self._cols):
            return np.column_stack([c.astype(np.float64) if c.dtype != np.float64 else c for c in self._cols])
        return np.column_stack([c.astype(object) for c in self._cols])

    def __contains__(self, name: str) -> bool:
        return name in self._col or f"{name}[1]" in self._col

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._cols[self._col[name]]
        except KeyError:
            raise KeyError(f"no recorded signal {name!r}") from None

    def port(self, name: str) -> np.ndarray:
        """An array port as a (rows, size) array; a scalar port as (rows, 1)."""
        if name in self._col:
            return self._cols[self._col[name]][:, None]
        cols = []
        i = 1
        while f"{name}[{i}]" in self._col:
            cols.append(self._cols[self._col[f"{name}[{i}]"]])
            i += 1
        if not cols:
            raise KeyError(f"no recorded port {name!r}")
        return np.column_stack(cols)

    @property
    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> values (each column its own typed array, in column order)."""
        return dict(zip(self.names, self._cols))

    def numeric_names(self) -> list[str]:
        """The columns that can be plotted (not String or Binary)."""
        return [n for n, c in zip(self.names, self._cols) if c.dtype != object]

    def as_dict(self) -> dict[str, np.ndarray]:
        return dict(self.columns)

    def to_pandas(self):
        """A ``pandas.DataFrame`` indexed by time, one column per recorded signal."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Results.to_pandas needs pandas: pip install pandas") from None
        frame = pd.DataFrame(self.as_dict(), index=pd.Index(self.time, name="time"))
        frame.attrs["meta"] = self.meta
        return frame

    def to_polars(self):
        """A ``polars.DataFrame``: a ``time`` column, then one column per recorded signal."""
        try:
            import polars as pl
        except ImportError:
            raise ImportError("Results.to_polars needs polars: pip install 'cosim[polars]'") from None
        data: dict[str, Any] = {"time": np.asarray(self.time)}
        for name, col in zip(self.names, self._cols):
            data[name] = list(col) if col.dtype == object else np.asarray(col)
        return pl.DataFrame(data)

    # -- how the run ended (from run.json) --------------------------------------------------

    @property
    def status(self) -> str:
        return str(self.meta.get("status") or "unknown")

    @property
    def stop_time(self) -> float | None:
        return (self.meta.get("time") or {}).get("stop")

    @property
    def stopped_at(self) -> float | None:
        value = self.meta.get("stopped_at")
        if value is None and self.time.size:
            value = float(self.time[-1])
        return value

    @property
    def partial(self) -> bool:
        """True when the run failed, or ended (or its recording ends) before the stop time."""
        if self.status != "completed" or self.problems:
            return True
        stop = self.stop_time
        step = (self.meta.get("time") or {}).get("step") or 0.0
        if stop is None:
            return False
        end = self.stopped_at if self.stopped_at is not None else -np.inf
        return end < stop - max(step, 1e-9) * 0.5

    def unit(self, signal: str) -> str | None:
        """The unit run.json gives a signal (or its port, for an element ``p[i]``)."""
        signals = self.meta.get("signals") or {}
        unit = (signals.get(signal) or {}).get("unit")
        if unit is None:
            base, index = split_element(signal)
            unit = (signals.get(base) or {}).get("unit") if index is not None else None
        return unit


@dataclass(repr=False)  # FolderDisplay's repr
class ResultsFolder(FolderDisplay):
    """Every variant of one run folder, plus the metrics computed on the full-resolution signals."""

    path: Path
    variants: list[Results]
    metrics: dict[str, dict[str, object]] | None
    metrics_meta: dict[str, dict]
    problems: list[str] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        """Every recorded column name over all variants, in first-seen order."""
        seen: dict[str, None] = {}
        for v in self.variants:
            for name in v.names:
                seen.setdefault(name, None)
        return list(seen)

    def has(self, name: str) -> bool:
        return any(name in v.columns for v in self.variants)

    def unit(self, signal: str) -> str | None:
        for v in self.variants:
            unit = v.unit(signal)
            if unit:
                return unit
        return None

    @property
    def first_run(self) -> dict:
        """The first variant's run.json (scenario, time, phases, report settings)."""
        return self.variants[0].meta if self.variants else {}


# -- writing --------------------------------------------------------------------------------


def _arrow_column(col: np.ndarray):
    import pyarrow as pa

    col = np.asarray(col)
    if col.dtype == object:
        if any(isinstance(v, (bytes, bytearray)) for v in col):  # Binary: hex text
            return pa.array([bytes(v).hex() if v is not None else None for v in col], type=pa.string())
        return pa.array([None if v is None else str(v) for v in col], type=pa.string())
    if col.dtype.kind in "fiu" and col.dtype.isnative:
        # the same array as pa.array(col), built on the buffer: pa.array imports pandas (0.3 s,
        # inside the first write of a run) only to ask whether col is a pandas object
        col = np.ascontiguousarray(col)
        return pa.Array.from_buffers(pa.from_numpy_dtype(col.dtype), len(col), [None, pa.py_buffer(col)])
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
    columns = [_arrow_column(np.asarray(time, dtype=np.float64))] + [_arrow_column(c) for c in cols]
    table = pa.Table.from_arrays(columns, names=["time", *names])
    if append:
        with open(path, "ab") as f:
            pacsv.write_csv(table, f, write_options=pacsv.WriteOptions(include_header=False))
    else:
        pacsv.write_csv(table, str(path))


def read_columns(path: Path, types: dict[str, str] | None = None) -> tuple[np.ndarray, list[str], list]:
    """(time, names, columns) of a ``signals.csv``; ``types`` (column -> FMI type name, as in
    run.json's ``signals``) makes the columns exact: int64 / uint64 for integers, str for
    String, bytes for Binary, float64 otherwise. Without it numbers read as float64 (integers
    beyond 2^53 stay int64) and text as str."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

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


def _jsonable(value: Any) -> Any:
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


def json_bytes(data: dict) -> bytes:
    """``data`` as run.json text (indented, NaN and inf as null)."""
    return (json.dumps(_jsonable(data), indent=2) + "\n").encode("utf-8")


def write_json(path: Path, data: dict) -> None:
    """Write ``path``, never through a symbolic link in its place (``O_NOFOLLOW``)."""
    blob = json_bytes(data)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0), 0o644)
    with os.fdopen(fd, "wb") as f:
        f.write(blob)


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


# -- reading --------------------------------------------------------------------------------


def read_signals(path: Path) -> tuple[np.ndarray, list[str], np.ndarray]:
    """(time, names, data) of a ``signals.csv`` as one 2-D array (rows x names): float64 when every
    column is numeric, else object. :func:`read_columns` keeps each column's own type."""
    time, names, cols = read_columns(path)
    if not cols:
        return time, names, np.zeros((len(time), 0))
    if all(c.dtype != object for c in cols):
        return time, names, np.column_stack([np.asarray(c, dtype=np.float64) for c in cols])
    return time, names, np.column_stack([np.asarray(c, dtype=object) for c in cols])


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def effective_status(meta: dict) -> dict:
    """``meta`` with a ``running`` status whose writer is gone read as ``incomplete``."""
    if meta.get("status") != "running":
        return meta
    pid, host = meta.get("pid"), meta.get("host")
    if pid and host == socket.gethostname() and _pid_alive(int(pid)):
        return meta
    stopped = meta.get("last_step_t", meta.get("last_flush_t"))
    out = dict(meta)
    out["status"] = "incomplete"
    out.setdefault(
        "stop_reason",
        "stopped unexpectedly: the process ended without recording how "
        "(killed, or a crash in native code); results up to the last "
        "step written" + (f" (t={stopped:g})" if stopped is not None else ""),
    )
    if stopped is not None:
        out.setdefault("stopped_at", stopped)
    return out


def _read_json(path: Path, problems: list[str]) -> dict | None:
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        problems.append(f"{path.name} could not be read: {exc}")
        return None


_TEXT = ("String", "Binary")


def load_run(folder: str | Path, strict: bool = True) -> Results:
    """Read the signals and ``run.json`` of one variant folder (or one signals file).

    The signals come from the first of ``signals.rows`` (the store: every row up to the last
    step written, also of a killed run), ``signals.csv``, ``signals.parquet``, ``signals.mat``
    that the folder holds. ``strict``: missing or unreadable signals raise :class:`CosimError`;
    otherwise (the report) what cannot be read becomes ``problems`` and the recording is empty."""
    path = Path(folder)
    only = None
    if path.is_file() and path.name in SIGNAL_FILES:
        path, only = path.parent, path.name
    problems: list[str] = []
    meta = _read_json(path / "run.json", problems)
    if meta is None:
        if not (path / "run.json").is_file():
            problems.append("run.json is missing")
        meta = {}
    found = [n for n in SIGNAL_FILES if (path / n).is_file() and only in (None, n)]
    time, names, data, last = _read_signals(path, found, meta, problems)
    if last is not None and meta.get("status") == "running":
        meta["last_step_t"] = last
    meta = effective_status(meta)  # a killed run's 'running' reads as 'incomplete'
    if not found:
        problems.append("signals.csv is missing: nothing was recorded")
    if strict and not names and problems and "signals" in problems[-1]:
        raise CosimError(problems[-1], str(path))
    return Results(time, names, data, meta, name=path.name, path=path, problems=problems)


def _read_signals(path: Path, found: list[str], meta: dict, problems: list[str]):
    """(time, names, columns, last row's time if from the store) from the first readable file."""
    types = {
        n: s.get("type", "")
        for n, s in (meta.get("signals") or {}).items()
        if isinstance(s, dict) and s.get("type")
    }
    for name in found:
        try:
            if name == "signals.rows":
                return read_store(path)
            if name == "signals.parquet":
                return (*read_parquet(path / name), None)
            if name == "signals.mat":
                return (*read_mat(path / name), None)
            time, names, data = read_columns(path / name, types)
            text = [n for n, c in zip(names, data) if c.dtype == object and types.get(n) not in _TEXT]
            if text:  # text where run.json declares no String/Binary signal: a damaged file
                raise ValueError(f"column {text[0]!r} holds text, not numbers")
            return time, names, data, None
        except Exception as exc:  # a truncated or malformed file: report it, try the next one
            problems.append(f"{name} could not be read: {exc}")
    return np.empty(0), [], [], None


def _variant_dirs(root: Path, metrics: dict | None) -> list[Path]:
    dirs = [
        p
        for p in root.iterdir()
        if p.is_dir() and any((p / n).is_file() for n in ("run.json", *SIGNAL_FILES))
    ]
    order = {name: i for i, name in enumerate(metrics or {})}
    return sorted(dirs, key=lambda p: (order.get(p.name, len(order)), p.name))


def load_results(results_dir: str | Path) -> ResultsFolder:
    """Load every variant folder under ``results_dir``; missing pieces become ``problems``."""
    root = Path(results_dir)
    if not root.is_dir():
        raise CosimError("is not a results folder (expected <out>/<variant>/run.json)", str(root))
    problems: list[str] = []
    metrics = _read_json(root / "metrics.json", problems)
    if metrics is None and not (root / "metrics.json").is_file():
        problems.append("metrics.json is missing: no metrics were computed")
    meta = _read_json(root / "metrics_meta.json", problems) or {}
    variants = [load_run(p, strict=False) for p in _variant_dirs(root, metrics)]
    if not variants:
        raise CosimError(
            "holds no variant folders (expected <out>/<variant>/run.json or signals.csv)", str(root)
        )
    return ResultsFolder(root, variants, metrics, meta, problems)
