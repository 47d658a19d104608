"""The library API behind the CLI: load, run variants, write results, metrics and report."""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ScenarioError
from .master import Master, Outcome
from .observers import Observer
from .results import Results, update_metrics
from .run_files import RunFiles
from .scenario import LoadedScenario, load_scenario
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

    def _repr_html_(self) -> str:
        """A compact summary when a run is displayed in Jupyter."""
        from html import escape

        o = self.outcome
        colour = "#1a7f37" if self.ok else "#cf222e"
        rows = "".join(
            f"<tr><td>{escape(str(k))}</td><td>{escape(_fmt(v))}</td></tr>"
            for k, v in self.metrics.items()
            if k not in ("completed", "wall_time_s")
        )
        return (
            f"<div><b>{escape(self.variant)}</b>: <span style='color:{colour}'>{escape(o.status)}</span>"
            f" &mdash; {o.steps} steps to t={o.stopped_at:g} s in {o.wall_time_s:.2f} s"
            f" ({len(self.results.names)} signals, {escape(str(self.folder))})<br>"
            f"<small>{escape(o.stop_reason)}</small>" + (f"<table>{rows}</table>" if rows else "") + "</div>"
        )


def _fmt(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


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
    observers: Iterable[Observer] = (),
) -> RunResult:
    """Run and write one variant into ``out/<variant>/``; never loses recorded data.

    ``system`` is the variant's built (not yet run) system, when the caller has already built
    it to check the scenario; otherwise it is built here. ``observers`` are called by the
    master besides the recorder, the progress bar and the run's files (see ``cosim.observers``).
    """
    name = variant or "base"
    sc = loaded.get(variant)
    metrics_fn = _load_metrics_function(sc.metrics, loaded) if sc.metrics else None
    if system is None:
        system = build_system(loaded, variant)
    master = Master(system, progress=progress, label=f"{loaded.name}/{name}")
    files = RunFiles(Path(out) / name, loaded, variant, master.recorder)
    master.observers[1:1] = [files, *observers]  # files right after the recorder
    outcome = master.run()
    results = files.results
    assert results is not None
    metrics, metrics_meta = _metrics(metrics_fn, results, sc, outcome, name)
    update_metrics(Path(out), name, metrics, metrics_meta)
    return RunResult(name, outcome, files.folder, results, metrics)


def _metrics(metrics_fn, results: Results, sc, outcome: Outcome, name: str) -> tuple[dict, dict]:
    """The scenario's metrics (a hook that raises is recorded as ``metrics_error``)."""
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
    return metrics, metrics_meta


def run_scenario(
    path: str | Path,
    variant: str | None = None,
    out: str | Path | None = None,
    progress: bool = True,
    report: bool = True,
    overrides: dict | None = None,
    observers: Iterable[Observer] = (),
) -> list[RunResult]:
    """Run one variant, or every variant in turn (the base when there are none).

    Results go to ``out`` (default ``results/<scenario name>/``); the comparative report
    is written to ``out/report.html`` afterwards, even when a run failed part-way.
    ``overrides`` (a partial scenario) applies on top of every variant and is recorded in
    each run.json. ``observers`` watch every variant's run (see ``cosim.observers``).
    """
    loaded = load_scenario(path)
    if overrides:
        loaded = loaded.with_overrides(overrides)
    out = Path(out) if out is not None else default_out(loaded)
    names = [variant] if variant is not None else (list(loaded.variants) or [None])
    systems = build_systems(loaded, names)  # fail on bad input before anything runs
    runs = []
    for v in names:
        runs.append(run_variant(loaded, v, out, progress=progress, system=systems[v], observers=observers))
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
