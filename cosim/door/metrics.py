"""Metrics of the door-opening scenarios: ``compute(results, scenario) -> {metric: value}``.

Component names are the scenarios' conventions: ``planner``, ``plant``, ``controller``.
Errors are measured signal minus reference at every communication point; "settled" metrics skip
the first ``SETTLE`` seconds (the initial transient from the plant's start state) and the
``GRASP_SETTLE`` seconds after the grasp closes (the plastic impact). Force errors are taken while
the controller has active constraints, on the active normals only.
"""

from __future__ import annotations

import math

import numpy as np

SETTLE = 1.0
GRASP_SETTLE = 0.5
DOOR_TOL = math.radians(3.0)


def _rms(x):
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def _max(x):
    x = np.asarray(x, float)
    return float(np.max(np.abs(x))) if x.size else 0.0


def _pct(x, q):
    x = np.abs(np.asarray(x, float))
    return float(np.percentile(x, q)) if x.size else 0.0


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _param(scenario, comp, name, default):
    try:
        return scenario.components[comp].parameters.get(name, default)
    except (KeyError, AttributeError):
        return default


def compute(results, scenario=None) -> dict:
    t = results.time
    out: dict = {}
    ee = np.linalg.norm(results.port("plant.ee_pos") - results.port("planner.x_d"), axis=1)
    settled = t >= t[0] + SETTLE
    grasped = results["plant.grasped"] > 0.5 if "plant.grasped" in results else np.zeros(len(t), bool)
    if grasped.any():
        tg = t[np.argmax(grasped)]
        settled &= ~((t >= tg) & (t < tg + GRASP_SETTLE))
    out["ee_rms_mm"] = 1e3 * _rms(ee)
    out["ee_max_mm"] = 1e3 * _max(ee)
    out["ee_rms_settled_mm"] = 1e3 * _rms(ee[settled])
    out["ee_max_settled_mm"] = 1e3 * _max(ee[settled])
    q1 = results["plant.q[1]"] - results["planner.q_d[1]"]
    out["waist_rms_deg"] = math.degrees(_rms(q1))
    out["waist_max_deg"] = math.degrees(_max(q1))
    eu = _wrap(results.port("plant.ee_euler") - results.port("planner.euler_d"))
    eun = np.linalg.norm(eu, axis=1)
    out["euler_rms_deg"] = math.degrees(_rms(eun))
    out["euler_max_deg"] = math.degrees(_max(eun))
    out["euler_max_settled_deg"] = math.degrees(_max(eun[settled]))
    bp = results.port("plant.base_pose")
    bd = results.port("planner.base_d")
    be = np.linalg.norm(bp[:, :2] - bd[:, :2], axis=1)
    out["base_rms_mm"] = 1e3 * _rms(be)
    out["base_max_mm"] = 1e3 * _max(be)
    out["base_heading_max_deg"] = math.degrees(_max(_wrap(bp[:, 2] - bd[:, 2])))
    if "controller.n_constraints" in results:
        m = results["controller.n_constraints"]
        act = m > 0.5
        fe = np.linalg.norm(
            results.port("controller.lambda_a") - results.port("controller.lambda_ref"), axis=1
        )
        out["force_rms_N"] = _rms(fe[act])
        out["force_median_N"] = _pct(fe[act], 50)
        out["force_p99_N"] = _pct(fe[act], 99)
        out["force_max_N"] = _max(fe[act])
        out["force_max_settled_N"] = _max(fe[act & settled])
    out["ee_p99_mm"] = 1e3 * _pct(ee, 99)
    out["contact_force_peak_N"] = _max(results["plant.contact_force_norm"])
    if "planner.phase" in results and "plant.handle_angle" in results:
        ph = results["planner.phase"]
        turn = (ph > 0.5) & (ph < 2.5) & grasped & settled  # rotate and clench, after the grasp transient
        cf = results["plant.contact_force_norm"]
        if "plant.handle_reaction" in results:
            spring = np.abs(results["plant.handle_reaction"])
        else:
            k = float(_param(scenario, "plant", "handle_spring", 16.5 * 0.1 / math.radians(60.0)))
            spring = k * np.abs(results["plant.handle_angle"]) / 0.1
        excess = cf - spring  # what is left of the contact force after the spring's share
        out["contact_excess_rms_N"] = _rms(excess[turn])
        out["contact_excess_median_N"] = _pct(excess[turn], 50)
        out["contact_excess_p99_N"] = _pct(excess[turn], 99)
        he = results["plant.handle_angle"] - results["planner.handle_angle_d"]
        hold = (ph > 0.5) & grasped & settled
        out["handle_err_rms_deg"] = math.degrees(_rms(he[hold]))
        out["handle_err_p99_deg"] = math.degrees(_pct(he[hold], 99))
        pull = (ph > 2.5) & grasped
        de = results["plant.door_angle"] - results["planner.door_angle_d"]
        out["door_err_rms_deg"] = math.degrees(_rms(de[pull]))
        out["door_err_max_deg"] = math.degrees(_max(de[pull]))
    if "plant.grasp_slip" in results:
        out["grasp_slip_mm"] = 1e3 * float(results["plant.grasp_slip"][-1])
    if "plant.hybrid_events" in results:
        out["hybrid_events"] = float(results["plant.hybrid_events"][-1])
    if "planner.phase" in results:
        pull = (results["planner.phase"] > 2.5) & grasped
        out["contact_force_mean_pull_N"] = (
            float(np.mean(results["plant.contact_force_norm"][pull])) if pull.any() else 0.0
        )
    tau = results.port("controller.tau")
    out["tau_rms_Nm"] = _rms(np.linalg.norm(tau, axis=1))
    target = float(_param(scenario, "planner", "door_angle_target", math.radians(45.0)))
    door = results["plant.door_angle"]
    out["door_angle_final_deg"] = math.degrees(float(door[-1]))
    out["door_opened"] = bool(abs(door[-1] - target) <= DOOR_TOL)
    out["grasp_held"] = bool(grasped.any() and grasped[-1])
    return out


