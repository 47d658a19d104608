"""The row cost of the results store against gathering alone and today's CSV writer (issue #25).

One process, one synthetic bus of ``--signals`` float signals (plus a few unrecorded slots),
``--rows`` communication points, interleaved, best of ``--repeat``:

(a) **gathering**: ``bus.take(index, out=rows[i])`` into a preallocated array (what the recorder
    did before the store: the cost of getting a row into memory at all);
(b) **store**: ``Recorder.step_complete`` into ``signals.rows`` (``cosim.results.rows.RowFile``:
    the row gathered straight into a memory-mapped segment, its time, the row counter stored);
(c) **CSV**: ``write_signals`` of the same rows (pyarrow, shortest round-trip floats), per row:
    what streaming ``signals.csv`` costs, on whichever thread does it.

Prints CPU us/row (process time: other jobs on the machine disturb it less than wall time)
of each, the store's cost beyond gathering (target <= 1 us for 100 signals) and
the resident memory the store adds after ``--rows`` and after 10x as many rows (flat: the
recorder maps one segment at a time), against the whole-run preallocation the old recorder made.

    python benchmarks/store.py [--signals 100] [--rows 200000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from cosim.execution.recorder import Recorder
from cosim.results.rows import RowFile
from cosim.results.run_files import rss_mb
from cosim.results.store import write_signals


def make(n_signals: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
    bus = np.random.default_rng(1).standard_normal(n_signals + 20)
    index = np.arange(10, 10 + n_signals, dtype=np.intp)
    return bus, index, [f"c.s[{i + 1}]" for i in range(n_signals)]


def gather(bus: np.ndarray, index: np.ndarray, n_rows: int) -> tuple[float, np.ndarray]:
    rows = np.empty((n_rows, len(index)))
    t0 = time.process_time()
    for i in range(n_rows):
        bus[0] = i
        bus.take(index, out=rows[i])
    return time.process_time() - t0, rows


def store(bus, index, names, n_rows: int, folder: Path) -> tuple[float, float, float]:
    """CPU seconds for n_rows rows into the store, the RSS it added (MB) at the end, and the
    kernel's part of the CPU time (reserving, mapping and dirtying the file's pages)."""
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    rec = Recorder(names, index, n_rows)
    sink = RowFile(folder, names, rec.cells, (rec.n_float, rec.n_wide, rec.n_object), n_rows_hint=n_rows)
    rec.attach(sink)
    rss0 = rss_mb()
    step = rec.step_complete
    t0, k0 = time.process_time(), os.times().system
    for i in range(n_rows):
        bus[0] = i
        step(i, i * 1e-3, bus)
    dt, kernel = time.process_time() - t0, os.times().system - k0
    grown = rss_mb() - rss0
    sink.close()
    return dt, grown, kernel


def csv(rows: np.ndarray, names: list[str], folder: Path) -> float:
    times = np.arange(len(rows)) * 1e-3
    t0 = time.process_time()
    write_signals(folder / "signals.csv", times, names, rows)
    return time.process_time() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--signals", type=int, default=100)
    ap.add_argument("--rows", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    bus, index, names = make(args.signals)
    n = args.rows
    tmp = Path(tempfile.mkdtemp(prefix="cosim-store-bench-"))
    best = {"gather": np.inf, "store": np.inf, "csv": np.inf}
    kernel = np.inf
    try:
        for _ in range(args.repeat):
            g, rows = gather(bus, index, n)
            s, _, k = store(bus, index, names, n, tmp / "store")
            if s / n < best["store"]:
                kernel = k / n
            c = csv(rows[: min(n, 50_000)], names, tmp)
            best["gather"] = min(best["gather"], g / n)
            best["store"] = min(best["store"], s / n)
            best["csv"] = min(best["csv"], c / min(n, 50_000))
            del rows
        _, grown_1, _ = store(bus, index, names, n, tmp / "store")
        _, grown_10, _ = store(bus, index, names, 10 * n, tmp / "store")
        size = (tmp / "store" / "signals.rows").stat().st_size
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    us = {k: v * 1e6 for k, v in best.items()}
    print(f"{args.signals} float signals a row, {n:,} rows, best of {args.repeat}")
    print(f"  (a) gathering into memory   {us['gather']:6.2f} us/row")
    print(
        f"  (b) results store (mmap)    {us['store']:6.2f} us/row ({kernel * 1e6:.2f} of it in the kernel: the file's pages)"
    )
    print(f"  (c) CSV writer (pyarrow)    {us['csv']:6.2f} us/row")
    beyond = us["store"] - us["gather"]
    verdict = "met" if beyond <= 1.0 else "NOT met"
    print(f"  store beyond gathering      {beyond:6.2f} us/row (target <= 1 us: {verdict})")
    old = (10 * n + 1) * (args.signals + 1) * 8 / 2**20
    print(
        f"  memory the store added: {grown_1:.1f} MB after {n:,} rows, {grown_10:.1f} MB after "
        f"{10 * n:,} rows ({size / 2**20:.0f} MB on disk); the old recorder preallocated "
        f"{old:.0f} MB for the latter"
    )


if __name__ == "__main__":
    main()
