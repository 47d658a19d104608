"""``metrics:`` and ``report: figures:`` hooks named ``file.py:function`` (like ``python:`` blocks),
checked (import and signature) before anything runs: by ``cosim run`` and by a sweep before its
first run."""

from __future__ import annotations

import pytest
import yaml

from cosim.api import run_scenario
from cosim.errors import ScenarioError
from cosim.report import hook_figures
from cosim.results.store import load_results
from cosim.sweep.run import run_sweep

from sweep_helpers import small_sweep, tracking_scenario, write

HOOKS = """
from cosim.report.figures import FigureBlock


def metrics(results, scenario):
    return {"final_x": float(results["plant.x"][-1])}


metrics.meta = {"final_x": {"unit": "m", "better": "lower"}}


def figures(results, colours):
    return [FigureBlock("From a file", {"data": [], "layout": {}})]


def one_argument(results):
    return {}
"""


def _scenario(folder, **extra):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tank_hooks.py").write_text(HOOKS)
    data = tracking_scenario(stop=0.2)
    data.pop("variants")
    data.update(extra)
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_file_py_hooks_for_metrics_and_report_figures(tmp_path):
    path = _scenario(
        tmp_path / "sc", metrics="tank_hooks.py:metrics", report={"figures": "tank_hooks.py:figures"}
    )
    [run] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert "final_x" in run.metrics and "metrics_error" not in run.metrics
    results = load_results(tmp_path / "out")
    title, blocks = hook_figures(results, {})
    assert [b.title for b in blocks] == ["From a file"] and not results.problems


@pytest.mark.parametrize(
    "spec, says",
    [
        ("tank_hooks.py:one_argument", "it is called as one_argument(results, scenario)"),
        ("tank_hooks.py:nope", "has no function 'nope'; functions there: metrics, figures, one_argument"),
        ("missing.py:metrics", "Python file not found"),
        ("no_such_module:metrics", "cannot import module 'no_such_module'"),
    ],
)
def test_a_broken_metrics_hook_is_refused_before_the_run(tmp_path, spec, says):
    path = _scenario(tmp_path / "sc", metrics=spec)
    with pytest.raises(ScenarioError, match="metrics") as exc:
        run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert says in str(exc.value)
    assert not (tmp_path / "out").exists()


def test_a_broken_figures_hook_is_refused_before_the_run(tmp_path):
    path = _scenario(tmp_path / "sc", report={"figures": "tank_hooks.py:metrics_"})
    with pytest.raises(ScenarioError, match="report figures tank_hooks.py:metrics_"):
        run_scenario(path, out=tmp_path / "out", progress=False, report=False)


@pytest.mark.parametrize("hook", ["metrics", "figures"])
def test_a_sweep_checks_every_hook_before_its_first_run(tmp_path, hook):
    scenario = tracking_scenario(stop=0.2)
    if hook == "metrics":
        scenario["variants"]["robust_adaptive"]["metrics"] = "tank_hooks.py:one_argument"
    else:
        scenario["report"] = {"figures": "tank_hooks.py:one_argument"}
    path = write(tmp_path / "sw", scenario, small_sweep(samples=2))
    (tmp_path / "sw" / "tank_hooks.py").write_text(HOOKS)
    with pytest.raises(ScenarioError, match="one_argument") as exc:
        run_sweep(path, out=tmp_path / "out", workers=1, progress=False)
    assert "sweep sweep.yaml" in str(exc.value)
    assert not (tmp_path / "out" / "runs").exists()
