"""Assemble the single self-contained report page (plain string templates, no network).

plotly.js is embedded once; every figure is a ``Plotly.newPlot`` call on packed figure data. A
JSON summary (``<script id="cosim-summary">``) lets the index read a report without its results.
"""

from __future__ import annotations

import html
import json
import math
from datetime import datetime, timezone

from cosim.report.figures import FigureBlock
from cosim.report.load import Results, VariantResult
from cosim.report.metrics_table import MetricRow, format_value, relative_to_best

CSS = """
:root { --fg:#1d2430; --muted:#5d6673; --line:#d5dae1; --bg:#f5f7fa; --ok:#1e7d32;
  --okbg:#e7f5e9; --bad:#b3261e; --badbg:#fdecea; --warn:#8a5a00; --warnbg:#fff4dc; }
* { box-sizing: border-box; }
body { margin:0; font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue",
  Arial, sans-serif; color:var(--fg); background:var(--bg); font-size:14px; line-height:1.45; }
header { background:#1d2430; color:#fff; padding:18px 28px 14px; }
header .kicker { text-transform:uppercase; letter-spacing:.08em; font-size:11px; color:#9fb0c8; }
header h1 { margin:2px 0 4px; font-size:24px; font-weight:650; }
header p { margin:0 0 6px; color:#d8e0ea; max-width:1100px; }
header .meta { font-size:12px; color:#9fb0c8; }
header .meta span { margin-right:18px; white-space:nowrap; }
main { padding:0 28px 40px; max-width:1500px; margin:0 auto; }
nav.toc { margin:16px 0 6px; font-size:13px; }
nav.toc a { margin-right:14px; color:#2457a6; text-decoration:none; white-space:nowrap; }
nav.toc a:hover { text-decoration:underline; }
section { background:#fff; border:1px solid var(--line); border-radius:8px; padding:14px 18px;
  margin:16px 0; }
section > h2 { margin:0 0 10px; font-size:17px; }
.banner { border-radius:8px; padding:12px 18px; margin:16px 0 0; border:1px solid; }
.banner h2 { margin:0 0 4px; font-size:16px; }
.banner ul { margin:4px 0 0; padding-left:20px; }
.banner.ok { background:var(--okbg); border-color:#9ccfa3; color:var(--ok); }
.banner.bad { background:var(--badbg); border-color:#efa9a3; color:var(--bad); }
.banner.warn { background:var(--warnbg); border-color:#e8c983; color:var(--warn); }
table { border-collapse:collapse; width:auto; max-width:100%; font-size:13px; }
th, td { border:1px solid var(--line); padding:5px 10px; text-align:left; vertical-align:top; }
th { background:#eef1f5; font-weight:600; }
td.variant { white-space:nowrap; }
code.ovr { word-break:break-word; }
td.num { text-align:right; font-variant-numeric:tabular-nums; white-space:nowrap; }
td.best { background:#e3f4e5; font-weight:650; color:#145a22; }
td.best::before { content:"★ "; color:#1e7d32; }
.rel { color:var(--muted); font-weight:400; font-size:11px; margin-left:6px; }
.swatch { display:inline-block; width:12px; height:12px; border-radius:3px; margin-right:6px;
  vertical-align:-1px; }
.status { display:inline-block; padding:1px 8px; border-radius:10px; font-size:12px;
  font-weight:600; }
.status.completed { background:var(--okbg); color:var(--ok); }
.status.failed, .status.partial, .status.unknown { background:var(--badbg); color:var(--bad); }
code, pre { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; font-size:12px; }
pre { margin:0; white-space:pre-wrap; word-break:break-word; max-width:520px; }
.muted { color:var(--muted); }
.small { font-size:12px; }
.grid2 { display:grid; grid-template-columns: minmax(0,1fr); gap:0; }
.figure { margin:8px 0 22px; }
.figure h3 { margin:6px 0 2px; font-size:15px; }
.figure .caption { color:var(--muted); margin:0 0 4px; font-size:13px; max-width:1100px; }
.plot { width:100%; border:1px solid var(--line); border-radius:6px; background:#fff; }
.plot .plot-error { color:var(--bad); padding:12px; }
.note { color:var(--warn); font-size:12px; }
footer { color:var(--muted); font-size:12px; padding:8px 28px 30px; text-align:center; }
"""

