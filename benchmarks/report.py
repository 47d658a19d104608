"""Size and time of the HTML report, against the targets of issue #16.

* one signal (10 s at 10 ms, one variant): under 2 MB -- almost all of it is plotly.js,
  carried gzip'd and inflated by the browser;
* flagship-like (a synthetic door opening, 40 s at 1 ms, two variants, ~60 columns, the
  scenario's plots and the paper figures): under 5 MB, written in under 5 s.

Prints the figures; asserts nothing.
    python benchmarks/report.py [--failed] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "report"))

from cosim.report import build_report, load_results, write_report  # noqa: E402
from cosim.report.payload import plotly_payload  # noqa: E402

from _synthetic import write_results  # noqa: E402

MB = 1e6
ONE_SIGNAL_TARGET_MB, FLAGSHIP_TARGET_MB, FLAGSHIP_TIME_S = 2.0, 5.0, 5.0


def one_signal(root: Path) -> Path:
    folder = root / "base"
    folder.mkdir(parents=True, exist_ok=True)
    t = np.arange(1001) * 0.01
    np.savetxt(
        folder / "signals.csv",
        np.column_stack([t, np.sin(t)]),
        delimiter=",",
        header="time,osc.x",
        comments="",
    )
    (folder / "run.json").write_text(
        json.dumps(
            {
                "scenario": {"name": "one_signal"},
                "time": {"start": 0.0, "stop": 10.0, "step": 0.01},
                "status": "completed",
                "stop_reason": "reached stop time",
                "stopped_at": 10.0,
                "steps": 1000,
            }
        )
    )
    return write_report(root)


def _verdict(value: float, target: float) -> str:
    return "ok" if value < target else "OVER"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--failed", action="store_true", help="add a third, failing variant")
    parser.add_argument("--keep", type=Path, help="write the results and reports here")
    args = parser.parse_args()
    root = args.keep or Path(tempfile.mkdtemp(prefix="cosim-report-bench-"))
    t0 = time.perf_counter()
    plotly_payload()  # compressed once per machine (cached on disk), not per report
    t_payload = time.perf_counter() - t0

    one = one_signal(root / "one_signal")
    size = one.stat().st_size / MB
    print(
        f"one-signal report: {size:.2f} MB  [target < {ONE_SIGNAL_TARGET_MB:g} MB: "
        f"{_verdict(size, ONE_SIGNAL_TARGET_MB)}]  {one}"
    )

    door = root / "flagship"
    write_results(door, failed=args.failed)
    t0 = time.perf_counter()
    results = load_results(door)
    t1 = time.perf_counter()
    build_report(results)
    t2 = time.perf_counter()
    out = write_report(door)
    t3 = time.perf_counter()
    rows = max(v.time.size for v in results.variants)
    size = out.stat().st_size / MB
    print(
        f"flagship-like results: {len(results.variants)} variants x {rows} rows x "
        f"{len(results.names)} columns ({door})"
    )
    print(
        f"  load {t1 - t0:.2f} s, build {t2 - t1:.2f} s; write_report (load+build+write) "
        f"{t3 - t2:.2f} s  [target < {FLAGSHIP_TIME_S:g} s: "
        f"{_verdict(t3 - t2, FLAGSHIP_TIME_S)}]"
    )
    print(
        f"  report.html {size:.2f} MB  [target < {FLAGSHIP_TARGET_MB:g} MB: "
        f"{_verdict(size, FLAGSHIP_TARGET_MB)}]  {out}"
    )
    print(
        f"(plotly.js payload: {len(plotly_payload()) / MB:.2f} MB in the page; "
        f"first compression {t_payload:.2f} s, then cached)"
    )


if __name__ == "__main__":
    main()
