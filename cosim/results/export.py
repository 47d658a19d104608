"""A run's store (``signals.rows``) written as CSV, Parquet or MAT: ``cosim export`` and ``--format``.

Every writer reads the store in blocks of ``BLOCK_ROWS`` rows (bounded memory; MAT writes one
variable at a time), and every value round-trips exactly:

* **CSV** (``signals.csv``): the format ``cosim run`` has always written (``write_signals``):
  shortest round-trip floats, integers as integers, String as text, Binary as hex.
* **Parquet** (``signals.parquet``): ``time`` then one column per signal, typed (float64, int64,
  uint64, string, binary); each field's metadata holds ``unit`` and ``type`` (the FMI type), the
  schema's metadata ``cosim`` the run's ``run.json``. pandas, polars and DuckDB read it.
* **MAT** (``signals.mat``, MAT v5 through ``scipy.io.savemat``, what MATLAB's ``load`` reads):
  ``time`` and one column vector per signal (double, int64, uint64; String / Binary as cell
  arrays); names that are not MATLAB identifiers are mapped (``plant.q[1]`` -> ``plant_q_1``,
  at most 63 characters, made unique), and the variable ``cosim_signals`` (an N x 3 cell array:
  MATLAB name, signal name, unit) keeps the mapping. A variable above MAT v5's 2 GB is refused
  with a pointer to Parquet.
"""

from __future__ import annotations

import fnmatch
import json
import os
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import IO

import numpy as np

from cosim.errors import CosimError
from cosim.execution.recorder import column_dtype
from cosim.results.outdir import check_output_folder, open_folder, open_in, write_in
from cosim.results.rows import ROWS_FILE, StoreReader
from cosim.results.store import _arrow_column

FORMATS = ("csv", "parquet", "mat")
EXTENSIONS = {"csv": "signals.csv", "parquet": "signals.parquet", "mat": "signals.mat"}
#: rows read from the store at a time
BLOCK_ROWS = 65536
#: MAT v5 stores a variable's size in 32 bits
MAT_VARIABLE_LIMIT = 2**31 - 1
_MAT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,62}\Z")


class ExportError(CosimError):
    """An export that cannot be written as asked (a MAT variable above 2 GB, an unknown format)."""


def parse_formats(text: str | Iterable[str] | None) -> list[str] | None:
    """``--format`` as a list (None: the default, CSV when it would be under 100 MB);
    ``rows`` or ``none``: only the store."""
    if text is None:
        return None
    items = text.split(",") if isinstance(text, str) else list(text)
    out: list[str] = []
    for item in (i.strip().lower() for i in items):
        if item in ("", "auto"):
            return None
        if item in ("rows", "none", "store"):
            continue
        if item not in FORMATS:
            raise CosimError(f"unknown format {item!r}: use csv, parquet, mat (comma-separated) or none")
        if item not in out:
            out.append(item)
    return out


def select(names: list[str], patterns: Iterable[str] | None) -> list[int]:
    """Indexes of the names matching any glob (every name without patterns)."""
    pats = [p for pat in (patterns or []) for p in pat.split(",") if p]
    if not pats:
        return list(range(len(names)))
    return [i for i, n in enumerate(names) if any(fnmatch.fnmatchcase(n, p) for p in pats)]


