"""Comparative HTML reports of cosim results.

``write_report(results_dir)`` writes ``<results_dir>/report.html``: one self-contained page (no
network) with what ran, a metrics table comparing the variants, interactive plots of every signal
group (plotly.js embedded once) and, for door-opening runs, the paper's Figures 4-8.
``write_index(reports_root)`` writes ``<reports_root>/index.html`` linking every report below it.
"""

from __future__ import annotations

from pathlib import Path

from cosim.report.index import write_index
from cosim.report.load import Results, load_results

__all__ = ["write_report", "write_index", "build_report", "load_results"]

#: Display budget: total points over every trace of a report, and the bounds per trace.
POINT_BUDGET = 300_000
MAX_POINTS_PER_TRACE = 2000
MIN_POINTS_PER_TRACE = 300


def _summary(results: Results, rows, generated: str) -> dict:
    run = results.first_run
    return {
        "format": "cosim-report/1",
        "generated": generated,
        "scenario": {k: (run.get("scenario") or {}).get(k) for k in ("name", "description")},
        "status": "partial" if any(v.partial for v in results.variants) else "completed",
        "variants": [
            {
                "name": v.name,
                "status": v.status,
                "partial": v.partial,
                "stop_reason": v.run.get("stop_reason"),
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


def build_report(results: Results) -> str:
    """The report page for loaded results, as a string."""
    from plotly.offline import get_plotlyjs

    from cosim.report.decimate import pack_figure
    from cosim.report.figures import plot_specs, spec_figure, variant_colours
    from cosim.report.html import now_text, render_page
    from cosim.report.metrics_table import metric_rows
    from cosim.report.paper_figures import paper_figures

    colours = variant_colours(results)
    paper = paper_figures(results, colours)
    plots = [b for spec in plot_specs(results) if (b := spec_figure(results, colours, spec))]
    blocks = paper + plots
    traces = sum(len(b.figure.get("data", [])) for b in blocks) or 1
    per_trace = max(MIN_POINTS_PER_TRACE, min(MAX_POINTS_PER_TRACE, POINT_BUDGET // traces))
    for block in blocks:
        if block.figure:
            pack_figure(block.figure, per_trace)
    rows = metric_rows(
        results.metrics,
        results.metrics_meta,
        [v.name for v in results.variants],
        {v.name for v in results.variants if v.partial},
    )
    generated = now_text()
    return render_page(
        results, colours, paper, plots, rows, _summary(results, rows, generated), get_plotlyjs(), generated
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
