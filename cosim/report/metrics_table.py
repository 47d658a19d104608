"""The metrics table: one row per metric, one column per variant, the better value marked."""

from __future__ import annotations

import math
from dataclasses import dataclass

LOWER_HINTS = ("err", "rms", "max")


@dataclass
class MetricRow:
    name: str
    label: str
    unit: str | None
    better: str | None  # "lower" | "higher" | None
    values: dict[str, object]  # variant -> value (float, bool or None)
    best: set[str]  # variants holding the better value (empty: nothing to compare)


def better_direction(name: str, meta: dict) -> str | None:
    if "better" in meta:
        return meta["better"] if meta["better"] in ("lower", "higher") else None
    lowered = name.lower()
    return "lower" if any(hint in lowered for hint in LOWER_HINTS) else None


def finite_number(value) -> float | None:
    """A metric value as a finite float, or None (booleans, missing, NaN, text)."""
    if isinstance(value, bool) or value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def metric_rows(
    metrics: dict | None, meta: dict, variants: list[str], partial: set[str] = frozenset()
) -> list[MetricRow]:
    """Rows in metadata order, then any other metric in first-seen order. Variants in
    ``partial`` (failed or stopped early) are shown but never marked better."""
    if not metrics:
        return []
    order: dict[str, None] = {name: None for name in meta}
    for values in metrics.values():
        for name in values or {}:
            order.setdefault(name, None)
    columns = [v for v in variants if v in metrics] + [v for v in metrics if v not in variants]
    rows = []
    for name in order:
        if not any(name in (metrics.get(v) or {}) for v in columns):
            continue
        info = meta.get(name) or {}
        values = {v: (metrics.get(v) or {}).get(name) for v in columns}
        better = better_direction(name, info)
        best: set[str] = set()
        numbers = {
            v: n for v, val in values.items() if v not in partial and (n := finite_number(val)) is not None
        }
        if better and len(numbers) > 1 and len(set(numbers.values())) > 1:
            target = min(numbers.values()) if better == "lower" else max(numbers.values())
            best = {v for v, n in numbers.items() if n == target}
        rows.append(MetricRow(name, info.get("label") or name, info.get("unit"), better, values, best))
    return rows


def format_value(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    number = finite_number(value)
    if number is None:
        return "NaN" if isinstance(value, float) else str(value)
    if number != 0 and (abs(number) >= 1e5 or abs(number) < 1e-3):
        return f"{number:.3e}"
    return f"{number:.4g}"


def relative_to_best(row: MetricRow, variant: str) -> str:
    """'+23 %' for a value worse than the best one ('' when it is the best or not comparable)."""
    if not row.best or variant in row.best:
        return ""
    value, best = finite_number(row.values.get(variant)), finite_number(row.values[next(iter(row.best))])
    if value is None or best is None or best == 0:
        return ""
    return f"{(value - best) / abs(best) * 100:+.0f} %"
