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
    assert expected >= 15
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
    page.locator("#fig8c").screenshot(path=str(fig))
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
