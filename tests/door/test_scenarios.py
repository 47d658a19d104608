"""The door-opening scenarios end to end with the plant FMUs.

Full runs here: paper_numerical (both controllers, 24 s) and door_opening (both controllers, 40 s).
Shortened copies (the approach and the grasp only, where the physics of interest happens) for the
effect switches and the FMI 3.0 swap. Thresholds come from the task: a grasp tolerance of 20 mm
and a handle that must be held at its 60 deg within a few mm mean the tool must stay within a few
mm after the initial transient; the handle spring's reaction is 16.5 N at 60 deg.
"""

import json
import math
import pathlib

import numpy as np
import pytest
import yaml

from cosim.api import run_scenario
from cosim.door import robot as R
from cosim.door.controllers import ModelBased
from cosim.door.metrics import compute
from cosim.door.nominal import NominalModel
from cosim.errors import ScenarioError
from cosim.results.store import read_signals

REPO = pathlib.Path(__file__).resolve().parents[2]
SCEN = REPO / "scenarios"


def run(path, variant, out):
    runs = run_scenario(path, variant, out=out, progress=False, report=False)
    assert runs[-1].outcome.status == "completed", runs[-1].outcome.stop_reason
    return json.loads((pathlib.Path(out) / "metrics.json").read_text())[variant]


def short_copy(tmp_path, name, stop, fmu=None, plant=None, controller=None, tag="s"):
    d = yaml.safe_load((SCEN / f"{name}.yaml").read_text())
    d["time"]["stop"] = stop
    d["components"]["plant"]["fmu"] = str(fmu or REPO / "fmus" / "DoorRobot.fmu")
    d["components"]["plant"].setdefault("parameters", {}).update(plant or {})
    d["components"]["controller"].setdefault("parameters", {}).update(controller or {})
    d["report"] = {"plots": []}
    p = tmp_path / f"{name}_{tag}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def check_task(m, contact_lo=14.5, contact_hi=18.5):
    assert m["completed"] and m["grasp_held"] and m["door_opened"], m
    assert abs(m["door_angle_final_deg"] - 45.0) < 3.0
    assert m["ee_max_settled_mm"] < 5.0
    assert m["waist_max_deg"] < 0.5
    assert m["euler_max_settled_deg"] < 3.0
    assert m["base_max_mm"] < 5.0
    assert m["force_rms_N"] < 1.0  # lambda_d = 0.5 N on the normals
    assert m["contact_force_peak_N"] < 25.0  # no crushing of the handle
    assert contact_lo < m["contact_force_mean_pull_N"] < contact_hi  # the handle-spring reaction


@pytest.mark.parametrize("variant", ["model_based", "robust_adaptive"])
def test_paper_numerical_full_run(door_fmus, tmp_path, variant):
    m = run(SCEN / "paper_numerical.yaml", variant, tmp_path)
    check_task(m)
    assert set(compute.meta) <= set(m)
    assert m["wall_time_s"] > 0


@pytest.mark.parametrize("variant", ["model_based", "robust_adaptive"])
def test_door_opening_full_run(door_fmus, tmp_path, variant):
    m = run(SCEN / "door_opening.yaml", variant, tmp_path)
    check_task(m)
    t, names, data = read_signals(tmp_path / variant / "signals.csv")
    door = data[:, names.index("plant.door_angle")]
    latch = data[:, names.index("plant.latch_closed")]
    assert door[t < 26.0].max() < math.radians(1.0)  # the door stays shut until the pull
    assert latch[t < 8.0].min() == 1.0 and latch[t > 24.0].max() == 0.0  # unlatched by the handle


def _sin3_amplitude(t, e, t0=1.0):
    k = t >= t0
    A = np.column_stack([np.sin(3 * t[k]), np.cos(3 * t[k]), np.ones(k.sum())])
    c, *_ = np.linalg.lstsq(A, e[k], rcond=None)
    return math.hypot(c[0], c[1])


