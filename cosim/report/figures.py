"""Plotly figure dicts for the report: time series with references and errors, and x-y paths.

Figures are plain dicts (``{"data": [...], "layout": {...}}``) holding full-resolution numpy
arrays; :func:`cosim.report.decimate.pack_figure` thins and packs them for display. Each variant
has one colour across every figure; signals within a panel differ by dash style; references are
dark and drawn over the actual signals; the scenario's phases are shaded and its events marked.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.ports import group_ports, match_signals
from cosim.report.style import FONT, colour
from cosim.results.store import Results, ResultsFolder

DASHES = ["solid", "dash", "dot", "dashdot", "longdash", "longdashdot"]
PHASE_FILLS = ["#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2", "#eeca3b"]
REFERENCE_COLOUR = "#111111"

VALUE_ROW_PX, ERROR_ROW_PX, GAP_PX, TOP_PX, BOTTOM_PX = 230, 120, 34, 64, 48
MAX_SIGNALS_PER_PANEL = 3


@dataclass
class Curve:
    """One plotted quantity: a column, or the Euclidean norm of several (``signals``)."""

    signals: tuple[str, ...]
    reference: tuple[str, ...] = ()
    label: str | None = None
    angle: bool = False  # wrap the error into [-pi, pi)

    @property
    def name(self) -> str:
        if self.label:
            return self.label
        return self.signals[0] if len(self.signals) == 1 else f"|{', '.join(self.signals)}|"


@dataclass
class Panel:
    """One value row of a time figure (and, with references and ``error``, an error row)."""

    title: str
    curves: list[Curve]
    unit: str | None = None
    error: bool = True


@dataclass
class FigureBlock:
    """A finished figure and the words around it in the report."""

    title: str
    figure: dict
    caption: str = ""
    anchor: str = ""
    notes: list[str] = field(default_factory=list)


def variant_colours(results: ResultsFolder) -> dict[str, str]:
    return {v.name: colour(i) for i, v in enumerate(results.variants)}


def with_unit(text: str, unit: str | None) -> str:
    return f"{text} [{unit}]" if unit else text


# -- values ---------------------------------------------------------------------------------


def numeric(column) -> np.ndarray | None:
    """A column as float64 values, or None for text (String / Binary signals are not plotted)."""
    column = np.asarray(column)
    if column.dtype.kind == "f":
        return column
    if column.dtype.kind in "iub":
        return column.astype(np.float64)
    try:
        return np.asarray(column, dtype=np.float64)
    except (TypeError, ValueError):
        return None


def _column(variant: Results, name: str) -> np.ndarray | None:
    columns = variant.columns
    col = (
        columns.get(name) if isinstance(columns, dict) else (variant[name] if name in variant.names else None)
    )
    return None if col is None else numeric(col)


def _value(variant: Results, names: tuple[str, ...]) -> np.ndarray | None:
    if not names:
        return None
    found = [_column(variant, n) for n in names]
    cols = [c for c in found if c is not None]
    if len(cols) < len(found):
        return None
    if len(cols) == 1:
        return cols[0]
    return np.sqrt(np.sum([c**2 for c in cols], axis=0))


def text_columns(results: ResultsFolder) -> list[str]:
    """Recorded columns holding text in some variant: listed in the report, never plotted."""
    return [n for n in results.names if any(n in v.names and _column(v, n) is None for v in results.variants)]


def _error(value: np.ndarray, reference: np.ndarray, angle: bool) -> np.ndarray:
    err = value - reference
    if angle:
        err = (err + np.pi) % (2 * np.pi) - np.pi
    return err


def _shared_reference(results: ResultsFolder, names: tuple[str, ...]):
    """[(variant or None, time, array)]: one entry (the longest) when every variant has the
    same reference over their common span, else one per variant."""
    refs = [(v, v.time, r) for v in results.variants if (r := _value(v, names)) is not None]
    if not refs:
        return []
    first = refs[0][2]
    same = all(
        np.allclose(r[: min(r.size, first.size)], first[: min(r.size, first.size)], equal_nan=True)
        for _, _, r in refs
    )
    _, t, longest = max(refs, key=lambda item: item[2].size)
    return [(None, t, longest)] if same else refs


# -- layout pieces --------------------------------------------------------------------------


def _base_layout(title: str, height: int) -> dict:
    return {
        "title": {
            "text": f"<b>{title}</b>",
            "x": 0.01,
            "xanchor": "left",
            "font": {"size": 15},
            "yref": "container",
            "y": 1,
            "yanchor": "top",
            "pad": {"t": 12},
        },
        "height": height,
        "margin": {"l": 70, "r": 20, "t": TOP_PX, "b": BOTTOM_PX},
        "font": {"family": FONT, "size": 12, "color": "#222"},
        "paper_bgcolor": "white",
        "plot_bgcolor": "white",
        "hovermode": "x unified",
        "hoverlabel": {"namelength": -1},
        "legend": {
            "orientation": "v",
            "x": 1.01,
            "y": 1,
            "xanchor": "left",
            "font": {"size": 11},
            "groupclick": "togglegroup",
        },
        "shapes": [],
        "annotations": [],
    }


def _top_margin(results: ResultsFolder) -> int:
    """Room for the title and the phase / event label rows above the top plot."""
    rows = label_rows(results)
    return max(TOP_PX, 44 + rows * LABEL_ROW_PX) if rows else TOP_PX


def _axis(**extra) -> dict:
    axis = {
        "showline": True,
        "linecolor": "#888",
        "mirror": True,
        "ticks": "outside",
        "gridcolor": "#e6e6e6",
        "zerolinecolor": "#bbb",
        "automargin": True,
    }
    axis.update(extra)
    return axis


def _time_span(results: ResultsFolder) -> tuple[float, float]:
    run = results.first_run.get("time") or {}
    starts = [float(v.time[0]) for v in results.variants if v.time.size]
    ends = [float(v.time[-1]) for v in results.variants if v.time.size]
    start = run.get("start", min(starts) if starts else 0.0)
    stop = run.get("stop", max(ends) if ends else 1.0)
    return float(start), float(stop)


def _event_text(event: dict) -> str:
    items = event.get("set") or {k: v for k, v in event.items() if k != "at"}
    text = ", ".join(f"{k} = {v}" for k, v in items.items()) if isinstance(items, dict) else str(items)
    return text if len(text) <= 40 else text[:37] + "..."


#: Phase and event labels sit in rows above a time plot, each row LABEL_ROW_PX high; a label
#: goes in the lowest row where it does not overlap another, assuming the plot is at least
#: ASSUMED_PLOT_PX wide (the page is responsive) and CHAR_PX per character of 11 px text.
LABEL_ROW_PX, ASSUMED_PLOT_PX, CHAR_PX, MAX_LABEL_ROWS = 15, 700.0, 6.8, 4


def time_labels(results: ResultsFolder) -> list[dict]:
    """The phase and event labels of a time axis: ``x`` (s), ``text``, ``colour``, ``hover``
    and ``row`` (0 = just above the plot), placed so no two labels of a row overlap."""
    run = results.first_run
    start, stop = _time_span(results)
    per_px = max(stop - start, 1e-12) / ASSUMED_PLOT_PX
    labels: list[dict[str, Any]] = []
    for i, phase in enumerate(run.get("phases") or []):
        try:
            p0, p1 = float(phase["start"]), float(phase["stop"])
        except (KeyError, TypeError, ValueError):
            continue
        name = str(phase.get("name", f"phase {i + 1}"))
        labels.append(
            {
                "x": (p0 + p1) / 2,
                "text": name,
                "kind": "phase",
                "colour": PHASE_FILLS[i % len(PHASE_FILLS)],
                "hover": f"phase {name}: {p0:g} to {p1:g} s",
            }
        )
    for event in run.get("events") or []:
        if "at" not in event:
            continue
        at = float(event["at"])
        labels.append(
            {
                "x": at,
                "text": f"⚑ {_event_text(event)}",
                "kind": "event",
                "colour": "#555",
                "hover": f"event at t = {at:g} s: {event.get('set', event)}",
            }
        )
    rows: list[list[tuple[float, float]]] = []
    for label in sorted(labels, key=lambda lb: lb["x"]):
        half = (len(label["text"]) * CHAR_PX + 10) * per_px / 2
        lo, hi = label["x"] - half, label["x"] + half
        for r, taken in enumerate(rows):
            if all(hi <= a or lo >= b for a, b in taken):
                taken.append((lo, hi))
                label["row"] = r
                break
        else:
            label["row"] = len(rows)
            rows.append([(lo, hi)])
    for label in labels:  # more rows than that: the label is a hover target only
        if label["row"] >= MAX_LABEL_ROWS:
            label["row"], label["text"] = MAX_LABEL_ROWS - 1, "·"
    return labels


def label_rows(results: ResultsFolder) -> int:
    return 1 + max((lb["row"] for lb in time_labels(results)), default=-1)


def _decorate_time_axis(
    layout: dict, results: ResultsFolder, colours: dict[str, str], rows: list[tuple[str, str]]
) -> None:
    """Shade phases, mark events and where each partial variant stopped, in every row.

    ``rows`` are (x axis, y axis) ids top to bottom, e.g. [("x", "y"), ("x2", "y2")]; phase and
    event labels go above the top row, in :func:`label_rows` rows of LABEL_ROW_PX (the caller
    leaves that room), hover text naming each; where a variant stopped goes in the bottom row."""
    run = results.first_run
    shapes, notes = layout["shapes"], layout["annotations"]
    top_x, top_y = rows[0]
    bottom_x, bottom_y = rows[-1]

    def span(xref, yref, **shape):
        shapes.append({"xref": xref, "yref": f"{yref} domain", "y0": 0, "y1": 1, **shape})

    for i, phase in enumerate(run.get("phases") or []):
        try:
            start, stop = float(phase["start"]), float(phase["stop"])
        except (KeyError, TypeError, ValueError):
            continue
        colour = PHASE_FILLS[i % len(PHASE_FILLS)]
        for xref, yref in rows:
            span(
                xref,
                yref,
                type="rect",
                x0=start,
                x1=stop,
                fillcolor=colour,
                opacity=0.09,
                line={"width": 0},
                layer="below",
            )
    for event in run.get("events") or []:
        if "at" not in event:
            continue
        at = float(event["at"])
        for xref, yref in rows:
            span(xref, yref, type="line", x0=at, x1=at, line={"color": "#555", "width": 1, "dash": "dot"})
    for label in time_labels(results):
        notes.append(
            {
                "x": label["x"],
                "y": 1,
                "xref": top_x,
                "yref": f"{top_y} domain",
                "yanchor": "bottom",
                "xanchor": "center",
                "text": label["text"],
                "yshift": 1 + label["row"] * LABEL_ROW_PX,
                "showarrow": False,
                "font": {"size": 11 if label["kind"] == "phase" else 10, "color": label["colour"]},
                "hovertext": label["hover"],
                "name": f"{label['kind']} label",
            }
        )
    for v in results.variants:
        if v.partial and v.stopped_at is not None and v.time.size:
            at = float(v.stopped_at)
            for xref, yref in rows:
                span(
                    xref,
                    yref,
                    type="line",
                    x0=at,
                    x1=at,
                    line={"color": colours[v.name], "width": 2, "dash": "dash"},
                )
            notes.append(
                {
                    "x": at,
                    "y": 0,
                    "xref": bottom_x,
                    "yref": f"{bottom_y} domain",
                    "yanchor": "bottom",
                    "xanchor": "right",
                    "text": f"{v.name} stopped ({v.status})",
                    "showarrow": False,
                    "font": {"size": 10, "color": colours[v.name]},
                    "bgcolor": "rgba(255,255,255,0.85)",
                }
            )


def _line(
    x, y, name, colour, dash="solid", width=1.8, group=None, legend=True, xaxis="x", yaxis="y", opacity=1.0
) -> dict:
    return {
        "type": "scatter",
        "mode": "lines",
        "x": x,
        "y": y,
        "name": name,
        "line": {"color": colour, "dash": dash, "width": width},
        "opacity": opacity,
        "legendgroup": group or name,
        "showlegend": legend,
        "xaxis": xaxis,
        "yaxis": yaxis,
    }


# -- time figures ---------------------------------------------------------------------------


def time_figure(
    results: ResultsFolder, colours: dict[str, str], title: str, panels: list[Panel]
) -> dict | None:
    """Stacked value rows (variants overlaid, reference dashed in black), each with an error row
    beneath when it has references; one zoom for all rows. None when nothing is recorded."""
    rows: list[tuple[str, Panel]] = []  # ("value" | "error", panel)
    for panel in panels:
        if not any(_value(v, c.signals) is not None for v in results.variants for c in panel.curves):
            continue
        rows.append(("value", panel))
        has_ref = any(_value(v, c.reference) is not None for v in results.variants for c in panel.curves)
        if panel.error and has_ref:
            rows.append(("error", panel))
    if not rows:
        return None
    heights = [VALUE_ROW_PX if kind == "value" else ERROR_ROW_PX for kind, _ in rows]
    area = sum(heights) + GAP_PX * (len(rows) - 1)
    top_px = _top_margin(results)
    layout = _base_layout(title, area + top_px + BOTTOM_PX)
    layout["margin"]["t"] = top_px
    data: list[dict] = []
    top = 1.0
    seen_legend: set[str] = set()
    for r, ((kind, panel), px) in enumerate(zip(rows, heights), start=1):
        suffix = "" if r == 1 else str(r)
        domain = [max(0.0, top - px / area), top]
        top = domain[0] - GAP_PX / area
        last = r == len(rows)
        layout[f"xaxis{suffix}"] = _axis(
            anchor=f"y{suffix}",
            showticklabels=last,
            hoverformat=".4~f",
            **({"title": {"text": "time [s]"}} if last else {}),
            **({} if r == 1 else {"matches": "x"}),
        )
        ytitle = (
            panel.title if kind == "value" else f"{panel.title} error" if len(panel.title) <= 10 else "error"
        )
        layout[f"yaxis{suffix}"] = _axis(
            anchor=f"x{suffix}",
            domain=domain,
            hoverformat=".5~g",
            title={"text": with_unit(ytitle, panel.unit), "font": {"size": 12}},
            # a value row has no zero line: a reference on y = 0 must not vanish into it
            **({"zeroline": True, "zerolinecolor": "#999"} if kind == "error" else {"zeroline": False}),
        )
        axes = {"xaxis": f"x{suffix}", "yaxis": f"y{suffix}"}
        multi = len(panel.curves) > 1
        for j, curve in enumerate(panel.curves):
            dash = DASHES[j % len(DASHES)]
            for v in results.variants:
                y = _value(v, curve.signals)
                if y is None:
                    continue
                name = f"{v.name} · {curve.name}" if multi else v.name
                if kind == "value":
                    group = name
                    data.append(
                        _line(
                            v.time,
                            y,
                            name,
                            colours[v.name],
                            dash,
                            group=group,
                            legend=group not in seen_legend,
                            **axes,
                        )
                    )
                else:
                    ref = _value(v, curve.reference)
                    if ref is None:
                        continue
                    group = name
                    data.append(
                        _line(
                            v.time,
                            _error(y, ref, curve.angle),
                            f"error · {name}",
                            colours[v.name],
                            dash,
                            width=1.4,
                            group=group,
                            legend=False,
                            **axes,
                        )
                    )
                seen_legend.add(group)
            if kind == "value" and curve.reference:
                for owner, t, ref in _shared_reference(results, curve.reference):
                    ref_name = "reference" + (f" · {curve.name}" if multi else "")
                    if owner is None:
                        ref_dash = dash if multi and dash != "solid" else "dash"
                        data.append(
                            _line(
                                t,
                                ref,
                                ref_name,
                                REFERENCE_COLOUR,
                                ref_dash,
                                width=1.6,
                                group=ref_name,
                                legend=ref_name not in seen_legend,
                                opacity=0.85,
                                **axes,
                            )
                        )
                        seen_legend.add(ref_name)
                    else:
                        name = f"{ref_name} ({owner.name})"
                        data.append(
                            _line(
                                owner.time,
                                ref,
                                name,
                                colours[owner.name],
                                "dot",
                                width=1.2,
                                group=name,
                                legend=name not in seen_legend,
                                opacity=0.6,
                                **axes,
                            )
                        )
                        seen_legend.add(name)
    start, stop = _time_span(results)
    layout["xaxis"]["range"] = [start, stop]
    _decorate_time_axis(
        layout,
        results,
        colours,
        [("x" if r == 1 else f"x{r}", "y" if r == 1 else f"y{r}") for r in range(1, len(rows) + 1)],
    )
    return {"data": data, "layout": layout, **_drawn(results, "time", [c for _, p in rows for c in p.curves])}


def _drawn(results: ResultsFolder, kind: str, curves: list[Curve]) -> dict:
    """What a figure shows (``_kind``, ``_signals``, ``_references``: recorded columns), for
    telling when a scenario plot repeats an application figure. Not sent to the page."""
    have = set(results.names)
    return {
        "_kind": kind,
        "_signals": sorted({s for c in curves for s in c.signals if s in have}),
        "_references": sorted({s for c in curves for s in c.reference if s in have}),
    }


def repeats(plot: FigureBlock, figures: list[FigureBlock]) -> FigureBlock | None:
    """The application figure that already shows everything ``plot`` shows, or None: the same
    kind (time or x-y), every signal of ``plot`` among its own, and references drawn there if
    ``plot`` draws any (the application may take them from other columns, e.g. the planner's
    instead of the controller's copy)."""
    kind, signals = plot.figure.get("_kind"), set(plot.figure.get("_signals") or ())
    refs = set(plot.figure.get("_references") or ())
    if not signals:
        return None
    for fig in figures:
        f = fig.figure
        if (
            f.get("_kind") == kind
            and signals <= set(f.get("_signals") or ())
            and (not refs or f.get("_references"))
        ):
            return fig
    return None


# -- x-y paths ------------------------------------------------------------------------------


def _extent(arrays) -> tuple[float, float]:
    finite = [a[np.isfinite(a)] for a in arrays if a.size]
    finite = [a for a in finite if a.size]
    if not finite:
        return 0.0, 0.0
    return float(min(a.min() for a in finite)), float(max(a.max() for a in finite))


def _comparable_extents(paths, max_ratio: float = 20.0) -> bool:
    """True when the x and y extents of all paths are within ``max_ratio`` of each other."""
    x0, x1 = _extent([xv for _, xv, _ in paths])
    y0, y1 = _extent([yv for _, _, yv in paths])
    small, large = sorted((x1 - x0, y1 - y0))
    return large == 0.0 or small * max_ratio >= large


def _length_text(value: float, unit: str | None) -> str:
    if unit == "m":
        for scale, name in ((1.0, "m"), (1e-2, "cm"), (1e-3, "mm"), (1e-6, "µm"), (1e-9, "nm")):
            if abs(value) >= scale:
                return f"{value / scale:.3g} {name}"
        return f"{value:.3g} m"
    return f"{value:.3g}" + (f" {unit}" if unit else "")


#: the reference path: a wide translucent band under the variants' lines, so it cannot be
#: mistaken for an axis or a zero line, and stays visible where it doubles back on itself
REFERENCE_BAND = {"color": "rgba(17,17,17,0.22)", "width": 7}


def xy_figure(
    results: ResultsFolder,
    colours: dict[str, str],
    title: str,
    x: Curve,
    y: Curve,
    unit: str | None = None,
    error: bool = True,
) -> dict | None:
    """A path in the plane at equal scale (``scaleanchor``), variants overlaid on the
    reference path (a grey band), phase starts marked on it; beneath, the distance to the
    reference over time.

    When one extent is tiny against the other (more than 20x: a 3 cm straight excursion with
    um of sideways drift), the equal-scale panel is kept -- it shows the truth, a straight line
    -- with a note saying so, and a detail panel beneath stretches the tiny direction (not to
    scale, its factor in the title)."""
    paths = [
        (v, xv, yv)
        for v in results.variants
        if (xv := _value(v, x.signals)) is not None and (yv := _value(v, y.signals)) is not None
    ]
    if not paths:
        return None
    refs = [
        (v, xr, yr)
        for v in results.variants
        if (xr := _value(v, x.reference)) is not None and (yr := _value(v, y.reference)) is not None
    ]
    show_error = error and bool(refs)
    comparable = _comparable_extents(paths + refs)
    xlo, xhi = _extent([p[1] for p in paths + refs])
    ylo, yhi = _extent([p[2] for p in paths + refs])
    dx, dy = xhi - xlo, yhi - ylo
    labels = label_rows(results) if show_error else 0
    xy_px = 440 if comparable else 240
    detail_px = 0 if comparable else 300
    err_px = ERROR_ROW_PX + 20
    gap = GAP_PX + 56
    err_gap = gap + labels * LABEL_ROW_PX
    area = xy_px + (gap + detail_px if detail_px else 0) + (err_gap + err_px if show_error else 0)
    layout = _base_layout(title, area + TOP_PX + BOTTOM_PX)
    layout["hovermode"] = "closest"

    def dom(top_px: float, height: float) -> list[float]:
        return [max(0.0, 1 - (top_px + height) / area), 1 - top_px / area]

    xtitle, ytitle = with_unit(x.name, unit), with_unit(y.name, unit)
    layout["xaxis"] = _axis(anchor="y", title={"text": xtitle}, hoverformat=".4~f", zeroline=False)
    # Equal scale: one metre is as long across as up. The y range grows to fill the panel
    # (constrain "range"), so a path that is nearly straight looks straight.
    layout["yaxis"] = _axis(
        anchor="x",
        domain=dom(0, xy_px),
        title={"text": ytitle},
        hoverformat=".4~f",
        zeroline=False,
        scaleanchor="x",
        scaleratio=1,
        constrain="range",
    )
    axes_of = {"main": ("x", "y")}
    if detail_px:
        tiny_is_y = dy < dx
        big, tiny = (dx, dy) if tiny_is_y else (dy, dx)
        factor = big / tiny if tiny > 0 else float("inf")
        tiny_name = y.name if tiny_is_y else x.name
        big_name = x.name if tiny_is_y else y.name
        note = (
            f"equal scale: {tiny_name} spans {_length_text(tiny, unit)}, "
            f"{big_name} {_length_text(big, unit)}"
            + (
                f" (1 : {factor:,.0f}), so the path looks straight; the panel below stretches {tiny_name}"
                if tiny > 0
                else f"; {tiny_name} does not change"
            )
        )
        layout["annotations"].append(
            {
                "xref": "x domain",
                "yref": "y domain",
                "x": 0.01,
                "y": 0.98,
                "xanchor": "left",
                "yanchor": "top",
                "showarrow": False,
                "text": note,
                "name": "extent note",
                "font": {"size": 11, "color": "#8a5a00"},
                "bgcolor": "rgba(255,244,220,0.9)",
                "bordercolor": "#e8c983",
                "borderwidth": 1,
                "borderpad": 3,
            }
        )
        if tiny > 0:
            top = xy_px + gap
            layout["xaxis3"] = _axis(anchor="y3", title={"text": xtitle}, hoverformat=".4~f", zeroline=False)
            layout["yaxis3"] = _axis(
                anchor="x3",
                domain=dom(top, detail_px),
                hoverformat=".4~g",
                title={"text": ytitle},
                zeroline=False,
            )
            layout["annotations"].append(
                {
                    "xref": "x3 domain",
                    "yref": "y3 domain",
                    "x": 0,
                    "y": 1,
                    "xanchor": "left",
                    "yanchor": "bottom",
                    "showarrow": False,
                    "name": "detail title",
                    "text": f"<b>detail, not to scale:</b> {tiny_name} stretched "
                    f"{factor:,.0f}× against {big_name}",
                    "font": {"size": 12},
                }
            )
            axes_of["detail"] = ("x3", "y3")
    data: list[dict] = []
    hover = "x %{x:.6~g}<br>y %{y:.6~g}"
    for panel, (xa, ya) in axes_of.items():
        first = panel == "main"
        if refs:
            v0, xr, yr = max(refs, key=lambda r: r[1].size)
            trace = _line(
                xr,
                yr,
                "reference",
                REFERENCE_BAND["color"],
                width=REFERENCE_BAND["width"],
                group="reference",
                legend=first,
                xaxis=xa,
                yaxis=ya,
            )
            trace.update(_path=True, hovertemplate=f"reference<br>{hover}<extra></extra>")
            data.append(trace)
        for v, xv, yv in paths:
            trace = _line(
                xv, yv, v.name, colours[v.name], group=v.name, width=2, legend=first, xaxis=xa, yaxis=ya
            )
            trace.update(_path=True, hovertemplate=f"{v.name}<br>{hover}<extra></extra>")
            data.append(trace)
            if xv.size:
                data.append(
                    {
                        "type": "scatter",
                        "mode": "markers",
                        "x": [float(xv[0]), float(xv[-1])],
                        "y": [float(yv[0]), float(yv[-1])],
                        "legendgroup": v.name,
                        "showlegend": False,
                        "name": f"{v.name} start/end",
                        "xaxis": xa,
                        "yaxis": ya,
                        "marker": {"color": colours[v.name], "size": [8, 10], "symbol": ["circle-open", "x"]},
                        "hovertemplate": f"{v.name} start / end<br>{hover}<extra></extra>",
                    }
                )
        if refs:
            v0, xr, yr = max(refs, key=lambda r: r[1].size)
            marks = _phase_marks(results, v0.time, xr, yr, (dx, dy) if first else None)
        else:
            marks = _phase_marks(
                results, paths[0][0].time, paths[0][1], paths[0][2], (dx, dy) if first else None
            )
        if marks:
            marks.update(xaxis=xa, yaxis=ya, showlegend=first)
            data.append(marks)
    if show_error:
        top = xy_px + (gap + detail_px if detail_px else 0) + err_gap
        layout["xaxis2"] = _axis(anchor="y2", title={"text": "time [s]"}, hoverformat=".4~f")
        layout["yaxis2"] = _axis(
            anchor="x2",
            domain=dom(top, err_px),
            hoverformat=".5~g",
            title={"text": with_unit("distance to ref.", unit), "font": {"size": 12}},
        )
        for v, xv, yv in paths:
            xr, yr = _value(v, x.reference), _value(v, y.reference)
            if xr is None or yr is None:
                continue
            dist = np.hypot(xv - xr, yv - yr)
            data.append(
                _line(
                    v.time,
                    dist,
                    f"distance · {v.name}",
                    colours[v.name],
                    width=1.4,
                    group=v.name,
                    legend=False,
                    xaxis="x2",
                    yaxis="y2",
                )
            )
        start, stop = _time_span(results)
        layout["xaxis2"]["range"] = [start, stop]
        _decorate_time_axis(layout, results, colours, [("x2", "y2")])
    return {"data": data, "layout": layout, **_drawn(results, "xy", [x, y])}


def _phase_marks(
    results: ResultsFolder,
    t: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    extents: tuple[float, float] | None = None,
) -> dict | None:
    """Diamonds where each phase starts on the path, labelled. Phases starting at the same
    place (within 3 % of the larger extent: the path held still) share one label, "clench,
    pull"; labels of nearby points alternate above and below. ``extents`` None: markers
    only, names on hover."""
    phases = results.first_run.get("phases") or []
    points: list[list] = []  # [x, y, [names], [starts]]
    big = max(extents) if extents else 0.0
    for phase in phases:
        try:
            start = float(phase["start"])
            i = int(np.searchsorted(t, start))
        except (KeyError, TypeError, ValueError):
            continue
        if not 0 <= i < t.size or not (np.isfinite(xs[i]) and np.isfinite(ys[i])):
            continue
        px, py, name = float(xs[i]), float(ys[i]), str(phase.get("name", ""))
        same = next(
            (
                p
                for p in points
                if big > 0
                and np.hypot(p[0] - px, p[1] - py) <= 0.03 * big
                or big == 0
                and (p[0], p[1]) == (px, py)
            ),
            None,
        )
        if same is not None:
            same[2].append(name)
            same[3].append(start)
        else:
            points.append([px, py, [name], [start]])
    if not points:
        return None
    positions: list[str] = []
    xs_all = xs[np.isfinite(xs)]
    x_lo, x_hi = (float(xs_all.min()), float(xs_all.max())) if xs_all.size else (0.0, 0.0)
    for k, p in enumerate(points):
        near = any(np.hypot(q[0] - p[0], q[1] - p[1]) <= 0.15 * big for q in points[:k]) if big else False
        vertical = "bottom" if near and positions and positions[-1].startswith("top") else "top"
        # a label near the right end of the path is written to the left of its point
        side = "left" if x_hi > x_lo and p[0] > x_lo + 0.7 * (x_hi - x_lo) else "right"
        positions.append(f"{vertical} {side}")
    text = [", ".join(p[2]) for p in points]
    hover = ["<br>".join(f"{n} starts at t = {s:g} s" for n, s in zip(p[2], p[3])) for p in points]
    return {
        "type": "scatter",
        "mode": "markers+text" if extents else "markers",
        "x": [p[0] for p in points],
        "y": [p[1] for p in points],
        "text": text,
        "textposition": positions,
        "name": "phase starts",
        "showlegend": True,
        "legendgroup": "phase starts",
        "hovertext": hover,
        "marker": {"color": "#444", "size": 7, "symbol": "diamond"},
        "textfont": {"size": 11, "color": "#444"},
        "cliponaxis": False,
        "hovertemplate": "%{hovertext}<extra></extra>",
    }


# -- PlotSpecs ------------------------------------------------------------------------------


def _expand(patterns: list[str], names: list[str]) -> list[list[str]]:
    return [match_signals(p, names) for p in patterns]


def _pair(
    signals: list[str], references: list[str], names: list[str], notes: list[str], title: str
) -> list[tuple[str, str | None]]:
    sig_groups = _expand(signals, names)
    flat = [s for g in sig_groups for s in g]
    if not references:
        return [(s, None) for s in flat]
    ref_groups = _expand(references, names)
    flat_refs = [r for g in ref_groups for r in g]
    if len(flat_refs) == len(flat):
        return list(zip(flat, flat_refs))
    if len(ref_groups) == len(sig_groups):
        pairs: list[tuple[str, str | None]] = []
        for pattern, sg, rg in zip(signals, sig_groups, ref_groups):
            if len(rg) == len(sg):
                pairs.extend(zip(sg, rg))
            elif len(rg) == 1:
                pairs.extend((s, rg[0]) for s in sg)
            else:
                notes.append(
                    f"{title}: {len(rg)} reference columns for the {len(sg)} signals "
                    f"of {pattern!r}; references not drawn for them"
                )
                pairs.extend((s, None) for s in sg)
        return pairs
    notes.append(f"{title}: {len(flat_refs)} reference columns for {len(flat)} signals; references not drawn")
    return [(s, None) for s in flat]


def spec_figure(results: ResultsFolder, colours: dict[str, str], spec: dict) -> FigureBlock | None:
    """A figure for one PlotSpec (``title``, ``signals``, ``reference``, ``kind``, ``unit``, ``error``)."""
    names = results.names
    title = str(spec.get("title") or ", ".join(spec.get("signals") or []) or "plot")
    notes: list[str] = []
    pairs = _pair(list(spec.get("signals") or []), list(spec.get("reference") or []), names, notes, title)
    if not pairs:
        return FigureBlock(title, {}, notes=[f"{title}: no recorded signal matches {spec.get('signals')}"])
    unit = spec.get("unit") or results.unit(pairs[0][0])
    error = bool(spec.get("error", True))
    if spec.get("kind") == "xy":
        if len(pairs) < 2:
            return FigureBlock(title, {}, notes=[f"{title}: an x-y plot needs two signals"])
        (xs, xr), (ys, yr) = pairs[0], pairs[1]
        fig = xy_figure(
            results,
            colours,
            with_unit(title, unit),
            Curve((xs,), (xr,) if xr else ()),
            Curve((ys,), (yr,) if yr else ()),
            unit,
            error,
        )
    else:
        curves = [Curve((s,), (r,) if r else ()) for s, r in pairs]
        if any(c.reference for c in curves):  # value and error rows for each signal
            panels = [Panel(c.name, [c], unit, error) for c in curves]
        else:
            panels = []
            for i in range(0, len(curves), MAX_SIGNALS_PER_PANEL):
                chunk = curves[i : i + MAX_SIGNALS_PER_PANEL]
                prefix, labels = _short_labels([c.name for c in chunk])
                if len(chunk) > 1:
                    for c, label in zip(chunk, labels):
                        c.label = label
                panels.append(Panel(prefix if len(chunk) > 1 else chunk[0].name, chunk, unit, error))
        fig = time_figure(results, colours, with_unit(title, unit), panels)
    return FigureBlock(title, fig or {}, notes=notes) if fig else None


def _short_labels(names: list[str]) -> tuple[str, list[str]]:
    """Common prefix (cut at a '.' or '[') and what is left of each name: 'plant.q', ['[1]', ...]."""
    prefix = os.path.commonprefix(names)
    cut = max(prefix.rfind("."), prefix.rfind("["))
    prefix = prefix[: cut + 1] if cut >= 0 else ""
    labels = [n[len(prefix) :] for n in names]
    if prefix.endswith("["):
        labels = ["[" + label for label in labels]
    return prefix.rstrip(".[") or "value", labels


def default_specs(results: ResultsFolder) -> list[dict]:
    """One time plot per recorded port (``comp.port[i]`` grouped under ``comp.port``)."""
    text = set(text_columns(results))
    names = [n for n in results.names if n not in text]
    return [
        {"title": port, "signals": cols, "reference": [], "kind": "time"}
        for port, cols in group_ports(names).items()
    ]


def plot_specs(results: ResultsFolder) -> list[dict]:
    specs = (results.first_run.get("report") or {}).get("plots") or []
    return list(specs) if specs else default_specs(results)
