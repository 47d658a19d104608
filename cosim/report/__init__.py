"""Comparative HTML reports of cosim results.

``write_report(results_dir)`` writes ``<results_dir>/report.html``: one self-contained page (no
network) with what ran, a metrics table comparing the variants, interactive plots of every signal
group (plotly.js and the figure data gzip'd inside the page, see :mod:`cosim.report.payload`) and
the figures of the scenario's ``report: figures:`` hook. The banner, the variants table, the index
and ``cosim run``'s summary share one verdict per run (:mod:`cosim.report.status`); a scenario
plot that repeats an application figure is left out, with a note.

The hook is ``'module:function'`` (like ``metrics:``), called as ``function(results, colours)``
with the :class:`~cosim.results.ResultsFolder` and the variant colours; it returns a list of
:class:`~cosim.report.figures.FigureBlock`. Its optional ``title`` attribute heads the section.
A hook that cannot be loaded or fails is named in the report's notes; the rest is written.
``write_index(reports_root)`` writes ``<reports_root>/index.html`` linking every report below it.
"""

from __future__ import annotations

import logging
from pathlib import Path

from cosim.report.decimate import pack_figure
from cosim.report.figures import FigureBlock, plot_specs, repeats, spec_figure, text_columns, variant_colours
from cosim.report.html import now_text, render_page
from cosim.report.index import write_index
from cosim.report.metrics_table import metric_rows
from cosim.report.payload import plotly_payload
from cosim.report.status import STATUS_WORD, folder_verdicts, overall
from cosim.results.store import ResultsFolder, load_results
from cosim.scenario.hooks import load_hook

__all__ = ["write_report", "write_index", "build_report", "load_results", "hook_figures"]

log = logging.getLogger("cosim.report")

#: Display budget: total points over every trace of a report, and the bounds per trace.
POINT_BUDGET = 300_000
MAX_POINTS_PER_TRACE = 2000
MIN_POINTS_PER_TRACE = 300


def _summary(results: ResultsFolder, rows, generated: str, verdicts: dict) -> dict:
    """What the index reads: the scenario, the page's verdict, each variant's, the metrics."""

    run = results.first_run
    level = overall(verdicts, results.problems)
    return {
        "format": "cosim-report/2",
        "generated": generated,
        "scenario": {k: (run.get("scenario") or {}).get(k) for k in ("name", "description")},
        "status": STATUS_WORD[level],
        "level": level,
        "problems": list(results.problems),
        "variants": [
            {
                "name": v.name,
                "status": v.status,
                "partial": verdicts[v.name].partial,
                "verdict": verdicts[v.name].label,
                "level": verdicts[v.name].level,
                "reasons": list(verdicts[v.name].reasons),
                "stop_reason": v.meta.get("stop_reason"),
                "stopped_at": v.stopped_at,
                "stop": v.stop_time,
            }
            for v in results.variants
        ],
        "metrics": [
            {
                "name": r.name,
                "label": r.label,
                "unit": r.unit,
                "better": r.better,
                "values": r.values,
                "best": sorted(r.best),
            }
            for r in rows
        ],
    }


def hook_figures(results: ResultsFolder, colours: dict[str, str]) -> tuple[str, list]:
    """(section title, figure blocks) of the scenario's ``report: figures:`` hook, if any.

    A hook that fails adds a line to ``results.problems`` (shown in the report's notes)."""
    spec = (results.first_run.get("report") or {}).get("figures")
    if not spec:
        return "", []
    try:
        scenario_file = (results.first_run.get("scenario") or {}).get("file")
        folder = Path(scenario_file).parent if scenario_file else Path.cwd()  # file.py: beside it
        hook = load_hook(str(spec), folder, "report figures")
        blocks = list(hook(results, colours))

        wrong = [type(b).__name__ for b in blocks if not isinstance(b, FigureBlock)]
        if wrong:
            raise TypeError(f"returned {', '.join(sorted(set(wrong)))} items, not FigureBlocks")
    except Exception as exc:  # the rest of the report is still worth writing
        log.error("report figures %s failed: %s: %s", spec, type(exc).__name__, exc)
        results.problems.append(f"report figures {spec} failed: {type(exc).__name__}: {exc}")
        return "", []
    return str(getattr(hook, "title", "") or "Figures"), blocks


def build_report(results: ResultsFolder) -> str:
    """The report page for loaded results, as a string."""

    colours = variant_colours(results)
    figures_title, extra = hook_figures(results, colours)
    plots = [b for spec in plot_specs(results) if (b := spec_figure(results, colours, spec))]
    # A scenario plot showing only what an application figure already shows is not drawn
    # twice: the application's figure (with its caption) stays, the plot becomes a note.
    repeated = [(b, f) for b in plots if (f := repeats(b, extra)) is not None]
    plots = [b for b in plots if all(b is not r for r, _ in repeated)]
    dedup_note = (
        ("Not repeated here (shown above): " + "; ".join(f"{b.title} → {f.title}" for b, f in repeated))
        if repeated
        else ""
    )
    blocks = extra + plots
    traces = sum(len(b.figure.get("data", [])) for b in blocks) or 1
    per_trace = max(MIN_POINTS_PER_TRACE, min(MAX_POINTS_PER_TRACE, POINT_BUDGET // traces))
    for block in blocks:
        if block.figure:
            pack_figure(block.figure, per_trace)
    verdicts = folder_verdicts(results)
    rows = metric_rows(
        results.metrics,
        results.metrics_meta,
        [v.name for v in results.variants],
        {name for name, v in verdicts.items() if v.partial},
    )
    generated = now_text()
    return render_page(
        results,
        colours,
        extra,
        plots,
        rows,
        _summary(results, rows, generated, verdicts),
        plotly_payload(),
        generated,
        figures_title,
        verdicts,
        text_columns(results),
        dedup_note,
    )


def write_report(results_dir: str | Path) -> Path:
    """Write ``<results_dir>/report.html`` from the results on disk; return its path."""
    results = load_results(results_dir)
    out = Path(results_dir) / "report.html"
    text = build_report(results)
    tmp = out.with_suffix(".html.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    return out
