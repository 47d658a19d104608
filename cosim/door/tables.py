"""Regenerate the comparison tables of the door study (docs/study.md) from ``metrics.json`` files.

    python -m cosim.door.tables results/paper_numerical results/paper_realistic ... [--doc docs/study.md]

Each argument is a results folder of ``cosim run`` (holding ``metrics.json``; a label can be given
as ``LABEL=FOLDER``). Prints one markdown table, a row per metric of ``ROWS`` that any run has, a
column per (folder, variant). With ``--doc`` the table replaces the lines between
``<!-- table:NAME -->`` and ``<!-- /table:NAME -->`` (``--name``, default ``comparison``), so the
numbers in docs/study.md are the runs' numbers, not typed. ``--readme`` is the old name of
``--doc`` (the tables lived in the README).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

ABBREV = {"model_based": "MB", "robust_adaptive": "RA"}

# (metric, label, format)
ROWS = (
    ("ee_rms_mm", "EE error RMS (mm)", "{:.3g}"),
    ("ee_p99_mm", "EE error 99th pct (mm)", "{:.3g}"),
    ("ee_max_mm", "EE error max (mm)", "{:.3g}"),
    ("waist_rms_deg", "waist q1 error RMS (deg)", "{:.3g}"),
    ("euler_rms_deg", "Euler error RMS (deg)", "{:.3g}"),
    ("euler_max_deg", "Euler error max (deg)", "{:.3g}"),
    ("base_rms_mm", "base error RMS (mm)", "{:.3g}"),
    ("base_max_mm", "base error max (mm)", "{:.3g}"),
    ("force_rms_N", "force error RMS (N)", "{:.3g}"),
    ("force_median_N", "force error median (N)", "{:.3g}"),
    ("force_p99_N", "force error 99th pct (N)", "{:.3g}"),
    ("force_max_N", "force error max (N)", "{:.3g}"),
    ("contact_excess_rms_N", "contact force - spring reaction, RMS (N)", "{:.3g}"),
    ("contact_excess_p99_N", "contact force - spring reaction, 99th pct (N)", "{:.3g}"),
    ("handle_err_rms_deg", "handle angle error RMS (deg)", "{:.3g}"),
    ("handle_err_p99_deg", "handle angle error 99th pct (deg)", "{:.3g}"),
    ("door_err_rms_deg", "door angle error RMS, pull (deg)", "{:.3g}"),
    ("contact_force_peak_N", "peak contact force (N)", "{:.3g}"),
    ("contact_force_mean_pull_N", "mean contact force, pull (N)", "{:.3g}"),
    ("grasp_slip_mm", "finger slip (mm)", "{:.3g}"),
    ("hybrid_events", "stick/slip, stop, latch events", "{:.0f}"),
    ("tau_rms_Nm", "RMS torque (N m)", "{:.3g}"),
    ("door_angle_final_deg", "final door angle (deg)", "{:.3g}"),
    ("door_opened", "door reached its target", None),
    ("completed", "run completed", None),
    ("wall_time_s", "wall time (s)", "{:.3g}"),
)


def _fmt(value, fmt):
    if value is None:
        return "-"
    if isinstance(value, bool) or fmt is None:
        return "yes" if value else "no"
    try:
        return fmt.format(float(value))
    except (TypeError, ValueError):
        return str(value)


def load(folders) -> list[tuple[str, dict]]:
    """[(column label, metrics)] for every variant of every folder, in order."""
    cols = []
    for spec in folders:
        label, _, path = spec.rpartition("=") if "=" in spec else ("", "", spec)
        path = pathlib.Path(path)
        metrics = json.loads((path / "metrics.json").read_text())
        name = label or path.name
        for variant, m in metrics.items():
            cols.append((f"{name} {ABBREV.get(variant, variant)}", m))
    return cols


def table(cols) -> str:
    lines = ["| metric | " + " | ".join(c for c, _ in cols) + " |", "|---|" + "---|" * len(cols)]
    for key, label, fmt in ROWS:
        if not any(key in m for _, m in cols):
            continue
        lines.append(f"| {label} | " + " | ".join(_fmt(m.get(key), fmt) for _, m in cols) + " |")
    return "\n".join(lines)


def replace_block(text: str, name: str, body: str) -> str:
    start, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"markers {start} ... {end} not found")
    return text[: i + len(start)] + "\n" + body + "\n" + text[j:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="results folders (LABEL=FOLDER to name a column group)")
    ap.add_argument(
        "--doc",
        "--readme",
        dest="doc",
        help="write the table into this file between the markers (docs/study.md)",
    )
    ap.add_argument("--name", default="comparison", help="marker name (<!-- table:NAME -->)")
    args = ap.parse_args(argv)
    body = table(load(args.folders))
    if args.doc:
        p = pathlib.Path(args.doc)
        p.write_text(replace_block(p.read_text(), args.name, body))
    print(body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
