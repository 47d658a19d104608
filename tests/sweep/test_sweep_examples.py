"""The example sweep files are valid against their scenarios (planned and built, not run)."""

from pathlib import Path

import pytest

from cosim.sweep.plan import make_plan
from cosim.sweep.spec import load_sweep

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"


@pytest.mark.parametrize(
    "name, runs", [("tracking_robustness", 100), ("tracking_gains", 60), ("door_robustness", 400)]
)
def test_example_sweeps_plan(name, runs):
    sweep = load_sweep(EXAMPLES / f"{name}.yaml")
    if not sweep.scenario_path.exists():
        pytest.skip(f"{sweep.scenario_path} not present")
    if name.startswith("door") and not (sweep.scenario_path.parents[1] / "fmus" / "DoorRobot.fmu").exists():
        pytest.skip("door FMUs not built (cosim build-fmus)")
    plan = make_plan(sweep)
    assert len(plan.runs) == runs
