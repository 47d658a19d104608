"""The library API behind the CLI: load, run variants, write results, metrics and report."""

from __future__ import annotations

import importlib
import logging
import time as _time
from dataclasses import dataclass, field
from pathlib import Path


from .errors import ScenarioError
from .master import Master, Outcome
from .results import Results, update_metrics, write_json, write_signals
from .scenario import LoadedScenario, load_scenario, scenario_fingerprint
from .system import System, build_system

log = logging.getLogger("cosim")


@dataclass
class RunResult:
    """One variant's run: how it ended, where its files are, what it measured."""

    variant: str
    outcome: Outcome
    folder: Path
    results: Results
    metrics: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.outcome.status == "completed"


def default_out(loaded: LoadedScenario) -> Path:
    return Path("results") / loaded.name


def _load_metrics_function(spec: str, loaded: LoadedScenario):
    module_name, _, func_name = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
        return getattr(module, func_name)
    except (ImportError, AttributeError) as exc:
        raise ScenarioError(f"metrics: cannot load {spec!r}: {exc}", where=str(loaded.path)) from None


def run_variant(
    loaded: LoadedScenario,
    variant: str | None,
    out: Path,
    progress: bool = True,
    system: System | None = None,
) -> RunResult:
    """Run and write one variant into ``out/<variant>/``; never loses recorded data.

    ``system`` is the variant's built (not yet run) system, when the caller has already built
    it to check the scenario; otherwise it is built here.
    """
    name = variant or "base"
    sc = loaded.get(variant)
    metrics_fn = _load_metrics_function(sc.metrics, loaded) if sc.metrics else None
    if system is None:
        system = build_system(loaded, variant)
    folder = Path(out) / name
    folder.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(folder / "run.log", mode="w", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    logging.getLogger("cosim").addHandler(handler)
    try:
        master = Master(system, progress=progress, label=f"{loaded.name}/{name}")
        outcome = master.run()
    finally:
        logging.getLogger("cosim").removeHandler(handler)
        handler.close()
    ticks, data = master.recorder.filled()
    times = sc.time.start + ticks * sc.time.step
    if len(times) and ticks[-1] == system.n_steps:
        times[-1] = sc.time.stop
    write_signals(folder / "signals.csv", times, system.record_names, data)
    results = Results(times, system.record_names, data)
    metrics: dict = {}
    metrics_meta: dict = {}
    if metrics_fn is not None and outcome.status == "completed":
        try:
            metrics = dict(metrics_fn(results, sc))
            metrics_meta = dict(getattr(metrics_fn, "meta", {}) or {})
        except Exception as exc:  # the run's data stays written; say what failed
            log.error("metrics %s failed for %s: %s: %s", sc.metrics, name, type(exc).__name__, exc)
            metrics["metrics_error"] = f"{type(exc).__name__}: {exc}"
    metrics["completed"] = outcome.status == "completed"
    metrics["wall_time_s"] = outcome.wall_time_s
    metrics_meta.setdefault("wall_time_s", {"unit": "s", "better": "lower", "label": "wall time"})
    sim_time = outcome.stopped_at - sc.time.start
    run_meta = {
        "scenario": {
            "name": loaded.name,
            "description": loaded.base.description,
            "variant_description": sc.description,
            "file": str(loaded.path),
            "hash": loaded.hash,
            "fingerprint": scenario_fingerprint(sc),
        },
        "variant": name,
        "overrides": loaded.overrides(variant),
        "algorithm": sc.algorithm,
        "time": sc.time.model_dump(),
        "components": [c.metadata() | {"every": c.every} for c in system.components],
        "order": [c.name for c in system.order],
        "connections": list(sc.connections),
        "signals": {n: {"unit": system.record_units.get(n, "")} for n in system.record_names},
        "phases": [p.model_dump() for p in sc.phases],
        "events": [e.model_dump() for e in sc.events],
        "report": sc.report.model_dump(),
        "status": outcome.status,
        "stop_reason": outcome.stop_reason,
        "error_where": outcome.error_where,
        "stopped_at": outcome.stopped_at,
        "steps": outcome.steps,
        "wall_time_s": outcome.wall_time_s,
        "real_time_factor": sim_time / outcome.wall_time_s if outcome.wall_time_s > 0 else None,
        "written_at": _time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    write_json(folder / "run.json", run_meta)
    results.meta = run_meta
    update_metrics(Path(out), name, metrics, metrics_meta)
    return RunResult(name, outcome, folder, results, metrics)


def run_scenario(
    path: str | Path,
    variant: str | None = None,
    out: str | Path | None = None,
    progress: bool = True,
    report: bool = True,
    overrides: dict | None = None,
) -> list[RunResult]:
    """Run one variant, or every variant in turn (the base when there are none).

    Results go to ``out`` (default ``results/<scenario name>/``); the comparative report
    is written to ``out/report.html`` afterwards, even when a run failed part-way.
    ``overrides`` (a partial scenario) applies on top of every variant and is recorded in
    each run.json.
    """
    loaded = load_scenario(path)
    if overrides:
        loaded = loaded.with_overrides(overrides)
    out = Path(out) if out is not None else default_out(loaded)
    names = [variant] if variant is not None else (list(loaded.variants) or [None])
    systems = build_systems(loaded, names)  # fail on bad input before anything runs
    runs = []
    for v in names:
        runs.append(run_variant(loaded, v, out, progress=progress, system=systems[v]))
        if runs[-1].outcome.status == "interrupted":
            break
    if report:
        write_report_safely(out)
    return runs


def build_systems(loaded: LoadedScenario, variants: list) -> dict:
    """Build (without running) each variant's system -- wiring, types, ports, events, records --
    and load its metrics hook, so every input error shows before anything runs."""
    systems = {}
    for v in variants:
        sc = loaded.get(v)
        if sc.metrics:
            _load_metrics_function(sc.metrics, loaded)
        systems[v] = build_system(loaded, v)
    return systems


def check_scenario(loaded: LoadedScenario, variants: list | None = None) -> list[str]:
    """One summary line per variant, after building every variant's system."""
    names = variants if variants is not None else (list(loaded.variants) or [None])
    summaries = []
    for v, system in build_systems(loaded, names).items():
        summaries.append(
            f"{v or 'base'}: {len(system.components)} components, "
            f"{len(system.connections)} connections, {len(system.record_names)} recorded "
            f"signals, {system.n_steps} steps of {system.scenario.time.step:g} s "
            f"({system.scenario.algorithm}; order {' -> '.join(c.name for c in system.order)})"
        )
    return summaries


def write_report_safely(out: Path) -> Path | None:
    """Write ``out/report.html``; a report problem is logged, never hides the results."""
    try:
        from .report import write_report
    except ImportError:
        return None
    try:
        return write_report(out)
    except Exception as exc:
        log.error("writing the report in %s failed: %s: %s", out, type(exc).__name__, exc)
        return None
