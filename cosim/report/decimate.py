"""Thin traces for display, and pack them compactly for plotly.js.

Display only: metrics are computed elsewhere on the full recording. Decimation keeps, per bucket
of consecutive samples, the samples holding the bucket's minimum and maximum (so spikes, such as
the clench in the door-opening force, survive) and always the first and last sample.
"""

from __future__ import annotations

import base64

import numpy as np


def _extreme_indices(values: np.ndarray, buckets: int) -> list[np.ndarray]:
    """Indices of each bucket's minimum and maximum (NaN-aware) in ``values``."""
    n = values.size
    size = -(-n // buckets)  # ceil: the last bucket is short but holds at least one sample
    buckets = -(-n // size)
    padded = np.full(buckets * size, np.nan)
    padded[:n] = values
    rows = padded.reshape(buckets, size)
    nan = np.isnan(rows)
    base = np.arange(buckets) * size
    lo = np.argmin(np.where(nan, np.inf, rows), axis=1) + base
    hi = np.argmax(np.where(nan, -np.inf, rows), axis=1) + base
    out = [lo, hi]
    if nan[: n // size].any():  # keep the gaps: one NaN sample per bucket that has one
        has_nan = nan.any(axis=1)
        out.append((np.argmax(nan, axis=1) + base)[has_nan])
    return [np.minimum(i, n - 1) for i in out]


def keep_indices(arrays: list[np.ndarray], max_points: int) -> np.ndarray | None:
    """Sorted sample indices to keep so the extremes of every array survive; None: keep all."""
    n = arrays[0].size
    if n <= max_points:
        return None
    buckets = max(1, max_points // (2 * len(arrays)))
    parts = [np.array([0, n - 1])]
    for a in arrays:
        parts.extend(_extreme_indices(np.asarray(a, dtype=np.float64), buckets))
    return np.unique(np.concatenate(parts))


def decimate_trace(trace: dict, max_points: int) -> None:
    """Thin a scatter trace in place (``x``/``y`` numpy arrays of equal length)."""
    x, y = trace.get("x"), trace.get("y")
    if not isinstance(x, np.ndarray) or not isinstance(y, np.ndarray) or x.size != y.size:
        return
    # A time trace keeps the extremes of y; a path (x-y) trace those of both coordinates.
    arrays = [x, y] if trace.pop("_path", False) else [y]
    keep = keep_indices(arrays, max_points)
    if keep is not None:
        trace["x"], trace["y"] = x[keep], y[keep]


def typed_array(values: np.ndarray) -> dict | list:
    """A plotly.js typed-array spec (base64); float32 unless that would blur the values."""
    a = np.asarray(values, dtype=np.float64)
    if a.size == 0:
        return []
    finite = a[np.isfinite(a)]
    dtype = np.float32
    if finite.size:
        scale = float(np.max(np.abs(finite)))
        spread = float(np.max(finite) - np.min(finite))
        # float32 keeps ~7 digits: use float64 where the variation is below that of the offset
        if scale > 0 and (scale > 1e30 or 0 < spread < 1e-4 * scale):
            dtype = np.float64
    packed = np.ascontiguousarray(a, dtype=dtype)
    return {
        "dtype": "f4" if dtype is np.float32 else "f8",
        "bdata": base64.b64encode(packed.tobytes()).decode("ascii"),
    }


def pack_figure(figure: dict, max_points: int) -> dict:
    """Decimate every trace of a figure dict and turn its numpy arrays into typed arrays."""
    for trace in figure.get("data", []):
        decimate_trace(trace, max_points)
        y = trace.get("y")
        if trace.get("mode") == "lines" and isinstance(y, np.ndarray) and y.size == 1:
            trace["mode"] = "lines+markers"  # a single sample: show it as a dot
        for key, value in list(trace.items()):
            if isinstance(value, np.ndarray):
                trace[key] = typed_array(value)
    return figure
