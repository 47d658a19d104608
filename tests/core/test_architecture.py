"""The core stands alone: the door is an application on top of it (issue #9).

* running a non-door example, ``cosim --help`` and ``import cosim`` load neither the door nor its
  heavy optional dependencies (Pinocchio, pythonfmu, Dask);
* no module outside ``cosim/door/`` imports ``cosim.door`` or names its FMUs;
* ``cosim build-fmus`` finds its builders in a registry (entry points), each naming its files.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import builders

import import_graph

REPO = Path(__file__).resolve().parents[2]
HEAVY = ("pinocchio", "pin", "pythonfmu", "pythonfmu3", "dask", "distributed", "cosim.door")

PROBE = """
import json, sys
import cosim
from cosim.cli import main
try:
    main(["--help"])
except SystemExit:
    pass
code = main(["run", sys.argv[1], "--out", sys.argv[2], "--no-progress"])
after_run = sorted(sys.modules)
from cosim.fmi.description import read_description
from cosim.errors import ScenarioError
from pathlib import Path
try:   # the hint for a missing FMU loads the builders, not their dependencies
    read_description(Path("nowhere/MassSpringDamper.fmu"), "here")
except ScenarioError as exc:
    hint = str(exc)
print(json.dumps({"code": code, "hint": hint, "after_run": after_run, "after_hint": sorted(sys.modules)}))
"""


def test_core_run_loads_no_application_or_heavy_dependency(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(REPO / "examples" / "two_masses.yaml"), str(tmp_path / "out")],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    probe = json.loads(proc.stdout.strip().splitlines()[-1])
    assert probe["code"] == 0
    assert "build it with 'cosim build-fmus'" in probe["hint"]

    def heavy(modules, names=HEAVY):
        return [m for m in modules if any(m == h or m.startswith(h + ".") for h in names)]

    assert heavy(probe["after_run"]) == []
    assert heavy(probe["after_hint"], HEAVY[:-1]) == []  # the door's builder, not pin & co
    assert (tmp_path / "out" / "report.html").is_file()


def test_no_core_module_imports_or_names_the_door():
    door_names = {"DoorRobot", "cosim.door", "from .door", "from ..door"}
    offenders = []
    for path in sorted((REPO / "cosim").rglob("*.py")):
        rel = path.relative_to(REPO / "cosim")
        if rel.parts[0] == "door":
            continue
        text = path.read_text(encoding="utf-8")
        code = re.sub(r'("""|\'\'\').*?\1', "", text, flags=re.S)  # docstrings may give examples
        code = "\n".join(line.split("#", 1)[0] for line in code.splitlines())
        offenders += [f"{rel}: {name}" for name in door_names if name in code]
    assert offenders == []


def test_builders_come_from_the_registry_and_name_their_files():
    found = builders.builders()
    assert {"door", "examples"} <= set(found)
    assert found["door"].target == "cosim.door.build:build_door_fmus"
    assert set(found["door"].produces) == {
        "DoorRobot.fmu",
        "DoorRobot3.fmu",
        "ThirdPartyDoorRobot.fmu",
        "DoorRobotNative.fmu",
        "DoorRobotNative3.fmu",
    }
    assert {"MassSpringDamper.fmu", "MassSpringDamper3.fmu", "DoorRobot.fmu"} <= builders.built_file_names()


def test_a_registered_builder_runs_and_unknown_names_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(builders, "_registered", {})
    builders.register("mine", "tests.core.test_architecture:_toy_builder")
    monkeypatch.syspath_prepend(str(REPO))
    assert builders.builders()["mine"].produces == ("Toy.fmu",)
    assert "Toy.fmu" in builders.built_file_names()
    out = builders.build_fmus(tmp_path, ["mine"])
    assert out == {"mine": [tmp_path / "Toy.fmu"]} and (tmp_path / "Toy.fmu").read_text() == "toy"
    from cosim.errors import CosimError

    with pytest.raises(CosimError, match="no FMU builder named 'nope'"):
        builders.build_fmus(tmp_path, ["nope"])


