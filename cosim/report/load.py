"""Read a results folder written by the orchestrator into plain objects for the report.

Layout read (see the orchestrator): ``<out>/<variant>/signals.csv`` and ``run.json`` per variant,
``<out>/metrics.json`` and ``<out>/metrics_meta.json`` (both optional). Nothing here is decimated:
the arrays are the recorded values, at full resolution.
"""

from __future__ import annotations

import fnmatch
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.errors import CosimError

_INDEXED = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")


@dataclass
class VariantResult:
    """One variant's recording: ``time`` and ``columns`` (CSV name -> float array, same length)."""

    name: str
    path: Path
    run: dict
    time: np.ndarray
    columns: dict[str, np.ndarray]
    problems: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        return str(self.run.get("status") or "unknown")

    @property
    def stop_time(self) -> float | None:
        return (self.run.get("time") or {}).get("stop")

    @property
    def stopped_at(self) -> float | None:
        value = self.run.get("stopped_at")
        if value is None and self.time.size:
            value = float(self.time[-1])
        return value

    @property
    def partial(self) -> bool:
        """True when the run failed, or ended (or its recording ends) before the stop time."""
        if self.status != "completed" or self.problems:
            return True
        stop = self.stop_time
        step = (self.run.get("time") or {}).get("step") or 0.0
        if stop is None:
            return False
        end = self.stopped_at if self.stopped_at is not None else -np.inf
        return end < stop - max(step, 1e-9) * 0.5

    def unit(self, signal: str) -> str | None:
        meta = (self.run.get("signals") or {}).get(signal) or {}
        return meta.get("unit")


@dataclass
class Results:
    """Every variant of one run, plus the metrics computed on the full-resolution signals."""

    path: Path
    variants: list[VariantResult]
    metrics: dict[str, dict[str, object]] | None
    metrics_meta: dict[str, dict]
    problems: list[str] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        """Every recorded column name over all variants, in first-seen order."""
        seen: dict[str, None] = {}
        for v in self.variants:
            for name in v.columns:
                seen.setdefault(name, None)
        return list(seen)

    def has(self, name: str) -> bool:
        return any(name in v.columns for v in self.variants)

    def unit(self, signal: str) -> str | None:
        for v in self.variants:
            unit = v.unit(signal)
            if unit is None:
                match = _INDEXED.match(signal)
                unit = v.unit(match["base"]) if match else None
            if unit:
                return unit
        return None

    @property
    def first_run(self) -> dict:
        return self.variants[0].run if self.variants else {}


def _read_json(path: Path, problems: list[str]) -> dict | None:
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        problems.append(f"{path.name} could not be read: {exc}")
        return None


def read_signals(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Read ``signals.csv`` fast (pyarrow); return (time, {column: float64 array})."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    table = pacsv.read_csv(
        path,
        read_options=pacsv.ReadOptions(block_size=1 << 24),
        convert_options=pacsv.ConvertOptions(strings_can_be_null=True),
    )
    columns: dict[str, np.ndarray] = {}
    for name, col in zip(table.column_names, table.columns):
        if not (
            pa.types.is_floating(col.type)
            or pa.types.is_integer(col.type)
            or pa.types.is_boolean(col.type)
            or pa.types.is_null(col.type)
        ):
            col = col.cast(pa.float64(), safe=False)  # raises for real text: a malformed file
        columns[name] = col.to_numpy(zero_copy_only=False).astype(np.float64, copy=False)
    if not columns:
        return np.empty(0), {}
    first = table.column_names[0]
    time = columns.pop(first)
    return time, columns


def _variant_dirs(root: Path, metrics: dict | None) -> list[Path]:
    dirs = [
        p
        for p in root.iterdir()
        if p.is_dir() and ((p / "run.json").is_file() or (p / "signals.csv").is_file())
    ]
    order = {name: i for i, name in enumerate(metrics or {})}
    return sorted(dirs, key=lambda p: (order.get(p.name, len(order)), p.name))


def load_variant(path: Path) -> VariantResult:
    problems: list[str] = []
    run = _read_json(path / "run.json", problems)
    if run is None:
        if not (path / "run.json").is_file():
            problems.append("run.json is missing")
        run = {}
    signals = path / "signals.csv"
    time, columns = np.empty(0), {}
    if signals.is_file():
        try:
            time, columns = read_signals(signals)
        except Exception as exc:  # a truncated or malformed file: report it, keep going
            problems.append(f"signals.csv could not be read: {exc}")
    else:
        problems.append("signals.csv is missing: nothing was recorded")
    return VariantResult(path.name, path, run, time, columns, problems)


def load_results(results_dir: str | Path) -> Results:
    """Load every variant folder under ``results_dir``; missing pieces become ``problems``."""
    root = Path(results_dir)
    if not root.is_dir():
        raise CosimError("is not a results folder (expected <out>/<variant>/run.json)", str(root))
    problems: list[str] = []
    metrics = _read_json(root / "metrics.json", problems)
    if metrics is None and not (root / "metrics.json").is_file():
        problems.append("metrics.json is missing: no metrics were computed")
    meta = _read_json(root / "metrics_meta.json", problems) or {}
    variants = [load_variant(p) for p in _variant_dirs(root, metrics)]
    if not variants:
        raise CosimError(
            "holds no variant folders (expected <out>/<variant>/run.json or signals.csv)", str(root)
        )
    return Results(root, variants, metrics, meta, problems)


# -- signal names ---------------------------------------------------------------------------


def _escape_brackets(pattern: str) -> str:
    return re.sub(r"([\[\]])", r"[\1]", pattern)


def match_signals(pattern: str, names: list[str]) -> list[str]:
    """Columns a PlotSpec entry names, in column order.

    Tries, in turn: the exact name; fnmatch with ``[``/``]`` taken literally (``plant.q[*]`` is not
    a character class); and a port name standing for its elements (``plant.q`` -> ``plant.q[i]``).
    """
    if pattern in names:
        return [pattern]
    escaped = _escape_brackets(pattern)
    found = [n for n in names if fnmatch.fnmatchcase(n, escaped)]
    if found:
        return found
    elements = [n for n in names if (m := _INDEXED.match(n)) and m["base"] == pattern]
    return sorted(elements, key=lambda n: int(_INDEXED.match(n)["index"]))


def group_ports(names: list[str]) -> dict[str, list[str]]:
    """``comp.port[i]`` columns grouped under ``comp.port``; scalar ports alone. Column order kept."""
    groups: dict[str, list[str]] = {}
    for name in names:
        match = _INDEXED.match(name)
        groups.setdefault(match["base"] if match else name, []).append(name)
    return groups
