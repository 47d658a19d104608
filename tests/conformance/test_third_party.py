"""Third-party FMUs: the example FMUs in the ``crane-fmu`` wheel (DNV; pythonfmu-built,
FMI 2.0 Co-Simulation, their Python code in resources/). What works here and what does not:

* HarmonicOscillator6D, DrivingForce: load, inspect, run, and agree with fmpy.simulate_fmu.
* MobileCraneStraight: its code imports matplotlib, which this environment does not have:
  instantiation fails inside the FMU; cosim refuses it with the FMU's own log line (exit 2).
* MobileCrane: instantiates, but refuses to have some of its inputs set ("Attempt to directly
  set the angle of a wire"), status Fatal; cosim ends the run as failed, without crashing.
"""

import importlib.metadata
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


def crane_fmu(name: str) -> Path:
    try:
        files = importlib.metadata.files("crane-fmu") or []
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("crane-fmu is not installed (pip install -e '.[dev]')")
    for f in files:
        if str(f).endswith(f"examples/{name}.fmu"):
            return Path(f.locate())
    pytest.skip(f"crane-fmu ships no {name}.fmu")


def fmpy_reference(fmu: Path, out: Path, **kwargs) -> np.ndarray:
    """fmpy.simulate_fmu in a child process: these FMUs ship their own (older) pythonfmu and
    component_model in resources/ and import them into the hosting Python, which would
    shadow the installed pythonfmu for every pythonfmu FMU loaded later in this process."""
    code = (
        "import sys, json, numpy as np; from fmpy import simulate_fmu; "
        "r = simulate_fmu(sys.argv[1], **json.loads(sys.argv[2])); np.save(sys.argv[3], r)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(fmu), json.dumps(kwargs), str(out)],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, proc.stderr
    return np.load(out)


def cosim_cli(*args, cwd=None):
    """In a child process: pythonfmu FMUs import their own modules into the hosting Python."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", "from cosim.cli import entry_point; entry_point()", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
        cwd=cwd,
    )


@pytest.mark.parametrize(
    "name", ["HarmonicOscillator6D", "DrivingForce", "MobileCrane", "MobileCraneStraight"]
)
def test_inspect_lists_variables(name):  # reads modelDescription.xml only: nothing is loaded
    from cosim.fmi.description import describe_fmu

    text = describe_fmu(crane_fmu(name))
    assert "FMI version:  2.0" in text and "PythonFMU" in text
    assert "inputs (" in text and "outputs (" in text


@pytest.mark.parametrize(
    "name, inputs, outputs",
    [
        ("HarmonicOscillator6D", {"f[2]": 1.0}, ["x[2]", "v[2]"]),
        ("DrivingForce", {}, ["f[0]", "f[1]", "f[2]"]),
    ],
)
def test_run_agrees_with_fmpy(name, inputs, outputs, tmp_path):
    fmu = crane_fmu(name)
    data = {
        "name": name,
        "time": {"start": 0.0, "stop": 1.0, "step": 0.01},
        "components": {"m": {"fmu": str(fmu)}},
        "events": [{"at": 0.0, "set": {f"m.{k}": v}} for k, v in inputs.items()],
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    proc = cosim_cli("run", path, "--out", tmp_path / "out", "--no-progress", "--no-report")
    assert proc.returncode == 0, proc.stderr
    from cosim.results.store import load_run

    res = load_run(tmp_path / "out" / "base")
    ref = fmpy_reference(
        fmu,
        tmp_path / "ref.npy",
        stop_time=1.0,
        step_size=0.01,
        output_interval=0.01,
        start_values=inputs,
        output=outputs,
    )
    assert len(ref) == len(res.time)
    for out in outputs:
        np.testing.assert_allclose(res[f"m.{out}"], ref[out], rtol=1e-9, atol=1e-12, err_msg=out)
    if name == "HarmonicOscillator6D":
        assert np.ptp(res["m.x[2]"]) > 0  # the force moved it: not a trivial comparison


def test_python_fmu_missing_a_host_module_is_refused(tmp_path):
    proc = cosim_cli(
        "run", crane_fmu("MobileCraneStraight"), "--out", tmp_path, "--no-progress", "--no-report"
    )
    assert proc.returncode == 2, proc.stderr
    assert "instantiating the FMU failed" in proc.stderr
    assert "No module named" in proc.stderr and "Traceback" not in proc.stderr


def test_fatal_fmu_ends_the_run_without_a_crash(tmp_path):
    proc = cosim_cli(
        "run", crane_fmu("MobileCrane"), "--stop", "0.05", "--out", tmp_path, "--no-progress", "--no-report"
    )
    assert proc.returncode in (0, 1), proc.stderr  # never a signal (was: exit 139)
    assert (tmp_path / "base" / "run.json").exists()
    if proc.returncode == 1:
        assert "Fatal" in proc.stderr
