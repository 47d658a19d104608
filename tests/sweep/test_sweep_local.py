"""Sweeps on the local process pool: rows, failures, a dying worker, resume, tables, report."""

import json
import re

import pytest

from cosim.cli.commands import main
from cosim.sweep import run_sweep

from sweep_helpers import journal_lines, small_sweep, stable, table, tracking_scenario, write


@pytest.fixture
def small(tmp_path):
    return write(tmp_path / "study", tracking_scenario(), small_sweep(samples=3))


def test_rows_tables_and_report(small, tmp_path):
    out = tmp_path / "out"
    res = run_sweep(small, out=out, workers=2, progress=False)
    assert res.ok and res.executed == 12 and res.skipped == 0
    rows = table(out)
    assert len(rows) == 12 and {r["status"] for r in rows} == {"completed"}
    assert stable(rows) == stable(res.rows)
    r = rows[0]
    assert r["variant"] == "model_based" and r["point"] == 0 and r["sample"] == 0
    assert r["components.ctrl.parameters.kd"] == 6.0 and 1.5 <= r["components.plant.parameters.m"] <= 2.5
    assert 0.9 <= r["scale(components.ctrl.parameters.m_hat)"] <= 1.1
    assert r["rms_error"] > 0 and r["wall_time_s"] > 0 and r["run_time_s"] >= r["wall_time_s"]
    assert (out / "runs.csv").read_text().splitlines()[0].startswith('"key","variant","point","sample"')
    # every run has its own results folder; its parameters were really applied
    run_json = json.loads((out / r["folder"] / "run.json").read_text())
    plant = next(c for c in run_json["components"] if c["name"] == "plant")
    assert run_json["status"] == "completed" and plant["class"] == "Plant"
    applied = json.loads((out / "runs" / r["key"] / "sweep_run.json").read_text())
    assert (
        applied["overrides"]["components"]["plant"]["parameters"]["m"] == r["components.plant.parameters.m"]
    )
    meta = json.loads((out / "metrics_meta.json").read_text())
    assert meta["rms_error"]["better"] == "lower"
    page = (out / "report.html").read_text()
    assert page.count("Plotly.newPlot(") >= 4 and page.count("<script>") == 2  # plotly.js once
    assert re.search(r"<b>\w+</b> has the lower RMS tracking error in \d+ % of 6 paired runs", page)
    assert 'href="runs/' in page and "Worst runs" in page
    assert len(list(out.glob("runs/*/report.html"))) == 1  # run_reports: 1


def test_same_rows_with_one_worker_and_rerun_resumes(small, tmp_path):
    a = run_sweep(small, out=tmp_path / "a", workers=2, progress=False)
    b = run_sweep(small, out=tmp_path / "b", workers=1, progress=False)
    assert stable(a.rows) == stable(b.rows)
    # rerun into the same folder: nothing runs again, the journal does not grow
    again = run_sweep(small, out=tmp_path / "a", workers=2, progress=False, report=False)
    assert again.executed == 0 and again.skipped == 12 and len(journal_lines(tmp_path / "a")) == 12
    assert stable(again.rows) == stable(a.rows)
    # an interrupted sweep: the last rows never made it, the last line is torn
    path = tmp_path / "a" / "journal.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:8]) + lines[8][:20])
    resumed = run_sweep(small, out=tmp_path / "a", workers=2, progress=False, report=False)
    assert resumed.executed == 4 and resumed.skipped == 8
    assert stable(resumed.rows) == stable(a.rows)
    # a grown sweep runs only the new runs
    grown = small.parent / "grown.yaml"
    grown.write_text(small.read_text().replace("samples: 3", "samples: 4"))
    more = run_sweep(grown, out=tmp_path / "a", workers=2, progress=False, report=False)
    assert more.executed == 4 and more.skipped == 12 and len(more.rows) == 16


