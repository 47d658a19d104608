"""The ``cosim`` command line as a user runs it (a subprocess through the supervisor): exit codes,
one-line usage errors, ``-v``/``-q`` anywhere, ``--version``, fmpy-style ``--start-values``,
``--output-variables`` and ``--output-interval`` (and ``record_interval:``), the rounding warning,
the results folder (cosim's own replaced, anything else refused without ``--force``) and the
distinct default folders of the FMI 2 and FMI 3 builds of one model."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.results.store import load_run
from cosim.testing.conf import build_feedthrough_fmu

ROOT = Path(__file__).resolve().parents[2]


def cosim(*args, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """``cosim ARGS`` in a fresh process, supervised like the console script."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    for key in ("COSIM_NO_SUPERVISE", "COSIM_SUPERVISED", "COSIM_CRUMB"):
        env.pop(key, None)
    return subprocess.run(
        [sys.executable, "-m", "cosim.cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def ft(tmp_path_factory):
    return build_feedthrough_fmu(2, tmp_path_factory.mktemp("ft"))


@pytest.fixture()
def two_components(tmp_path, msd2_fmu):
    """A scenario of one FMU and a Python gain."""
    path = tmp_path / "sc" / "feedback.yaml"
    path.parent.mkdir()
    path.write_text(
        yaml.safe_dump(
            {
                "name": "feedback",
                "time": {"start": 0.0, "stop": 1.0, "step": 0.01},
                "components": {
                    "plant": {"fmu": str(msd2_fmu)},
                    "gain": {"python": "cosim.blocks:Gain", "parameters": {"k": -0.5}},
                },
                "connections": ["plant.v -> gain.u", "gain.y -> plant.F"],
            }
        )
    )
    return path


# -- exit codes and conventions -----------------------------------------------------------------


@pytest.mark.parametrize(
    "args, says",
    [
        (["run", "{fmu}", "--bogus"], "cosim run: error: unrecognized arguments: --bogus"),
        (["run"], "cosim run: error: the following arguments are required: scenario"),
        (["run", "{fmu}", "--stop", "abc"], "invalid float value: 'abc'"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
        (["run", "{fmu}", "-v", "-q"], "give -v or -q, not both"),
    ],
)
def test_a_usage_error_is_one_line_and_exit_code_2(ft, args, says):
    proc = cosim(*[a.format(fmu=ft) for a in args])
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr  # one line, no usage block
    assert says in proc.stderr
    assert "ended abruptly" not in proc.stderr and "usage:" not in proc.stderr


def test_bad_input_is_exit_code_2_with_one_message(tmp_path):
    proc = cosim("run", tmp_path / "missing.yaml")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and "ended abruptly" not in proc.stderr


def test_version():
    proc = cosim("--version")
    assert proc.returncode == 0
    assert proc.stdout.startswith("cosim ") and "fmpy" in proc.stdout


def test_verbose_and_quiet_before_or_after_the_subcommand(ft, tmp_path):
    for i, args in enumerate(
        [["-v", "run", ft], ["run", ft, "-v"], ["run", "-vv", ft], ["-q", "run", ft], ["run", ft, "--quiet"]]
    ):
        proc = cosim(*args, "--out", tmp_path / str(i), "--no-report", "--no-progress")
        assert proc.returncode == 0, proc.stderr
        quiet = "-q" in args or "--quiet" in args
        assert ("completed" in proc.stdout) != quiet, (args, proc.stdout)
    proc = cosim("validate", ft, "-q")
    assert proc.returncode == 0, proc.stderr


def test_a_step_that_does_not_divide_the_span_is_rounded_with_a_warning(ft, tmp_path):
    proc = cosim("run", ft, "--step", "0.3333", "--stop", "1", "--out", tmp_path, "--no-report")
    assert proc.returncode == 0, proc.stderr
    assert "step 0.3333 does not divide stop - start = 1 s" in proc.stderr
    assert "using 0.25 s (4 steps)" in proc.stderr
    assert len(load_run(tmp_path / "base").time) == 5


# -- fmpy-style flags ---------------------------------------------------------------------------


def test_fmpy_style_flags_on_an_fmu(msd2_fmu, tmp_path):
    proc = cosim(
        "run",
        msd2_fmu,
        "--start-values",
        "x0",
        "0.5",
        "m",
        "2",
        "--output-variables",
        "x",
        "v*",
        "--output-interval",
        "0.05",
        "--stop",
        "1",
        "--out",
        tmp_path,
        "--no-report",
    )
    assert proc.returncode == 0, proc.stderr
    res = load_run(tmp_path / "base")
    assert res.names == ["MassSpringDamper.x", "MassSpringDamper.v"]
    assert res["MassSpringDamper.x"][0] == 0.5
    np.testing.assert_allclose(res.time, np.linspace(0, 1, 21), atol=1e-12)
    assert res.meta["time"]["step"] == 0.01  # decimated what is written, not what is computed
    # scenario.yaml reruns the same
    sc = yaml.safe_load((tmp_path / "scenario.yaml").read_text())
    assert sc["components"]["MassSpringDamper"]["parameters"] == {"x0": 0.5, "m": 2}
    assert sc["record_interval"] == 0.05


def test_start_values_output_variables_and_interval_on_a_scenario(two_components, tmp_path):
    out = tmp_path / "out"
    proc = cosim(
        "run",
        two_components,
        "--start-values",
        "gain.k",
        "-2",
        "x0",  # a bare name: the scenario's only FMU
        "0.25",
        "--output-variables",
        "plant.x",
        "gain.*",
        "--output-interval",
        "0.1",
        "--out",
        out,
        "--no-report",
    )
    assert proc.returncode == 0, proc.stderr
    res = load_run(out / "base")
    assert res.names == ["plant.x", "gain.y"]
    assert res["plant.x"][0] == 0.25
    assert len(res.time) == 11
    assert res.meta["overrides"]["components"]["gain"]["parameters"] == {"k": -2}


def test_record_interval_in_the_scenario_file(two_components, tmp_path):
    data = yaml.safe_load(two_components.read_text())
    data["record_interval"] = 0.025  # not a whole number of steps of 0.01: 2 steps, said so
    two_components.write_text(yaml.safe_dump(data))
    proc = cosim("run", two_components, "--out", tmp_path / "out", "--no-report")
    assert proc.returncode == 0, proc.stderr
    assert "record_interval 0.025 s is not a whole number of steps" in proc.stderr
    res = load_run(tmp_path / "out" / "base")
    np.testing.assert_allclose(np.diff(res.time), 0.02, atol=1e-12)
    assert res.time[-1] == 1.0


def test_flag_mistakes_are_usage_errors(two_components, tmp_path):
    for args, says in [
        (["--start-values", "x0"], "--start-values takes NAME VALUE pairs"),
        (["--start-values", "plant.nope", "1"], "no parameter or input 'nope'"),
        (["--output-variables", "zz*"], "record pattern 'zz*' matches no signal"),
        (["--output-interval", "-1"], "record_interval must be a positive number"),
    ]:
        proc = cosim("run", two_components, *args, "--out", tmp_path / "x")
        assert proc.returncode == 2, (args, proc.stderr)
        assert says in proc.stderr and "ended abruptly" not in proc.stderr
        assert not (tmp_path / "x").exists()


def test_a_start_value_of_a_scenario_with_several_fmus_names_its_component(
    two_components, msd2_fmu, tmp_path
):
    data = yaml.safe_load(two_components.read_text())
    data["components"]["other"] = {"fmu": str(msd2_fmu)}
    two_components.write_text(yaml.safe_dump(data))
    proc = cosim("run", two_components, "--start-values", "x0", "1", "--out", tmp_path / "x")
    assert proc.returncode == 2
    assert "name its component, as component.variable" in proc.stderr


# -- the results folder -------------------------------------------------------------------------


def test_a_folder_cosim_wrote_is_replaced_and_any_other_refused_without_force(ft, tmp_path):
    out = tmp_path / "out"
    assert cosim("run", ft, "--out", out, "--no-report").returncode == 0
    (out / "stale").mkdir()
    (out / "stale" / "run.json").write_text("{}")  # a variant of an earlier run
    proc = cosim("run", ft, "--out", out, "--no-report")
    assert proc.returncode == 0, proc.stderr
    assert f"replacing the results cosim wrote before in {out}" in proc.stderr
    assert not (out / "stale").exists() and (out / "base" / "run.json").exists()

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    proc = cosim("run", ft, "--out", mine, "--no-report")
    assert proc.returncode == 2
    assert "is not empty and was not written by cosim (it holds notes.txt)" in proc.stderr
    assert proc.stderr.count("\n") == 1
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    proc = cosim("run", ft, "--out", mine, "--no-report", "--force")
    assert proc.returncode == 0, proc.stderr
    assert (mine / "notes.txt").read_text() == "keep me" and (mine / "base" / "signals.csv").exists()


def test_a_variant_run_replaces_only_that_variant(two_components, tmp_path):
    data = yaml.safe_load(two_components.read_text())
    data["variants"] = {"a": {}, "b": {"components": {"gain": {"parameters": {"k": -1.0}}}}}
    two_components.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert cosim("run", two_components, "--out", out, "--no-report").returncode == 0
    before = (out / "b" / "run.json").read_text()
    proc = cosim("run", two_components, "--variant", "a", "--out", out, "--no-report")
    assert proc.returncode == 0, proc.stderr
    assert "replacing" in proc.stderr and "(a)" in proc.stderr
    assert (out / "b" / "run.json").read_text() == before


def _renamed(fmu: Path, folder: Path, model_name: str) -> Path:
    """A copy of ``fmu`` whose modelDescription.xml says ``modelName=model_name``."""
    import re

    folder.mkdir(parents=True, exist_ok=True)
    copy = folder / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(copy, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'modelName="[^"]*"', f'modelName="{model_name}"'.encode(), data)
            dst.writestr(item, data)
    return copy


def test_fmi2_and_fmi3_builds_of_one_model_get_distinct_default_folders(ft, tmp_path_factory, tmp_path):
    ft3 = _renamed(build_feedthrough_fmu(3, tmp_path_factory.mktemp("ft3")), tmp_path / "v3", "FeedThrough")
    for fmu in (ft, ft3):
        proc = cosim("run", fmu, "--no-report", cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        assert "replacing" not in proc.stderr
    assert (
        load_run(tmp_path / "results" / "FeedThrough" / "base").meta["components"][0]["fmi_version"] == "2.0"
    )
    assert (
        load_run(tmp_path / "results" / "FeedThrough_fmi3" / "base").meta["components"][0]["fmi_version"]
        == "3.0"
    )


def test_a_bad_flag_on_an_fmu_leaves_nothing_behind(ft, tmp_path):
    for args, says in [
        (["--start-values", "nope", "1"], "has no parameter or input 'nope'"),
        (["--output-variables", "nope"], "record pattern 'FeedThrough.nope' matches no signal"),
    ]:
        proc = cosim("run", ft, *args, "--out", tmp_path / "x")
        assert proc.returncode == 2, proc.stderr
        assert says in proc.stderr
        assert not (tmp_path / "x").exists()
