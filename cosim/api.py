"""The library API behind the CLI: load, run variants, write results, metrics and report."""

from __future__ import annotations

import logging
import os
import shutil
import stat
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cosim import report as reports  # called as reports.write_report: one seam to patch
from cosim.checks import check_system_memory
from cosim.errors import CosimError, ScenarioError
from cosim.execution.master import Master
from cosim.execution.observers import Observer, Outcome
from cosim.fmi.description import fmu_interface, read_description
from cosim.fmi.inputs import check_regular
from cosim.ports import split_element
from cosim.results.export import parse_formats
from cosim.results.outdir import (
    REPORT_BYTES,
    OutputError,
    check_not_special,
    check_output_folder,
    results_bytes,
)
from cosim.results.run_files import RunFiles
from cosim.results.store import Results, update_metrics, write_json
from cosim.scenario.hooks import check_hooks, load_hook
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import CONNECTION, ConnectionSpec, LoadedScenario, Scenario, deep_merge
from cosim.scenario.yamlsource import load_yaml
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


# -- fmpy-style options: start values, output variables, output interval ------------------------


def fmpy_style_overrides(
    loaded: LoadedScenario,
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
) -> dict:
    """The overrides of fmpy's ``start_values``, ``output`` and ``output_interval`` for a scenario.

    A start value's name is ``component.variable``; a bare ``variable`` (or one whose first part
    is no component) belongs to the scenario's only component, or its only FMU. Text values are
    read as YAML. Output variables are ``record:`` patterns (``m1.x``, ``plant.*``)."""
    out: dict[str, Any] = {}
    for name, value in (start_values or {}).items():
        comp, variable = _start_value_target(loaded.base, name)
        out = deep_merge(out, {"components": {comp: {"parameters": {variable: _yaml_value(value)}}}})
    if output_variables:
        out["record"] = list(output_variables)
    if output_interval is not None:
        out["record_interval"] = output_interval
    return out


def _start_value_target(sc: Scenario, name: str) -> tuple[str, str]:
    comps = sc.components
    head, dot, rest = name.partition(".")
    if dot and head in comps and rest:
        return head, rest
    fmus = [c for c, spec in comps.items() if spec.fmu is not None]
    if len(comps) == 1 or len(fmus) == 1:
        return (next(iter(comps)) if len(comps) == 1 else fmus[0]), name
    raise ScenarioError(
        f"start value {name!r}: name its component, as component.variable "
        f"(the scenario has {len(comps)} components: {', '.join(comps)})"
    )


def record_every(sc: Scenario) -> int:
    """Every how many communication steps a row is recorded (``record_interval:``)."""
    if sc.record_interval is None:
        return 1
    return max(1, round(sc.record_interval / sc.time.step))


def _record_interval_warning(sc: Scenario) -> str | None:
    """What a ``record_interval`` that is not a whole number of steps becomes."""
    if sc.record_interval is None:
        return None
    every = record_every(sc)
    if abs(every * sc.time.step - sc.record_interval) <= 1e-9 * max(1.0, sc.record_interval):
        return None
    return (
        f"record_interval {sc.record_interval:g} s is not a whole number of steps of "
        f"{sc.time.step:g} s: recording every {every} step{'s' if every > 1 else ''} "
        f"({every * sc.time.step:g} s)"
    )


# -- the results folder: cosim's own is replaced, anything else needs force ------------------

#: the files cosim writes at the top of a results folder (variant folders hold run.json)
RESULT_FILES = ("metrics.json", "metrics_meta.json", "report.html", "scenario.yaml")


def _foreign_entries(out: Path) -> list[str]:
    """The entries of ``out`` that cosim did not write (a variant folder holds run.json)."""
    foreign = []
    for entry in sorted(out.iterdir()):
        if entry.name in RESULT_FILES or entry.name.startswith(".cosim-"):
            continue
        if entry.is_dir() and ((entry / "run.json").is_file() or (entry / "signals.csv").is_file()):
            continue
        foreign.append(entry.name + ("/" if entry.is_dir() else ""))
    return foreign


