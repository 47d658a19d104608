"""A run's results on disk and in memory: one type per concept.

* :class:`Results` -- one run (one variant): ``time``, the recorded columns, and its
  ``run.json`` metadata; indexable by signal name: ``res['plant.q[1]']``, ``res.port('plant.q')``.
* :class:`ResultsFolder` -- every variant of one ``cosim run`` (``<out>/<variant>/``) plus the
  metrics computed on the full-resolution signals; what the report reads.

Layout: ``<out>/<variant>/signals.csv`` and ``run.json`` per variant, ``<out>/metrics.json`` and
``<out>/metrics_meta.json`` (both optional). Nothing here is decimated.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import CosimError
from .ports import split_element


class Results:
    """Recorded signals of one run, indexable by name: ``res['plant.q[1]']``, ``res.port('plant.q')``.

    ``meta`` is the run's ``run.json`` (empty until written); ``name``, ``path`` and ``problems``
    are set when the run was read from a results folder (``problems``: what could not be read).
    """

    def __init__(
        self,
        time: np.ndarray,
        names: list[str],
        data: np.ndarray,
        meta: dict | None = None,
        *,
        name: str = "",
        path: Path | None = None,
        problems: list[str] | None = None,
    ):
        self.time = time
        self.names = list(names)
        self.data = data
        self.meta = meta or {}
        self.name = name
        self.path = path
        self.problems = list(problems or [])
        self._col = {n: i for i, n in enumerate(self.names)}
        self._columns: dict[str, np.ndarray] | None = None

    # -- signals ----------------------------------------------------------------------------

    def __contains__(self, name: str) -> bool:
        return name in self._col or f"{name}[1]" in self._col

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self._col[name]]
        except KeyError:
            raise KeyError(f"no recorded signal {name!r}") from None

    def port(self, name: str) -> np.ndarray:
        """An array port as a (rows, size) array; a scalar port as (rows, 1)."""
        if name in self._col:
            return self.data[:, [self._col[name]]]
        cols = []
        i = 1
        while f"{name}[{i}]" in self._col:
            cols.append(self._col[f"{name}[{i}]"])
            i += 1
        if not cols:
            raise KeyError(f"no recorded port {name!r}")
        return self.data[:, cols]

    @property
    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> values (views into ``data``, in column order)."""
        if self._columns is None:
            self._columns = {n: self.data[:, i] for i, n in enumerate(self.names)}
        return self._columns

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


@dataclass
class ResultsFolder:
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


def write_signals(path: Path, time: np.ndarray, names: list[str], data: np.ndarray) -> None:
    """CSV with a ``time`` column; written by pyarrow (fast for 40 000 x 60 values)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    columns = [pa.array(time)] + [pa.array(data[:, i]) for i in range(data.shape[1])]
    table = pa.Table.from_arrays(columns, names=["time", *names])
    pacsv.write_csv(table, str(path))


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


def write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n", encoding="utf-8")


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
    """Read ``signals.csv`` fast (pyarrow): ``(time, names, data)`` with ``data[:, i]`` the
    float64 values of column ``names[i]`` (column-major, so each column is contiguous).

    Integer, Boolean and empty columns become floats; text raises (a malformed file)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    table = pacsv.read_csv(
        str(path),
        read_options=pacsv.ReadOptions(block_size=1 << 24),
        convert_options=pacsv.ConvertOptions(strings_can_be_null=True),
    )
    names = list(table.column_names)
    if not names or names[0] != "time":
        raise ValueError(f"{path}: the first column must be 'time'")
    data = np.empty((table.num_rows, len(names) - 1), dtype=np.float64, order="F")
    time = np.empty(0)
    for i, col in enumerate(table.columns):
        if not (
            pa.types.is_floating(col.type)
            or pa.types.is_integer(col.type)
            or pa.types.is_boolean(col.type)
            or pa.types.is_null(col.type)
        ):
            col = col.cast(pa.float64(), safe=False)  # raises for real text
        values = col.to_numpy(zero_copy_only=False)
        if i == 0:
            time = values.astype(np.float64, copy=False)
        else:
            data[:, i - 1] = values
    return time, names[1:], data


def _read_json(path: Path, problems: list[str]) -> dict | None:
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        problems.append(f"{path.name} could not be read: {exc}")
        return None


def load_run(folder: str | Path, strict: bool = True) -> Results:
    """Read ``signals.csv`` and ``run.json`` of one variant folder.

    ``strict``: a missing or unreadable ``signals.csv`` raises :class:`CosimError`; otherwise
    (the report) what cannot be read becomes ``problems`` and the recording is empty."""
    path = Path(folder)
    problems: list[str] = []
    meta = _read_json(path / "run.json", problems)
    if meta is None:
        if not (path / "run.json").is_file():
            problems.append("run.json is missing")
        meta = {}
    signals = path / "signals.csv"
    time, data = np.empty(0), np.zeros((0, 0))
    names: list[str] = []
    if signals.is_file():
        try:
            time, names, data = read_signals(signals)
        except Exception as exc:  # a truncated or malformed file: report it, keep going
            problems.append(f"signals.csv could not be read: {exc}")
    else:
        problems.append("signals.csv is missing: nothing was recorded")
    if strict and not names and problems and "signals.csv" in problems[-1]:
        raise CosimError(problems[-1], str(path))
    return Results(time, names, data, meta, name=path.name, path=path, problems=problems)


def _variant_dirs(root: Path, metrics: dict | None) -> list[Path]:
    dirs = [
        p
        for p in root.iterdir()
        if p.is_dir() and ((p / "run.json").is_file() or (p / "signals.csv").is_file())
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
