"""``cosim sweep sweep.yaml [--workers N] [--scheduler tcp://HOST:PORT] [--out DIR]``."""

from __future__ import annotations

import argparse
import sys

from cosim.errors import CosimError
from cosim.runtime import signals
from cosim.sweep.run import run_sweep


def run_sweep_command(args: argparse.Namespace) -> int:
    """0: every run completed; 1: some run failed; 2: bad input (raised); 128 + signal: interrupted
    (130 Ctrl-C, 143 SIGTERM)."""

    if args.workers is not None and args.workers < 1:
        raise CosimError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.workers > 256:
        raise CosimError(
            f"--workers {args.workers}: at most 256 local worker processes; for more, "
            "use a Dask cluster (--scheduler)"
        )
    if args.workers is not None and args.scheduler:
        raise CosimError("give either --workers (local pool) or --scheduler (Dask cluster), not both")
    result = run_sweep(
        args.sweep,
        out=args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not (args.no_progress or getattr(args, "quiet", 0)),
        report=not getattr(args, "no_report", False),
        retry_failed=getattr(args, "retry_failed", False),
    )
    c = result.counts
    total = len(result.plan.runs)
    print(
        f"sweep {result.plan.sweep.name}: {total} runs: {c.get('completed', 0)} completed, "
        f"{c.get('failed', 0)} failed, {c.get('error', 0)} error"
        + (
            f", {c['missing'] + c.get('interrupted', 0)} not finished"
            if c.get("missing") or c.get("interrupted")
            else ""
        )
        + f" ({result.skipped} already done, {result.executed} run now on {result.backend}, "
        f"{result.wall_time_s:.1f} s)"
    )
    bad = [r for r in result.rows if r["status"] != "completed"]
    for r in bad[:5]:
        print(f"  {r['status']}: {r['variant']} {r['key']}: {r['stop_reason']}", file=sys.stderr)
    if len(bad) > 5:
        print(f"  ... and {len(bad) - 5} more (see runs.csv)", file=sys.stderr)
    print(f"results: {result.out / 'runs.parquet'}, {result.out / 'runs.csv'}")
    if result.report is not None:
        print(f"report: {result.report}")
    if result.interrupted:
        print(
            f"interrupted by {signals.name()}: run the same command again to resume "
            "(the runs in flight are rerun)",
            file=sys.stderr,
        )
        return signals.exit_code()
    return 0 if not bad and not c.get("missing") else 1