SCRIPT = """
(function () {
  var config = {responsive: true, displaylogo: false, displayModeBar: true,
    modeBarButtonsToRemove: ["select2d", "lasso2d"],
    toImageButtonOptions: {format: "png", scale: 2}};
  var figures = window.COSIM_FIGURES || [];
  var drawn = 0;
  function done() { document.body.setAttribute("data-plots-drawn", String(drawn)); }
  function draw(i) {
    if (i >= figures.length) { window.cosimReportReady = true; done(); return; }
    var f = figures[i], el = document.getElementById(f.id);
    Plotly.newPlot(el, f.data, f.layout, config).then(function () {
      drawn += 1; done(); setTimeout(function () { draw(i + 1); }, 0);
    }, function (err) {
      el.innerHTML = '<div class="plot-error">This plot could not be drawn: ' + err + '</div>';
      console.error("cosim report: plot " + f.id + " failed", err);
      setTimeout(function () { draw(i + 1); }, 0);
    });
  }
  draw(0);
})();
"""


def esc(value) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def _js_literal(value) -> str:
    """JSON as a JavaScript literal safe inside <script> (NaN stays NaN, '</' is escaped)."""
    text = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def _strict_json(value) -> str:
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(value), separators=(",", ":")).replace("</", "<\\/")


def _fmt(value, spec: str = "g", suffix: str = "") -> str:
    if value is None:
        return "—"
    try:
        return f"{float(value):{spec}}{suffix}"
    except (TypeError, ValueError):
        return esc(value)


def variant_status(v: VariantResult) -> str:
    if v.status == "completed" and v.partial:
        return "partial"
    return v.status


# -- sections -------------------------------------------------------------------------------


def _header(results: Results, generated: str) -> str:
    run = results.first_run
    sc = run.get("scenario") or {}
    t = run.get("time") or {}
    meta = [
        ("scenario file", sc.get("file")),
        ("hash", (sc.get("hash") or "")[:12] or None),
        ("algorithm", run.get("algorithm")),
        ("step", _fmt(t.get("step"), "g", " s") if t.get("step") is not None else None),
        ("stop time", _fmt(t.get("stop"), "g", " s") if t.get("stop") is not None else None),
        ("variants", str(len(results.variants))),
        ("generated", generated),
    ]
    items = "".join(f"<span>{esc(k)}: <b>{esc(v)}</b></span>" for k, v in meta if v)
    return (
        f'<header><div class="kicker">cosim co-simulation report</div>'
        f"<h1>{esc(sc.get('name') or results.path.name)}</h1>"
        f'<p>{esc(sc.get("description") or "")}</p><div class="meta">{items}</div></header>'
    )


def _banner(results: Results) -> str:
    bad = [v for v in results.variants if v.partial]
    notes = list(results.problems)
    for v in results.variants:
        notes.extend(f"{v.name}: {p}" for p in v.problems)
    if bad:
        items = []
        for v in bad:
            stop = v.stop_time
            at = v.stopped_at
            where = (
                f"stopped at t = {_fmt(at)} s of {_fmt(stop)} s"
                if at is not None
                else "stopped before recording anything"
            )
            items.append(
                f"<li><b>{esc(v.name)}</b> ({esc(variant_status(v))}): {esc(where)} — "
                f"{esc(v.run.get('stop_reason') or 'no reason recorded')}</li>"
            )
        head = "Run failed" if any(v.status == "failed" for v in bad) else "Partial run"
        extra = "".join(f"<li>{esc(n)}</li>" for n in notes)
        return (
            f'<div class="banner bad" id="status"><h2>⚠ {head}: {len(bad)} of '
            f"{len(results.variants)} variant(s) did not reach the stop time</h2>"
            f"<ul>{''.join(items)}{extra}</ul>"
            f'<div class="small">The report shows everything that was recorded up to the '
            f"stop; metrics of a partial variant cover only the recorded span.</div></div>"
        )
    ok = '<div class="banner ok" id="status"><h2>✓ Completed: every variant reached the stop time</h2>'
    if notes:
        ok += "</div>" + (
            f'<div class="banner warn"><b>Notes</b><ul>{"".join(f"<li>{esc(n)}</li>" for n in notes)}</ul>'
        )
    return ok + "</div>"


