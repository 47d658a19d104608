"""The sweep report: ``<out>/report.html``, one self-contained page (plotly.js embedded once).

* a paired comparison per metric: runs of two variants with the same grid point and sample
  (so the same sampled parameters) are compared, e.g. "robust_adaptive has the lower RMS
  force error in 87 % of 200 samples";
* the distribution of every metric per variant (box plots, grouped by grid point), and the
  ranking metric against each sampled parameter;
* the worst runs (failures first), linked to their own results folders, and the failures
  grouped by reason.
"""

from __future__ import annotations

import html
import json
import time
from collections import Counter
from itertools import combinations
from pathlib import Path
from typing import TYPE_CHECKING

from cosim.api import write_report_safely
from cosim.report.metrics_table import better_direction as _better_direction
from cosim.report.metrics_table import finite_number
from cosim.report.style import BASE_CSS, colour
from cosim.sweep.journal import FIXED, STATUS

if TYPE_CHECKING:
    from cosim.sweep.plan import Plan

CSS = (
    BASE_CSS
    + """
body { margin: 1.5em 2em; max-width: 1400px; }
.figs { display: grid; grid-template-columns: repeat(auto-fill, minmax(560px, 1fr)); gap: 0 1em; }
table { margin: 0.5em 0 1.5em; }
td.links { white-space: nowrap; }
.reason { color: var(--bad); font-size: 0.85em; max-width: 40em; }
.summary li { margin: 0.3em 0; }
.fig { margin-bottom: 1em; }
code { background: #eef1f5; }
footer { text-align: left; padding: 0; margin-top: 2em; }
"""
)


def better_direction(name: str, meta: dict) -> str | None:
    """``meta`` maps metric names to their metadata (metrics_meta.json)."""
    return _better_direction(name, meta.get(name) or {})


def _fmt(v) -> str:
    x = finite_number(v)
    if x is None:
        return "—" if v is None else html.escape(str(v))
    return f"{x:.4g}"


def metric_columns(rows: list[dict], param_columns: set[str], meta: dict) -> list[str]:
    """Numeric metric columns: metadata order first, then first-seen order."""
    skip = set(FIXED) | set(STATUS) | param_columns
    seen: dict[str, None] = {}
    for name in meta:
        seen[name] = None
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    return [
        c
        for c in seen
        if c not in skip
        and not c.startswith("scale(")
        and any(finite_number(r.get(c)) is not None for r in rows)
    ]


