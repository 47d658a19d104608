"""Sweep machinery: speed-up of 2 local workers over 1, and its per-run overhead.

    python benchmarks/sweep.py [--runs 20] [--stop 10] [--dask]

The runs are the Python-only tracking scenario of ``examples/sweeps/tracking.yaml`` (Monte
Carlo over the plant), long enough (about 0.2 s each) for the parallel part to dominate.
"Direct" runs the same merged scenarios one after another in this process with
``cosim.api.run_variant`` (what ``cosim run`` does); the per-run overhead of the sweep is
(sweep wall time with 1 worker - direct time) / runs: planning, process start, task
transfer, journal and tables. Each timing is the best of ``--repeat`` (other load on the machine
only ever makes a timing longer). ``--dask`` also times a ``distributed.LocalCluster`` (processes).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cosim.api import run_variant  # noqa: E402
from cosim.sweep import run_sweep  # noqa: E402
from cosim.sweep.plan import make_plan  # noqa: E402
from cosim.sweep.spec import load_sweep  # noqa: E402


def setup(folder: Path, runs: int, stop: float) -> Path:
    scenario = yaml.safe_load((ROOT / "examples" / "sweeps" / "tracking.yaml").read_text())
    scenario["time"] = {"start": 0.0, "stop": stop, "step": 0.001}
    scenario["components"]["plant"]["parameters"]["substeps"] = 8
    (folder / "tracking.yaml").write_text(yaml.safe_dump(scenario, sort_keys=False))
    sweep = {
        "name": "bench",
        "scenario": "tracking.yaml",
        "variants": ["robust_adaptive"],
        "monte_carlo": {
            "samples": runs,
            "seed": 1,
            "parameters": {
                "components.plant.parameters.m": {"uniform": [1.5, 2.5]},
                "components.plant.parameters.mu": {"uniform": [0.0, 0.1]},
            },
        },
    }
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep, sort_keys=False))
    return path


def direct(path: Path, out: Path) -> float:
    plan = make_plan(load_sweep(path))
    t0 = time.perf_counter()
    for run in plan.runs:
        run_variant(plan.scenario.with_overrides(run.overrides), run.variant, out / run.key, progress=False)
    return time.perf_counter() - t0


def timed_sweep(path: Path, out: Path, **kw) -> float:
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    res = run_sweep(path, out=out, progress=False, report=False, **kw)
    wall = time.perf_counter() - t0
    assert res.counts["completed"] == len(res.plan.runs), res.counts
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--stop", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3, help="best of N timings (the machine may be busy)")
    ap.add_argument("--dask", action="store_true", help="also time a Dask LocalCluster")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = setup(tmp, args.runs, args.stop)
        timed_sweep(path, tmp / "warm", workers=1)  # warm caches (imports, files)
        t_direct, t1, t2 = (
            min(ts)
            for ts in zip(
                *[
                    (
                        direct(path, tmp / f"direct{i}"),
                        timed_sweep(path, tmp / "w1", workers=1),
                        timed_sweep(path, tmp / "w2", workers=2),
                    )
                    for i in range(max(1, args.repeat))
                ]
            )
        )
        n = args.runs
        print(
            f"{n} runs of {args.stop:g} s simulated ({os.cpu_count()} cores, best of {args.repeat}, "
            f"load average {os.getloadavg()[0]:.1f})"
        )
        print(
            f"  direct (run_variant in-process, sequential): {t_direct:6.2f} s  "
            f"({1000 * t_direct / n:.0f} ms per run)"
        )
        print(f"  sweep, 1 local worker:                      {t1:6.2f} s")
        print(f"  sweep, 2 local workers:                     {t2:6.2f} s")
        print(f"speed-up 2 workers vs 1: {t1 / t2:.2f}x")
        print(
            f"per-run overhead of the sweep machinery (1 worker vs direct): "
            f"{1000 * (t1 - t_direct) / n:+.1f} ms per run "
            f"({100 * (t1 - t_direct) / t_direct:+.1f} %)"
        )
        if args.dask:
            from distributed import LocalCluster

            for workers in (1, 2):
                with LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cluster:
                    td = timed_sweep(path, tmp / f"d{workers}", scheduler=cluster.scheduler_address)
                print(
                    f"  sweep, Dask LocalCluster {workers} worker(s):         {td:6.2f} s "
                    f"({1000 * (td - t_direct) / n:+.1f} ms per run vs direct)"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
