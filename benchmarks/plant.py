"""Speed of the door-and-robot plant FMU (fmus/DoorRobot.fmu) at a 1 ms communication step.

Prints wall-clock seconds per simulated second (and the real-time factor) for
  1. zero inputs (the arm falls freely under gravity with friction; the base rolls),
  2. a grasped pull (handle held at -60 deg, the door pulled open by a Jacobian-transpose law
     computed in this script from the nominal arm model; the controller's own cost is excluded),
each through fmpy: doStep alone; doStep + every output after every step through fmpy's
getReal/getBoolean (which build ctypes arrays per call); doStep + every output through the raw
fmi2GetReal/fmi2GetBoolean with preallocated arrays, one call per type (what cosim's FMU component
does); plus the plain-Python plant (no FMI layer) without and with its outputs built every step.

    python benchmarks/plant.py [--seconds 5] [--substep 0.001]
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from cosim.door import robot  # noqa: E402
from cosim.door.build import build_door_fmus  # noqa: E402
from cosim.door.plant import DoorRobotPlant  # noqa: E402

H = 1e-3
K_HANDLE = 16.5 * 0.1 / math.radians(60.0)


def open_fmu(path, params):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    d = extract(str(path))
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    bouts = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Boolean"]
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench"
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for k, v in params.items():
        if isinstance(v, bool):
            fmu.setBoolean([vr[k]], [v])
        else:
            fmu.setReal([vr[k]], [float(v)])
    fmu.exitInitializationMode()
    return fmu, vr, (outs, bouts)


def output_reader(fmu, outs, mode):
    """A function reading every output once: mode "fmpy" (fmpy's wrappers) or "raw" (preallocated
    ctypes arrays, one fmi2GetReal and one fmi2GetBoolean call)."""
    reals, bools = outs
    if mode == "fmpy":

        def read():
            fmu.getReal(reals)
            fmu.getBoolean(bools)

        return read
    from fmpy.fmi2 import fmi2Boolean, fmi2Real, fmi2ValueReference

    vr_r = (fmi2ValueReference * len(reals))(*reals)
    vr_b = (fmi2ValueReference * len(bools))(*bools)
    val_r = (fmi2Real * len(reals))()
    val_b = (fmi2Boolean * len(bools))()
    get_r, get_b, comp = fmu.fmi2GetReal, fmu.fmi2GetBoolean, fmu.component
    nr, nb = len(reals), len(bools)

    def read():
        get_r(comp, vr_r, nr, val_r)
        get_b(comp, vr_b, nb, val_b)

    return read


def grasp_params(substep):
    th = -math.radians(60.0)
    tip = np.array([0.66, -0.19 + 0.1 * math.cos(th), 0.76 + 0.1 * math.sin(th)])
    q = robot.inverse_kinematics(tip, math.pi / 2, 0.0)
    p = {f"q0[{i + 1}]": q[i] for i in range(5)}
    p.update(handle_angle0=th, grasp0=True, substep=substep)
    return p, q


def pull_inputs(q, f_world):
    arm = ARM
    return arm.gravity(q) + arm.position_jacobian(q).T @ f_world


def run_fmu(path, seconds, substep, case, read_outputs):
    n = int(round(seconds / H))
    if case == "zero":
        fmu, vr, outs = open_fmu(path, {"substep": substep})
        read = output_reader(fmu, outs, read_outputs) if read_outputs else None
        t0 = time.perf_counter()
        for k in range(n):
            fmu.doStep(k * H, H)
            if read:
                read()
        wall = time.perf_counter() - t0
    else:
        params, q = grasp_params(substep)
        fmu, vr, outs = open_fmu(path, params)
        read = output_reader(fmu, outs, read_outputs) if read_outputs else None
        fmu.setBoolean([vr["grasp"]], [True])
        vq = [vr[f"q[{i}]"] for i in range(1, 6)]
        vt = [vr[f"tau[{i}]"] for i in range(1, 6)]
        th = -math.radians(60.0)
        tangent = np.array([0.0, -math.sin(th), math.cos(th)])
        # a fixed pulling force (towards the robot) plus the handle hold, refreshed every 10 ms
        f = K_HANDLE * th / 0.1 * tangent + np.array([-4.0, 0.0, 0.0])
        wall = 0.0
        tau = pull_inputs(np.array(fmu.getReal(vq)), f)
        for k in range(n):
            if k % 10 == 0:
                tau = pull_inputs(np.array(fmu.getReal(vq)), f)
                fmu.setReal(vt, list(tau))
            t0 = time.perf_counter()
            fmu.doStep(k * H, H)
            if read:
                read()
            wall += time.perf_counter() - t0
        assert fmu.getBoolean([vr["grasped"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    return wall / seconds


def run_python(seconds, substep, case, read_outputs=False):
    p = DoorRobotPlant()
    p.params["substep"] = substep
    if case == "grasp":
        params, q = grasp_params(substep)
        p.params.update(params)
    p.initialize()
    outputs = getattr(p, "output_values", p.refresh)  # refresh(): plants before output_values()
    n = int(round(seconds / H))
    th = -math.radians(60.0)
    f = K_HANDLE * th / 0.1 * np.array([0.0, -math.sin(th), math.cos(th)]) + np.array([-4.0, 0.0, 0.0])
    wall = 0.0
    for k in range(n):
        if case == "grasp" and k % 10 == 0:
            p.tau[:] = pull_inputs(p.y[3:8], f)
        t0 = time.perf_counter()
        p.do_step(k * H, H)
        if read_outputs:
            outputs()
        wall += time.perf_counter() - t0
    return wall / seconds


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per case")
    ap.add_argument("--substep", type=float, default=1e-3, help="RK4 sub-step (s)")
    args = ap.parse_args(argv)
    global ARM
    ARM = robot.ArmModel()
    fmu2, _ = build_door_fmus(REPO / "fmus")
    print(
        f"DoorRobot.fmu, communication step {H * 1e3:g} ms, RK4 sub-step {args.substep * 1e3:g} ms, "
        f"{args.seconds:g} s simulated per case"
    )
    print(f"{'case':<14}{'layer':<42}{'wall s / sim s':>16}{'x real time':>14}")
    for case, label in (("zero", "zero inputs"), ("grasp", "grasped pull")):
        rows = [
            ("fmpy, doStep only", run_fmu(fmu2, args.seconds, args.substep, case, None)),
            (
                "fmpy, doStep + all outputs (fmpy get*)",
                run_fmu(fmu2, args.seconds, args.substep, case, "fmpy"),
            ),
            (
                "fmpy, doStep + all outputs (raw fmi2Get*)",
                run_fmu(fmu2, args.seconds, args.substep, case, "raw"),
            ),
            ("plain Python plant", run_python(args.seconds, args.substep, case)),
            ("plain Python plant + all outputs", run_python(args.seconds, args.substep, case, True)),
        ]
        for layer, w in rows:
            print(f"{label:<14}{layer:<42}{w:>16.4f}{1.0 / w:>14.1f}")


if __name__ == "__main__":
    main()
