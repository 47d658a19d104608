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
        out["force_max_N"] = _max(fe[act])
        out["force_max_settled_N"] = _max(fe[act & settled])
    out["contact_force_peak_N"] = _max(results["plant.contact_force_norm"])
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


compute.meta = {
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
    "contact_force_peak_N": {"unit": "N", "better": "lower", "label": "peak contact force"},
    "contact_force_mean_pull_N": {"unit": "N", "better": None, "label": "mean contact force while pulling"},
    "tau_rms_Nm": {"unit": "N.m", "better": "lower", "label": "arm torque (norm), RMS"},
    "door_angle_final_deg": {"unit": "deg", "better": None, "label": "final door angle"},
    "door_opened": {"unit": "", "better": "higher", "label": "door reached its target angle (3 deg)"},
    "grasp_held": {"unit": "", "better": "higher", "label": "grasp closed and held to the end"},
}
