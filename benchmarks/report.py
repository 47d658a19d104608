"""Time and size of the HTML report for a 40 s run at 1 ms (two variants, ~60 columns).

Target: generated in under 5 s, under 10 MB. Prints the figures; asserts nothing.
    python benchmarks/report.py [--variants N] [--keep DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "report"))

from _synthetic import write_results  # noqa: E402

from cosim.report import build_report, load_results, write_report  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--failed", action="store_true", help="add a third, failing variant")
    parser.add_argument("--keep", type=Path, help="write the results and report here")
    args = parser.parse_args()
    root = args.keep or Path(tempfile.mkdtemp(prefix="cosim-report-bench-"))
    write_results(root, failed=args.failed)
    t0 = time.perf_counter()
    results = load_results(root)
    t1 = time.perf_counter()
    build_report(results)
    t2 = time.perf_counter()
    out = write_report(root)
    t3 = time.perf_counter()
    rows = max(v.time.size for v in results.variants)
    print(f"results: {len(results.variants)} variants x {rows} rows x {len(results.names)} columns ({root})")
    print(
        f"load {t1 - t0:.2f} s, build {t2 - t1:.2f} s; write_report (load+build+write) "
        f"{t3 - t2:.2f} s  [target < 5 s]"
    )
    print(f"report.html {out.stat().st_size / 1e6:.2f} MB  [target < 10 MB]  {out}")


if __name__ == "__main__":
    main()