def _swatch(colour: str) -> str:
    return f'<span class="swatch" style="background:{esc(colour)}"></span>'


def _flatten(value, prefix: str = ""):
    if isinstance(value, dict) and value:
        for key, item in value.items():
            yield from _flatten(item, f"{prefix}.{key}" if prefix else str(key))
    else:
        yield prefix, value


def _overrides(overrides) -> str:
    """Overrides as dotted paths: ``components.ctrl.python = pkg:Class``."""
    if not overrides:
        return '<span class="muted">none (base scenario)</span>'
    lines = [
        f"{esc(path)} = <b>{esc(json.dumps(value) if not isinstance(value, str) else value)}</b>"
        for path, value in _flatten(overrides)
    ]
    return f'<code class="ovr">{"<br>".join(lines)}</code>'


def _variants_table(results: Results, colours: dict[str, str]) -> str:
    rows = []
    for v in results.variants:
        r = v.run
        rtf = r.get("real_time_factor")
        stopped = v.stopped_at
        rows.append(
            "<tr>"
            f'<td class="variant">{_swatch(colours[v.name])}<b>{esc(v.name)}</b></td>'
            f'<td><span class="status {esc(variant_status(v))}">{esc(variant_status(v))}</span></td>'
            f"<td>{esc(r.get('stop_reason') or '—')}</td>"
            f'<td class="num">{_fmt(stopped)} / {_fmt(v.stop_time)} s</td>'
            f'<td class="num">{_fmt(r.get("steps"), "d") if isinstance(r.get("steps"), int) else _fmt(r.get("steps"))}</td>'
            f'<td class="num">{_fmt(r.get("wall_time_s"), ".2f", " s")}</td>'
            f'<td class="num">{_fmt(rtf, ".3g", "×") if rtf is not None else "—"}</td>'
            f"<td>{_overrides(r.get('overrides'))}</td></tr>"
        )
    return (
        '<section id="variants"><h2>Variants</h2><table><thead><tr><th>variant</th>'
        "<th>status</th><th>stop reason</th><th>stopped at / stop</th><th>steps</th>"
        "<th>wall time</th><th>real-time factor</th><th>overrides</th></tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table>"
        '<div class="small muted">Real-time factor: simulated time / wall time.</div>'
        "</section>"
    )


def _components_table(results: Results) -> str:
    seen: dict[tuple, list[str]] = {}
    for v in results.variants:
        for c in v.run.get("components") or []:
            key = tuple(
                str(c.get(k) or "") for k in ("name", "kind", "source", "model_name", "guid", "fmi_version")
            )
            seen.setdefault(key, []).append(v.name)
    if not seen:
        return ""
    everyone = len(results.variants)
    rows = []
    for key, used_by in seen.items():
        cells = "".join(
            f"<td>{esc(x) if x else '—'}</td>" if i != 4 else f"<td><code>{esc(x) or '—'}</code></td>"
            for i, x in enumerate(key)
        )
        who = "all" if len(used_by) == everyone else ", ".join(used_by)
        rows.append(f"<tr>{cells}<td>{esc(who)}</td></tr>")
    return (
        '<section id="components"><h2>Components</h2><table><thead><tr><th>name</th>'
        "<th>kind</th><th>source</th><th>model</th><th>GUID</th><th>FMI</th>"
        f"<th>variants</th></tr></thead><tbody>{''.join(rows)}</tbody></table></section>"
    )