def csv_chunk(time: np.ndarray, names: list[str], cols: list[np.ndarray], header: bool) -> bytes:
    """These rows as signals.csv text (the header line too when ``header``)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    columns = [_arrow_column(np.asarray(time, dtype=np.float64))] + [_arrow_column(c) for c in cols]
    table = pa.Table.from_arrays(columns, names=["time", *names])
    sink = pa.BufferOutputStream()
    pacsv.write_csv(table, sink, write_options=pacsv.WriteOptions(include_header=header))
    return sink.getvalue().to_pybytes()


def _blocks(reader: StoreReader, only: list[int], start: int = 0):
    for lo in range(start, reader.rows, BLOCK_ROWS):
        block = reader.block(lo, lo + BLOCK_ROWS)
        yield np.array(block[:, 0]), reader.decode(block, only)


def write_csv(reader: StoreReader, f: IO[bytes], only: list[int]) -> None:
    names = [reader.info.names[i] for i in only]
    f.write(csv_chunk(np.empty(0), names, [np.empty(0)] * len(names), header=True))
    for time, cols in _blocks(reader, only):
        f.write(csv_chunk(time, names, cols, header=False))


def _arrow_type(type_name: str):
    import pyarrow as pa

    dtype = column_dtype(type_name)
    if dtype is object:
        return pa.binary() if type_name == "Binary" else pa.string()
    return pa.from_numpy_dtype(dtype)


def write_parquet(reader: StoreReader, f: IO[bytes], only: list[int], meta: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = [reader.info.columns[i] for i in only]
    fields = [pa.field("time", pa.float64(), metadata={"unit": "s", "type": "Float64"})]
    for c in cols:
        t = c.get("type", "")
        fields.append(pa.field(c["name"], _arrow_type(t), metadata={"unit": c.get("unit") or "", "type": t}))
    schema = pa.schema(fields, metadata={"cosim": json.dumps(meta, default=str)})
    with pq.ParquetWriter(f, schema) as writer:
        for time, values in _blocks(reader, only):
            arrays = [pa.array(time, pa.float64())]
            for field, v in zip(fields[1:], values):
                if v.dtype == object:
                    arrays.append(pa.array(list(v), type=field.type))
                else:  # NaN in an integer column stays a float: write it as the column's type
                    arrays.append(pa.array(v, type=pa.float64() if v.dtype == np.float64 else field.type))
            arrays = [a if a.type == fl.type else a.cast(fl.type) for a, fl in zip(arrays, fields)]
            writer.write_table(pa.Table.from_arrays(arrays, schema=schema))
        if reader.rows == 0:
            writer.write_table(schema.empty_table())


def mat_names(names: list[str]) -> list[str]:
    """MATLAB identifiers for signal names: unique, not ``time`` or ``cosim_signals``."""
    taken = {"time", "cosim_signals"}
    out = []
    for name in names:
        base = re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "signal"
        if not base[0].isalpha():
            base = "s_" + base
        base = base[:63]
        candidate, i = base, 2
        while candidate in taken or not _MAT_NAME.match(candidate):
            suffix = f"_{i}"
            candidate = base[: 63 - len(suffix)] + suffix
            i += 1
        taken.add(candidate)
        out.append(candidate)
    return out


def _mat_writer(f: IO[bytes]):
    """scipy's MAT v5 writer, one variable at a time (what ``scipy.io.savemat`` uses); or, where
    its module has moved, ``savemat`` of everything at once."""
    try:
        from scipy.io.matlab._mio5 import MatFile5Writer

        writer = MatFile5Writer(f, unicode_strings=True, long_field_names=True, oned_as="column")
        return lambda mdict, first: writer.put_variables(mdict, write_header=first)
    except ImportError:
        from scipy.io import savemat

        pending: dict = {}

        def put(mdict, first):
            pending.update(mdict)
            if mdict is _FLUSH:
                savemat(f, pending, long_field_names=True, oned_as="column")

        return put


_FLUSH: dict = {}


def write_mat(reader: StoreReader, f: IO[bytes], only: list[int]) -> None:
    info = reader.info
    cols = [info.columns[i] for i in only]
    n = reader.rows
    if n * 8 > MAT_VARIABLE_LIMIT:
        raise ExportError(
            f"a MAT v5 variable holds at most 2 GB; {n:,} rows of 8 bytes are more: export to "
            "Parquet instead (cosim export ... --to parquet), which MATLAB reads with parquetread"
        )
    names = mat_names([c["name"] for c in cols])
    put = _mat_writer(f)
    table = np.empty((len(cols), 3), dtype=object)
    for row, (mat, c) in enumerate(zip(names, cols)):
        table[row] = [mat, c["name"], c.get("unit") or ""]
    rows = reader.all_rows()
    put({"time": np.array(rows[:, 0]), "cosim_signals": table}, True)
    for k, (mat, c) in enumerate(zip(names, cols)):  # one variable at a time: bounded memory
        [col] = reader.decode(rows, [only[k]])
        if col.dtype == object:
            cell = np.empty((len(col), 1), dtype=object)
            for i, v in enumerate(col):
                cell[i, 0] = np.frombuffer(v, dtype=np.uint8) if isinstance(v, bytes) else ("" if v is None else v)
            col = cell
        put({mat: np.ascontiguousarray(col)}, False)
    put(_FLUSH, False)


def _run_meta(folder: Path) -> dict:
    try:
        return json.loads((folder / "run.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def export_store(
    folder: Path,
    formats: Iterable[str],
    out: Path | None = None,
    signals: Iterable[str] | None = None,
    dir_fd: int | None = None,
) -> list[Path]:
    """Write ``folder``'s store in each format into ``out`` (default: ``folder``); the files
    written. ``dir_fd``: ``out`` already opened (by the run's files)."""
    folder = Path(folder)
    out = Path(out) if out is not None else folder
    written: list[Path] = []
    own = dir_fd is None
    fd = open_folder(out) if own else dir_fd
    assert fd is not None
    try:
        with StoreReader(folder) as reader:
            only = select(reader.info.names, signals)
            meta = _run_meta(folder)
            for fmt in formats:
                name = EXTENSIONS[fmt]
                _write_one(fd, out, name, fmt, reader, only, meta)
                written.append(out / name)
            if out != folder and meta and not os.path.lexists(out / "run.json"):
                _copy_meta(fd, out, meta)
    finally:
        if own:
            os.close(fd)
    return written


def _write_one(fd: int, out: Path, name: str, fmt: str, reader: StoreReader, only, meta) -> None:
    writers: dict[str, Callable[[IO[bytes]], None]] = {
        "csv": lambda f: write_csv(reader, f, only),
        "parquet": lambda f: write_parquet(reader, f, only, meta),
        "mat": lambda f: write_mat(reader, f, only),
    }
    tmp = f".{name}.tmp"
    with os.fdopen(open_in(fd, tmp, "w", out), "wb") as f:
        writers[fmt](f)
    os.replace(tmp, name, src_dir_fd=fd, dst_dir_fd=fd)


def _copy_meta(fd: int, out: Path, meta: dict) -> None:
    write_in(fd, "run.json", (json.dumps(meta, indent=2) + "\n").encode(), out)


def complete_exports(folder: Path) -> list[Path]:
    """After a run's process died: the files ``--format`` asked for (run.json's ``formats``),
    written from the store (which holds every row up to the last step)."""
    folder = Path(folder)
    formats = [f for f in _run_meta(folder).get("formats") or [] if f in FORMATS]
    if not formats or not (folder / ROWS_FILE).is_file():
        return []
    return export_store(folder, formats)


def export_results(
    results: Path, to: str, out: Path | str | None = None, signals: Iterable[str] | None = None
) -> list[Path]:
    """``cosim export``: a variant folder, or each variant of a results folder, written as ``to``
    into ``out`` (``out/<variant>/`` for a results folder; default: in place)."""
    results = Path(results)
    if to not in FORMATS:
        raise ExportError(f"unknown format {to!r}: use one of {', '.join(FORMATS)}")
    if (results / ROWS_FILE).is_file():
        variants = [(results, Path(out) if out else None)]
    elif results.is_dir():
        variants = [
            (p, Path(out) / p.name if out else None)
            for p in sorted(results.iterdir())
            if p.is_dir() and (p / ROWS_FILE).is_file()
        ]
    else:
        variants = []
    if not variants:
        raise ExportError(
            f"{results} holds no results store ({ROWS_FILE}): give a variant folder or a results "
            "folder written by 'cosim run'"
        )
    written: list[Path] = []
    for folder, dest in variants:
        if dest is not None:
            check_output_folder(dest.parent, [dest.name])
        written += export_store(folder, [to], dest, signals)
    return written
