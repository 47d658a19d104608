"""The library API behind the CLI: load, run variants, write results, metrics and report."""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from cosim import report as reports  # called as reports.write_report: one seam to patch
from cosim.checks import check_system_memory
from cosim.errors import ScenarioError
from cosim.execution.master import Master
from cosim.execution.observers import Observer, Outcome
from cosim.fmi.description import read_description
from cosim.results.export import parse_formats
from cosim.results.outdir import REPORT_BYTES, check_not_special, check_output_folder, results_bytes
from cosim.results.run_files import RunFiles
from cosim.results.store import Results, update_metrics, write_json
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import LoadedScenario
from cosim.system.build import System, build_system
from cosim.system.factory import isolation_default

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
    formats: list[str] | None = None,
) -> RunResult:
    """Run and write one variant into ``out/<variant>/``; never loses recorded data.

    ``system`` is the variant's built (not yet run) system, when the caller has already built
    it to check the scenario; otherwise it is built here. ``observers`` are called by the
    master besides the recorder, the progress bar and the run's files (see ``cosim.execution.observers``).
    ``formats`` (``csv``, ``parquet``, ``mat``) are written besides the results store
    (``signals.rows``); None: ``signals.csv`` when it would be under 100 MB.
    """
    name = variant or "base"
    sc = loaded.get(variant)
    metrics_fn = _load_metrics_function(sc.metrics, loaded) if sc.metrics else None
    if system is None:
        system = build_system(loaded, variant)
    master = Master(system, progress=progress, label=f"{loaded.name}/{name}")
    files = RunFiles(Path(out) / name, loaded, variant, master.recorder, write_report_safely, formats)
    master.observers[1:1] = [files, *observers]  # files right after the recorder
    outcome = master.run()
    results = files.results
    assert results is not None
    metrics, metrics_meta = _metrics(metrics_fn, results, sc, outcome, name)
    if "metrics_error" in metrics:  # not a clean success: say so in run.json too
        _add_warning(
            files.folder / "run.json",
            results.meta,
            f"metrics {sc.metrics} failed: {metrics['metrics_error']}",
        )
    update_metrics(Path(out), name, metrics, metrics_meta)
    return RunResult(name, outcome, files.folder, results, metrics)


def _add_warning(path: Path, meta: dict, warning: str) -> None:

    meta.setdefault("warnings", []).append(warning)
    write_json(path, meta)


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
    path: str | Path | dict | LoadedScenario,
    variant: str | None = None,
    out: str | Path | None = None,
    progress: bool = True,
    report: bool = True,
    overrides: dict | None = None,
    observers: Iterable[Observer] = (),
    isolation: str | None = None,
    formats: str | list[str] | None = None,
) -> list[RunResult]:
    """Run one variant, or every variant in turn (the base when there are none).

    Results go to ``out`` (default ``results/<scenario name>/``); the comparative report
    is written to ``out/report.html`` afterwards, even when a run failed part-way.
    ``overrides`` (a partial scenario) applies on top of every variant and is recorded in
    each run.json. ``observers`` watch every variant's run (see ``cosim.execution.observers``).
    An ``.fmu`` file instead of a scenario runs that FMU on its own (see :func:`run_fmu`); a dict
    is a scenario built in code (``cosim.load_scenario(data, folder)`` resolves its paths
    elsewhere than the working directory). ``isolation`` ("none", "auto", "process") applies to
    the FMUs whose entry has no ``isolation:`` (like ``cosim run --isolate`` for "process"): in
    this interpreter there is no supervisor, so a native FMU that crashes in process ends it.
    ``formats`` (``"csv,parquet,mat"`` or a list; ``"none"``: the store only) are the files
    written besides the results store; default: ``signals.csv`` when under 100 MB.
    """
    if isinstance(path, LoadedScenario):
        loaded = path
    elif isinstance(path, dict):
        loaded = load_scenario(path)  # relative paths in it: against the working directory
    elif is_fmu_file(path):
        return run_fmu(
            path,
            out=out,
            progress=progress,
            report=report,
            overrides=overrides,
            isolation=isolation,
            formats=formats,
        )
    else:
        loaded = load_scenario(path)
    if overrides:
        loaded = loaded.with_overrides(overrides)
    out = Path(out) if out is not None else default_out(loaded)
    chosen = parse_formats(formats)
    names: list[str | None] = [variant] if variant is not None else (list(loaded.variants) or [None])

    check_not_special(out)  # before the disk space of --out is asked
    with isolation_default(isolation):
        systems = build_systems(loaded, names, out)  # fail on bad input before anything runs
    check_output_folder(
        out,
        [v or "base" for v in names],
        need_bytes=sum(
            results_bytes(s.n_steps, len(s.record_names), None if chosen is None else "csv" in chosen)
            for s in systems.values()
        )
        + (REPORT_BYTES if report else 0),
    )
    runs = []
    for v in names:
        runs.append(
            run_variant(
                loaded, v, out, progress=progress, system=systems[v], observers=observers, formats=chosen
            )
        )
        if runs[-1].outcome.status == "interrupted":
            break
    if report:
        write_report_safely(out)
    return runs


def build_systems(loaded: LoadedScenario, variants: list, out: Path | None = None) -> dict:
    """Build (without running) each variant's system -- wiring, types, ports, events, records --
    and load its metrics hook, so every input error shows before anything runs."""
    systems = {}
    for v in variants:
        sc = loaded.get(v)
        if sc.metrics:
            _load_metrics_function(sc.metrics, loaded)
        systems[v] = build_system(loaded, v)
        check_system_memory(systems[v], where=str(loaded.path), folder=out)
    return systems