def _metrics_table(
    rows: list[MetricRow], variants: list[str], colours: dict[str, str], missing: bool, partial: set[str]
) -> str:
    if not rows:
        why = (
            "metrics.json is missing: no metrics were computed for this run."
            if missing
            else "No metrics were recorded."
        )
        return f'<section id="metrics"><h2>Metrics</h2><p class="muted">{why}</p></section>'
    cols = [v for v in variants if any(v in r.values for r in rows)]
    cols += [v for r in rows for v in r.values if v not in cols]
    cols = list(dict.fromkeys(cols))
    tag = ' <span class="status partial" title="failed or stopped early: not compared">partial</span>'
    head = "".join(
        f"<th>{_swatch(colours.get(v, '#999'))}{esc(v)}{tag if v in partial else ''}</th>" for v in cols
    )
    body = []
    for r in rows:
        cells = []
        for v in cols:
            cls = "num best" if v in r.best else "num"
            rel = relative_to_best(r, v)
            rel_html = f'<span class="rel">{esc(rel)}</span>' if rel else ""
            cells.append(f'<td class="{cls}">{esc(format_value(r.values.get(v)))}{rel_html}</td>')
        better = {"lower": "lower", "higher": "higher"}.get(r.better or "", "—")
        body.append(
            f'<tr><td title="{esc(r.name)}">{esc(r.label)}</td><td>{esc(r.unit or "")}</td>'
            f'<td class="muted small">{better}</td>{"".join(cells)}</tr>'
        )
    return (
        '<section id="metrics"><h2>Metrics</h2><table><thead><tr><th>metric</th><th>unit</th>'
        f"<th>better</th>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
        '<div class="small muted">★ marks the better value of each row; the percentage is '
        "the difference to it; partial variants are not compared. Metrics are computed on the "
        "full-resolution signals.</div>"
        "</section>"
    )


def _figure_html(block: FigureBlock, plot_id: str | None) -> str:
    notes = "".join(f'<div class="note">{esc(n)}</div>' for n in block.notes)
    caption = f'<p class="caption">{esc(block.caption)}</p>' if block.caption else ""
    plot = ""
    if plot_id:
        height = int(block.figure.get("layout", {}).get("height", 400))
        plot = f'<div class="plot" id="{plot_id}" style="height:{height}px"></div>'
    anchor = f' id="{esc(block.anchor)}"' if block.anchor else ""
    heading = "" if plot_id else f"<h3>{esc(block.title)}</h3>"  # a plot carries its own title
    return f'<div class="figure"{anchor}>{heading}{caption}{notes}{plot}</div>'


def render_page(
    results: Results,
    colours: dict[str, str],
    paper: list[FigureBlock],
    plots: list[FigureBlock],
    metric_rows: list[MetricRow],
    summary: dict,
    plotly_js: str,
    generated: str,
) -> str:
    figures: list[dict] = []

    def blocks_html(blocks: list[FigureBlock], prefix: str) -> str:
        parts = []
        for i, block in enumerate(blocks):
            plot_id = None
            if block.figure.get("data"):
                plot_id = f"{prefix}-{i}"
                figures.append(
                    {"id": plot_id, "data": block.figure["data"], "layout": block.figure["layout"]}
                )
            parts.append(_figure_html(block, plot_id))
        return "".join(parts)

    toc = [
        '<a href="#status">status</a>',
        '<a href="#variants">variants</a>',
        '<a href="#components">components</a>',
        '<a href="#metrics">metrics</a>',
    ]
    sections = []
    if paper:
        sections.append(
            '<section id="paper"><h2>Paper figures (door opening, Figs 4–8)</h2>'
            f"{blocks_html(paper, 'paper')}</section>"
        )
        toc.append('<a href="#paper">paper figures</a>')
    if plots:
        sections.append(f'<section id="signals"><h2>Signals</h2>{blocks_html(plots, "plot")}</section>')
        toc.append('<a href="#signals">signals</a>')
    variants = [v.name for v in results.variants]
    title = (summary.get("scenario") or {}).get("name") or results.path.name
    return "".join(
        [
            '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{esc(title)} — cosim report</title><style>{CSS}</style>",
            f'<script type="application/json" id="cosim-summary">{_strict_json(summary)}</script>',
            "</head><body>",
            _header(results, generated),
            "<main>",
            _banner(results),
            f'<nav class="toc">{"".join(toc)}</nav>',
            _variants_table(results, colours),
            _components_table(results),
            _metrics_table(
                metric_rows,
                variants,
                colours,
                results.metrics is None,
                {v.name for v in results.variants if v.partial},
            ),
            *sections,
            "</main>",
            f"<footer>Generated by cosim on {esc(generated)} from <code>{esc(results.path)}</code>. "
            "Plots are thinned for display (extremes kept); metrics use every sample.</footer>",
            f"<script>{plotly_js}</script>",
            f"<script>window.COSIM_FIGURES = {_js_literal(figures)};</script>",
            f"<script>{SCRIPT}</script>",
            "</body></html>",
        ]
    )


def now_text() -> str:
    return datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")
