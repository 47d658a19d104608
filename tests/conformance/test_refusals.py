"""Clear refusals, exit 2, no traceback: no binary for this platform (naming the platforms it
has), C sources only, Scheduled Execution only, Model Exchange only, no interface, and a
Python-hosted FMU whose instantiation fails (showing the FMU's own log lines)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from cosim.cli.commands import main
from cosim.testing.conf import MISSING_MODULE, build_broken_python_fmu, build_refused_fmu

ROOT = Path(__file__).resolve().parents[2]

EXPECTED = {
    "ScheduledOnly": "implements only Scheduled Execution",
    "NoInterface": "declares no interface at all",
    "Fmi1": "is an FMI 1.0 FMU; cosim supports FMI 2.0 and 3.0",
    "OtherPlatforms": "cannot run on this machine (linux64): it has binaries for darwin64, win64 only",
    "OtherPlatforms3": "(x86_64-linux): it has binaries for aarch64-darwin, x86_64-windows only",
    "SourcesOnly": "ships C sources (sources/), but cosim does not compile FMUs",
    "WrongBinaryName": "holds SomethingElse.so but not WrongBinaryName.so (the modelIdentifier)",
}


@pytest.fixture(scope="module")
def refused_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("refused")
    for kind in EXPECTED:
        build_refused_fmu(kind, out)
    return out


@pytest.mark.parametrize("kind", list(EXPECTED))
@pytest.mark.parametrize("command", ["validate", "run"])
def test_refused_fmu(kind, command, refused_dir, tmp_path, capsys):
    fmu = refused_dir / f"{kind}.fmu"
    args = [command, str(fmu)] + (["--out", str(tmp_path), "--no-progress"] if command == "run" else [])
    assert main(args) == 2
    err = capsys.readouterr().err
    assert EXPECTED[kind] in err and "Traceback" not in err


@pytest.mark.parametrize("kind", [k for k in EXPECTED if k != "Fmi1"])
def test_inspect_describes_a_refused_fmu_and_says_why(kind, refused_dir, capsys):
    assert main(["inspect", str(refused_dir / f"{kind}.fmu")]) == 0
    out = capsys.readouterr().out
    assert f"model:        {kind}" in out and "runs here:    no: " in out and EXPECTED[kind] in out


def test_refused_fmu_in_a_scenario_names_the_component(refused_dir, tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "s",
                "time": {"stop": 1, "step": 0.1},
                "components": {"plant": {"fmu": str(refused_dir / "OtherPlatforms.fmu")}},
            }
        )
    )
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "components.plant" in err and "darwin64, win64" in err


@pytest.mark.parametrize("fmi_version", [2, 3], ids=["pythonfmu", "pythonfmu3"])
def test_python_hosted_fmu_whose_instantiation_fails(fmi_version, tmp_path_factory, tmp_path):
    """Run in a child process: it must end with exit 2 and the FMU's own log (the missing
    module), not a segfault (exit 139) or a traceback."""
    fmu = build_broken_python_fmu(tmp_path_factory.mktemp("broken"), fmi_version)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "from cosim.cli import entry_point; entry_point()",
            "run",
            str(fmu),
            "--out",
            str(tmp_path),
            "--no-progress",
            "--no-report",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert f"No module named '{MISSING_MODULE}'" in proc.stderr
    assert "instantiating the FMU failed" in proc.stderr and "Traceback" not in proc.stderr
    assert (tmp_path / "base" / "run.json").exists()


@pytest.mark.parametrize(
    "interface, expected",
    [
        ("model-exchange", "has no Model Exchange interface (interface: model-exchange was asked for)"),
        ("scheduled-execution", "interface 'scheduled-execution': use 'co-simulation' or 'model-exchange'"),
        ("co-simulator", "interface"),
    ],
)
def test_scenario_asking_for_an_interface_the_fmu_does_not_have(
    msd2_fmu, interface, expected, tmp_path, capsys
):
    path = tmp_path / "s.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "s",
                "time": {"stop": 1, "step": 0.1},
                "components": {"m": {"fmu": str(msd2_fmu), "interface": interface}},
            }
        )
    )
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err


def test_interface_co_simulation_is_accepted(msd2_fmu, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "s",
                "time": {"stop": 1, "step": 0.1},
                "components": {"m": {"fmu": str(msd2_fmu), "interface": "co-simulation"}},
            }
        )
    )
    assert main(["validate", str(path)]) == 0