# the columns' units, direction and labels, read by cosim.api (getattr(metrics_fn, "meta")): the
# attribute convention of metrics functions (the sweep demo's too)
compute.meta = {  # type: ignore[attr-defined]  # an attribute on a function, which mypy does not model
    "ee_rms_mm": {"unit": "mm", "better": "lower", "label": "end-effector error, RMS"},
    "ee_max_mm": {"unit": "mm", "better": "lower", "label": "end-effector error, max"},
    "ee_rms_settled_mm": {
        "unit": "mm",
        "better": "lower",
        "label": "end-effector error after convergence, RMS",
    },
    "ee_max_settled_mm": {
        "unit": "mm",
        "better": "lower",
        "label": "end-effector error after convergence, max",
    },
    "waist_rms_deg": {"unit": "deg", "better": "lower", "label": "waist joint q1 error, RMS"},
    "waist_max_deg": {"unit": "deg", "better": "lower", "label": "waist joint q1 error, max"},
    "euler_rms_deg": {"unit": "deg", "better": "lower", "label": "Euler angle error (norm), RMS"},
    "euler_max_deg": {"unit": "deg", "better": "lower", "label": "Euler angle error (norm), max"},
    "euler_max_settled_deg": {
        "unit": "deg",
        "better": "lower",
        "label": "Euler angle error after convergence, max",
    },
    "base_rms_mm": {"unit": "mm", "better": "lower", "label": "base position error, RMS"},
    "base_max_mm": {"unit": "mm", "better": "lower", "label": "base position error, max"},
    "base_heading_max_deg": {"unit": "deg", "better": "lower", "label": "base heading error, max"},
    "force_rms_N": {"unit": "N", "better": "lower", "label": "constraint force error, RMS"},
    "force_max_N": {"unit": "N", "better": "lower", "label": "constraint force error, max"},
    "force_max_settled_N": {
        "unit": "N",
        "better": "lower",
        "label": "constraint force error after the grasp transient, max",
    },
    "force_median_N": {"unit": "N", "better": "lower", "label": "constraint force error, median"},
    "force_p99_N": {"unit": "N", "better": "lower", "label": "constraint force error, 99th percentile"},
    "ee_p99_mm": {"unit": "mm", "better": "lower", "label": "end-effector error, 99th percentile"},
    "contact_excess_rms_N": {
        "unit": "N",
        "better": "lower",
        "label": "contact force minus the handle-spring reaction (turn and clench), RMS",
    },
    "contact_excess_median_N": {
        "unit": "N",
        "better": "lower",
        "label": "contact force minus the handle-spring reaction, median of |.|",
    },
    "contact_excess_p99_N": {
        "unit": "N",
        "better": "lower",
        "label": "contact force minus the handle-spring reaction, 99th percentile of |.|",
    },
    "handle_err_rms_deg": {"unit": "deg", "better": "lower", "label": "handle angle error while held, RMS"},
    "handle_err_p99_deg": {
        "unit": "deg",
        "better": "lower",
        "label": "handle angle error while held, 99th percentile",
    },
    "door_err_rms_deg": {"unit": "deg", "better": "lower", "label": "door angle error while pulling, RMS"},
    "door_err_max_deg": {"unit": "deg", "better": "lower", "label": "door angle error while pulling, max"},
    "grasp_slip_mm": {
        "unit": "mm",
        "better": "lower",
        "label": "finger slip along the lever (compliant grasp)",
    },
    "hybrid_events": {"unit": "", "better": None, "label": "located stick/slip, stop and latch events"},
    "contact_force_peak_N": {"unit": "N", "better": "lower", "label": "peak contact force"},
    "contact_force_mean_pull_N": {"unit": "N", "better": None, "label": "mean contact force while pulling"},
    "tau_rms_Nm": {"unit": "N.m", "better": "lower", "label": "arm torque (norm), RMS"},
    "door_angle_final_deg": {"unit": "deg", "better": None, "label": "final door angle"},
    "door_opened": {"unit": "", "better": "higher", "label": "door reached its target angle (3 deg)"},
    "grasp_held": {"unit": "", "better": "higher", "label": "grasp closed and held to the end"},
}
