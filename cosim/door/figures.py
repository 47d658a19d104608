"""Figures matching the door-opening paper's Figures 4 to 8, for door-robot recordings.

A report hook: the door scenarios name it under ``report: {figures: cosim.door.figures:paper_figures}``
and the generic report calls it (see :mod:`cosim.report`).

Used when the plant records ``plant.base_pose``, ``plant.ee_pos``, ``plant.q``, ``plant.ee_euler``
or ``plant.contact_force*``; each figure is drawn only if its signals exist, and a reference only if
the planner's column for it (``planner.base_d``, ``planner.x_d``, ``planner.q_d``,
``planner.euler_d``, ``planner.force_d``, ``planner.lambda_d``) was recorded.
"""

from __future__ import annotations

from cosim.ports import match_signals
from cosim.report.figures import Curve, FigureBlock, Panel, time_figure, with_unit, xy_figure
from cosim.results.store import ResultsFolder

PAPER_FORCE_N = 16.5  # contact force the paper's co-simulation settles at (Fig. 8c)


def _cols(results: ResultsFolder, *patterns: str) -> list[str]:
    """Columns of the first pattern that matches anything (a port name stands for its elements)."""
    names = results.names
    for pattern in patterns:
        found = match_signals(pattern, names)
        if found:
            return found
    return []


def _curves(signals: list[str], refs: list[str], labels: list[str], angle=False) -> list[Curve]:
    out = []
    for i, s in enumerate(signals[: len(labels)]):
        ref = (refs[i],) if i < len(refs) else ()
        out.append(Curve((s,), ref, label=labels[i], angle=angle))
    return out


def _unit(results: ResultsFolder, column: str | None, default: str) -> str:
    return (results.unit(column) if column else None) or default


def is_door_run(results: ResultsFolder) -> bool:
    return bool(
        _cols(results, "plant.ee_pos", "plant.base_pose", "plant.ee_euler")
        or _cols(results, "plant.contact_force", "plant.contact_force*")
    )


def _fig4(results, colours) -> list[FigureBlock]:
    base, ref = _cols(results, "plant.base_pose"), _cols(results, "planner.base_d")
    out = []
    if len(base) >= 2:
        unit = _unit(results, base[0], "m")
        fig = xy_figure(
            results,
            colours,
            "Fig. 4a — vehicle path (x-y)",
            Curve((base[0],), tuple(ref[:1]), "x_b"),
            Curve((base[1],), tuple(ref[1:2]), "y_b"),
            unit,
        )
        if fig:
            out.append(
                FigureBlock(
                    "Fig. 4a — vehicle path",
                    fig,
                    anchor="fig4a",
                    caption=(
                        "Paper: robust adaptive control tracks the vehicle with smaller errors than "
                        "model-based control. In the door-opening application the base stays still."
                    ),
                )
            )
    if base:
        labels = ["x_b", "y_b", "θ_b"]
        # the port's unit is the position's (m); its third element, the heading, is an angle
        units = [_unit(results, c, "m") for c in base[:2]] + ["rad"]
        panels = [
            Panel(c.name, [c], units[i], True) for i, c in enumerate(_curves(base[:2], ref[:2], labels[:2]))
        ]
        panels += [
            Panel(c.name, [c], units[2], True) for c in _curves(base[2:3], ref[2:3], labels[2:3], angle=True)
        ]
        fig = time_figure(results, colours, "Fig. 4b — vehicle pose over time", panels)
        if fig:
            out.append(FigureBlock("Fig. 4b — vehicle pose over time", fig, anchor="fig4b"))
    return out


def _fig5(results, colours) -> list[FigureBlock]:
    ee, ref = _cols(results, "plant.ee_pos"), _cols(results, "planner.x_d")
    out = []
    unit = _unit(results, ee[0] if ee else None, "m")
    if len(ee) >= 2:
        fig = xy_figure(
            results,
            colours,
            "Fig. 5a — end-effector path (x-y, arm base frame)",
            Curve((ee[0],), tuple(ref[:1]), "x_e"),
            Curve((ee[1],), tuple(ref[1:2]), "y_e"),
            unit,
        )
        if fig:
            out.append(
                FigureBlock(
                    "Fig. 5a — end-effector path",
                    fig,
                    anchor="fig5a",
                    caption=(
                        "Approach along a line, rotate the handle on an arc about its axis, pull the door "
                        "on an arc about the hinge. Paper: robust adaptive control tracks with smaller "
                        "errors than model-based control."
                    ),
                )
            )
    if ee:
        panels = [Panel(c.name, [c], unit) for c in _curves(ee, ref, ["x_e", "y_e", "z_e"])]
        fig = time_figure(results, colours, "Fig. 5b — end-effector position over time", panels)
        if fig:
            out.append(FigureBlock("Fig. 5b — end-effector position over time", fig, anchor="fig5b"))
    return out


