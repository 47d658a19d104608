"""How results show in a console and in Jupyter: ``repr`` and ``_repr_html_`` of
:class:`~cosim.results.store.Results` and :class:`~cosim.results.store.ResultsFolder` (mixins,
kept apart from how results are read and written).

A run shows its status, rows and time span, and a small table of its signals (unit, first and
last value, range); a results folder a table of its variants (status, end time, signals and the
first metrics).
"""

from __future__ import annotations

from html import escape
from typing import Any

import numpy as np

#: at most this many rows in a table (the rest is counted)
MAX_ROWS = 12
#: at most this many metric columns in a folder's table
MAX_METRICS = 6
_COLOURS = {"completed": "#1a7f37", "running": "#9a6700", "interrupted": "#9a6700"}


def _value(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if isinstance(v, (bytes, bytearray)):
        return bytes(v[:8]).hex() + ("..." if len(v) > 8 else "")
    text = str(v)
    return text if len(text) <= 24 else text[:21] + "..."


def _status_html(status: str) -> str:
    return f"<span style='color:{_COLOURS.get(status, '#cf222e')}'>{escape(status)}</span>"


def _names(names: list[str], limit: int = 5) -> str:
    if len(names) <= limit:
        return ", ".join(names)
    return ", ".join(names[: limit - 1]) + f", ... ({len(names)} in all)"


def _span(time: np.ndarray) -> str:
    if not len(time):
        return "no rows"
    rows = f"{len(time)} row{'s' if len(time) != 1 else ''}"
    return f"{rows}, t={float(time[0]):g}..{float(time[-1]):g} s"


def _table(head: list[str], rows: list[list[str]], more: int) -> str:
    cells = "".join(f"<th style='text-align:left'>{escape(h)}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    if more:
        body += f"<tr><td colspan='{len(head)}'><i>... and {more} more</i></td></tr>"
    return f"<table><thead><tr>{cells}</tr></thead><tbody>{body}</tbody></table>"


class RunDisplay:
    """``repr`` and ``_repr_html_`` of one run (a :class:`~cosim.results.store.Results`)."""

    # ``self`` is a Results: time, names, name, path, problems, status, unit(), [name]

    def __repr__(self: Any) -> str:
        where = f" from {self.path}" if self.path is not None else ""
        label = f" {self.name}" if self.name else ""
        return (
            f"<Results{label}: {self.status}, {_span(self.time)}, {len(self.names)} signals"
            f"{' (' + _names(self.names) + ')' if self.names else ''}"
            f"{'; ' + '; '.join(self.problems) if self.problems else ''}{where}>"
        )

    def _signal_row(self: Any, name: str) -> list[str]:
        col = self[name]
        if not len(col):
            return [name, self.unit(name) or "", "", "", ""]
        if col.dtype == object:
            low_high = ""
        else:
            finite = col[np.isfinite(col.astype(float))]
            low_high = f"{_value(finite.min())} .. {_value(finite.max())}" if len(finite) else "nan"
        return [name, self.unit(name) or "", _value(col[0]), _value(col[-1]), low_high]

    def _repr_html_(self: Any) -> str:
        rows = [self._signal_row(n) for n in self.names[:MAX_ROWS]]
        head = f"<b>{escape(self.name or 'run')}</b>: {_status_html(self.status)} &mdash; {escape(_span(self.time))}"
        where = f"<br><small>{escape(str(self.path))}</small>" if self.path is not None else ""
        problems = "".join(f"<br><small>&#9888; {escape(p)}</small>" for p in self.problems)
        table = _table(["signal", "unit", "first", "last", "range"], rows, len(self.names) - len(rows))
        return f"<div>{head}{where}{problems}{table if self.names else ''}</div>"


class FolderDisplay:
    """``repr`` and ``_repr_html_`` of a results folder (a :class:`~cosim.results.store.ResultsFolder`)."""

    # ``self`` is a ResultsFolder: path, variants, metrics, problems, names

    def __repr__(self: Any) -> str:
        runs = ", ".join(f"{v.name}: {v.status}" for v in self.variants[:MAX_ROWS])
        more = f", ... ({len(self.variants)} in all)" if len(self.variants) > MAX_ROWS else ""
        return (
            f"<ResultsFolder {self.path}: {len(self.variants)} variant"
            f"{'s' if len(self.variants) != 1 else ''} ({runs}{more}), {len(self.names)} signals>"
        )

    def _repr_html_(self: Any) -> str:
        metric_names: list[str] = []
        for values in (self.metrics or {}).values():
            for m in values:
                if m not in metric_names and m not in ("completed", "wall_time_s"):
                    metric_names.append(m)
        metric_names = metric_names[:MAX_METRICS]
        head = ["variant", "status", "stopped at", "rows", "signals", *metric_names]
        rows = []
        for v in self.variants[:MAX_ROWS]:
            own = (self.metrics or {}).get(v.name) or {}
            stopped = v.stopped_at
            rows.append(
                [
                    v.name,
                    v.status,
                    "" if stopped is None else f"{stopped:g} s",
                    str(len(v.time)),
                    str(len(v.names)),
                    *(_value(own[m]) if m in own else "" for m in metric_names),
                ]
            )
        title = f"<b>{escape(str(self.path))}</b>: {len(self.variants)} variants, {len(self.names)} signals"
        problems = "".join(f"<br><small>&#9888; {escape(p)}</small>" for p in self.problems)
        return f"<div>{title}{problems}{_table(head, rows, len(self.variants) - len(rows))}</div>"
