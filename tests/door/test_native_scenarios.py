"""The study's scenarios on the native plant: it swaps in with no connection edits, and the approach
and the grasp (the first 4.6 s of paper_numerical; the grasp closes at 4 s) go the same way on both plants, to within what the
contact model legitimately changes (a pad grasp instead of a weld, wheels instead of an ideal
no-slip base). The full 24 s two-plant study is scenarios/two_plants.yaml (results in docs/study.md)."""

from __future__ import annotations

import json
import pathlib

import yaml
from native_kit import live_fmpy_logger, native_fmus, native_unzipped  # noqa: F401  (fixtures)

from cosim.api import run_scenario

REPO = pathlib.Path(__file__).resolve().parents[2]
SCEN = REPO / "scenarios"


def _short(tmp_path, name, stop, fmu, tag):
    d = yaml.safe_load((SCEN / f"{name}.yaml").read_text())
    d["time"]["stop"] = stop
    d["components"]["plant"]["fmu"] = str(fmu)
    d["report"] = {"plots": []}
    d.pop("variants", None)
    p = tmp_path / f"{name}_{tag}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def _run(path, out):
    runs = run_scenario(path, None, out=out, progress=False, report=False)
    assert runs[-1].outcome.status == "completed", runs[-1].outcome.stop_reason
    return json.loads((pathlib.Path(out) / "metrics.json").read_text())["base"]


def test_scenarios_differ_from_paper_numerical_only_in_the_plant():
    ref = yaml.safe_load((SCEN / "paper_numerical.yaml").read_text())
    nat = yaml.safe_load((SCEN / "native_plant.yaml").read_text())
    assert nat["components"]["plant"]["fmu"] == "../fmus/DoorRobotNative.fmu"
    ref["components"]["plant"]["fmu"] = nat["components"]["plant"]["fmu"]
    assert nat["components"] == ref["components"] and nat["connections"] == ref["connections"]
    two = yaml.safe_load((SCEN / "two_plants.yaml").read_text())
    assert two["connections"] == ref["connections"]
    assert set(two["variants"]) == {
        "pinocchio_model_based",
        "pinocchio_robust_adaptive",
        "native_model_based",
        "native_robust_adaptive",
    }
    swap = yaml.safe_load((SCEN / "swap_plant_fmi3.yaml").read_text())  # same-name swaps
    assert swap["variants"]["native"]["components"] == {"plant": {"fmu": "../fmus/DoorRobotNative.fmu"}}


def test_approach_and_grasp_on_both_plants(native_fmus, door_fmus, tmp_path):
    m_nat = _run(_short(tmp_path, "paper_numerical", 4.6, native_fmus["fmi2"], "native"), tmp_path / "n")
    m_pin = _run(_short(tmp_path, "paper_numerical", 4.6, door_fmus["fmi2"], "pin"), tmp_path / "p")
    print(
        {
            k: (round(m_pin[k], 3), round(m_nat[k], 3))
            for k in ("ee_rms_settled_mm", "ee_max_settled_mm", "waist_max_deg", "base_max_mm", "force_rms_N")
        }
    )
    assert m_nat["completed"] and m_nat["grasp_held"] and m_pin["grasp_held"]
    # the tracking during the approach and the first second of the handle turn: same controller,
    # same arm, so the same few millimetres (the contact plant's fingers add 0.1 kg at the tool)
    assert m_nat["ee_max_settled_mm"] < 10.0
    assert abs(m_nat["ee_rms_settled_mm"] - m_pin["ee_rms_settled_mm"]) < 3.0
    assert m_nat["waist_max_deg"] < 1.0
    assert m_nat["base_max_mm"] < 5.0


def test_the_pads_hold_the_lever_through_the_whole_pull(native_fmus, tmp_path):
    """The full 24 s study (model-based control) on the native plant: the lever stays between the
    pads until the door is open (45 deg; before the fix it crept out of the pads at door ~34 deg,
    t = 19.3 s: pyramidal cones let the pads' soft friction creep, and half of each pad hung past
    the lever's end; docs/native_plant.md, "The lever slip")."""
    d = yaml.safe_load((SCEN / "native_plant.yaml").read_text())
    d["components"]["plant"]["fmu"] = str(native_fmus["fmi2"])
    d["report"] = {"plots": []}
    d.pop("variants", None)
    p = tmp_path / "native_full.yaml"
    p.write_text(yaml.safe_dump(d))
    m = _run(p, tmp_path / "full")
    print(
        {k: round(m[k], 3) for k in ("door_angle_final_deg", "grasp_slip_mm", "hybrid_events", "ee_rms_mm")}
    )
    assert m["completed"] and m["grasp_held"] and m["door_opened"]
    assert m["door_angle_final_deg"] > 43.0  # the planner's 45 deg
    assert m["grasp_slip_mm"] < 30.0  # the tool tip's path along the lever: ~17 mm (pads 30 mm wide)
    assert m["hybrid_events"] == 2.0  # the pads close, the latch releases; no slip, no regrasp