def claim_output_folder(out: Path, force: bool = False) -> None:
    """Refuse a non-empty ``out`` that cosim did not write (OutputError, exit code 2), unless ``force``."""
    if force or not out.is_dir():
        return
    foreign = _foreign_entries(out)
    if foreign:
        shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
        raise OutputError(
            f"{out} is not empty and was not written by cosim (it holds {shown}); give an empty "
            "or new folder, or --force (force=True) to write into it anyway (nothing in it is removed)",
            where="--out",
        )


def replace_previous_results(out: Path, variants: list[str], every_variant: bool) -> None:
    """Remove the results cosim wrote before in ``out``: of ``variants``, or all of them (and the
    metrics and report) when ``every_variant`` runs; say so. A folder holding anything else is
    left as it is (written into with ``force``)."""
    if not out.is_dir() or _foreign_entries(out):
        return
    old = [p for p in out.iterdir() if p.is_dir() and (every_variant or p.name in variants)]
    if not old:
        return
    if every_variant:
        old += [out / n for n in RESULT_FILES[:3] if (out / n).exists()]
    log.warning(
        "replacing the results cosim wrote before in %s (%s)",
        out,
        ", ".join(sorted(p.name for p in old if p.is_dir())),
    )
    for p in old:
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()


def _load_metrics_function(spec: str, loaded: LoadedScenario):
    return load_hook(spec, loaded.folder, "metrics", where=str(loaded.path))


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
    master.recorder.step_every = record_every(sc)  # record_interval: fewer rows, same steps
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
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
    force: bool = False,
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

    ``start_values`` (``component.variable`` -> value; a bare ``variable`` when the scenario has
    one FMU), ``output_variables`` (``record:`` patterns) and ``output_interval`` (``record_interval:``,
    seconds between recorded rows) are overrides like fmpy's arguments of the same names.
    ``out`` may be missing, empty or a folder cosim wrote (its previous results of the variants
    run -- all of them when every variant runs -- are replaced, with a logged notice); any other
    non-empty folder is refused (:class:`~cosim.results.outdir.OutputError`) unless ``force``.
    ``formats`` (``"csv,parquet,mat"`` or a list; ``"none"``: the store only) are the files
    written besides the results store; default: ``signals.csv`` when under 100 MB.
    """
    if not isinstance(path, (LoadedScenario, dict)) and is_fmu_file(path):
        return run_fmu(
            path,
            out=out,
            progress=progress,
            report=report,
            overrides=overrides,
            isolation=isolation,
            start_values=start_values,
            output_variables=output_variables,
            output_interval=output_interval,
            force=force,
            formats=formats,
        )
    # a dict: relative paths in it resolve against the working directory
    loaded = path if isinstance(path, LoadedScenario) else load_scenario(path)
    extra = fmpy_style_overrides(loaded, start_values, output_variables, output_interval)
    for more in (overrides, extra):
        if more:
            loaded = loaded.with_overrides(more)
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
            results_bytes(
                s.n_steps // record_every(s.scenario),
                len(s.record_names),
                None if chosen is None else "csv" in chosen,
            )
            for s in systems.values()
        )
        + (REPORT_BYTES if report else 0),
    )
    claim_output_folder(out, force)
    replace_previous_results(out, [v or "base" for v in names], every_variant=variant is None)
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
    warned: set[str] = set()
    for v in variants:
        sc = loaded.get(v)
        check_hooks(sc, loaded.folder, where=str(loaded.path))  # metrics:, report: figures:
        systems[v] = build_system(loaded, v)
        check_system_memory(systems[v], where=str(loaded.path), folder=out)
        rounded = _record_interval_warning(sc)
        if rounded and rounded not in warned:
            warned.add(rounded)
            log.warning("%s", rounded)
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


def check_without_import(loaded: LoadedScenario, variants: list | None = None) -> list[str]:
    """``cosim validate --no-import``: what can be checked without running any of the
    scenario's Python. Loading already checked the schema of the base and every variant; here
    every FMU's model description is read (its binary is never loaded), every connection end
    must name a component and, on an FMU without port aliases, one of its ports. Python
    components and hooks (``metrics:``, ``report: figures:``) are named, not imported: their
    ports and the system's order are not checked."""
    names: list[str | None] = variants if variants is not None else (list(loaded.variants) or [None])
    lines = []
    for v in names:
        sc = loaded.get(v)
        ports, python = _fmu_ports_static(loaded, sc)
        for i, item in enumerate(sc.connections):
            text = item if isinstance(item, str) else ConnectionSpec.model_validate(item).text()
            m = CONNECTION.match(text)
            where = loaded.source.where(("connections", i))
            if not m:
                raise ScenarioError(
                    f"connection {text!r} must look like 'comp.output -> comp.input'", where=where
                )
            for end in (m["src"], m["dst"]):
                _check_end_static(end, sc, ports, where)
        hooks = [h for h in (sc.metrics, sc.report.figures) if h]
        lines.append(
            f"{v or 'base'}: {len(sc.components)} components ({len(ports)} FMUs read), "
            f"{len(sc.connections)} connections; not imported (unchecked): "
            + (", ".join(python + hooks) or "nothing")
        )
    return lines


