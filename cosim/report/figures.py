"""Plotly figure dicts for the report: time series with references and errors, and x-y paths.

Figures are plain dicts (``{"data": [...], "layout": {...}}``) holding full-resolution numpy
arrays; :func:`cosim.report.decimate.pack_figure` thins and packs them for display. Each variant
has one colour across every figure; signals within a panel differ by dash style; references are
dark and drawn over the actual signals; the scenario's phases are shaded and its events marked.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from cosim.report.load import Results, VariantResult, group_ports, match_signals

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
DASHES = ["solid", "dash", "dot", "dashdot", "longdash", "longdashdot"]
PHASE_FILLS = ["#4c78a8", "#f58518", "#54a24b", "#b279a2", "#e45756", "#72b7b2", "#eeca3b"]
REFERENCE_COLOUR = "#111111"
FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif"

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


def variant_colours(results: Results) -> dict[str, str]:
    return {v.name: PALETTE[i % len(PALETTE)] for i, v in enumerate(results.variants)}


def with_unit(text: str, unit: str | None) -> str:
    return f"{text} [{unit}]" if unit else text


# -- values ---------------------------------------------------------------------------------


def _value(variant: VariantResult, names: tuple[str, ...]) -> np.ndarray | None:
    if not names or any(n not in variant.columns for n in names):
        return None
    if len(names) == 1:
        return variant.columns[names[0]]
    return np.sqrt(sum(variant.columns[n] ** 2 for n in names))


def _error(value: np.ndarray, reference: np.ndarray, angle: bool) -> np.ndarray:
    err = value - reference
    if angle:
        err = (err + np.pi) % (2 * np.pi) - np.pi
    return err


def _shared_reference(results: Results, names: tuple[str, ...]):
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
        "title": {"text": f"<b>{title}</b>", "x": 0.01, "xanchor": "left", "font": {"size": 15}},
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


def _time_span(results: Results) -> tuple[float, float]:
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


def _decorate_time_axis(
    layout: dict, results: Results, colours: dict[str, str], rows: list[tuple[str, str]]
) -> None:
    """Shade phases, mark events and where each partial variant stopped, in every row.

    ``rows`` are (x axis, y axis) ids top to bottom, e.g. [("x", "y"), ("x2", "y2")]; labels go
    in the top row (phases, events) and the bottom row (where a variant stopped)."""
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
        notes.append(
            {
                "x": (start + stop) / 2,
                "y": 1,
                "xref": top_x,
                "yref": f"{top_y} domain",
                "yanchor": "top",
                "text": str(phase.get("name", f"phase {i + 1}")),
                "showarrow": False,
                "font": {"size": 11, "color": colour},
            }
        )
    for event in run.get("events") or []:
        if "at" not in event:
            continue
        at = float(event["at"])
        for xref, yref in rows:
            span(xref, yref, type="line", x0=at, x1=at, line={"color": "#555", "width": 1, "dash": "dot"})
        notes.append(
            {
                "x": at,
                "y": 1,
                "xref": top_x,
                "yref": f"{top_y} domain",
                "yanchor": "bottom",
                "xanchor": "center",
                "text": f"⚑ {_event_text(event)}",
                "showarrow": False,
                "font": {"size": 10, "color": "#555"},
                "hovertext": f"event at t = {at:g} s: {event.get('set', event)}",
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


def time_figure(results: Results, colours: dict[str, str], title: str, panels: list[Panel]) -> dict | None:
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
    layout = _base_layout(title, area + TOP_PX + BOTTOM_PX)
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
            **({"zeroline": True, "zerolinecolor": "#999"} if kind == "error" else {}),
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
                        data.append(
                            _line(
                                t,
                                ref,
                                ref_name,
                                REFERENCE_COLOUR,
                                dash if multi else "dash",
                                width=1.3,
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
    return {"data": data, "layout": layout}


# -- x-y paths ------------------------------------------------------------------------------


def _comparable_extents(paths, max_ratio: float = 20.0) -> bool:
    """True when the x and y extents of all paths are within ``max_ratio`` of each other."""

    def extent(arrays):
        finite = [a[np.isfinite(a)] for a in arrays if a.size]
        finite = [a for a in finite if a.size]
        return float(max(a.max() for a in finite) - min(a.min() for a in finite)) if finite else 0.0

    dx = extent([xv for _, xv, _ in paths])
    dy = extent([yv for _, _, yv in paths])
    small, large = sorted((dx, dy))
    return large == 0.0 or small * max_ratio >= large


def xy_figure(
    results: Results,
    colours: dict[str, str],
    title: str,
    x: Curve,
    y: Curve,
    unit: str | None = None,
    error: bool = True,
) -> dict | None:
    """A path in the plane (equal axes), variants overlaid on the reference path, phase starts
    marked on it; beneath, the distance to the reference over time."""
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
    xy_px, err_px = 440, ERROR_ROW_PX + 20
    area = xy_px + (GAP_PX + 56 + err_px if show_error else 0)
    layout = _base_layout(title, area + TOP_PX + BOTTOM_PX)
    layout["hovermode"] = "closest"
    split = 1.0 - xy_px / area
    layout["xaxis"] = _axis(
        anchor="y", title={"text": with_unit(x.name, unit)}, hoverformat=".4~f", constrain="domain"
    )
    # Equal axes show the true shape of a path, unless one extent dwarfs the other (a 3 cm
    # straight excursion with um of sideways drift): then equal axes squash it to a line.
    equal = {"scaleanchor": "x", "scaleratio": 1} if _comparable_extents(paths) else {}
    layout["yaxis"] = _axis(
        anchor="x",
        domain=[split if show_error else 0.0, 1.0],
        title={"text": with_unit(y.name, unit)},
        hoverformat=".4~f",
        constrain="domain",
        **equal,
    )
    data: list[dict] = []
    hover = "x %{x:.4f}<br>y %{y:.4f}"
    for v, xv, yv in paths:
        trace = _line(xv, yv, v.name, colours[v.name], group=v.name, width=2)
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
                    "marker": {"color": colours[v.name], "size": [8, 10], "symbol": ["circle-open", "x"]},
                    "hovertemplate": f"{v.name} start / end<br>{hover}<extra></extra>",
                }
            )
    if refs:
        v0, xr, yr = max(refs, key=lambda r: r[1].size)
        trace = _line(xr, yr, "reference", REFERENCE_COLOUR, "dash", width=1.3, opacity=0.85)
        trace.update(_path=True, hovertemplate=f"reference<br>{hover}<extra></extra>")
        data.append(trace)
        marks = _phase_marks(results, v0.time, xr, yr)
    else:
        marks = _phase_marks(results, paths[0][0].time, paths[0][1], paths[0][2])
    if marks:
        data.append(marks)
    if show_error:
        layout["xaxis2"] = _axis(anchor="y2", title={"text": "time [s]"}, hoverformat=".4~f")
        layout["yaxis2"] = _axis(
            anchor="x2",
            domain=[0.0, err_px / area],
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
    return {"data": data, "layout": layout}


def _phase_marks(results: Results, t: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> dict | None:
    phases = results.first_run.get("phases") or []
    px, py, text = [], [], []
    for phase in phases:
        try:
            i = int(np.searchsorted(t, float(phase["start"])))
        except (KeyError, TypeError, ValueError):
            continue
        if 0 <= i < t.size:
            px.append(float(xs[i]))
            py.append(float(ys[i]))
            text.append(str(phase.get("name", "")))
    if not px:
        return None
    return {
        "type": "scatter",
        "mode": "markers+text",
        "x": px,
        "y": py,
        "text": text,
        "textposition": "top right",
        "name": "phase starts",
        "showlegend": True,
        "marker": {"color": "#444", "size": 7, "symbol": "diamond"},
        "textfont": {"size": 11, "color": "#444"},
        "hovertemplate": "%{text} starts<extra></extra>",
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
        pairs = []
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


def spec_figure(results: Results, colours: dict[str, str], spec: dict) -> FigureBlock | None:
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


def default_specs(results: Results) -> list[dict]:
    """One time plot per recorded port (``comp.port[i]`` grouped under ``comp.port``)."""
    return [
        {"title": port, "signals": cols, "reference": [], "kind": "time"}
        for port, cols in group_ports(results.names).items()
    ]


def plot_specs(results: Results) -> list[dict]:
    specs = (results.first_run.get("report") or {}).get("plots") or []
    return list(specs) if specs else default_specs(results)
