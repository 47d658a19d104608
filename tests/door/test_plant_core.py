"""The plant's native core (cosim/door/plant_core.cpp) against the plant's Python path.

Both paths run on the same DoorRobotPlant class with the same inputs; they differ only in the
order of floating-point operations, so states and outputs agree to round-off (1e-9) over seconds
of free motion, a welded grasp that releases and re-closes the latch, and a grasp closed and
released mid-run. Plus: the FMUs built by cosim.door.build carry the core and use it, and every
way of not having it (no library, $DOORROBOT_PLANT_CORE=python, a path the core does not cover)
falls back to the Python path and says so.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml

from cosim.door import robot
from cosim.door.plant import REAL_OUTPUTS, DoorRobotPlant
from cosim.door.plant_core_build import compile_core

ARM = robot.ArmModel()
H = 1e-3
HERE = pathlib.Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def core_lib():
    lib = compile_core()
    assert lib is not None, "the plant core did not compile (see the log above)"
    return lib


def _run(core, params, inputs, seconds, set_params=None):
    """Step a fresh plant; returns it, its logs and the real outputs after every step."""
    logs = []
    p = DoorRobotPlant(core=core, log=lambda msg, level="info": logs.append(msg))
    p.params.update(params)
    p.initialize()
    outs = []
    for k in range(int(round(seconds / H))):
        t = k * H
        tau, tw, grasp = inputs(t, p)
        p.tau[:] = tau
        p.tau_wheel[:] = tw
        p.grasp = grasp
        for name, value in (set_params or {}).get(k, {}).items():
            p.set_param(name, value)
        assert p.do_step(t, H)
        outs.append(list(p.output_values()[0]))
    return p, logs, np.array(outs)


def _compare(core_lib, params, inputs, seconds, **kw):
    py, py_logs, py_out = _run(False, params, inputs, seconds, **kw)
    nat, nat_logs, nat_out = _run(core_lib, params, inputs, seconds, **kw)
    assert py.core_status.startswith("python") and nat.core_status == "native"
    assert np.abs(nat.y - py.y).max() < 1e-9
    scale = np.maximum(1.0, np.abs(py_out).max(axis=0))
    worst = np.abs(nat_out - py_out).max(axis=0) / scale
    assert worst.max() < 1e-9, REAL_OUTPUTS[int(worst.argmax())]
    strip = lambda logs: [m for m in logs if not m.startswith("plant core:")]  # noqa: E731
    assert strip(nat_logs) == strip(py_logs)  # the same events at the same times
    assert nat.latched == py.latched and nat.grasped == py.grasped
    return py, nat, strip(py_logs)


def _hold(q_ref, f_world):
    """Arm torques: gravity, J^T f at the tool, PD towards q_ref (nominal arm model)."""

    def tau(p):
        q, qd = p.y[3:8], p.y[12:17]
        return ARM.gravity(q) + ARM.position_jacobian(q).T @ f_world + 40.0 * (q_ref - q) - 4.0 * qd

    return tau


def test_free_motion(core_lib):
    """Arm and base driven, no grasp (latched door, friction dead zone, disturbance): 2 s."""

    def inputs(t, p):
        return np.full(5, 0.3 * math.sin(2.0 * t)), [0.4 + 0.2 * math.cos(t), 0.5], False

    params = {"joint_limit_stiffness": 50.0, "joint_limit_damping": 1.0, "base_damping": 2.0}
    _compare(core_lib, params, inputs, 2.0)


def test_welded_grasp_latch_release_and_close(core_lib):
    """Grasped at -40 deg: press the handle (latch releases), pull the door open, push it shut
    with the handle let up (latch closes); the force sensor filter on; a tunable changed mid-run."""
    q = robot.inverse_kinematics(_tip_in_M(-0.70), math.pi / 2, 0.0, elbow=1)
    params = {f"q0[{i + 1}]": q[i] for i in range(5)}
    params.update(handle_angle0=-0.70, grasp0=True, force_sensor_cutoff=20.0, door_closer_preload=0.5)

    def inputs(t, p):
        f = [0.0, 0.0, -40.0] if t < 0.5 else ([-20.0, 0.0, -30.0] if t < 1.5 else [40.0, 0.0, 15.0])
        qn = p.y[3:8]
        return ARM.gravity(qn) + ARM.position_jacobian(qn).T @ np.array(f) - 2.0 * p.y[12:17], [0, 0], True

    _, nat, logs = _compare(core_lib, params, inputs, 3.0, set_params={1000: {"door_damping": 3.0}})
    assert any("latch released" in m for m in logs) and any("latch closed" in m for m in logs)
    assert nat.grasped and nat.constraint_residual < 1e-9


def test_grasp_closed_and_released_mid_run(core_lib):
    """The gripper held at the handle, the grasp commanded at 0.3 s (its anchor reaches the core)
    and released at 1.6 s; paper friction, the disturbance switched on and the base rolling while
    grasped."""
    theta = 0.0  # the handle at rest
    q = robot.inverse_kinematics(_tip_in_M(theta), math.pi / 2, 0.0, elbow=1)
    params = {f"q0[{i + 1}]": q[i] for i in range(5)}
    params.update(handle_angle0=theta, disturbance_amplitude=0.0)  # the paper's from the grasp on
    hold, press = _hold(q, np.zeros(3)), _hold(q, np.array([2.0, 0.0, -3.0]))

    def inputs(t, p):
        grasp = 0.3 <= t < 1.6
        return (press if grasp else hold)(p), [0.05, 0.05] if grasp else [0.0, 0.0], grasp

    _, nat, logs = _compare(core_lib, params, inputs, 2.0, set_params={300: {"disturbance_amplitude": 1.0}})
    assert any("grasp closed" in m for m in logs) and any("grasp released" in m for m in logs)
    assert not nat.grasped


def _tip_in_M(theta):
    hx, hy = robot.HINGE_IN_M
    py = robot.HANDLE_PIVOT_IN_M[1] - hy + robot.HANDLE_LEVER * math.cos(theta)
    pz = robot.HANDLE_PIVOT_IN_M[2] + robot.HANDLE_LEVER * math.sin(theta)
    return np.array([hx, hy + py, pz])


def test_solve_ivp_runs_in_python(core_lib):
    p = DoorRobotPlant(core=core_lib)
    p.params.update({"integrator": "solve_ivp", "friction_coulomb": 0.0})
    p.initialize()
    assert p.core_status == "python (integrator solve_ivp not covered by the core)"
    assert p.do_step(0.0, H)


# --- hybrid events and the compliant grasp: the core computes single derivatives (dr_deriv)

# the plant of scenarios/paper_realistic.yaml (stick/slip, compliant grasp, unilateral door stop,
# handle stops, closer, frictions, payload, motor limits, force sensor), read from the scenario
REALISTIC = yaml.safe_load((HERE.parents[1] / "scenarios" / "paper_realistic.yaml").read_text())[
    "components"
]["plant"]["parameters"]


def _at_handle(theta=0.0):
    q = robot.inverse_kinematics(_tip_in_M(theta), math.pi / 2, 0.0, elbow=1)
    return q, {f"q0[{i + 1}]": q[i] for i in range(5)}


def _realistic_case(case):
    """(params, inputs, seconds) of a short realistic run with many events."""
    params = dict(REALISTIC)
    if case == "door_shuts":  # free arm, unlatched door swinging shut: door stop impact, latch
        q, qp = _at_handle(0.0)
        params.update(qp, door_angle0=0.06)
        hold = _hold(q, np.zeros(3))
        return params, lambda t, p: (hold(p), [0.0, 0.0], False), 0.3
    q, qp = _at_handle(0.0)
    params.update(qp, grasp_clench_delay=0.15, grasp_clench_time=0.3)
    if case == "welded":
        params.update(grasp_compliant=False)
    free, press = _hold(q, np.zeros(3)), _hold(q, np.array([0.0, 0.0, -60.0]))
    # free until 0.05 s, then grasped (compliant: touching only while pressing, then clenched)
    return params, lambda t, p: ((press if t >= 0.1 else free)(p), [0.0, 0.0], t >= 0.05), 0.3


@pytest.mark.parametrize("case", ["compliant", "welded", "door_shuts"])
def test_native_deriv_equals_python(core_lib, case):
    """Every derivative of a realistic run (event location, multipliers, consistent modes) on
    the native core, compared with the Python _deriv at the same (t, y) in the same modes: dy,
    the multipliers of every constraint row and, compliant, lambda and the contact state."""
    params, inputs, seconds = _realistic_case(case)
    p = DoorRobotPlant(core=core_lib)
    p.params.update(params)
    p.initialize()
    assert p.core_status == "native" and p._nderiv is not None and p._native is None
    native = p._deriv
    worst = [0.0, 0.0]
    modes = set()

    def both(t, y, out=None):
        y0 = y.copy()
        dn = native(t, y, out).copy()
        ln = p._nderiv.lam_c[: p._C.shape[0]].copy()
        lam_n, cs_n = p.lam.copy(), p._contact_state
        dp = p._deriv_python(t, y0)
        lp = p.data.lambda_c
        worst[0] = max(worst[0], np.abs(dn - dp).max() / max(1.0, np.abs(dp).max()))
        worst[1] = max(worst[1], np.abs(ln - lp).max() / max(1.0, np.abs(lp).max()))
        if p.grasped and not p.welded:
            assert cs_n[0] == p._contact_state[0]
            assert cs_n[1:] == pytest.approx(p._contact_state[1:], rel=1e-12, abs=1e-9)
            worst[1] = max(worst[1], np.abs(lam_n - p.lam).max() / max(1.0, np.abs(p.lam).max()))
        contact = p._contact_state[0] if p.grasped and not p.welded else None
        modes.add((p.grasped, p.welded, p.latched, bool(p.locks), contact))
        return dn if out is None else out

    p._deriv = both
    for k in range(int(round(seconds / H))):
        tau, tw, grasp = inputs(k * H, p)
        p.tau[:], p.tau_wheel[:], p.grasp = tau, tw, grasp
        assert p.do_step(k * H, H)
    assert worst[0] < 1e-12 and worst[1] < 1e-12, worst
    expect = {
        # (grasped, welded, latched, holds, compliant contact)
        "compliant": {
            (False, False, True, True, None),
            (True, False, True, True, True),
            (True, False, True, False, False),
        },
        "welded": {
            (False, False, True, True, None),
            (True, True, True, True, None),
            (True, True, True, False, None),
        },
        "door_shuts": {(False, False, False, True, None), (False, False, True, True, None)},
    }[case]
    assert expect <= modes, modes
    assert p.n_events > 10


@pytest.mark.parametrize("case", ["compliant", "door_shuts"])
def test_realistic_run_native_vs_python(core_lib, case):
    """The same run on both paths: the same events at the same times (the event location's
    bisection sees the same signs), states and outputs equal to round-off amplified by it."""
    params, inputs, seconds = _realistic_case(case)
    py, py_logs, py_out = _run(False, params, lambda t, p: inputs(t, p), seconds)
    nat, nat_logs, nat_out = _run(core_lib, params, lambda t, p: inputs(t, p), seconds)
    assert nat._nderiv is not None and py.core_status.startswith("python")
    assert nat.n_events == py.n_events > 10
    assert len(nat.impulses) == len(py.impulses)
    strip = lambda logs: [m for m in logs if not m.startswith("plant core:")]  # noqa: E731
    assert strip(nat_logs) == strip(py_logs)
    assert np.abs(nat.y - py.y).max() < 1e-8
    scale = np.maximum(1.0, np.abs(py_out).max(axis=0))
    worst = np.abs(nat_out - py_out).max(axis=0) / scale
    assert worst.max() < 1e-8, REAL_OUTPUTS[int(worst.argmax())]


def test_fallback_without_library(tmp_path, monkeypatch):
    """No library (a missing path; the default, none beside cosim/door/plant_core.py): Python, logged."""
    logs = []
    p = DoorRobotPlant(core=tmp_path / "libplant_core.so", log=lambda m, level="info": logs.append(m))
    p.initialize()
    assert p.core_status == f"python (no {tmp_path / 'libplant_core.so'})"
    assert logs == [f"plant core: Python path (no {tmp_path / 'libplant_core.so'})"]
    assert p.do_step(0.0, H)
    monkeypatch.setenv("DOORROBOT_PLANT_CORE", "python")
    p = DoorRobotPlant()
    p.initialize()
    assert p.core_status == "python ($DOORROBOT_PLANT_CORE=python)"


_MESSAGES: list[str] = []  # what the FMUs log through _CALLBACKS


def _callbacks():
    from fmpy.fmi2 import (
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )

    def logger(component, instance, status, category, message):
        _MESSAGES.append(message.decode())

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


def _fmu_run(unzipdir, steps=200):
    """(the FMU's log messages, its real outputs after steps) of one FMI 2.0 instance."""
    from ctypes import byref

    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave, defaultCallbacks
    from fmpy.logging import addLoggerProxy

    md = read_model_description(unzipdir)
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    cb = _callbacks()
    addLoggerProxy(byref(cb))  # fmpy's one process-wide proxy forwards to our logger ...
    _MESSAGES.clear()
    try:
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="plant",
        )
        fmu.instantiate(callbacks=cb, loggingOn=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(steps):
            fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        values = np.array(fmu.getReal(outs))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        addLoggerProxy(byref(defaultCallbacks))  # ... until it is pointed back at fmpy's default
    return list(_MESSAGES), values


def test_fmu_carries_and_uses_the_core(door_fmus, tmp_path, monkeypatch):
    """DoorRobot.fmu ships libplant_core.so and runs on it; with $DOORROBOT_PLANT_CORE=python or
    without the library it runs the Python path (and says so), with the same results."""
    from fmpy import extract

    unzipdir = extract(str(door_fmus["fmi2"]), str(tmp_path / "fmu"))
    msgs, native = _fmu_run(unzipdir)
    assert any(m.startswith("plant core: native (") for m in msgs), msgs
    monkeypatch.setenv("DOORROBOT_PLANT_CORE", "python")
    msgs, forced = _fmu_run(unzipdir)
    assert "plant core: Python path ($DOORROBOT_PLANT_CORE=python)" in msgs, msgs
    monkeypatch.delenv("DOORROBOT_PLANT_CORE")
    bare = shutil.copytree(unzipdir, tmp_path / "bare")
    (bare / "resources" / "doorrobot_model" / "libplant_core.so").unlink()
    # a fresh process: this one has imported doorrobot_model from the first copy already
    code = (
        f"import json, sys; sys.path.insert(0, {str(HERE)!r}); from test_plant_core import _fmu_run;"
        f" m, v = _fmu_run({str(bare)!r}); print(json.dumps([m, v.tolist()]))"
    )
    env = dict(os.environ, PYTHONPATH=str(HERE.parents[1]))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    msgs, fallback = json.loads(res.stdout.strip().splitlines()[-1])
    assert any(m.startswith("plant core: Python path (no ") for m in msgs), msgs
    assert np.abs(native - forced).max() < 1e-9 and np.array_equal(forced, np.array(fallback))
