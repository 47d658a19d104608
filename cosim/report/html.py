"""Assemble the single self-contained report page (plain string templates, no network).

plotly.js and the figure data are embedded once each, gzip'd (see :mod:`cosim.report.payload`);
a bootstrap inflates them in the browser and draws every figure with ``Plotly.newPlot``. A
JSON summary (``<script id="cosim-summary">``) lets the index read a report without its results.
"""

from __future__ import annotations

import html
import json
import math
from datetime import datetime, timezone

from cosim.report import payload
from cosim.report.figures import FigureBlock
from cosim.report.metrics_table import MetricRow, format_value, relative_to_best
from cosim.report.status import BAD, OK, WARN, Verdict, folder_verdicts, overall
from cosim.report.style import BASE_CSS
from cosim.results.store import Results, ResultsFolder

CSS = (
    BASE_CSS
    + """
header .kicker { text-transform:uppercase; letter-spacing:.08em; font-size:11px; color:#9fb0c8; }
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
.banner li.ok { color:var(--ok); }
.banner.warn { background:var(--warnbg); border-color:#e8c983; color:var(--warn); }
td.variant { white-space:nowrap; }
code.ovr { word-break:break-word; }
td.best::before { content:"★ "; color:#1e7d32; }
.rel { color:var(--muted); font-weight:400; font-size:11px; margin-left:6px; }
.swatch { display:inline-block; width:12px; height:12px; border-radius:3px; margin-right:6px;
  vertical-align:-1px; }
pre { margin:0; white-space:pre-wrap; word-break:break-word; max-width:520px; }
.grid2 { display:grid; grid-template-columns: minmax(0,1fr); gap:0; }
.figure { margin:8px 0 22px; }
.figure h3 { margin:6px 0 2px; font-size:15px; }
.figure .caption { color:var(--muted); margin:0 0 4px; font-size:13px; max-width:1100px; }
.plot { width:100%; border:1px solid var(--line); border-radius:6px; background:#fff; }
.plot .plot-error { color:var(--bad); padding:12px; }
.note { color:var(--warn); font-size:12px; }
.metric-error { background:var(--warnbg); color:var(--warn); border:1px solid #e8c983;
  border-radius:6px; padding:6px 10px; margin:0 0 8px; }
"""
)

SCRIPT = """
(function () {
  var config = {responsive: true, displaylogo: false, displayModeBar: true,
    modeBarButtonsToRemove: ["select2d", "lasso2d"],
    toImageButtonOptions: {format: "png", scale: 2}};
  var drawn = 0, figures = [];
  function done() { document.body.setAttribute("data-plots-drawn", String(drawn)); }
  function fail(err) {
    var box = document.getElementById("plots-unavailable");
    if (box) {
      box.style.display = "block";
      box.textContent = "The plots could not be drawn: " + (err && err.message || err);
    }
    console.error("cosim report: plots unavailable", err);
    window.cosimReportReady = true; done();
  }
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
  if (!document.getElementById("cosim-figures")) { window.cosimReportReady = true; done(); return; }
  cosimInflate("cosim-plotly").then(function (js) {
    (0, eval)(js);  // plotly.js defines window.Plotly
    return cosimInflate("cosim-figures");
  }).then(function (text) {
    figures = JSON.parse(text);
    window.COSIM_FIGURES = figures;
    draw(0);
  }).catch(fail);
})();
"""


def esc(value: object) -> str:
    return html.escape("" if value is None else str(value), quote=True)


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


# -- sections -------------------------------------------------------------------------------


def _header(results: ResultsFolder, generated: str) -> str:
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


def _where(v: Results) -> str:
    at, stop = v.stopped_at, v.stop_time
    if at is None or not v.time.size:
        return "stopped before recording anything"
    return f"stopped at t = {_fmt(at)} s of {_fmt(stop)} s"


def _banner(results: ResultsFolder, verdicts: dict[str, Verdict]) -> str:
    """Green only when every variant is ``completed`` (or completed early at the FMU's request)
    with something recorded and its metrics computed; amber with the reasons for warnings; red
    when a variant failed, was interrupted or stopped unexpectedly."""
    notes = list(results.problems)
    level = overall(verdicts, notes)
    n = len(results.variants)
    items = []
    for v in results.variants:
        verdict = verdicts[v.name]
        if verdict.level == OK and not verdict.reasons:
            continue
        if verdict.level == BAD:
            why = [f"{_where(v)} — {v.meta.get('stop_reason') or 'no reason recorded'}"]
            if v.status in ("running", "incomplete"):
                why = [f"{_where(v)} — {verdict.reasons[0]}"]
            why += [p for p in v.problems]
        else:
            why = list(verdict.reasons)
        items.append(
            f'<li class="{verdict.level}"><b>{esc(v.name)}</b> '
            f'(<span class="verdict">{esc(verdict.label)}</span>): '
            f"{esc('; '.join(why))}</li>"
        )
    items += [f"<li>{esc(note)}</li>" for note in notes]
    not_ok = [v for v in results.variants if verdicts[v.name].level != OK]
    if level == BAD:
        bad = [v for v in not_ok if verdicts[v.name].level == BAD]
        head = "⚠ Run failed" if any(v.status == "failed" for v in bad) else "⚠ Run did not finish"
        head += f": {len(bad)} of {n} variant(s) did not reach the stop time"
        tail = (
            '<div class="small">The report shows everything that was recorded up to the '
            "stop; metrics of a partial variant cover only the recorded span.</div>"
        )
    elif level == WARN:
        head = "⚠ Completed with warnings"
        head += (
            f": {len(not_ok)} of {n} variant(s) need a look"
            if not_ok
            else ": every variant reached the stop time, but see the notes"
        )
        tail = ""
    else:
        early = [v for v in results.variants if verdicts[v.name].label == "completed early"]
        head = (
            "✓ Completed: every variant reached the stop time"
            if not early
            else "✓ Completed: every variant ran to its end "
            f"({len(early)} stopped early at the FMU's request)"
        )
        tail = ""
    ul = f"<ul>{''.join(items)}</ul>" if items else ""
    return (
        f'<div class="banner {level}" id="status" data-level="{level}"><h2>{esc(head)}</h2>{ul}{tail}</div>'
    )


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