def test_model_error_friction_and_disturbance_reach_plant_and_controller(door_fmus, tmp_path):
    """Free approach (0-3.5 s), model-based control: switch each effect off in turn."""
    cases = {
        "all": ({}, {}),
        "no_model_error": ({}, {"model_error": 0.0}),
        "plant_as_nominal": ({"arm_mass_scale": 0.9, "base_mass_scale": 0.9}, {}),
        "no_friction": ({"friction_viscous": 0.0, "friction_coulomb": 0.0}, {}),
        "no_disturbance": ({"disturbance_amplitude": 0.0}, {}),
    }
    res = {}
    for tag, (plant, ctl) in cases.items():
        p = short_copy(tmp_path, "paper_numerical", 3.5, plant=plant, controller=ctl, tag=tag)
        m = run(p, "model_based", tmp_path / tag)
        t, names, data = read_signals(tmp_path / tag / "model_based" / "signals.csv")
        e3 = data[:, names.index("plant.q[3]")] - data[:, names.index("planner.q_d[3]")]
        res[tag] = (m["ee_rms_settled_mm"], _sin3_amplitude(t, e3), float(np.mean(e3[t > 1.0])))
    base = res["all"]
    # the 10 % lighter nominal model under-compensates gravity: the elbow sags by about
    # 0.1 G3 / (K_p33 Lambda) -- and the sag vanishes when the controller's model is exact, or
    # when the plant is made as light as the controller believes
    q_mid = R.inverse_kinematics([0.58, -0.09, 0.76], math.pi / 2, math.pi / 2)
    nom = NominalModel(0.1).update(np.zeros(3), q_mid, np.zeros(2), np.zeros(5))
    ctl = ModelBased()
    sag = (nom.G[4] / 0.9 * 0.1) / ((ctl.k_s * nom.M[4, 4] + ctl.k_floor) * ctl.Lambda)
    diff = base[2] - res["no_model_error"][2]
    assert 0.6 * abs(sag) < abs(diff) < 1.5 * abs(sag)
    assert abs(res["plant_as_nominal"][2] - res["no_model_error"][2]) < 0.2 * abs(sag)
    assert res["no_model_error"][0] < base[0] and res["plant_as_nominal"][0] < base[0]
    # friction opposes the motion: removing it reduces the error
    assert res["no_friction"][0] < base[0]
    # the sin(3 t) disturbance shows up at 3 rad/s in the joint error, and only with it on
    assert res["no_disturbance"][1] < 0.3 * base[1]


def test_swap_plant_fmi3_gives_the_fmi2_results(door_fmus, tmp_path):
    src = yaml.safe_load((SCEN / "swap_plant_fmi3.yaml").read_text())
    assert src["components"]["plant"]["fmu"] == "../fmus/DoorRobot3.fmu"
    d = yaml.safe_load((SCEN / "paper_numerical.yaml").read_text())
    # the swap is the plant's fmu line (and the name/description/comment); components are otherwise equal
    d["components"]["plant"]["fmu"] = "../fmus/DoorRobot3.fmu"
    assert d["components"] == src["components"] and d["connections"] == src["connections"]
    p3 = short_copy(tmp_path, "swap_plant_fmi3", 5.0, fmu=door_fmus["fmi3"], tag="fmi3")
    p2 = short_copy(tmp_path, "swap_plant_fmi3", 5.0, fmu=door_fmus["fmi2"], tag="fmi2")
    m3 = run(p3, "model_based", tmp_path / "fmi3")
    m2 = run(p2, "model_based", tmp_path / "fmi2")
    assert m3["grasp_held"] and m2["grasp_held"]
    for key in ("ee_rms_mm", "ee_max_mm", "force_rms_N", "contact_force_peak_N"):
        assert m3[key] == pytest.approx(m2[key], rel=1e-6, abs=1e-9)


def test_plant_with_mismatched_ports_is_rejected(door_fmus, msd2_fmu, tmp_path):
    p = short_copy(tmp_path, "paper_numerical", 1.0, fmu=msd2_fmu, tag="msd")
    d = yaml.safe_load(p.read_text())
    with pytest.raises(ScenarioError) as exc:  # the plant's parameters do not exist either
        run_scenario(p, "model_based", out=tmp_path / "msd", progress=False, report=False)
    assert "has no parameter" in str(exc.value) and "valid: F, c" in str(exc.value)
    d["components"]["plant"]["parameters"] = {}
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ScenarioError) as exc:
        run_scenario(p, "model_based", out=tmp_path / "msd", progress=False, report=False)
    msg = str(exc.value)
    # every port the scenario connects and the plant lacks ...
    assert "inputs grasp, tau, tau_wheel" in msg
    assert "outputs base_pose, base_vel, contact_force, door_angle, grasped, q, qd" in msg
    # ... and the ports the plant does have
    assert "plant has inputs: F" in msg and "plant has outputs: x, v, a, steps, moving" in msg


def test_realistic_mobile_scenario_runs_through_the_grasp(door_fmus, tmp_path):
    """paper_mobile (the realistic plant, model and sensor of paper_realistic, plus the backing base)
    up to the start of the handle turn: the compliant grasp closes and presses on the lever, the
    force loop engages on contact, friction sticks and slips at located events. (The full runs of
    paper_realistic / paper_mobile are in docs/study.md; they take minutes.)"""
    p = short_copy(tmp_path, "paper_mobile", 5.8)
    m = run(p, "robust_adaptive", tmp_path / "out")  # tmp_path holds the scenario: not a results folder
    assert m["completed"] and m["grasp_held"] and m["hybrid_events"] > 10
    t, names, data = read_signals(tmp_path / "out" / "robust_adaptive" / "signals.csv")
    col = {n: data[:, i] for i, n in enumerate(names)}
    assert col["plant.grasp_contact"][-1] == 1.0 and col["controller.n_constraints"][-1] == 2.0
    assert col["plant.grip_force"].max() == 0.0  # not clenched yet
    assert np.abs(col["plant.contact_force_measured[1]"] - col["plant.contact_force[1]"]).max() > 0.01
