"""``reports/index.html``: every report under a folder, newest first, with headline metrics.

Each report carries a JSON summary (``<script id="cosim-summary">``); the index reads only that,
so it works on a folder of reports whose results were not kept.
"""

from __future__ import annotations

import html
import json
import os
import re
from datetime import datetime
from pathlib import Path

from cosim.report.metrics_table import format_value
from cosim.report.status import STATUS_WORD
from cosim.report.style import BASE_CSS

HEADLINE_METRICS = 4
_SUMMARY = re.compile(r'<script type="application/json" id="cosim-summary">(.*?)</script>', re.S)


def read_summary(report: Path) -> dict | None:
    """The summary embedded in a report (read from its head only), or None."""
    try:
        with report.open("r", encoding="utf-8", errors="replace") as f:
            head = f.read(1 << 20)
    except OSError:
        return None
    match = _SUMMARY.search(head)
    if not match:
        return None
    try:
        return json.loads(match.group(1).replace("<\\/", "</"))
    except ValueError:
        return None


def summary_level(summary: dict) -> tuple[str, str]:
    """(level, status word) of a report's summary; older summaries said completed / partial."""

    level = summary.get("level")
    if level not in STATUS_WORD:
        level = {"completed": "ok", "partial": "bad"}.get(str(summary.get("status")), "warn")
    status = summary.get("status") or STATUS_WORD[level]
    if status == "partial":
        status = "failed"
    return level, str(status)


def _when(report: Path, summary: dict) -> tuple[float, float]:
    """Sort key: when the report was generated (its summary), then the file's mtime."""
    mtime = report.stat().st_mtime
    try:
        return datetime.fromisoformat(summary["generated"]).timestamp(), mtime
    except (KeyError, TypeError, ValueError):
        return mtime, mtime


def _fmt(value) -> str:

    return format_value(value)


def _entry(root: Path, report: Path, summary: dict | None) -> str:
    esc = html.escape
    link = Path(os.path.relpath(report, root)).as_posix()
    if summary is None:
        return (
            f'<tr><td><a href="{esc(link)}">{esc(link)}</a></td><td colspan="4" '
            'class="muted">no summary (not a cosim report, or an older one)</td></tr>'
        )
    scenario = summary.get("scenario") or {}
    level, status = summary_level(summary)
    variants = summary.get("variants") or []
    vparts = []
    for v in variants:
        vlevel = v.get("level") or ("bad" if v.get("partial") else "ok")
        label = v.get("verdict") or ("partial" if v.get("partial") else "")
        tag = (
            f' <span class="status {esc(vlevel)}">{esc(label)}</span>'
            if vlevel != "ok" or label not in ("", "completed")
            else ""
        )
        reasons = "; ".join(v.get("reasons") or [])
        why = f'<div class="muted small">{esc(reasons)}</div>' if reasons and vlevel != "ok" else ""
        vparts.append(f"<div>{esc(v['name'])}{tag}{why}</div>")
    vtext = "".join(vparts)
    metrics = (summary.get("metrics") or [])[:HEADLINE_METRICS]
    names = [v["name"] for v in variants]
    if metrics:
        head = "".join(f"<th>{esc(n)}</th>" for n in names)
        rows = []
        for m in metrics:
            cells = "".join(
                f'<td class="num{" best" if n in (m.get("best") or []) else ""}">'
                f"{esc(_fmt((m.get('values') or {}).get(n)))}</td>"
                for n in names
            )
            unit = f" [{esc(m['unit'])}]" if m.get("unit") else ""
            rows.append(f"<tr><td>{esc(m.get('label') or m['name'])}{unit}</td>{cells}</tr>")
        mtable = (
            f'<table class="mini"><thead><tr><th>metric</th>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>"
        )
    else:
        mtable = '<span class="muted">no metrics</span>'
    return (
        f'<tr><td><a href="{esc(link)}"><b>{esc(scenario.get("name") or link)}</b></a>'
        f'<div class="muted small">{esc(link)}</div>'
        f'<div class="small">{esc(scenario.get("description") or "")}</div></td>'
        f'<td class="small">{esc(str(summary.get("generated", "")).replace("T", " "))}</td>'
        f'<td><span class="status {esc(level)}" data-level="{esc(level)}">{esc(status)}</span></td>'
        f'<td class="small">{vtext}</td><td>{mtable}</td></tr>'
    )


CSS = (
    BASE_CSS
    + """
header h1 { margin:0; font-size:22px; }
main { padding:16px 28px 40px; }
table { background:#fff; }
table.mini { font-size:12px; }
table.mini th, table.mini td { padding:2px 6px; }
"""
)


def write_index(reports_root: str | Path = "reports") -> Path:
    """Write ``<reports_root>/index.html`` linking every ``report.html`` below it, newest first."""
    root = Path(reports_root)
    root.mkdir(parents=True, exist_ok=True)
    found = []
    for report in root.rglob("report.html"):
        summary = read_summary(report)
        found.append((_when(report, summary or {}), report, summary))
    found.sort(key=lambda item: item[0], reverse=True)
    rows = "".join(_entry(root, report, summary) for _, report, summary in found)
    body = (
        f"<table><thead><tr><th>report</th><th>generated</th><th>status</th><th>variants</th>"
        f"<th>headline metrics (★ better)</th></tr></thead><tbody>{rows}</tbody></table>"
        if found
        else '<p class="muted">No reports yet.</p>'
    )
    page = (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>cosim reports</title><style>{CSS}</style></head><body>"
        f'<header><h1>cosim reports</h1><div class="small">{len(found)} report(s), '
        f"newest first</div></header><main>{body}</main></body></html>"
    )
    out = root / "index.html"
    out.write_text(page, encoding="utf-8")
    return out