def _variants_table(results: ResultsFolder, colours: dict[str, str], verdicts: dict[str, Verdict]) -> str:
    rows = []
    for v in results.variants:
        verdict = verdicts[v.name]
        r = v.meta
        rtf = r.get("real_time_factor")
        stopped = v.stopped_at
        rows.append(
            "<tr>"
            f'<td class="variant">{_swatch(colours[v.name])}<b>{esc(v.name)}</b></td>'
            f'<td><span class="status {verdict.level}" title="{esc("; ".join(verdict.reasons))}">'
            f"{esc(verdict.label)}</span></td>"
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


def _kind_label(c: dict) -> str:
    """ "fmu", with how it ran when that is not the plain in-process co-simulation."""
    kind = str(c.get("kind") or "")
    how = [
        "Model Exchange" if c.get("interface") == "model-exchange" else "",
        "own process" if c.get("isolation") == "process" else "",
    ]
    how = [h for h in how if h]
    return f"{kind} ({', '.join(how)})" if how else kind


def _components_table(results: ResultsFolder) -> str:
    seen: dict[tuple, list[str]] = {}
    for v in results.variants:
        for c in v.meta.get("components") or []:
            c = {**c, "kind": _kind_label(c)}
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
    rows: list[MetricRow],
    variants: list[str],
    colours: dict[str, str],
    missing: bool,
    partial: set[str],
    errors: dict[str, str],
) -> str:
    """The metrics; a metrics hook that raised is an error note above it, never a row."""
    notes = "".join(
        f'<div class="metric-error">⚠ metrics hook failed for <b>{esc(v)}</b>: '
        f"{esc(e)} — its metrics are missing</div>"
        for v, e in errors.items()
    )
    if not rows:
        why = (
            "metrics.json is missing: no metrics were computed for this run."
            if missing
            else "No metrics were recorded."
        )
        return f'<section id="metrics"><h2>Metrics</h2>{notes}<p class="muted">{why}</p></section>'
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
        '<section id="metrics"><h2>Metrics</h2>' + notes + "<table><thead><tr><th>metric</th><th>unit</th>"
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
    results: ResultsFolder,
    colours: dict[str, str],
    extra: list[FigureBlock],
    plots: list[FigureBlock],
    metric_rows: list[MetricRow],
    summary: dict,
    plotly_js: str,
    generated: str,
    extra_title: str = "Figures",
    verdicts: dict[str, Verdict] | None = None,
    text_signals: list[str] | None = None,
    repeated_note: str = "",
) -> str:
    """The page: header, status, variants, components, metrics, the scenario hook's figures
    (``extra``, under ``extra_title``), then the signal plots."""
    figures: list[dict] = []
    if verdicts is None:
        verdicts = folder_verdicts(results)
    errors = {
        name: str(m["metrics_error"])
        for name, m in (results.metrics or {}).items()
        if isinstance(m, dict) and m.get("metrics_error")
    }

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
    if extra:
        sections.append(
            f'<section id="figures"><h2>{esc(extra_title)}</h2>{blocks_html(extra, "figures")}</section>'
        )
        toc.append(f'<a href="#figures">{esc(extra_title.split(" (")[0].lower())}</a>')
    text = ""
    if text_signals:  # recorded text (String) columns: named, never plotted
        text = (
            '<p class="small muted" id="text-signals">Text signals (recorded, not plotted): '
            + ", ".join(f"<code>{esc(n)}</code>" for n in text_signals)
            + "</p>"
        )
    if repeated_note:
        text += f'<p class="small muted" id="not-repeated">{esc(repeated_note)}</p>'
    if plots or text:
        sections.append(f'<section id="signals"><h2>Signals</h2>{text}{blocks_html(plots, "plot")}</section>')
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
            _banner(results, verdicts),
            '<div class="banner bad" id="plots-unavailable" style="display:none"></div>',
            f'<nav class="toc">{"".join(toc)}</nav>',
            _variants_table(results, colours, verdicts),
            _components_table(results),
            _metrics_table(
                metric_rows,
                variants,
                colours,
                results.metrics is None,
                {n for n, v in verdicts.items() if v.partial},
                errors,
            ),
            *sections,
            "</main>",
            f"<footer>Generated by cosim on {esc(generated)} from <code>{esc(results.path)}</code>. "
            "Plots are thinned for display (extremes kept); metrics use every sample.</footer>",
            *(
                [
                    payload.element("cosim-plotly", plotly_js),
                    payload.element("cosim-figures", payload.encode(_strict_json(figures).encode(), 6)),
                ]
                if figures
                else []
            ),
            f"<script>{payload.INFLATE_JS}{SCRIPT}</script>",
            "</body></html>",
        ]
    )


def now_text() -> str:
    return datetime.now(timezone.utc).astimezone().isoformat(timespec="seconds")