def _fmu_ports_static(loaded: LoadedScenario, sc) -> tuple[dict[str, set | None], list[str]]:
    """{FMU component: its port names (None: it has aliases)}, ['name (module:Class)', ...]."""
    ports: dict[str, set | None] = {}
    python = []
    for name, spec in sc.components.items():
        where = loaded.source.where(("components", name))
        if spec.fmu is None:
            python.append(f"{name} ({spec.python})")
            module = str(spec.python).rpartition(":")[0]
            if module.endswith(".py"):
                check_regular(loaded.resolve(module), "Python file", where)
            continue
        me = spec.interface == "model-exchange"
        md = read_description(loaded.resolve(spec.fmu), where, spec.interface, runnable=not me)
        if me and md.modelExchange is None:
            raise ScenarioError(f"{spec.fmu} has no Model Exchange interface", where=where)
        iface = fmu_interface(md)
        ports[name] = None if spec.ports else {*iface.inputs, *iface.outputs, *iface.parameters}
    return ports, python


def _check_end_static(end: str, sc, ports: dict[str, set | None], where: str) -> None:
    comp, dot, port = end.partition(".")
    if not dot or not port:
        raise ScenarioError(f"{end!r} must be 'component.port'", where=where)
    if comp not in sc.components:
        raise ScenarioError(
            f"unknown component {comp!r}; components: {', '.join(sc.components)}", where=where
        )
    known = ports.get(comp)
    if known is not None and port not in known and split_element(port)[0] not in known:
        raise ScenarioError(
            f"{comp} has no port {port!r}; its ports: {', '.join(sorted(known))}", where=where
        )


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
        if not stat.S_ISREG(os.stat(p).st_mode):  # a FIFO would block the open
            return False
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
        source = "step" if step is not None else "the FMU's default step"
        log.warning(
            "%s %g does not divide stop - start = %g s into whole steps: using %.6g s (%d steps)",
            source,
            h,
            t1 - t0,
            (t1 - t0) / n,
            n,
        )
        h = (t1 - t0) / n
    return {"start": t0, "stop": t1, "step": h}


def fmu_name(md) -> str:
    """The scenario (and default results folder) name of an FMU run on its own: the model name,
    with ``_fmi3`` for an FMI 3 build (so that the FMI 2 and FMI 3 builds of a model do not share
    ``results/<name>/``)."""
    name = _identifier(md.modelName)
    return f"{name}_fmi3" if str(md.fmiVersion).startswith("3") else name


