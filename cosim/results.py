"""Writing and reading a run's results: ``signals.csv`` and ``run.json`` per variant."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


class Results:
    """Recorded signals of one run, indexable by name: ``res['plant.q[1]']``, ``res.port('plant.q')``."""

    def __init__(self, time: np.ndarray, names: list[str], data: np.ndarray, meta: dict | None = None):
        self.time = time
        self.names = list(names)
        self.data = data
        self.meta = meta or {}
        self._col = {n: i for i, n in enumerate(self.names)}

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

    def as_dict(self) -> dict[str, np.ndarray]:
        return {n: self.data[:, i] for i, n in enumerate(self.names)}


def write_signals(path: Path, time: np.ndarray, names: list[str], data: np.ndarray) -> None:
    """CSV with a ``time`` column; written by pyarrow (fast for 40 000 x 60 values)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    columns = [pa.array(time)] + [pa.array(data[:, i]) for i in range(data.shape[1])]
    table = pa.Table.from_arrays(columns, names=["time", *names])
    pacsv.write_csv(table, str(path))


def read_signals(path: Path) -> tuple[np.ndarray, list[str], np.ndarray]:
    import pyarrow.csv as pacsv

    table = pacsv.read_csv(str(path))
    names = table.column_names
    if not names or names[0] != "time":
        raise ValueError(f"{path}: the first column must be 'time'")
    cols = [
        np.asarray(table.column(i).to_numpy(zero_copy_only=False), dtype=float) for i in range(len(names))
    ]
    data = np.column_stack(cols[1:]) if len(cols) > 1 else np.zeros((len(cols[0]), 0))
    return cols[0], names[1:], data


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
    time, names, data = read_signals(folder / "signals.csv")
    return Results(time, names, data, meta)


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