def check_scenario(loaded: LoadedScenario, variants: list | None = None) -> list[str]:
    """One summary line per variant, after building every variant's system."""
    names: list[str | None] = variants if variants is not None else (list(loaded.variants) or [None])
    summaries = []
    for v, system in build_systems(loaded, names).items():
        summaries.append(
            f"{v or 'base'}: {len(system.components)} components, "
            f"{len(system.connections)} connections, {len(system.record_names)} recorded "
            f"signals, {system.n_steps} steps of {system.scenario.time.step:g} s "
            f"({system.scenario.algorithm}; order {' -> '.join(c.name for c in system.order)})"
            + "".join(f"\n    warning: {w}" for w in system.warnings)
        )
    return summaries


def write_report_safely(out: Path) -> Path | None:
    """Write ``out/report.html``; a report problem is logged, never hides the results."""
    try:
        return reports.write_report(out)
    except Exception as exc:
        log.error("writing the report in %s failed: %s: %s", out, type(exc).__name__, exc)
        return None


# -- one FMU on its own: ``cosim run model.fmu`` ------------------------------------------------

#: without a default experiment: stop = start + DEFAULT_SPAN, and the span is cut into
#: DEFAULT_STEPS communication steps when the FMU suggests no step size
DEFAULT_SPAN = 1.0
DEFAULT_STEPS = 500


def is_fmu_file(path: str | Path) -> bool:
    """True for an FMU (a zip archive with a modelDescription.xml), whatever its name; an SSP
    (also a zip) is a system, not an FMU."""
    import zipfile

    p = Path(path)
    if p.suffix.lower() in (".ssp", ".ssd", ".xml", ".yaml", ".yml"):
        return False
    if p.suffix.lower() == ".fmu":
        return True
    try:
        with open(p, "rb") as fh:
            if fh.read(4) != b"PK\x03\x04":
                return False
        with zipfile.ZipFile(p) as zf:
            return "modelDescription.xml" in zf.namelist()
    except (OSError, zipfile.BadZipFile):
        return False


def _identifier(text: str) -> str:
    import re

    name = re.sub(r"\W", "_", text or "model").strip("_") or "model"
    return name if re.match(r"[A-Za-z_]", name) else f"m_{name}"


def fmu_experiment(
    md, start: float | None = None, stop: float | None = None, step: float | None = None
) -> dict:
    """The run's time: given values, else the FMU's default experiment, else start 0, stop
    start + 1 s, step (stop - start) / 500. The step is shortened to divide the span."""
    import math

    de = md.defaultExperiment

    def pick(given, attr):
        if given is not None:
            return float(given)
        value = getattr(de, attr, None) if de is not None else None
        return float(value) if value not in (None, "") else None

    t0 = pick(start, "startTime")
    t0 = 0.0 if t0 is None else t0
    t1 = pick(stop, "stopTime")
    t1 = t0 + DEFAULT_SPAN if t1 is None else t1
    if not t1 > t0:
        raise ScenarioError(f"stop time {t1:g} must be after the start time {t0:g}")
    h = pick(step, "stepSize")
    h = (t1 - t0) / DEFAULT_STEPS if h is None else h
    if not h > 0:
        raise ScenarioError(f"step {h:g} must be positive")
    n = max(1, math.ceil((t1 - t0) / h - 1e-9))
    if abs(n * h - (t1 - t0)) > 1e-9 * max(1.0, t1 - t0):
        h = (t1 - t0) / n
    return {"start": t0, "stop": t1, "step": h}


def fmu_scenario(
    fmu: str | Path,
    folder: str | Path,
    start: float | None = None,
    stop: float | None = None,
    step: float | None = None,
) -> Path:
    """Write ``folder/scenario.yaml`` running one FMU on its default experiment, recording
    every output; return its path (it reruns with ``cosim run``)."""
    import yaml

    path = Path(fmu).resolve()
    md = read_description(path, where=str(fmu))
    name = _identifier(md.modelName)
    data = {
        "name": name,
        "description": f"{md.modelName} ({path.name}) on its own, as 'cosim run {path.name}'",
        "time": fmu_experiment(md, start, stop, step),
        "algorithm": "jacobi",
        "components": {name: {"fmu": str(path)}},
    }
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "scenario.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return out


def run_fmu(
    fmu: str | Path,
    out: str | Path | None = None,
    start: float | None = None,
    stop: float | None = None,
    step: float | None = None,
    progress: bool = True,
    report: bool = True,
    overrides: dict | None = None,
    isolation: str | None = None,
    formats: str | list[str] | None = None,
) -> list[RunResult]:
    """Simulate one FMU like ``fmpy simulate``: its default experiment (or ``start``, ``stop``,
    ``step``), inputs at their start values, every output recorded. Results, the generated
    ``scenario.yaml`` and the report go to ``out`` (default ``results/<model name>/``)."""

    md = read_description(Path(fmu).resolve(), where=str(fmu))
    out = Path(out) if out is not None else Path("results") / _identifier(md.modelName)
    scenario = fmu_scenario(fmu, out, start, stop, step)
    return run_scenario(
        scenario,
        out=out,
        progress=progress,
        report=report,
        overrides=overrides,
        isolation=isolation,
        formats=formats,
    )
