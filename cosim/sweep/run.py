"""Run a sweep: plan, skip what is finished, execute the rest, write tables and the report."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

from cosim.results.outdir import check_output_folder
from cosim.results.store import write_json
from cosim.runtime import signals
from cosim.sweep.execute import DaskBackend, LocalBackend
from cosim.sweep.journal import FINAL, Journal, flatten, write_tables
from cosim.sweep.plan import Plan, Run, make_plan
from cosim.sweep.report import write_sweep_report
from cosim.sweep.spec import load_sweep

log = logging.getLogger("cosim.sweep")


@dataclass
class SweepResult:
    out: Path
    plan: Plan
    rows: list[dict]  # flat rows, in plan order (runs not yet done are absent)
    skipped: int  # finished before this call
    executed: int  # finished by this call
    wall_time_s: float
    backend: str
    interrupted: bool = False
    report: Path | None = None
    counts: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.interrupted and self.counts.get("completed", 0) == len(self.plan.runs)


def default_out(name: str) -> Path:
    return Path("results") / "sweeps" / name


def make_task(run: Run, plan: Plan, out: Path) -> dict:
    return {
        "key": run.key,
        "variant": run.variant,
        "point": run.point,
        "sample": run.sample,
        "params": run.params,
        "overrides": run.overrides,
        "scenario": str(plan.scenario.path),
        "scenario_hash": plan.scenario.hash,
        "out": str(out.resolve()),
    }


class _Progress:
    def __init__(self, total: int, done: int, failed: int, enabled: bool, label: str):
        self.total, self.done, self.failed = total, done, failed
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done + failed, desc=label, unit="run", dynamic_ncols=True)
            self._postfix()

    def _postfix(self):
        assert self.bar is not None  # called only with the bar enabled
        self.bar.set_postfix_str(
            f"done {self.done}, failed {self.failed}, remaining {self.total - self.done - self.failed}",
            refresh=False,
        )

    def update(self, row: dict) -> None:
        if row["status"] == "completed":
            self.done += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._postfix()
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _load_meta(out: Path) -> dict:
    path = out / "metrics_meta.json"
    try:
        return json.loads(path.read_text()) if path.exists() else {}
    except ValueError:
        return {}


def run_sweep(
    path: str | Path,
    out: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    report: bool = True,
    retry_failed: bool = False,
) -> SweepResult:
    """Run every run of the sweep file not already finished in ``out``; see ``SWEEP.md``."""
    t0 = time.perf_counter()
    sweep = load_sweep(path)
    plan = make_plan(sweep)
    out = Path(out) if out is not None else default_out(sweep.name)
    check_output_folder(out, ["runs"])
    out.mkdir(parents=True, exist_ok=True)
    journal = Journal(out)
    previous = journal.read()
    final = ("completed",) if retry_failed else FINAL
    finished = {k for k, r in previous.items() if r.get("status") in final}
    todo = [r for r in plan.runs if r.key not in finished]
    runs_by_key = {r.key: r for r in plan.runs}
    skipped = len(plan.runs) - len(todo)
    write_json(
        out / "sweep.json",
        {
            "name": sweep.name,
            "description": sweep.spec.description,
            "sweep_file": str(sweep.path),
            "scenario": str(plan.scenario.path),
            "scenario_hash": plan.scenario.hash,
            "variants": plan.variants,
            "grid": sweep.spec.grid,
            "monte_carlo": sweep.spec.monte_carlo.model_dump() if sweep.spec.monte_carlo else None,
            "runs": len(plan.runs),
            "keys": plan.keys,
            "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        },
    )
    backend = (
        DaskBackend(scheduler, retries=sweep.spec.retries)
        if scheduler
        else LocalBackend(workers, retries=sweep.spec.retries)
    )
    meta = _load_meta(out)
    done_before = sum(1 for k in finished if k in runs_by_key and previous[k]["status"] == "completed")
    bar = _Progress(len(plan.runs), done_before, skipped - done_before, progress, sweep.name)
    executed = 0
    interrupted = False

    def on_row(row: dict) -> None:
        nonlocal executed
        run = runs_by_key[row["key"]]
        row["params"], row["scales"] = run.params, run.scales
        meta.update(row.pop("metrics_meta", None) or {})
        journal.append(row)
        previous[row["key"]] = row
        executed += 1
        bar.update(row)

    import signal as _signal

    saved = {s: _signal.getsignal(s) for s in signals.HANDLED}
    signals.reset()
    signals.install()  # SIGTERM / SIGHUP stop the sweep like Ctrl-C (workers stopped)
    try:
        if todo:
            backend.run([make_task(r, plan, out) for r in todo], on_row)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        journal.close()
        for s, h in saved.items():
            try:
                _signal.signal(s, h)
            except (ValueError, TypeError):
                pass
    if meta:
        write_json(out / "metrics_meta.json", meta)
    result = finish(out, plan, previous, meta, report=report)
    result.skipped, result.executed = skipped, executed
    result.wall_time_s = time.perf_counter() - t0
    result.backend = backend.describe()
    result.interrupted = interrupted
    return result


def finish(out: Path, plan: Plan, journal_rows: dict, meta: dict, report: bool = True) -> SweepResult:
    """Tables (and report) of the runs of ``plan`` found in the journal rows."""
    param_paths = plan.grid_paths + plan.sampled_paths
    mc = plan.sweep.spec.monte_carlo
    scale_paths = [
        p for p in plan.sampled_paths if mc is not None and mc.parameters[p].kind.startswith("scale_")
    ]
    rows = [
        flatten(journal_rows[r.key], param_paths, scale_paths) for r in plan.runs if r.key in journal_rows
    ]
    write_tables(out, rows)
    counts = {"completed": 0, "failed": 0, "error": 0, "interrupted": 0}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    counts["missing"] = len(plan.runs) - len(rows)
    result = SweepResult(out, plan, rows, 0, 0, 0.0, "", counts=counts)
    if report:
        try:
            result.report = write_sweep_report(out, plan, rows, meta)
        except Exception as exc:  # a report problem never hides the results
            log.error("writing the sweep report failed: %s: %s", type(exc).__name__, exc)
    return result
