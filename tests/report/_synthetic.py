"""Synthetic results folders, laid out as the orchestrator writes them, for the report tests.

A door-opening-like recording (about 60 columns) for each variant: the planner's references, a
plant tracking them with a variant-dependent error, a contact force with a clench spike, phases
and an event. One variant can be made to fail part-way (status "failed", rows end early).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv

PHASES = [
    {"name": "approach", "start": 0.0, "stop": 8.0},
    {"name": "rotate", "start": 8.0, "stop": 25.0},
    {"name": "clench", "start": 25.0, "stop": 26.0},
    {"name": "pull", "start": 26.0, "stop": 40.0},
]
EVENTS = [{"at": 20.0, "set": {"plant.friction_scale": 1.2}}]

PLOTS = [
    {
        "title": "End-effector position",
        "signals": ["plant.ee_pos[*]"],
        "reference": ["planner.x_d[*]"],
        "kind": "time",
        "unit": "m",
    },
    {
        "title": "End-effector path",
        "signals": ["plant.ee_pos[1]", "plant.ee_pos[2]"],
        "reference": ["planner.x_d[1]", "planner.x_d[2]"],
        "kind": "xy",
        "unit": "m",
    },
    {
        "title": "Joint angles",
        "signals": ["plant.q"],
        "reference": ["planner.q_d"],
        "kind": "time",
        "unit": "rad",
    },
    {"title": "Controller torque", "signals": ["ctrl.tau[*]"], "kind": "time", "unit": "N m", "error": False},
    {"title": "Contact force", "signals": ["plant.contact_force[*]"], "kind": "time"},
    {"title": "Adaptive estimates", "signals": ["ctrl.a_hat[*]"], "kind": "time"},
    {"title": "Door", "signals": ["door.*"], "kind": "time", "unit": "rad"},
]


def _smooth_step(t, t0, t1):
    u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return u * u * (3 - 2 * u)


def door_signals(t: np.ndarray, error_scale: float, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    cols: dict[str, np.ndarray] = {}
    # planner references (arm base frame)
    a = _smooth_step(t, 0, 8)
    r = _smooth_step(t, 8, 25)
    p = _smooth_step(t, 26, 40)
    theta_h = -np.pi / 3 * r
    phi = -np.pi / 2 - np.pi / 4 * p
    x_d = np.where(t < 26, 0.5 + 0.16 * a, 0.66 + 0.69 * np.cos(phi))
    y_d = np.where(t < 8, -0.09, np.where(t < 26, -0.19 + 0.1 * np.cos(theta_h), 0.55 + 0.69 * np.sin(phi)))
    z_d = np.where(t < 8, 0.76, np.where(t < 26, 0.76 + 0.1 * np.sin(theta_h), 0.6734))
    ref = {"planner.x_d[1]": x_d, "planner.x_d[2]": y_d, "planner.x_d[3]": z_d}
    gamma = np.pi / 2 - np.pi * np.clip(0.5 * t - 4.5, 0, 1) / 2
    ref.update(
        {
            "planner.euler_d[1]": np.arctan2(y_d, x_d),
            "planner.euler_d[2]": np.full_like(t, np.pi / 2),
            "planner.euler_d[3]": gamma,
        }
    )
    for i in range(5):
        ref[f"planner.q_d[{i + 1}]"] = 0.3 * np.sin(0.1 * (i + 1) * t) + 0.1 * i
    # the base: one 3 cm backward-and-forward excursion during the approach, then still (as
    # in paper_numerical); sideways it drifts by micrometres (Fig. 4a's tiny extent)
    ref["planner.base_d[1]"] = -0.03 * np.sin(np.pi * np.clip(t / 8, 0, 1)) ** 2
    ref["planner.base_d[2]"] = np.zeros_like(t)
    ref["planner.base_d[3]"] = np.zeros_like(t)
    force_d = np.where(t < 25, 0.0, 16.5)
    ref["planner.force_d"] = force_d
    cols.update(ref)

    def track(name, scale=1.0):
        lag = error_scale * scale * (0.02 * np.sin(3 * t + seed) + 0.0008 * rng.standard_normal(t.size))
        return cols[name] + lag

    for i in range(3):
        cols[f"plant.ee_pos[{i + 1}]"] = track(f"planner.x_d[{i + 1}]", 0.5)
        cols[f"plant.ee_euler[{i + 1}]"] = track(f"planner.euler_d[{i + 1}]")
        cols[f"plant.base_pose[{i + 1}]"] = track(f"planner.base_d[{i + 1}]", (0.02, 1e-4, 0.1)[i])
    for i in range(5):
        cols[f"plant.q[{i + 1}]"] = track(f"planner.q_d[{i + 1}]")
        cols[f"plant.qd[{i + 1}]"] = np.gradient(cols[f"plant.q[{i + 1}]"], t) * 0.01
        cols[f"ctrl.tau[{i + 1}]"] = 5 * np.sin(0.3 * t + i) + error_scale * (
            0.8 * np.sin(9 * t + i) + 0.1 * rng.standard_normal(t.size)
        )
        cols[f"ctrl.s[{i + 1}]"] = error_scale * 0.05 * np.sin(2 * t + i)
    spike = 12 * np.exp(-(((t - 25.4) / 0.15) ** 2)) * np.sin(40 * t)
    late = error_scale * 3 * _smooth_step(t, 36, 40)
    magnitude = force_d + np.where(t >= 25, spike + late + error_scale * 1.5 * np.sin(5 * t), 0)
    cols["plant.contact_force[1]"] = 0.8 * magnitude
    cols["plant.contact_force[2]"] = 0.6 * magnitude
    cols["plant.contact_force[3]"] = 0.05 * rng.standard_normal(t.size)
    for i in range(3):
        cols[f"ctrl.a_hat[{i + 1}]"] = (1 + i) * (1 - np.exp(-t / (5 + i))) * error_scale
    for i in range(2):
        cols[f"ctrl.e_lambda[{i + 1}]"] = error_scale * 0.2 * np.sin(t * (i + 1))
    pull = t >= 26
    for i in range(2):
        cols[f"planner.lambda_d[{i + 1}]"] = np.where(pull, 0.5, 0.0)
        cols[f"plant.lambda[{i + 1}]"] = cols[f"planner.lambda_d[{i + 1}]"] + np.where(
            pull, error_scale * 0.3 * np.sin(7 * t + i) * (1 + 0.5 * rng.standard_normal(t.size)), 0
        )
    cols["door.angle"] = np.pi / 4 * p
    cols["door.handle_angle"] = -theta_h
    cols["plant.clenched"] = (t >= 25.5).astype(float)
    return cols


def write_variant(
    root: Path,
    name: str,
    *,
    stop: float = 40.0,
    step: float = 1e-3,
    error_scale: float = 1.0,
    seed: int = 0,
    fail_at: float | None = None,
    plots: list | None = None,
    overrides: dict | None = None,
) -> Path:
    folder = root / name
    folder.mkdir(parents=True, exist_ok=True)
    steps = int(round(stop / step))
    end = steps if fail_at is None else int(round(fail_at / step))
    t = np.arange(end + 1) * step
    cols = door_signals(t, error_scale, seed)
    table = pa.table({"time": t, **cols})
    pacsv.write_csv(table, folder / "signals.csv")
    units = {f"plant.ee_pos[{i}]": {"unit": "m"} for i in (1, 2, 3)}
    units.update({f"plant.q[{i}]": {"unit": "rad"} for i in range(1, 6)})
    units.update({f"plant.contact_force[{i}]": {"unit": "N"} for i in (1, 2, 3)})
    failed = fail_at is not None
    run = {
        "scenario": {
            "name": "door_opening_synthetic",
            "description": "Synthetic door opening: approach, rotate the handle, clench, pull.",
            "file": str(root / "door_opening_synthetic.yaml"),
            "hash": "ab" * 32,
        },
        "variant": name,
        "overrides": overrides or {},
        "algorithm": "jacobi",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "components": [
            {
                "name": "plant",
                "kind": "fmu",
                "source": "fmus/DoorRobot.fmu",
                "model_name": "DoorRobot",
                "guid": "{8c4e810f-3df3-4a00-8276-176fa3c9f000}",
                "fmi_version": "2.0",
                "isolation": "process",
            },
            {"name": "planner", "kind": "python", "source": "cosim.door.planner:Planner"},
            {"name": "ctrl", "kind": "python", "source": f"cosim.door.controllers:{name}"},
        ],
        "signals": units,
        "phases": PHASES,
        "events": EVENTS,
        "report": {"plots": PLOTS if plots is None else plots, "figures": "cosim.door.figures:paper_figures"},
        "status": "failed" if failed else "completed",
        "stop_reason": (f"ctrl.tau[2]: NaN output at t = {fail_at} s" if failed else "reached stop time"),
        "stopped_at": float(t[-1]),
        "steps": end,
        "wall_time_s": 12.3 * end / steps,
        "real_time_factor": float(t[-1]) / (12.3 * end / steps) if end else None,
    }
    (folder / "run.json").write_text(json.dumps(run, indent=1))
    return folder


def write_results(
    root: Path,
    *,
    stop: float = 40.0,
    step: float = 1e-3,
    failed: bool = False,
    plots: list | None = None,
    metrics: bool = True,
) -> Path:
    """Two variants (model_based, robust_adaptive) and, with ``failed``, a third that fails."""
    root.mkdir(parents=True, exist_ok=True)
    write_variant(
        root,
        "model_based",
        stop=stop,
        step=step,
        error_scale=2.0,
        seed=1,
        plots=plots,
        overrides={"components": {"ctrl": {"python": "cosim.door.controllers:ModelBased"}}},
    )
    write_variant(
        root,
        "robust_adaptive",
        stop=stop,
        step=step,
        error_scale=0.7,
        seed=2,
        plots=plots,
        overrides={"components": {"ctrl": {"python": "cosim.door.controllers:RobustAdaptive"}}},
    )
    names = ["model_based", "robust_adaptive"]
    if failed:
        write_variant(
            root,
            "unstable_gain",
            stop=stop,
            step=step,
            error_scale=4.0,
            seed=3,
            fail_at=min(31.2, stop * 0.78),
            plots=plots,
            overrides={"parameters": {"ctrl.Kp": 500}},
        )
        names.append("unstable_gain")
    if metrics:
        values = {
            "model_based": (0.021, 0.035, 3.1, 16.9, True),
            "robust_adaptive": (0.008, 0.012, 1.2, 16.6, True),
            "unstable_gain": (0.090, 0.300, None, 14.0, False),
        }
        keys = ("rms_ee_err", "rms_q1_err", "max_force_err", "mean_contact_force", "door_opened")
        (root / "metrics.json").write_text(
            json.dumps({n: dict(zip(keys, values[n])) for n in names}, indent=1)
        )
        (root / "metrics_meta.json").write_text(
            json.dumps(
                {
                    "rms_ee_err": {"unit": "m", "better": "lower", "label": "RMS end-effector error"},
                    "rms_q1_err": {"unit": "rad", "better": "lower", "label": "RMS waist-joint error"},
                    "max_force_err": {"unit": "N", "better": "lower", "label": "Max contact-force error"},
                    "mean_contact_force": {"unit": "N", "better": None, "label": "Mean contact force (pull)"},
                    "door_opened": {"unit": None, "better": None, "label": "Door opened 45°"},
                },
                indent=1,
            )
        )
    return root


def write_small_run(
    root: Path,
    name: str = "base",
    *,
    status: str = "completed",
    stop: float = 2.0,
    step: float = 0.01,
    end: float | None = None,
    columns: int = 1,
    stop_reason: str | None = None,
    warnings: list | None = None,
    metrics: dict | None = None,
) -> Path:
    """A small run (``columns`` sine signals ``osc.x[i]``, or none) in ``root/name``, for the
    banner cases: recorded nothing (``columns=0``), a failed or killed run (``status``), an
    FMU-requested early stop (``end`` < ``stop``), a metrics hook that raised (``metrics``)."""
    folder = root / name
    folder.mkdir(parents=True, exist_ok=True)
    end = stop if end is None else end
    t = np.arange(int(round(end / step)) + 1) * step if columns else np.empty(0)
    table = pa.table({"time": t, **{f"osc.x[{i + 1}]": np.sin(t + i) for i in range(columns)}})
    if columns:
        pacsv.write_csv(table, folder / "signals.csv")
    else:
        (folder / "signals.csv").write_text('"time"\n')
    run = {
        "scenario": {"name": "small", "description": "a small run"},
        "variant": name,
        "overrides": {},
        "algorithm": "jacobi",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "status": status,
        "stop_reason": stop_reason
        or {"completed": "reached stop time", "failed": "osc: fmi2DoStep returned Error"}.get(status, ""),
        "stopped_at": float(t[-1]) if t.size else 0.0,
        "steps": max(0, int(t.size - 1)),
        "wall_time_s": 0.1,
        "phases": [],
        "events": [],
        "report": {},
    }
    if status == "running":
        for key in ("stop_reason", "stopped_at", "steps", "wall_time_s"):
            run.pop(key)
    if warnings is not None:
        run["warnings"] = warnings
    (folder / "run.json").write_text(json.dumps(run, indent=1))
    path = root / "metrics.json"
    current = json.loads(path.read_text()) if path.exists() else {}
    current[name] = metrics if metrics is not None else {"rms_x": 0.5, "completed": status == "completed"}
    path.write_text(json.dumps(current))
    return folder