def paired_summaries(
    rows: list[dict], variants: list[str], metrics: list[str], meta: dict, unit_word: str
) -> list[str]:
    """One sentence per metric with a direction and pair of variants."""
    by = {(r["point"], r["sample"], r["variant"]): r for r in rows if r["status"] == "completed"}
    out = []
    for m in metrics:
        better = better_direction(m, meta)
        if better is None:
            continue
        info = meta.get(m) or {}
        label = info.get("label") or m
        unit = f" {info['unit']}" if info.get("unit") else ""
        for a, b in combinations(variants, 2):
            diffs = []
            for (point, sample, v), ra in by.items():
                if v != a or (point, sample, b) not in by:
                    continue
                xa, xb = finite_number(ra.get(m)), finite_number(by[(point, sample, b)].get(m))
                if xa is not None and xb is not None:
                    diffs.append(xa - xb)
            if not diffs:
                continue
            n = len(diffs)
            a_wins = sum(1 for d in diffs if (d < 0 if better == "lower" else d > 0))
            ties = sum(1 for d in diffs if d == 0)
            b_wins = n - a_wins - ties
            if a_wins == b_wins:
                out.append(
                    f"neither has the {better} {html.escape(label)} more often: "
                    f"{html.escape(a)} in {a_wins}, {html.escape(b)} in {b_wins} of {n} "
                    f"{unit_word if n != 1 else unit_word.rstrip('s')}"
                    + (f", tied in {ties}" if ties else "")
                )
                continue
            winner, wins, other = (a, a_wins, b) if a_wins > b_wins else (b, b_wins, a)
            sign = 1 if winner == a else -1
            med = (
                sorted(sign * d for d in diffs)[n // 2]
                if n % 2
                else 0.5 * sum(sorted(sign * d for d in diffs)[n // 2 - 1 : n // 2 + 1])
            )
            word = unit_word if n != 1 else unit_word.rstrip("s")
            tie_text = f", tied in {ties}" if ties else ""
            out.append(
                f"<b>{html.escape(winner)}</b> has the {better} {html.escape(label)} "
                f"in {100.0 * wins / n:.0f} % of {n} {word} (vs {html.escape(other)}"
                f"{tie_text}; median difference {med:+.3g}{html.escape(unit)})"
            )
    return out


def rate_summaries(rows: list[dict], variants: list[str], meta: dict) -> list[str]:
    """'door reached its target angle: model_based 98 %, robust_adaptive 100 % of completed runs'."""
    names: dict[str, None] = {}
    for r in rows:
        for k, v in r.items():
            if isinstance(v, bool) and k not in STATUS:
                names.setdefault(k, None)
    out = []
    for name in names:
        if not all(isinstance(r.get(name), bool) or r.get(name) is None for r in rows):
            continue
        parts = []
        for v in variants:
            values = [
                r[name]
                for r in rows
                if r["variant"] == v and r["status"] == "completed" and isinstance(r.get(name), bool)
            ]
            if values:
                parts.append(f"{html.escape(v)} {100.0 * sum(values) / len(values):.0f} % of {len(values)}")
        if parts:
            label = (meta.get(name) or {}).get("label") or name
            out.append(f"{html.escape(label)}: " + ", ".join(parts) + " completed runs")
    return out


def _box_figure(rows, variants, metric, meta, points, point_label):
    import plotly.graph_objects as go

    info = meta.get(metric) or {}
    fig = go.Figure()
    many = len(points) > 1
    for i, v in enumerate(variants):
        sel = [
            r
            for r in rows
            if r["variant"] == v and r["status"] == "completed" and finite_number(r.get(metric)) is not None
        ]
        if not sel:
            continue
        fig.add_trace(
            go.Box(
                name=v,
                y=[finite_number(r[metric]) for r in sel],
                legendgroup=v,
                x=[point_label[r["point"]] for r in sel] if many else None,
                marker_color=colour(i),
                boxmean=True,
                boxpoints="all" if len(sel) <= 400 else "outliers",
                jitter=0.4,
                pointpos=0,
                text=[f"{r['key']} sample {r['sample']}" for r in sel],
                hoverinfo="y+text+name",
            )
        )
    unit = f" [{info['unit']}]" if info.get("unit") else ""
    better = better_direction(metric, meta)
    fig.update_layout(
        title=f"{info.get('label') or metric}{unit}" + (f" ({better} is better)" if better else ""),
        boxmode="group" if many else "overlay",
        height=380,
        legend=dict(orientation="h", y=1.02, yanchor="bottom", x=1, xanchor="right"),
        margin=dict(l=60, r=20, t=50, b=50),
        yaxis_title=metric + unit,
    )
    return fig


def _scatter_figure(rows, variants, metric, param, meta):
    import plotly.graph_objects as go

    fig = go.Figure()
    for i, v in enumerate(variants):
        sel = [
            r
            for r in rows
            if r["variant"] == v
            and r["status"] == "completed"
            and finite_number(r.get(metric)) is not None
            and finite_number(r.get(param)) is not None
        ]
        if sel:
            fig.add_trace(
                go.Scattergl(
                    x=[finite_number(r[param]) for r in sel],
                    y=[finite_number(r[metric]) for r in sel],
                    mode="markers",
                    name=v,
                    marker=dict(color=colour(i), size=6, opacity=0.7),
                    text=[r["key"] for r in sel],
                )
            )
    info = meta.get(metric) or {}
    fig.update_layout(
        title=f"{info.get('label') or metric} vs {param}",
        height=340,
        legend=dict(orientation="h", y=1.02, yanchor="bottom", x=1, xanchor="right"),
        margin=dict(l=60, r=20, t=50, b=50),
        xaxis_title=param,
        yaxis_title=metric,
    )
    return fig


def worst_runs(rows: list[dict], rank_by: str | None, meta: dict, limit: int) -> list[dict]:
    bad = [r for r in rows if r["status"] != "completed"]
    good = [r for r in rows if r["status"] == "completed"]
    if rank_by is not None:
        lower = better_direction(rank_by, meta) != "higher"
        good = [r for r in good if finite_number(r.get(rank_by)) is not None]
        good.sort(key=lambda r: finite_number(r[rank_by]) or 0.0, reverse=lower)  # all finite
    else:
        good = []
    return (bad + good)[:limit]


def _short(path: str) -> str:
    """``components.plant.parameters.door_mass`` -> ``plant.door_mass`` for table headers."""
    keys = path.split(".")
    if len(keys) >= 4 and keys[0] == "components" and keys[2] == "parameters":
        return f"{keys[1]}.{'.'.join(keys[3:])}"
    return path


def _link(out: Path, rel: str, text: str) -> str:
    return f'<a href="{html.escape(rel)}">{html.escape(text)}</a>' if (out / rel).exists() else ""


def write_sweep_report(out: Path, plan: Plan, rows: list[dict], meta: dict) -> Path:
    import plotly.io as pio
    from plotly.offline import get_plotlyjs

    out = Path(out)
    spec = plan.sweep.spec
    variants = plan.variants
    params = plan.grid_paths + plan.sampled_paths
    metrics = metric_columns(rows, set(params), meta)
    if spec.report.metrics:
        metrics = [m for m in spec.report.metrics if m in metrics]
    rank_by = (
        spec.report.rank_by
        if spec.report.rank_by in metrics
        else next((m for m in metrics if better_direction(m, meta)), None)
    )
    n_points = max((r.point for r in plan.runs), default=0) + 1
    points = list(range(n_points))
    point_label = {}
    for run in plan.runs:
        if run.point not in point_label:
            point_label[run.point] = (
                ", ".join(f"{p.split('.')[-1]}={run.params[p]}" for p in plan.grid_paths) or "all"
            )
    mc = spec.monte_carlo
    unit_word = (
        ("samples" if n_points == 1 else "paired runs (samples x grid points)")
        if mc
        else ("grid points" if n_points > 1 else "runs")
    )

    worst = worst_runs(rows, rank_by, meta, spec.report.worst)

    for r in worst[: spec.report.run_reports]:
        folder = out / "runs" / r["key"]
        if (folder / r["variant"] / "run.json").exists() and not (folder / "report.html").exists():
            write_report_safely(folder)

    counts = Counter(r["status"] for r in rows)
    missing = len(plan.runs) - len(rows)
    figures = [_box_figure(rows, variants, m, meta, points, point_label) for m in metrics]
    if rank_by and plan.sampled_paths:
        figures += [
            _scatter_figure(rows, variants, rank_by, p, meta)
            for p in plan.sampled_paths[:8]
            if any(finite_number(r.get(p)) is not None for r in rows)
        ]
    if any(r.get("run_time_s") is not None for r in rows):
        meta_rt = {"run_time_s": {"unit": "s", "label": "time per run (load, simulate, write)"}}
        figures.append(_box_figure(rows, variants, "run_time_s", meta_rt, [0], {0: "all"}))

    summary = paired_summaries(rows, variants, metrics, meta, unit_word) if len(variants) > 1 else []
    summary += rate_summaries(rows, variants, meta)
    esc = html.escape
    parts = [f"<h1>Sweep {esc(spec.name)}</h1>"]
    if spec.description:
        parts.append(f"<p>{esc(spec.description)}</p>")
    total = len(plan.runs)
    parts.append(
        f"<p>Scenario <code>{esc(str(plan.scenario.path))}</code>; variants {esc(', '.join(variants))}; "
        f"{n_points} grid point{'s' if n_points != 1 else ''}"
        + (f" x {mc.samples} Monte Carlo samples (seed {mc.seed})" if mc else "")
        + f" = {total} runs.</p>"
        f"<p class='counts'>completed <b>{counts.get('completed', 0)}</b> · failed "
        f"<b>{counts.get('failed', 0)}</b> · error <b>{counts.get('error', 0)}</b>"
        + (f" · interrupted {counts['interrupted']}" if counts.get("interrupted") else "")
        + (f" · not run yet <b>{missing}</b>" if missing else "")
        + " — tables: <a href='runs.csv'>runs.csv</a>, <a href='runs.parquet'>runs.parquet</a></p>"
    )
    if plan.grid_paths or plan.sampled_paths:
        items = [f"<li><code>{esc(p)}</code>: {esc(json.dumps(spec.grid[p]))}</li>" for p in plan.grid_paths]
        items += [
            f"<li><code>{esc(p)}</code>: {esc(mc.parameters[p].kind)} "
            f"{esc(json.dumps(mc.parameters[p].args))}</li>"
            for p in plan.sampled_paths
            if mc is not None
        ]
        parts.append("<h2>What varies</h2><ul>" + "".join(items) + "</ul>")
    if summary:
        parts.append(
            "<h2>Summary</h2><ul class='summary'>" + "".join(f"<li>{s}</li>" for s in summary) + "</ul>"
        )
    parts.append("<h2>Distributions</h2><div class='figs'>")
    for i, _ in enumerate(figures):
        parts.append(f"<div class='fig' id='fig{i}'></div>")
    parts.append("</div>")

    if worst:
        head = ["#", "variant", "point", "sample", *params, "status", rank_by or "", "results"]
        lines = ["<tr>" + "".join(f"<th title='{esc(h)}'>{esc(_short(h))}</th>" for h in head) + "</tr>"]
        for i, r in enumerate(worst, 1):
            base = f"runs/{r['key']}"
            folder = r.get("folder") or f"{base}/{r['variant']}"
            links = " ".join(
                x
                for x in (
                    _link(out, folder + "/", "folder"),
                    _link(out, folder + "/signals.csv", "signals"),
                    _link(out, folder + "/run.log", "log"),
                    _link(out, base + "/report.html", "report"),
                )
                if x
            )
            status = esc(r["status"]) + (
                f"<div class='reason'>{esc(str(r.get('stop_reason') or ''))}</div>"
                if r["status"] != "completed"
                else ""
            )
            cells = [
                str(i),
                esc(r["variant"]),
                str(r["point"]),
                _fmt(r["sample"]),
                *(_fmt(r.get(p)) for p in params),
                status,
                _fmt(r.get(rank_by)) if rank_by else "",
                links,
            ]
            lines.append(
                "<tr>"
                + "".join(f"<td>{c}</td>" for c in cells[:-1])
                + f"<td class='links'>{cells[-1]}</td></tr>"
            )
        title = f"Worst runs (failures first, then by {esc(rank_by)})" if rank_by else "Failed runs"
        parts.append(f"<h2>{title}</h2><table>{''.join(lines)}</table>")
    reasons = Counter(
        (r["status"], str(r.get("stop_reason") or "")) for r in rows if r["status"] != "completed"
    )
    if reasons:
        parts.append(
            "<h2>Failures by reason</h2><table><tr><th>status</th><th>runs</th><th>reason</th></tr>"
            + "".join(
                f"<tr><td>{esc(s)}</td><td>{n}</td><td class='reason'>{esc(why)}</td></tr>"
                for (s, why), n in reasons.most_common(30)
            )
            + "</table>"
        )

    safe = "<" + "\\/"
    fig_js = "\n".join(
        f"(function (f) {{ Plotly.newPlot('fig{i}', f.data, f.layout, {{responsive: true}}); }})"
        f"({pio.to_json(f, validate=False).replace('</', safe)});"
        for i, f in enumerate(figures)
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Sweep {esc(spec.name)}</title>
<style>{CSS}</style>
<script>{get_plotlyjs()}</script></head><body>
{"".join(parts)}
<footer>generated {esc(time.strftime("%Y-%m-%d %H:%M:%S"))} by cosim sweep</footer>
<script>{fig_js}</script>
</body></html>
"""
    path = out / "report.html"
    tmp = out / "report.html.tmp"
    tmp.write_text(page, encoding="utf-8")
    tmp.replace(path)
    return path