def test_failures_are_rows_with_reasons_and_the_sweep_goes_on(tmp_path, msd2_fmu, capsys):
    scenario = {
        "name": "msd",
        "time": {"start": 0.0, "stop": 1.0, "step": 0.01},
        "components": {"m1": {"fmu": "fmus/MassSpringDamper.fmu", "parameters": {"k": 4.0, "x0": 1.0}}},
    }
    sweep = {
        "name": "faults",
        "scenario": "scenario.yaml",
        "grid": {
            "components.m1.parameters.fail_at": [0.3, 100.0],
            "components.m1.parameters.nan_at": [0.5, 100.0],
        },
    }
    path = write(tmp_path / "msd", scenario, sweep, {"MassSpringDamper.fmu": msd2_fmu})
    out = tmp_path / "out"
    code = main(["sweep", str(path), "--out", str(out), "--workers", "2", "--no-progress"])
    assert code == 1
    text = capsys.readouterr()
    assert "4 runs: 1 completed, 3 failed" in text.out and "fmi2DoStep returned Error" in text.err
    rows = {
        (r["components.m1.parameters.fail_at"], r["components.m1.parameters.nan_at"]): r for r in table(out)
    }
    assert rows[(100.0, 100.0)]["status"] == "completed" and rows[(100.0, 100.0)]["steps"] == 100
    assert rows[(0.3, 100.0)]["status"] == "failed" and "fmi2DoStep" in rows[(0.3, 100.0)]["stop_reason"]
    assert rows[(0.3, 100.0)]["steps"] == 29  # doStep from t=0.29 failed
    assert rows[(100.0, 0.5)]["status"] == "failed" and "nan" in rows[(100.0, 0.5)]["stop_reason"].lower()
    # the failed run's data up to the failure is in its folder
    assert (out / rows[(0.3, 100.0)]["folder"] / "signals.csv").exists()
    page = (out / "report.html").read_text()
    assert "Failures by reason" in page and "fmi2DoStep" in page
    # failed runs are finished: a rerun skips them, unless asked to retry them
    assert run_sweep(path, out=out, workers=1, progress=False, report=False).executed == 0
    assert run_sweep(path, out=out, workers=1, progress=False, report=False, retry_failed=True).executed == 3


def test_python_exception_and_bad_later_grid_point_are_failed_rows(tmp_path):
    sweep = small_sweep(
        samples=1,
        variants=["model_based"],
        monte_carlo=None,
        grid={
            "components.plant.parameters.m": [2.0, 0.0],
            "components.ref.python": ["cosim.sweep.demo:Reference", "cosim.sweep.demo:NoSuchBlock"],
        },
    )
    path = write(tmp_path / "s", tracking_scenario(), sweep)
    res = run_sweep(path, out=tmp_path / "out", workers=2, progress=False, report=True)
    reasons = {
        (r["components.plant.parameters.m"], r["components.ref.python"].rpartition(":")[2]): (
            r["status"],
            r["stop_reason"],
        )
        for r in res.rows
    }
    assert reasons[(2.0, "Reference")][0] == "completed"
    status, why = reasons[(0.0, "Reference")]
    assert status == "failed" and "mass must be positive" in why and "plant" in why
    status, why = reasons[(2.0, "NoSuchBlock")]
    assert status == "failed" and "ScenarioError" in why and "NoSuchBlock" in why
    assert res.counts == {"completed": 1, "failed": 3, "error": 0, "interrupted": 0, "missing": 0}


def test_killed_worker_loses_nothing(tmp_path):
    """A worker process killed mid-run (SIGKILL, as a crashing FMU would): its runs are retried."""
    marker = tmp_path / "killed-once"
    scenario = tracking_scenario(killer={"mode": "once", "marker": str(marker)})
    path = write(tmp_path / "k", scenario, small_sweep(samples=3))
    res = run_sweep(path, out=tmp_path / "out", workers=2, progress=False, report=False)
    assert marker.exists()  # a worker really died
    rows = table(tmp_path / "out")
    assert len(rows) == 12 and {r["status"] for r in rows} == {"completed"}
    assert max(r["attempts"] for r in rows) == 2
    assert len(journal_lines(tmp_path / "out")) == 12
    # same results as a sweep where nothing died
    ref = run_sweep(
        write(
            tmp_path / "ref",
            tracking_scenario(killer={"mode": "never", "marker": ""}),
            small_sweep(samples=3),
        ),
        out=tmp_path / "ref_out",
        workers=2,
        progress=False,
        report=False,
    )
    pick = lambda rows: sorted((r["variant"], r["point"], r["sample"], r["rms_error"]) for r in rows)
    assert pick(res.rows) == pick(ref.rows)


def test_run_that_always_kills_its_worker_is_an_error_row(tmp_path):
    sweep = small_sweep(
        samples=1,
        variants=["model_based"],
        retries=1,
        grid={
            "components.killer.parameters.mode": ["never", "always"],
            "components.killer.parameters.at": [0.05, 0.06],
        },
    )
    scenario = tracking_scenario(killer={"mode": "never", "marker": ""})
    path = write(tmp_path / "k", scenario, sweep)
    res = run_sweep(path, out=tmp_path / "out", workers=2, progress=False, report=True)
    for r in res.rows:
        if r["components.killer.parameters.mode"] == "never":
            assert r["status"] == "completed" and r["attempts"] <= 2
        else:
            assert r["status"] == "error" and "died 2 times" in r["stop_reason"]
    assert not res.ok and res.counts["error"] == 2 and res.counts["completed"] == 2
    assert "its worker process died" in (tmp_path / "out" / "report.html").read_text()
    # "error" rows are not final: a rerun tries them again
    again = run_sweep(path, out=tmp_path / "out", workers=1, progress=False, report=False)
    assert again.executed == 2
