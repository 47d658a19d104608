"""``cosim run model.fmu [--stop T] [--step H]``: one FMU on its default experiment, like
``fmpy simulate``; ``cosim validate model.fmu``; a non-UTF-8 scenario file is a clear error."""

import types

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.api import DEFAULT_STEPS, fmu_experiment, run_fmu
from cosim.cli.commands import main
from cosim.results.store import load_run
from cosim.testing.conf import build_feedthrough_fmu


@pytest.fixture(scope="module")
def ft(tmp_path_factory):
    return build_feedthrough_fmu(2, tmp_path_factory.mktemp("ft"))


def test_run_fmu_on_its_default_experiment(ft, tmp_path, capsys):
    assert main(["run", str(ft), "--out", str(tmp_path), "--no-progress"]) == 0
    assert "completed 20 steps to t=2 s" in capsys.readouterr().out
    for f in ("scenario.yaml", "report.html", "base/signals.csv", "base/run.json"):
        assert (tmp_path / f).exists(), f
    res = load_run(tmp_path / "base")
    assert len(res.time) == 21 and res.time[-1] == pytest.approx(2.0)
    assert {"FeedThrough.y", "FeedThrough.integral", "FeedThrough.steps", "FeedThrough.stopped"} <= set(
        res.names
    )
    # the written scenario reruns as it is
    assert (
        main(
            [
                "run",
                str(tmp_path / "scenario.yaml"),
                "--out",
                str(tmp_path / "again"),
                "--no-progress",
                "--no-report",
            ]
        )
        == 0
    )


def test_stop_and_step_options(ft, tmp_path):
    assert (
        main(
            [
                "run",
                str(ft),
                "--out",
                str(tmp_path),
                "--stop",
                "0.5",
                "--step",
                "0.05",
                "--no-progress",
                "--no-report",
            ]
        )
        == 0
    )
    res = load_run(tmp_path / "base")
    assert len(res.time) == 11 and res.time[-1] == pytest.approx(0.5)


def test_default_results_folder_is_named_after_the_model(ft, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    [run] = run_fmu(ft, stop=0.2, progress=False, report=False)
    assert (
        run.folder == tmp_path / "results" / "FeedThrough" / "base"
        or run.folder.resolve() == (tmp_path / "results" / "FeedThrough" / "base").resolve()
    )


def test_experiment_defaults():
    none = types.SimpleNamespace(defaultExperiment=None)
    assert fmu_experiment(none) == {"start": 0.0, "stop": 1.0, "step": 1.0 / DEFAULT_STEPS}
    de = types.SimpleNamespace(
        defaultExperiment=types.SimpleNamespace(startTime="1.0", stopTime="2.0", stepSize=None)
    )
    assert fmu_experiment(de) == {"start": 1.0, "stop": 2.0, "step": pytest.approx(1.0 / DEFAULT_STEPS)}
    # a step that does not divide the span is shortened to one that does
    t = fmu_experiment(none, stop=1.0, step=0.3)
    assert t["step"] == pytest.approx(0.25)


def test_msd_agrees_with_fmpy_simulate(msd2_fmu, tmp_path):
    [run] = run_fmu(msd2_fmu, out=tmp_path, progress=False, report=False)
    ref = simulate_fmu(str(msd2_fmu), output_interval=0.01, output=["x", "v", "a"])
    assert len(ref) == len(run.results.time)
    for name in ("x", "v", "a"):
        np.testing.assert_allclose(run.results[f"MassSpringDamper.{name}"], ref[name], atol=1e-12)


def test_validate_an_fmu(ft, capsys):
    assert main(["validate", str(ft)]) == 0
    assert "valid" in capsys.readouterr().out


def test_non_utf8_scenario_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "binary.yaml"
    bad.write_bytes(b"name: x\n\xff\xfe\x00garbage")
    for command in ("run", "validate"):
        assert main([command, str(bad)]) == 2
        err = capsys.readouterr().err
        assert "not UTF-8 text" in err and "Traceback" not in err


def test_a_zip_that_is_not_an_fmu(tmp_path, capsys):
    import zipfile

    z = tmp_path / "thing.fmu"
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("readme.txt", "hello")
    assert main(["run", str(z), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read the model description" in capsys.readouterr().err
