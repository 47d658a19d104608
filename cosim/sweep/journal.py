"""The sweep's journal (``journal.jsonl``: one JSON line per finished run, appended and flushed at
once, so a killed sweep loses nothing) and its tables (``runs.parquet``, ``runs.csv``).

A run is *finished* when its row says "completed" or "failed" (a deterministic failure of the
run itself); rows saying "error" (its worker kept dying, or a resource ran out: a full disk,
an unwritable folder) or "interrupted" (SIGTERM / Ctrl-C of the sweep) are kept for the
record but the run is tried again when the sweep is rerun. A line is appended with one
``write`` (whole, or cut back), so a kill or a full disk never leaves half a row.
"""

from __future__ import annotations

import errno
import json
import math
import os
import time
from pathlib import Path

from cosim.errors import CosimError
from cosim.results.run_files import describe_os_error

FINAL = ("completed", "failed")
#: columns that differ between two executions of the same runs (timing, placement)
VOLATILE = ("wall_time_s", "run_time_s", "worker", "attempts", "finished_at")
FIXED = ("key", "variant", "point", "sample")
STATUS = (
    "status",
    "stop_reason",
    "steps",
    "stopped_at",
    "wall_time_s",
    "run_time_s",
    "attempts",
    "worker",
    "folder",
    "finished_at",
)


def _clean(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):  # numpy scalars
        return _clean(value.item())
    return value


class Journal:
    def __init__(self, out: Path):
        self.path = Path(out) / "journal.jsonl"
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: int | None = None  # an O_APPEND file descriptor, opened on the first append

    def read(self) -> dict[str, dict]:
        """The latest row of every key (a torn last line, from a kill, is skipped)."""
        rows: dict[str, dict] = {}
        if not self.path.exists():
            return rows
        with self.path.open(encoding="utf-8") as f:
            for line in f:
                try:
                    row = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(row, dict) and "key" in row:
                    rows[row["key"]] = row
        return rows

    def append(self, row: dict) -> None:
        """One whole line, or nothing: a single ``write`` on an O_APPEND descriptor, cut back
        to the previous size if the disk fills part-way (so a journal never holds half a row)."""

        row.setdefault("finished_at", time.strftime("%Y-%m-%dT%H:%M:%S"))
        line = (json.dumps(_clean(row)) + "\n").encode("utf-8")
        try:
            if self._file is None:
                self._file = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
                size = os.fstat(self._file).st_size
                if size:
                    with self.path.open("rb") as f:
                        f.seek(size - 1)
                        if f.read(1) != b"\n":
                            line = b"\n" + line  # after a torn line (an older version, a kill)
            size = os.fstat(self._file).st_size
            try:
                n = os.write(self._file, line)
                if n != len(line):
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.path))
            except OSError:
                os.ftruncate(self._file, size)
                raise
        except OSError as exc:
            raise CosimError(
                describe_os_error(exc, "append to the sweep journal")
                + "; the runs already journaled are kept, rerun the sweep to "
                "resume"
            ) from None

    def close(self) -> None:
        if self._file is not None:
            os.close(self._file)
            self._file = None


def flatten(row: dict, param_paths: list[str], scale_paths: list[str]) -> dict:
    """One table row: fixed columns, parameters (by dotted path), status, then metrics."""
    flat = {k: row.get(k) for k in FIXED}
    params = row.get("params") or {}
    for p in param_paths:
        value = params.get(p)
        flat[p] = (
            value
            if isinstance(value, (int, float, str, bool)) or value is None
            else json.dumps(value, sort_keys=True)
        )
    scales = row.get("scales") or {}
    for p in scale_paths:
        flat[f"scale({p})"] = scales.get(p)
    for k in STATUS:
        flat[k] = row.get(k)
    for name, value in (row.get("metrics") or {}).items():
        col = name if name not in flat else f"metric.{name}"
        flat[col] = value
    return flat


def _column(values: list):
    import pyarrow as pa

    kinds = {type(v) for v in values if v is not None}
    if kinds <= {bool}:
        return pa.array(values, type=pa.bool_())
    if kinds <= {int}:
        return pa.array(values, type=pa.int64())
    if kinds <= {int, float}:
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    return pa.array(
        [None if v is None else v if isinstance(v, str) else json.dumps(v) for v in values], type=pa.string()
    )


def write_tables(out: Path, rows: list[dict]) -> tuple[Path, Path]:
    """``runs.parquet`` and ``runs.csv`` from flat rows (columns: union, in first-seen order)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    columns: dict[str, None] = {}
    for r in rows:
        for k in r:
            columns.setdefault(k, None)
    table = (
        pa.table({c: _column([r.get(c) for r in rows]) for c in columns})
        if rows
        else pa.table({c: pa.array([], pa.string()) for c in (*FIXED, *STATUS)})
    )
    out = Path(out)
    pq.write_table(table, str(out / "runs.parquet.tmp"))
    (out / "runs.parquet.tmp").replace(out / "runs.parquet")
    pacsv.write_csv(table, str(out / "runs.csv.tmp"))
    (out / "runs.csv.tmp").replace(out / "runs.csv")
    return out / "runs.parquet", out / "runs.csv"