def test_cli_lists_the_builders():
    proc = subprocess.run(
        [sys.executable, "-m", "cosim.cli", "build-fmus", "--list"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"^door\s+cosim\.door\.build:build_door_fmus\s+DoorRobot\.fmu", proc.stdout, re.M)
    assert re.search(r"^examples\s.*MassSpringDamper3\.fmu", proc.stdout, re.M)


@builders.produces("Toy.fmu")
def _toy_builder(out_dir, force: bool = False) -> list[Path]:
    path = Path(out_dir) / "Toy.fmu"
    path.write_text("toy")
    return [path]


def test_one_results_type_for_a_run_and_one_for_a_folder(tmp_path):
    from cosim.errors import CosimError
    from cosim.results.store import Results, ResultsFolder, load_results, load_run, write_signals

    folder = tmp_path / "out" / "base"
    folder.mkdir(parents=True)
    t = np.linspace(0.0, 1.0, 11)
    write_signals(folder / "signals.csv", t, ["a.x", "a.q[1]", "a.q[2]"], np.column_stack([t, 2 * t, 3 * t]))
    (folder / "run.json").write_text(
        json.dumps(
            {
                "status": "completed",
                "time": {"start": 0, "stop": 1.0, "step": 0.1},
                "signals": {"a.q": {"unit": "rad"}},
            }
        )
    )
    run = load_run(folder)
    assert isinstance(run, Results) and run.name == "base" and not run.partial
    assert run.port("a.q").shape == (11, 2) and run.unit("a.q[2]") == "rad"
    assert run.columns["a.q[2]"].flags["C_CONTIGUOUS"]  # column views, no copies
    np.testing.assert_array_equal(run["a.x"], t)
    folder_results = load_results(tmp_path / "out")
    assert isinstance(folder_results, ResultsFolder)
    assert [type(v) for v in folder_results.variants] == [Results]
    assert folder_results.names == ["a.x", "a.q[1]", "a.q[2]"]

    (folder / "signals.csv").write_text("time,a.x\n0.0,not-a-number\n")
    with pytest.raises(CosimError, match="signals.csv could not be read"):
        load_run(folder)
    lenient = load_results(tmp_path / "out").variants[0]  # the report keeps going
    assert lenient.partial and "signals.csv could not be read" in lenient.problems[0]


# -- the layers (issue #21): no import cycle, no upward import, no cosim import inside a function --

COSIM = REPO / "cosim"


def test_no_import_cycles():
    modules, found = import_graph.edges(COSIM)
    assert import_graph.cycles(modules, found) == []


def test_each_layer_imports_only_layers_below_it():
    modules, found = import_graph.edges(COSIM)
    unplaced = sorted(m for m in modules if m != import_graph.FACADE and import_graph.layer_of(m) is None)
    assert unplaced == [], "every module belongs to a layer (tests/core/import_graph.py LAYERS)"
    assert import_graph.upward(found) == []


def test_no_function_level_imports_of_cosim_modules():
    _, found = import_graph.edges(COSIM)
    assert import_graph.function_level(found) == []


def test_the_checks_catch_a_deliberate_cycle_an_upward_and_a_lazy_import():
    planted = {
        # the execution layer reaching up into the API, and the API importing it back: a cycle
        "cosim.execution.planted": "from cosim.api import run_scenario\n",
        "cosim.api": (COSIM / "api.py").read_text(encoding="utf-8")
        + "\nfrom cosim.execution import planted\n",
        # a component importing the system builder inside a function
        "cosim.components.planted_lazy": "def f():\n    from cosim.system.build import build_system\n",
    }
    modules, found = import_graph.edges(COSIM, planted)
    assert ["cosim.api", "cosim.execution.planted"] in import_graph.cycles(modules, found)
    up = import_graph.upward(found)
    assert any(u.startswith("cosim.execution.planted:1 (execution) imports cosim.api (api)") for u in up)
    assert any(u.startswith("cosim.components.planted_lazy:2 (components) imports cosim.system") for u in up)
    assert import_graph.function_level(found) == [
        "cosim.components.planted_lazy:2 imports cosim.system.build inside a function"
    ]
