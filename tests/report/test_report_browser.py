"""The report in a real browser: headless Chromium (Debian's package) driven by playwright.

Checks that the page loads with no console errors and no network request, that every plot is
drawn, that hovering shows values; saves screenshots (pytest's tmp dir, and
``$COSIM_SCREENSHOT_DIR`` when set, e.g. ``reports/screenshots`` on CI).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from cosim.report import write_index, write_report

CHROMIUM = Path("/usr/bin/chromium")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="needs Debian's chromium at /usr/bin/chromium (apt-get install chromium; .ci/run installs it)",
)


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory):
    sync_api = pytest.importorskip("playwright.sync_api")
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_api.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": 1400, "height": 900},
        )
        try:
            yield context
        finally:
            context.close()


def _open(context, path: Path):
    """Open a local page; collect console errors, page errors and any non-local request."""
    page = context.new_page()
    problems: list[str] = []
    page.on(
        "console",
        lambda m: problems.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning") else None,
    )
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))

    def route(r):
        if r.request.url.startswith(("file:", "data:", "blob:", "about:")):
            r.continue_()
        else:
            problems.append(f"network request: {r.request.url}")
            r.abort()

    page.route("**/*", route)
    page.goto(path.as_uri())
    return page, problems


def _save(page, tmp_path: Path, name: str, **kw) -> Path:
    """Screenshot a page (or a locator) into tmp_path and $COSIM_SCREENSHOT_DIR."""
    shot = tmp_path / name
    page.screenshot(path=str(shot), **kw)
    extra = os.environ.get("COSIM_SCREENSHOT_DIR")
    if extra:
        Path(extra).mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, Path(extra) / name)
    return shot


def test_report_draws_every_plot(browser_page, failed_results, tmp_path):
    report = write_report(failed_results)
    page, problems = _open(browser_page, report)
    page.wait_for_function("window.cosimReportReady === true", timeout=120_000)
    expected = page.evaluate("document.querySelectorAll('div.plot').length")
    drawn = page.evaluate("""Array.from(document.querySelectorAll('div.plot')).filter(
        d => d.classList.contains('js-plotly-plot') && d.querySelector('svg.main-svg')
             && d.querySelectorAll('.scatterlayer .trace').length > 0).length""")
    assert expected >= 10  # the paper figures and the scenario plots they do not repeat
    assert drawn == expected
    assert page.get_attribute("body", "data-plots-drawn") == str(expected)
    assert page.locator("#status.banner.bad").is_visible()  # the failed run says so at the top

    # interactive: hovering over a time plot shows values
    drag = page.locator("#fig5b .plot .nsewdrag").first
    drag.scroll_into_view_if_needed()
    box = drag.bounding_box()
    page.mouse.move(box["x"] + 5, box["y"] + 5)
    page.mouse.move(box["x"] + box["width"] * 0.4, box["y"] + box["height"] * 0.5, steps=5)
    page.wait_for_timeout(300)
    assert page.locator("#fig5b .hoverlayer .hovertext, #fig5b .hoverlayer .legend").count() > 0
    _save(page, tmp_path, "report_hover.png")

    page.evaluate("window.scrollTo(0, 0)")
    top = _save(page, tmp_path, "report_top.png")
    fig = tmp_path / "report_fig8c.png"
    _save(page.locator("#fig8c"), tmp_path, fig.name)
    full = _save(page, tmp_path, "report_full.png", full_page=True)
    assert top.stat().st_size > 10_000 and full.stat().st_size > top.stat().st_size
    assert problems == []
    page.close()


def test_index_opens(browser_page, failed_results, tmp_path):
    reports = tmp_path / "reports"
    shutil.copytree(failed_results, reports / "door_opening")
    write_report(reports / "door_opening")
    index = write_index(reports)
    page, problems = _open(browser_page, index)
    page.wait_for_load_state("load")
    assert page.locator('a[href="door_opening/report.html"]').count() >= 1
    _save(page, tmp_path, "index.png", full_page=True)
    page.click('a[href="door_opening/report.html"] >> nth=0')
    page.wait_for_function("window.cosimReportReady === true", timeout=120_000)
    assert problems == []
    page.close()


# -- figure fixes (#16), asserted through plotly's layout and the drawn DOM -----------------


@pytest.fixture(scope="module")
def door_page(browser_page, tmp_path_factory):
    """A door-like report (two variants, 40 s at 10 ms, the scenario's plots and the paper
    figures), drawn once for the figure checks."""
    from _synthetic import write_results

    root = write_results(tmp_path_factory.mktemp("door_small") / "door", step=0.01)
    page, problems = _open(browser_page, write_report(root))
    page.wait_for_function("window.cosimReportReady === true", timeout=180_000)
    yield page, problems, tmp_path_factory.mktemp("door_shots")
    page.close()


def _layouts(page) -> list[dict]:
    return page.evaluate("""Array.from(document.querySelectorAll('div.plot.js-plotly-plot')).map(
        d => ({id: d.id, anchor: d.closest('.figure').id, title: d.layout.title.text,
               layout: JSON.parse(JSON.stringify(d.layout)),
               traces: d.data.map(t => ({name: t.name, line: t.line || null, mode: t.mode,
                                         yaxis: t.yaxis || 'y', text: t.text || null}))}))""")


def test_no_console_errors_and_every_plot_drawn(door_page):
    page, problems, shots = door_page
    total = page.evaluate("document.querySelectorAll('div.plot').length")
    drawn = page.evaluate("""Array.from(document.querySelectorAll('div.plot')).filter(
        d => d.querySelectorAll('.scatterlayer .trace').length > 0).length""")
    assert total >= 10 and drawn == total
    assert page.evaluate("typeof Plotly") == "object"  # inflated from the page itself
    assert page.locator("#plots-unavailable").is_hidden()
    assert problems == []


def test_no_duplicate_figures(door_page):
    page, problems, shots = door_page
    titles = page.evaluate("""Array.from(document.querySelectorAll('div.plot .gtitle'))
                              .map(e => e.textContent)""")
    assert len(titles) == len(set(titles)), titles
    assert not any("End-effector path" in t or "End-effector position" in t for t in titles)
    assert "Not repeated here" in page.locator("#not-repeated").inner_text()


def test_path_plots_have_equal_scale_and_a_note_when_one_extent_is_tiny(door_page):
    page, problems, shots = door_page
    paths = [f for f in _layouts(page) if "xy" in f["title"] or "path" in f["title"]]
    assert {f["anchor"] for f in paths} >= {"fig4a", "fig5a"}
    for f in paths:
        assert f["layout"]["yaxis"]["scaleanchor"] == "x", f["title"]
        assert f["layout"]["yaxis"]["scaleratio"] == 1
    # drawn at equal scale: one metre is as many pixels across as up
    ratio = page.evaluate("""(() => { const d = document.querySelector('#fig5a .plot');
        const xa = d._fullLayout.xaxis, ya = d._fullLayout.yaxis;
        return (xa._length / (xa.range[1] - xa.range[0])) /
               (ya._length / (ya.range[1] - ya.range[0])); })()""")
    assert ratio == pytest.approx(1.0, rel=0.02)
    fig4a = next(f for f in paths if f["anchor"] == "fig4a")
    notes = [a["text"] for a in fig4a["layout"]["annotations"]]
    assert any(n.startswith("equal scale: y_b spans") and "µm" in n and "cm" in n for n in notes), notes
    assert "yaxis3" in fig4a["layout"] and any("not to scale" in n for n in notes)
    fig5a = next(f for f in paths if f["anchor"] == "fig5a")
    assert "yaxis3" not in fig5a["layout"]  # comparable extents: no detail panel
    page.locator("#fig4a").scroll_into_view_if_needed()
    _save(page.locator("#fig4a"), shots, "fig4a_path.png")
    _save(page.locator("#fig5a"), shots, "fig5a_path.png")


def _overlaps(boxes: list[dict]) -> list[tuple[str, str]]:
    bad = []
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            if (
                a["x"] < b["x"] + b["w"] - 0.5
                and b["x"] < a["x"] + a["w"] - 0.5
                and a["y"] < b["y"] + b["h"] - 0.5
                and b["y"] < a["y"] + a["h"] - 0.5
            ):
                bad.append((a["text"], b["text"]))
    return bad


LABEL_BOXES = """Array.from(document.querySelectorAll('div.plot')).map(d => ({
    id: d.closest('.figure').id || d.id,
    notes: Array.from(d.querySelectorAll('.infolayer g.annotation')).map(g => {
        const r = g.querySelector('.annotation-text').getBoundingClientRect();
        return {text: g.textContent, x: r.x, y: r.y, w: r.width, h: r.height}; }),
    marks: Array.from(d.querySelectorAll('.scatterlayer .textpoint text')).map(t => {
        const r = t.getBoundingClientRect();
        return {text: t.textContent, x: r.x, y: r.y, w: r.width, h: r.height}; })}))"""


def _check_labels(per_plot) -> int:
    checked = 0
    for plot in per_plot:
        labels = [n for n in plot["notes"] if n["w"] > 0]
        assert _overlaps(labels) == [], plot["id"]
        assert _overlaps([m for m in plot["marks"] if m["w"] > 0]) == [], plot["id"]
        checked += len(labels)
    return checked


def test_phase_labels_do_not_overlap(door_page):
    page, problems, shots = door_page
    per_plot = page.evaluate(LABEL_BOXES)
    assert _check_labels(per_plot) > 20
    # phases that start at one place on a path share one label ("rotate, clench, pull")
    fig4a = next(p for p in per_plot if p["id"] == "fig4a")
    assert any("," in m["text"] for m in fig4a["marks"]), fig4a["marks"]
    page.locator("#fig4b").scroll_into_view_if_needed()
    _save(page.locator("#fig4b"), shots, "fig4b_pose.png")
    # a laptop-sized window: the plots shrink (responsive), the labels still do not overlap
    page.set_viewport_size({"width": 1024, "height": 800})
    try:
        page.wait_for_timeout(1500)
        assert _check_labels(page.evaluate(LABEL_BOXES)) > 20
    finally:
        page.set_viewport_size({"width": 1400, "height": 900})
        page.wait_for_timeout(1000)


def test_references_are_distinguishable_from_axes(door_page):
    page, problems, shots = door_page
    for f in _layouts(page):
        refs = [t for t in f["traces"] if (t["name"] or "").startswith("reference")]
        path = f["layout"]["yaxis"].get("scaleanchor") == "x"
        for t in refs:
            if path and t["yaxis"] in ("y", "y3"):  # a path's reference: a wide grey band
                assert t["line"]["width"] >= 5 and t["line"]["color"].startswith("rgba"), f["title"]
            else:  # a time plot's: dashed, dark, and no zero line beneath it
                assert t["line"]["dash"] == "dash", (f["title"], t)
                axis = f["layout"]["yaxis" + t["yaxis"][1:]]
                assert axis.get("zeroline") is False, (f["title"], t["yaxis"])


# -- banners (#16): green only when everything completed --------------------------------------

BANNER_CASES = {
    "all_completed": ("ok", "Completed: every variant reached the stop time", {}),
    "recorded_nothing": ("warn", "Completed with warnings", {"columns": 0}),
    "metrics_hook_raised": (
        "warn",
        "Completed with warnings",
        {"metrics": {"metrics_error": "KeyError: 'osc.y'", "completed": True}},
    ),
    "failed_run": ("bad", "Run failed", {"status": "failed", "end": 0.8}),
}


@pytest.mark.parametrize("case", list(BANNER_CASES))
def test_banner(browser_page, tmp_path, case):
    from _synthetic import write_small_run

    level, head, odd = BANNER_CASES[case]
    write_small_run(tmp_path / case, "reference_run")
    write_small_run(tmp_path / case, "odd_one", **odd)
    page, problems = _open(browser_page, write_report(tmp_path / case))
    page.wait_for_function("window.cosimReportReady === true", timeout=120_000)
    banner = page.locator("#status")
    assert banner.get_attribute("data-level") == level
    assert head in banner.inner_text()
    colour = banner.evaluate("e => getComputedStyle(e).backgroundColor")
    assert (
        colour
        == {"ok": "rgb(231, 245, 233)", "warn": "rgb(255, 244, 220)", "bad": "rgb(253, 236, 234)"}[level]
    )
    metric_names = page.locator("#metrics td[title]").all_inner_texts()
    assert "metrics_error" not in metric_names
    if case == "metrics_hook_raised":
        assert (
            "metrics hook failed for odd_one: KeyError" in page.locator("#metrics .metric-error").inner_text()
        )
    if case == "recorded_nothing":
        assert "recorded nothing" in banner.inner_text()
    if case == "failed_run":
        assert "osc: fmi2DoStep returned Error" in banner.inner_text()
    assert page.evaluate("document.querySelectorAll('div.plot .scatterlayer .trace').length") > 0
    assert problems == []
    _save(page, tmp_path, f"banner_{case}.png", clip={"x": 0, "y": 0, "width": 1400, "height": 520})
    page.close()
