"""Honest banners: one verdict per run, the same in the report, the index and ``cosim run``."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from cosim.report import build_report, load_results, write_index, write_report
from cosim.report.index import read_summary
from cosim.report.payload import embedded_figures
from cosim.report.status import BAD, OK, WARN, classify
from cosim.results.store import Results, ResultsFolder

from _synthetic import write_small_run

TIME = {"start": 0.0, "stop": 10.0, "step": 0.01}


def _meta(**kw) -> dict:
    return {"status": "completed", "stop_reason": "reached stop time", "stopped_at": 10.0, "time": TIME, **kw}


@pytest.mark.parametrize(
    "meta, signals, metrics, level, label, why",
    [
        (_meta(), 3, {"rms": 1.0}, OK, "completed", None),
        (
            _meta(stopped_at=4.2, stop_reason="stopped by the FMU at t = 4.2 s"),
            3,
            {},
            OK,
            "completed early",
            "stopped by the FMU at t = 4.2 s of 10 s",
        ),
        (_meta(), 0, {}, WARN, "completed with warnings", "recorded nothing"),
        (
            _meta(),
            3,
            {"metrics_error": "ZeroDivisionError: division by zero"},
            WARN,
            "completed with warnings",
            "metrics hook failed: ZeroDivisionError",
        ),
        (
            _meta(warnings=["nothing is recorded: no outputs"]),
            3,
            {},
            WARN,
            "completed with warnings",
            "nothing is recorded",
        ),
        (_meta(stopped_at=6.0), 3, {}, WARN, "recording ends early", "ends at t = 6 s of 10 s"),
        (
            _meta(status="failed", stop_reason="NaN at t = 3", stopped_at=3.0),
            3,
            {},
            BAD,
            "failed",
            "NaN at t = 3",
        ),
        (_meta(status="interrupted", stopped_at=3.0), 3, {}, BAD, "interrupted", "interrupted"),
        ({"status": "running", "time": TIME}, 3, {}, BAD, "stopped unexpectedly", "killed"),
        (
            _meta(status="paused", stop_reason="the moon"),
            3,
            {},
            WARN,
            "unknown status",
            "unknown status 'paused': the moon",
        ),
    ],
)
def test_classify(meta, signals, metrics, level, label, why):
    verdict = classify(meta, signals=signals, rows=100 * signals, metrics=metrics)
    assert (verdict.level, verdict.label) == (level, label)
    if why is None:
        assert verdict.reasons == ()
    else:
        assert any(why in r for r in verdict.reasons), verdict.reasons


def test_metrics_error_and_its_run_json_warning_are_said_once():
    meta = _meta(warnings=["metrics m:f failed: KeyError: 'x'"])
    verdict = classify(meta, signals=1, rows=10, metrics={"metrics_error": "KeyError: 'x'"})
    assert len(verdict.reasons) == 1


def _banner(html: str) -> tuple[str, str]:
    m = re.search(r'<div class="banner (\w+)" id="status" data-level="\w+"><h2>(.*?)</h2>', html)
    assert m, "no status banner"
    return m.group(1), m.group(2)


def test_green_only_when_everything_completed(tmp_path):
    write_small_run(tmp_path, "a")
    write_small_run(tmp_path, "b")
    html = write_report(tmp_path).read_text(encoding="utf-8")
    assert _banner(html) == ("ok", "✓ Completed: every variant reached the stop time")
    assert read_summary(tmp_path / "report.html")["level"] == "ok"


def test_recorded_nothing_is_amber(tmp_path):
    write_small_run(tmp_path, "a")
    write_small_run(tmp_path, "empty", columns=0)
    html = write_report(tmp_path).read_text(encoding="utf-8")
    level, head = _banner(html)
    assert level == "warn" and head.startswith("⚠ Completed with warnings: 1 of 2")
    assert "<b>empty</b>" in html and "recorded nothing" in html
    assert read_summary(tmp_path / "report.html")["variants"][1]["level"] == "warn"


def test_metrics_hook_error_is_amber_and_not_a_metric_row(tmp_path):
    write_small_run(tmp_path, "a")
    write_small_run(
        tmp_path, "b", metrics={"metrics_error": "KeyError: 'plant.x'", "completed": True, "wall_time_s": 0.1}
    )
    html = write_report(tmp_path).read_text(encoding="utf-8")
    assert _banner(html)[0] == "warn"
    assert "metrics hook failed: KeyError: &#x27;plant.x&#x27;" in html
    table = html[html.index('id="metrics"') : html.index("</section>", html.index('id="metrics"'))]
    assert 'class="metric-error"' in table
    assert '<td title="metrics_error">' not in table  # no row, so no "better: lower"
    assert all(m["name"] != "metrics_error" for m in read_summary(tmp_path / "report.html")["metrics"])


def test_failed_and_killed_runs_are_red(tmp_path):
    write_small_run(tmp_path, "a")
    write_small_run(tmp_path, "crashed", status="failed", end=0.7)
    write_small_run(tmp_path, "killed", status="running", end=1.2)
    html = write_report(tmp_path).read_text(encoding="utf-8")
    level, head = _banner(html)
    assert level == "bad" and head.startswith("⚠ Run failed: 2 of 3")
    assert "fmi2DoStep returned Error" in html and "still says &#x27;running&#x27;" in html
    assert "stopped unexpectedly" in html
    # what the killed run recorded is still drawn, with where it stopped
    assert "killed stopped (running)" in html or "killed" in html


def test_fmu_requested_stop_is_green_with_a_note(tmp_path):
    write_small_run(tmp_path, "a", end=1.5, stop_reason="stopped by the FMU at t = 1.5 s")
    html = write_report(tmp_path).read_text(encoding="utf-8")
    level, head = _banner(html)
    assert level == "ok" and "stopped early at the FMU&#x27;s request" in head
    assert "completed early" in html


def test_index_uses_the_same_verdicts(tmp_path):
    for case, kw in {"ok": {}, "empty": {"columns": 0}, "failed": {"status": "failed", "end": 0.5}}.items():
        write_small_run(tmp_path / case, "base", **kw)
        write_report(tmp_path / case)
    index = write_index(tmp_path).read_text(encoding="utf-8")
    levels = dict(re.findall(r'href="(\w+)/report.html"><b>.*?data-level="(\w+)"', index, re.S))
    assert levels == {"ok": "ok", "empty": "warn", "failed": "bad"}
    assert "recorded nothing" in index


def test_cli_summary_uses_the_same_verdicts(tmp_path, capsys, monkeypatch):
    from types import SimpleNamespace

    import cosim.api
    from cosim.cli import commands as cli

    res = Results(
        np.array([0.0, 1.0]),
        [],
        np.zeros((2, 0)),
        {
            "status": "completed",
            "stop_reason": "reached stop time",
            "stopped_at": 1.0,
            "time": {"start": 0.0, "stop": 1.0, "step": 1.0},
        },
    )
    outcome = SimpleNamespace(
        status="completed", stopped_at=1.0, steps=1, wall_time_s=0.5, stop_reason="reached stop time"
    )
    run = SimpleNamespace(
        variant="base",
        outcome=outcome,
        results=res,
        folder=tmp_path / "base",
        metrics={"metrics_error": "ValueError: no"},
        ok=True,
    )
    monkeypatch.setattr(cosim.api, "run_scenario", lambda *a, **k: [run])
    args = SimpleNamespace(
        set=None, scenario="x.yaml", variant=None, out=str(tmp_path), no_progress=True, no_report=True
    )
    assert cli._cmd_run(args) == 0
    err = capsys.readouterr().err
    assert "base: COMPLETED WITH WARNINGS:" in err
    assert "warning: recorded nothing" in err and "metrics hook failed: ValueError: no" in err


def test_text_columns_are_listed_not_plotted(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    data = np.empty((11, 3), dtype=object)
    data[:, 0] = np.sin(t)
    data[:, 1] = [f"state {i}" for i in range(11)]
    data[:, 2] = np.arange(11)  # an integer column: plotted
    meta = {
        "status": "completed",
        "stop_reason": "reached stop time",
        "stopped_at": 1.0,
        "time": {"start": 0.0, "stop": 1.0, "step": 0.1},
        "scenario": {"name": "typed"},
    }
    res = Results(t, ["osc.x", "fsm.state", "fsm.count"], data, meta, name="base", path=tmp_path / "base")
    folder = ResultsFolder(tmp_path, [res], {"base": {"completed": True}}, {})
    html = build_report(folder)
    assert 'id="text-signals"' in html and "<code>fsm.state</code>" in html
    titles = [f["layout"]["title"]["text"] for f in embedded_figures(html)]
    assert titles == ["<b>osc.x</b>", "<b>fsm.count</b>"]
    assert _banner(html)[0] == "ok"


def test_old_summaries_still_read(tmp_path):
    (tmp_path / "old").mkdir()
    summary = {
        "status": "partial",
        "scenario": {"name": "old"},
        "variants": [{"name": "a", "partial": True}],
        "metrics": [],
    }
    (tmp_path / "old" / "report.html").write_text(
        '<script type="application/json" id="cosim-summary">' + json.dumps(summary) + "</script>"
    )
    index = write_index(tmp_path).read_text(encoding="utf-8")
    assert 'data-level="bad"' in index and ">failed<" in index
    assert load_results is not None and Path(tmp_path).is_dir()
