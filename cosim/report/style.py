"""The one palette and base stylesheet of every cosim page (run reports, the index, sweeps).

A variant keeps its palette colour in every figure of a page; pages add their own rules after
:data:`BASE_CSS`.
"""

from __future__ import annotations

#: Variant colours, in variant order (plotly's default qualitative colours).
PALETTE = [
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#7f7f7f",
    "#bcbd22",
]

FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif"


def colour(i: int) -> str:
    """The palette colour of the i-th variant (the palette repeats)."""
    return PALETTE[i % len(PALETTE)]


BASE_CSS = """
:root { --fg:#1d2430; --muted:#5d6673; --line:#d5dae1; --bg:#f5f7fa; --ok:#1e7d32;
  --okbg:#e7f5e9; --bad:#b3261e; --badbg:#fdecea; --warn:#8a5a00; --warnbg:#fff4dc; }
* { box-sizing: border-box; }
body { margin:0; font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue",
  Arial, sans-serif; color:var(--fg); background:var(--bg); font-size:14px; line-height:1.45; }
header { background:#1d2430; color:#fff; padding:18px 28px 14px; }
header h1 { margin:2px 0 4px; font-size:24px; font-weight:650; }
a { color:#2457a6; }
table { border-collapse:collapse; width:auto; max-width:100%; font-size:13px; }
th, td { border:1px solid var(--line); padding:5px 10px; text-align:left; vertical-align:top; }
th { background:#eef1f5; font-weight:600; }
td.num { text-align:right; font-variant-numeric:tabular-nums; white-space:nowrap; }
td.best { background:#e3f4e5; font-weight:650; color:#145a22; }
code, pre { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; font-size:12px; }
.muted { color:var(--muted); }
.small { font-size:12px; }
.status { display:inline-block; padding:1px 8px; border-radius:10px; font-size:12px;
  font-weight:600; background:var(--badbg); color:var(--bad); }
.status.completed, .status.ok { background:var(--okbg); color:var(--ok); }
.status.warn { background:var(--warnbg); color:var(--warn); }
footer { color:var(--muted); font-size:12px; padding:8px 28px 30px; text-align:center; }
"""