def _fig6(results, colours) -> list[FigureBlock]:
    out = []
    q, q_d = _cols(results, "plant.q"), _cols(results, "planner.q_d")
    if q:
        unit = _unit(results, q[0], "rad")
        panels = [Panel("q1 (waist)", _curves(q[:1], q_d[:1], ["q1 (waist)"], angle=True), unit)]
        fig = time_figure(results, colours, with_unit("Fig. 6a — waist joint q1", unit), panels)
        if fig:
            out.append(
                FigureBlock(
                    "Fig. 6a — waist joint",
                    fig,
                    anchor="fig6a",
                    caption=("The unconstrained waist joint against its reference."),
                )
            )
    lam = _cols(
        results, "plant.constraint_force", "plant.lambda", "plant.constraint_force*", "controller.lambda_a"
    )
    lam_d = _cols(results, "planner.lambda_d", "planner.lambda_ad")
    caption = (
        "Paper: the constraint force fluctuates strongly under model-based control and "
        "stays gentle under robust adaptive control (reference λ_ad = 0.5 N)."
    )
    if not lam:  # no constraint-force output: fall back on the contact force's components
        lam = _cols(results, "plant.contact_force", "plant.contact_force*")
        lam_d = _cols(results, "planner.force_d") if len(lam) == 1 else []
        caption += " This plant records no constraint force; its contact force is shown instead."
    if lam:
        unit = _unit(results, lam[0], "N")
        labels = [f"λ{i + 1}" for i in range(len(lam))]
        panels = [Panel(c.name, [c], unit) for c in _curves(lam, lam_d, labels)]
        fig = time_figure(results, colours, with_unit("Fig. 6b — constraint force", unit), panels)
        if fig:
            out.append(FigureBlock("Fig. 6b — constraint force", fig, anchor="fig6b", caption=caption))
    return out


def _fig7(results, colours) -> list[FigureBlock]:
    eul, eul_d = _cols(results, "plant.ee_euler"), _cols(results, "planner.euler_d")
    if not eul:
        return []
    unit = _unit(results, eul[0], "rad")
    panels = [
        Panel(c.name, [c], unit)
        for c in _curves(eul, eul_d, ["α (= q1)", "β (= q2+q3+q4)", "γ (= q5)"], angle=True)
    ]
    fig = time_figure(results, colours, with_unit("Fig. 7 — Euler angles (ZYZ)", unit), panels)
    if not fig:
        return []
    return [
        FigureBlock(
            "Fig. 7 — Euler angles",
            fig,
            anchor="fig7",
            caption=("ZYZ Euler angles of the gripper against the planner's orientation law."),
        )
    ]


def _fig8(results, colours) -> list[FigureBlock]:
    contact = _cols(results, "plant.contact_force", "plant.contact_force*")
    if not contact:
        return []
    force_d = _cols(results, "planner.force_d")
    unit = _unit(results, contact[0], "N")
    label = "|F| contact" if len(contact) > 1 else "contact force"
    curve = Curve(tuple(contact), tuple(force_d[:1]), label=label)
    fig = time_figure(
        results,
        colours,
        with_unit("Fig. 8c — contact force during the door opening", unit),
        [Panel(label, [curve], unit)],
    )
    if not fig:
        return []
    if unit == "N":
        fig["layout"]["shapes"].append(
            {
                "type": "line",
                "xref": "paper",
                "yref": "y",
                "x0": 0,
                "x1": 1,
                "y0": PAPER_FORCE_N,
                "y1": PAPER_FORCE_N,
                "line": {"color": "#888", "width": 1, "dash": "dashdot"},
            }
        )
        fig["layout"]["annotations"].append(
            {
                "xref": "paper",
                "yref": "y",
                "x": 0.0,
                "y": PAPER_FORCE_N,
                "xanchor": "left",
                "yanchor": "bottom",
                "showarrow": False,
                "text": "paper: ≈16.5 N",
                "font": {"size": 10, "color": "#666"},
            }
        )
    return [
        FigureBlock(
            "Fig. 8c — contact force",
            fig,
            anchor="fig8c",
            caption=(
                "Paper: held near the handle-spring reaction (about 16.5 N in simulation, 15 N measured), "
                "with a spike at the clench (25–26 s) and a growing error late in the pull (36–40 s)."
                + (" The magnitude of the recorded force vector is shown." if len(contact) > 1 else "")
            ),
        )
    ]


def paper_figures(results: ResultsFolder, colours: dict[str, str]) -> list[FigureBlock]:
    """The paper's Figures 4-8 that this recording can draw (empty for non-door runs)."""
    if not is_door_run(results):
        return []
    blocks: list[FigureBlock] = []
    for build in (_fig4, _fig5, _fig6, _fig7, _fig8):
        blocks.extend(build(results, colours))
    return blocks


paper_figures.title = "Paper figures (door opening, Figs 4–8)"  # type: ignore[attr-defined]
