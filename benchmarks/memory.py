"""Memory of many runs of a pythonfmu FMU in one process (the pythonfmu Van der Pol).

Runs the same short scenario N times through ``run_variant`` in this process (as a sweep
worker does) and prints RSS and the number of memory maps after a warm-up and at the end,
with the growth extrapolated to 10,000 runs (target: under 50 MB). Before the FMU cache,
every run extracted the FMU afresh and loaded a new copy of its library, about +300 MB and
+8 maps per 1000 runs. With one extraction per file (``fmu_cache``) the maps stay flat, but
pythonfmu itself leaks about 70 kB per instance (it re-imports the slave module on every
``fmi2Instantiate``), so in-process (``--isolation none``) RSS still grows; isolated (the
default for pythonfmu FMUs) the leak stays in a host process that is replaced every 200 runs.

    python benchmarks/memory.py [--runs 1000] [--warmup 50] [--isolation auto|none|process]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import yaml


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def n_maps() -> int:
    with open("/proc/self/maps") as f:
        return sum(1 for _ in f)


def measure(runs: int, warmup: int, isolation: str = "auto", folder: Path | None = None) -> dict:
    from cosim.api import run_variant
    from cosim.scenario.loader import load_scenario
    from cosim.testing import build_vdp_fmu

    tmp = Path(folder or tempfile.mkdtemp())
    fmu = build_vdp_fmu(tmp / "build")
    (tmp / "fmus").mkdir(exist_ok=True)
    shutil.copy(fmu, tmp / "fmus" / fmu.name)
    data = {
        "name": "mem",
        "time": {"start": 0.0, "stop": 0.05, "step": 0.01},
        "components": {
            "osc": {"fmu": "fmus/VanDerPol.fmu", "parameters": {"mu": 1.0}, "isolation": isolation}
        },
    }
    path = tmp / "mem.yaml"
    path.write_text(yaml.safe_dump(data))
    loaded = load_scenario(path)
    out = tmp / "out"
    base = None
    t0 = time.perf_counter()
    for i in range(runs):
        r = run_variant(loaded, None, out, progress=False)
        assert r.ok, r.outcome.stop_reason
        if i + 1 == warmup:
            base = (rss_mb(), n_maps(), time.perf_counter())
    end = (rss_mb(), n_maps(), time.perf_counter())
    n = runs - warmup
    per_run_mb = (end[0] - base[0]) / n
    per_run_maps = (end[1] - base[1]) / n
    return {
        "runs": runs,
        "warmup": warmup,
        "rss_warm_mb": base[0],
        "rss_end_mb": end[0],
        "maps_warm": base[1],
        "maps_end": end[1],
        "mb_per_1000": 1000 * per_run_mb,
        "maps_per_1000": 1000 * per_run_maps,
        "mb_at_10000": 10_000 * per_run_mb,
        "s_per_run": (end[2] - t0) / runs,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument(
        "--isolation",
        default="auto",
        choices=["auto", "none", "process"],
        help="the FMU's isolation: (auto, the default, isolates pythonfmu FMUs)",
    )
    a = ap.parse_args()
    m = measure(a.runs, a.warmup, a.isolation)
    print(
        f"{m['runs']} runs of the pythonfmu Van der Pol in one process ({m['s_per_run'] * 1e3:.1f} ms/run), "
        f"isolation: {a.isolation}"
    )
    print(
        f"RSS   after {m['warmup']}: {m['rss_warm_mb']:.1f} MB, at the end {m['rss_end_mb']:.1f} MB "
        f"({m['mb_per_1000']:+.1f} MB per 1000 runs)"
    )
    print(
        f"maps  after {m['warmup']}: {m['maps_warm']}, at the end {m['maps_end']} "
        f"({m['maps_per_1000']:+.1f} per 1000 runs)"
    )
    print(f"extrapolated growth over 10,000 runs: {m['mb_at_10000']:+.1f} MB (target < 50 MB)")
    os._exit(0)  # pythonfmu: skip interpreter finalization (see cosim/cli.py)


if __name__ == "__main__":
    main()