def fmu_scenario_data(
    fmu: str | Path,
    start: float | None = None,
    stop: float | None = None,
    step: float | None = None,
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
) -> dict:
    """The scenario running one FMU on its default experiment, recording every output (or
    ``output_variables``, globs of the FMU's variable names, every ``output_interval`` seconds),
    with ``start_values`` (FMU variable name -> value)."""
    path = Path(fmu).resolve()
    md = read_description(path, where=str(fmu))
    component = _identifier(md.modelName)
    entry: dict[str, Any] = {"fmu": str(path)}
    if start_values:
        entry["parameters"] = {name: _yaml_value(v) for name, v in start_values.items()}
    data: dict[str, Any] = {
        "name": fmu_name(md),
        "description": f"{md.modelName} ({path.name}) on its own, as 'cosim run {path.name}'",
        "time": fmu_experiment(md, start, stop, step),
        "algorithm": "jacobi",
        "components": {component: entry},
    }
    if output_variables:
        data["record"] = [
            v if v.startswith(f"{component}.") else f"{component}.{v}" for v in output_variables
        ]
    if output_interval is not None:
        data["record_interval"] = output_interval
    return data


def fmu_scenario(
    fmu: str | Path,
    folder: str | Path,
    start: float | None = None,
    stop: float | None = None,
    step: float | None = None,
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
) -> Path:
    """Write ``folder/scenario.yaml`` of :func:`fmu_scenario_data`; return its path (it reruns
    with ``cosim run``)."""
    import yaml

    data = fmu_scenario_data(fmu, start, stop, step, start_values, output_variables, output_interval)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "scenario.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return out


def load_any(scenario: str | Path | dict | LoadedScenario) -> LoadedScenario:
    """What :func:`run_scenario` accepts, loaded: a scenario file, an SSP (``.ssp``, ``.ssd``), an
    ``OspSystemStructure.xml``, a dict, an already loaded scenario, or an ``.fmu`` (on its own,
    as ``cosim run model.fmu``; nothing is written)."""
    if isinstance(scenario, LoadedScenario):
        return scenario
    if not isinstance(scenario, dict) and is_fmu_file(scenario):
        return load_scenario(fmu_scenario_data(scenario))
    return load_scenario(scenario)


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
    start_values: dict[str, Any] | None = None,
    output_variables: list[str] | None = None,
    output_interval: float | None = None,
    force: bool = False,
    formats: str | list[str] | None = None,
) -> list[RunResult]:
    """Simulate one FMU like ``fmpy simulate``: its default experiment (or ``start``, ``stop``,
    ``step``), inputs at their start values, every output recorded. Results, the generated
    ``scenario.yaml`` and the report go to ``out`` (default ``results/<model name>/``, with
    ``_fmi3`` for an FMI 3 FMU). ``start_values`` maps the FMU's variable names to values
    (fmpy's ``start_values``; a text value is read as YAML), ``output_variables`` are globs of
    its variable names, ``output_interval`` the seconds between recorded rows; all three are
    written into ``scenario.yaml``. ``force``: see :func:`run_scenario`."""

    md = read_description(Path(fmu).resolve(), where=str(fmu))
    out = Path(out) if out is not None else Path("results") / fmu_name(md)
    claim_output_folder(out, force)  # before scenario.yaml is written into it
    made, path = not out.exists(), out / "scenario.yaml"
    before = path.read_bytes() if path.is_file() else None
    scenario = fmu_scenario(fmu, out, start, stop, step, start_values, output_variables, output_interval)
    try:
        return run_scenario(
            scenario,
            out=out,
            progress=progress,
            report=report,
            overrides=overrides,
            isolation=isolation,
            force=force,
            formats=formats,
        )
    except CosimError:  # bad input, refused before anything ran: leave the folder as it was
        if before is not None:
            path.write_bytes(before)
        else:
            path.unlink(missing_ok=True)
            if made and not any(out.iterdir()):
                out.rmdir()
        raise


def _yaml_value(value: Any) -> Any:
    """A command-line value (text) read as YAML, like ``--set``: ``2`` -> 2, ``[1, 2]`` -> a list."""
    if not isinstance(value, str):
        return value
    try:
        parsed, _ = load_yaml(value, "a start value")
    except ScenarioError:
        return value
    return value if parsed is None else parsed
