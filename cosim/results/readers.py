"""Reading a run's signals from any of the files a run or ``cosim export`` writes:
``signals.rows`` (the store), ``signals.parquet``, ``signals.mat`` (``signals.csv`` is read by
``cosim.results.store.read_columns``). Each returns (time, names, columns), typed as ``Results``
columns are: float64, int64 / uint64, object arrays of str (String) and bytes (Binary).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.results.rows import StoreReader

#: the files a variant folder may hold its signals in, in the order they are read
SIGNAL_FILES = ("signals.rows", "signals.csv", "signals.parquet", "signals.mat")


def read_store(folder: Path) -> tuple[np.ndarray, list[str], list[np.ndarray], float | None]:
    """(time, names, columns, time of the last row) of ``folder/signals.rows``."""
    with StoreReader(folder) as reader:
        time, names, cols = reader.columns()
    return time, names, cols, (float(time[-1]) if len(time) else None)


def read_parquet(path: Path) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(str(path))
    names = table.column_names
    if not names or names[0] != "time":
        raise ValueError(f"{path.name}: the first column must be 'time'")
    cols = []
    for col in table.columns:
        if pa.types.is_string(col.type) or pa.types.is_binary(col.type) or pa.types.is_large_string(col.type):
            arr = np.empty(len(col), dtype=object)
            arr[:] = col.to_pylist()
        else:
            arr = col.to_numpy()
        cols.append(arr)
    return np.asarray(cols[0], dtype=np.float64), names[1:], cols[1:]


def read_mat(path: Path) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
    from scipy.io import loadmat

    mat = loadmat(str(path))
    table = mat.get("cosim_signals")
    if "time" not in mat or table is None:
        raise ValueError(f"{path.name} holds no 'time' and 'cosim_signals' (not written by cosim)")
    time = np.asarray(mat["time"], dtype=np.float64).reshape(-1)
    names, cols = [], []
    for row in np.atleast_2d(table):
        var, name = str(row[0].item() if row[0].size else ""), str(row[1].item() if row[1].size else "")
        value = mat[var]
        if value.dtype == object:  # a cell array: String (char) or Binary (uint8)
            out = np.empty(value.shape[0], dtype=object)
            out[:] = [_cell_value(v) for v in value.reshape(-1)]
            cols.append(out)
        else:
            cols.append(np.ascontiguousarray(value.reshape(-1)))
        names.append(name)
    return time, names, cols


def _cell_value(v: np.ndarray) -> object:
    if v.dtype == np.uint8:
        return v.reshape(-1).tobytes()
    return str(v.item()) if v.size else ""
