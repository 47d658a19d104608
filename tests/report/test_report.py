"""The HTML report: contents, offline-ness, size, failure banner, metrics marking, index."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from cosim.door.figures import paper_figures
from cosim.errors import CosimError
from cosim.ports import group_ports, match_signals
from cosim.report import build_report, load_results, payload, write_index, write_report
from cosim.report.decimate import keep_indices, pack_figure
from cosim.report.figures import plot_specs, spec_figure, variant_colours
from cosim.report.index import read_summary
from cosim.report.metrics_table import metric_rows
from cosim.report.style import PALETTE

from _synthetic import write_results, write_variant

ONLINE = [
    r"<script[^>]*\bsrc\s*=",  # no external scripts at all
    r"<link[^>]*\bhref\s*=\s*[\"']?(https?:)?//",  # no stylesheets / fonts from the web
    r"@import",
    r"url\(\s*[\"']?(https?:)?//",
    r"<(img|iframe|embed|object)[^>]*\b(src|data)\s*=\s*[\"']?(https?:)?//",
    r"@font-face",
]


@pytest.fixture(scope="module")
def full_report(full_results) -> Path:
    return write_report(full_results)


@pytest.fixture(scope="module")
def failed_report(failed_results) -> Path:
    return write_report(failed_results)


def _figures(html: str) -> list[dict]:
    match = re.search(
        r'<script type="application/x-cosim-gz85" id="cosim-figures">(.*?)</script>', html, re.S
    )
    assert match, "figure data not found"
    return json.loads(payload.decode(match.group(1)))


# -- what ran -------------------------------------------------------------------------------


def test_report_says_what_ran(full_report):
    html = full_report.read_text(encoding="utf-8")
    assert full_report.name == "report.html"
    for text in [
        "door_opening_synthetic",
        "Synthetic door opening",
        "model_based",
        "robust_adaptive",
        "{8c4e810f-3df3-4a00-8276-176fa3c9f000}",
        "DoorRobot",
        "fmus/DoorRobot.fmu",
        ">2.0<",
        "0.001 s",
        "40 s",
        "12.30 s",
        "3.25×",
        "reached stop time",
        "components.ctrl.python",
        "cosim.door.controllers:RobustAdaptive",
        "jacobi",
        "fmu (own process)",  # the plant ran isolated
    ]:
        assert text in html, text
    assert 'class="banner ok"' in html
    assert "Run failed" not in html


def test_report_is_offline(full_report):
    html = full_report.read_text(encoding="utf-8")
    for pattern in ONLINE:
        assert not re.search(pattern, html, re.I), pattern
    # plotly.js embedded exactly once (compressed), every figure drawn with it
    assert html.count("<script>") == 1  # the bootstrap; the rest is data, not executed
    assert html.count('id="cosim-plotly"') == 1 and html.count('id="cosim-figures"') == 1
    assert html.count("Plotly.newPlot") == 1
    plotly_js = payload.decode(re.search(r'id="cosim-plotly">(.*?)</script>', html, re.S).group(1))
    assert len(plotly_js) > 3_000_000 and b"Plotly" in plotly_js[:5000]


def test_full_size_report_under_5_mb(full_results, full_report):
    assert len(load_results(full_results).names) >= 59  # ~60 columns, 40 001 rows each
    assert full_report.stat().st_size < 5_000_000


def test_one_signal_report_under_2_mb(tmp_path):
    from _synthetic import write_small_run

    write_small_run(tmp_path, "base", stop=10.0)
    report = write_report(tmp_path)
    assert report.stat().st_size < 2_000_000
    assert len(_figures(report.read_text(encoding="utf-8"))) == 1


def test_traces_are_thinned_for_display_only(full_results, full_report):
    results = load_results(full_results)
    assert all(v.time.size == 40001 for v in results.variants)  # full resolution kept
    for fig in _figures(full_report.read_text(encoding="utf-8")):
        for trace in fig["data"]:
            y = trace["y"]
            n = (
                len(y)
                if isinstance(y, list)
                else len(y["bdata"]) * 3 // 4 // (4 if y["dtype"] == "f4" else 8)
            )
            assert n <= 2002


def test_figures_cover_specs_and_paper(full_report):
    html = full_report.read_text(encoding="utf-8")
    figs = _figures(html)
    titles = [f["layout"]["title"]["text"] for f in figs]
    for expected in [
        "Joint angles [rad]",
        "Controller torque [N m]",
        "Fig. 4a",
        "Fig. 5a",
        "Fig. 5b",
        "Fig. 6a",
        "Fig. 6b",
        "Fig. 7",
        "Fig. 8c",
    ]:
        assert any(expected in t for t in titles), expected
    # the scenario's plots of what a paper figure already shows are not drawn twice
    assert not any("End-effector position" in t or "End-effector path" in t for t in titles)
    assert "Not repeated here (shown above): End-effector position → Fig. 5b" in html
    assert len(titles) == len(set(titles))
    for anchor in ["fig4a", "fig4b", "fig5a", "fig5b", "fig6a", "fig6b", "fig7", "fig8c"]:
        assert f'id="{anchor}"' in html
    ee = next(f for f in figs if "Joint angles" in f["layout"]["title"]["text"])
    names = {t["name"] for t in ee["data"]}
    assert {"model_based · plant.q[1]", "robust_adaptive · plant.q[1]", "reference"} <= names or {
        "model_based",
        "robust_adaptive",
        "reference",
    } <= names, names
    assert any(t["name"].startswith("error") for t in ee["data"])  # error rows beneath
    # phases shaded and the event marked
    rects = [s for s in ee["layout"]["shapes"] if s["type"] == "rect"]
    assert {(s["x0"], s["x1"]) for s in rects} == {(0.0, 8.0), (8.0, 25.0), (25.0, 26.0), (26.0, 40.0)}
    texts = [a["text"] for a in ee["layout"]["annotations"]]
    assert {"approach", "rotate", "clench", "pull"} <= set(texts)
    assert any("plant.friction_scale" in t for t in texts)


def test_a_variant_has_one_colour_everywhere(full_results):
    results = load_results(full_results)
    colours = variant_colours(results)
    assert colours == {"model_based": PALETTE[0], "robust_adaptive": PALETTE[1]}
    blocks = paper_figures(results, colours) + [
        b for s in plot_specs(results) if (b := spec_figure(results, colours, s))
    ]
    for block in blocks:
        for trace in block.figure["data"]:
            group = trace.get("legendgroup", "")
            for variant, colour in colours.items():
                if group.split(" · ")[0] == variant and "line" in trace:
                    assert trace["line"]["color"] == colour, (block.title, trace["name"])


def test_metrics_table_marks_the_better_value(full_report):
    html = full_report.read_text(encoding="utf-8")
    table = html[html.index('id="metrics"') : html.index("</section>", html.index('id="metrics"'))]
    assert "RMS end-effector error" in table and "<td>m</td>" in table
    best = re.findall(r'<td class="num best">([^<]*)<', table)
    assert best == ["0.008", "0.012", "1.2"]  # lower is better; none for better=None rows
    assert "+162 %" in table


def test_metric_fallback_without_meta():
    metrics = {
        "a": {"rms_e": 1.0, "max_force": 5.0, "gain": 2.0, "ok": True},
        "b": {"rms_e": 2.0, "max_force": 4.0, "gain": 3.0, "ok": False},
    }
    rows = {r.name: r for r in metric_rows(metrics, {}, ["a", "b"])}
    assert rows["rms_e"].best == {"a"} and rows["max_force"].best == {"b"}
    assert rows["gain"].best == set() and rows["ok"].best == set()
    meta = {"gain": {"better": "higher", "unit": "1", "label": "Gain"}}
    rows = {r.name: r for r in metric_rows(metrics, meta, ["a", "b"])}
    assert rows["gain"].best == {"b"} and rows["gain"].label == "Gain"
    assert metric_rows(metrics, {}, ["a", "b"], partial={"a"})[0].best == set()  # one left


# -- failure --------------------------------------------------------------------------------


def test_failed_run_banner_at_top(failed_report):
    html = failed_report.read_text(encoding="utf-8")
    body = html[html.index("<body>") :]
    banner = body.index('class="banner bad"')
    assert banner < body.index('id="variants"')  # at the top, before everything else
    text = body[banner : body.index("</div>", banner)]
    assert "Run failed" in text and "unstable_gain" in text
    assert "31.2 s of 40 s" in text and "ctrl.tau[2]: NaN output at t = 31.2 s" in text
    summary = read_summary(failed_report)
    assert summary["status"] == "failed" and summary["level"] == "bad"
    # what was recorded is still drawn, with where it stopped
    figs = _figures(html)
    assert any(t["name"] == "unstable_gain" for f in figs for t in f["data"])
    assert any("unstable_gain stopped" in a["text"] for f in figs for a in f["layout"]["annotations"])
    # the failed variant is shown but never marked better
    assert "partial</span></th>" in html


def test_variant_without_signals_and_no_metrics(tmp_path):
    root = write_results(tmp_path / "r", step=0.05, metrics=False)
    broken = root / "crashed"
    broken.mkdir()
    (broken / "run.json").write_text(
        json.dumps(
            {
                "scenario": {"name": "door_opening_synthetic"},
                "variant": "crashed",
                "time": {"start": 0.0, "stop": 40.0, "step": 0.05},
                "status": "failed",
                "stop_reason": "plant: fmi2Instantiate failed",
                "stopped_at": None,
            }
        )
    )
    html = write_report(root).read_text(encoding="utf-8")
    assert "Run failed" in html and "fmi2Instantiate failed" in html
    assert "signals.csv is missing" in html
    assert "metrics.json is missing" in html


def test_not_a_results_folder(tmp_path):
    with pytest.raises(CosimError):
        write_report(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(CosimError):
        write_report(tmp_path / "empty")


# -- plots from specs -----------------------------------------------------------------------


def test_default_plots_one_per_port(small_results):
    results = load_results(small_results)
    specs = plot_specs(results)
    groups = group_ports(results.names)
    assert [s["title"] for s in specs] == list(groups)
    assert groups["plant.q"] == [f"plant.q[{i}]" for i in range(1, 6)]
    html = build_report(results)
    assert len(_figures(html)) >= len(groups)


def test_non_door_run_has_no_paper_figures(tmp_path):
    folder = tmp_path / "r" / "base"
    folder.mkdir(parents=True)
    t = np.linspace(0, 1, 101)
    rows = np.column_stack([t, np.sin(t), np.cos(t)])
    np.savetxt(folder / "signals.csv", rows, delimiter=",", header="time,osc.x,osc.v", comments="")
    (folder / "run.json").write_text(
        json.dumps(
            {
                "scenario": {"name": "oscillator", "description": "d"},
                "variant": "base",
                "time": {"start": 0, "stop": 1.0, "step": 0.01},
                "status": "completed",
                "stop_reason": "reached stop time",
                "stopped_at": 1.0,
                "steps": 100,
            }
        )
    )
    results = load_results(tmp_path / "r")
    assert paper_figures(results, variant_colours(results)) == []
    html = write_report(tmp_path / "r").read_text(encoding="utf-8")
    assert 'id="figures"' not in html and len(_figures(html)) == 2


def test_match_signals():
    names = ["plant.q[1]", "plant.q[2]", "plant.q[10]", "plant.qd[1]", "door.angle"]
    assert match_signals("plant.q[1]", names) == ["plant.q[1]"]
    assert match_signals("plant.q[*]", names) == ["plant.q[1]", "plant.q[2]", "plant.q[10]"]
    assert match_signals("plant.q", names) == ["plant.q[1]", "plant.q[2]", "plant.q[10]"]
    assert match_signals("door.*", names) == ["door.angle"]
    assert match_signals("plant.q[3]", names) == []


def test_reference_count_mismatch_is_noted(small_results):
    results = load_results(small_results)
    spec = {"title": "bad", "signals": ["plant.q[*]"], "reference": ["planner.x_d[*]"]}
    block = spec_figure(results, variant_colours(results), spec)
    assert any("references not drawn" in n for n in block.notes)
    assert not any(t["name"] == "reference" for t in block.figure["data"])


# -- decimation -----------------------------------------------------------------------------


def test_decimation_keeps_extremes_and_ends():
    t = np.linspace(0, 40, 40001)
    y = np.sin(t)
    y[12345] = 50.0  # a one-sample spike
    y[30000] = -50.0
    keep = keep_indices([y], 2000)
    assert keep.size <= 2002 and keep[0] == 0 and keep[-1] == 40000
    assert 12345 in keep and 30000 in keep
    assert np.all(np.diff(keep) > 0)
    assert keep_indices([y[:1500]], 2000) is None


def test_decimation_keeps_gaps():
    y = np.arange(10000.0)
    y[5000:5100] = np.nan
    keep = keep_indices([y], 500)
    assert np.isnan(y[keep]).any()


def test_pack_figure_uses_typed_arrays():
    fig = {"data": [{"x": np.linspace(0, 1, 5000), "y": np.linspace(0, 1, 5000) ** 2}]}
    pack_figure(fig, 1000)
    trace = fig["data"][0]
    assert trace["x"]["dtype"] == "f4" and trace["y"]["dtype"] == "f4"
    assert len(trace["y"]["bdata"]) * 3 // 4 // 4 <= 1002


# -- index ----------------------------------------------------------------------------------


def test_index_lists_reports_newest_first(tmp_path, small_results, failed_report):
    reports = tmp_path / "reports"
    old = reports / "paper_numerical"
    shutil.copytree(small_results, old)
    write_report(old)
    older = reports / "door_opening"  # a report whose results were not kept, from 2000
    older.mkdir(parents=True)
    html = re.sub(
        r'"generated":"[^"]+"',
        '"generated":"2000-01-01T00:00:00+00:00"',
        failed_report.read_text(encoding="utf-8"),
        count=1,
    )
    (older / "report.html").write_text(html, encoding="utf-8")
    text = write_index(reports).read_text(encoding="utf-8")
    assert text.index('href="paper_numerical/report.html"') < text.index('href="door_opening/report.html"')
    assert "RMS end-effector error" in text and "[m]" in text
    assert 'class="num best"' in text and 'data-level="bad"' in text and "failed" in text
    for pattern in ONLINE:
        assert not re.search(pattern, text, re.I)


def test_index_of_empty_folder(tmp_path):
    assert "No reports yet" in write_index(tmp_path / "reports").read_text(encoding="utf-8")


def test_single_variant_partial(tmp_path):
    root = tmp_path / "r"
    write_variant(root, "base", stop=10.0, step=0.01, fail_at=4.0)
    html = write_report(root).read_text(encoding="utf-8")
    assert "Run failed" in html and "4 s of 10 s" in html


def test_xy_paths_keep_equal_axes_unless_one_extent_dwarfs_the_other():
    import numpy as np

    from cosim.report.figures import _comparable_extents

    t = np.linspace(0, 1, 50)
    circle = [(None, np.cos(t), np.sin(t))]
    sliver = [(None, 0.03 * t, 2e-6 * np.sin(t))]  # 3 cm long, um wide
    assert _comparable_extents(circle)
    assert not _comparable_extents(sliver)


@pytest.mark.parametrize(
    "hook, why",
    [
        ("no_such_module.figures:draw", "cannot import module 'no_such_module.figures'"),
        ("cosim.report.figures:with_unit", "TypeError"),  # loads, but fails when called
    ],
)
def test_a_failing_figures_hook_is_a_note_not_a_crash(tmp_path, hook, why):
    root = tmp_path / "r"
    write_variant(root, "base", stop=2.0, step=0.02, plots=[])
    run = json.loads((root / "base" / "run.json").read_text())
    run["report"]["figures"] = hook
    (root / "base" / "run.json").write_text(json.dumps(run))
    html = write_report(root).read_text(encoding="utf-8")
    assert f"report figures {hook} failed: " in html and why in html
    assert 'id="figures"' not in html and len(_figures(html)) > 0  # the signals still drawn


def test_the_figures_hook_heads_its_section(full_report):
    html = full_report.read_text(encoding="utf-8")
    assert '<section id="figures"><h2>Paper figures (door opening, Figs 4–8)</h2>' in html
    assert '<a href="#figures">paper figures</a>' in html


def test_phase_and_event_labels_take_separate_rows_when_they_would_overlap(tmp_path):
    from cosim.report.figures import CHAR_PX, time_labels

    root = tmp_path / "r"
    write_variant(root, "base", stop=40.0, step=0.1, plots=[])
    run = json.loads((root / "base" / "run.json").read_text())
    run["phases"] = [
        {"name": "approach", "start": 0, "stop": 8},
        {"name": "grasp", "start": 8, "stop": 8.2},
        {"name": "release", "start": 8.2, "stop": 8.5},
        {"name": "pull", "start": 8.5, "stop": 40},
    ]
    run["events"] = [{"at": 8.1, "set": {"plant.k": 2}}]
    (root / "base" / "run.json").write_text(json.dumps(run))
    labels = time_labels(load_results(root))
    rows = {lb["text"].split(" ")[-1]: lb["row"] for lb in labels}
    assert rows["approach"] == 0 and rows["pull"] == 0
    assert len({rows["grasp"], rows["release"], rows["2"]}) == 3  # three labels at ~8 s
    assert all(lb["hover"] for lb in labels) and CHAR_PX > 0
