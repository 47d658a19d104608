"""Speed of the door-and-robot plant FMU (fmus/DoorRobot.fmu) at a 1 ms communication step.

Prints wall-clock seconds per simulated second (and the real-time factor) for
  1. zero inputs (the arm falls freely under gravity with friction; the base rolls),
  2. a grasped pull (handle held at -60 deg, the door pulled open by a Jacobian-transpose law
     computed in this script from the nominal arm model; the controller's own cost is excluded),
each through fmpy: doStep alone; doStep + every output after every step through fmpy's
getReal/getBoolean (which build ctypes arrays per call); doStep + every output through the raw
fmi2GetReal/fmi2GetBoolean with preallocated arrays, one call per type (what cosim's FMU component
does); plus the plain-Python plant (no FMI layer) without and with its outputs built every step.
Each of these rows runs on the plant's Python path ($DOORROBOT_PLANT_CORE=python) and on its
native core (cosim/door/plant_core.cpp), interleaved, best of --repeat: before/after in one run.

In the same run, the native MuJoCo plant (fmus/DoorRobotNative.fmu, C, no Python at run time):
contact model (wheels, pads) and ideal model (the Pinocchio plant's structure), through fmpy
(doStep alone; doStep + every Real output through the raw fmi2GetReal), and through the plain C host
(cosim/door/native/host/fmi2_host.c, compiled here; doStep + every Real output each step), which
shows the plant's own cost without the Python caller. The grasped pull on the contact model holds
the lever between the pads (gamma = pi/2 + theta) and adds the fingers' weight to the law.

The native plant's default integrator is implicitfast (one MuJoCo step per 1 ms step); RK4 rows
(4 forward passes a step, the integrator of the cross-validation) are beside it. ``--compare
PATH`` adds the native rows of another build of DoorRobotNative.fmu (e.g. an older commit's) to the
same run, interleaved with this build's, for before/after figures on a shared machine. ``--repeat N``
takes the best of N runs of each native row (default 3).

    python benchmarks/plant.py [--seconds 5] [--substep 0.001] [--no-pinocchio] [--no-mujoco]
                               [--compare PATH] [--repeat N]
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from cosim.door import robot  # noqa: E402
from cosim.door.build import build_door_fmus  # noqa: E402
from cosim.door.native.build import build_native_fmus  # noqa: E402
from cosim.door.plant import DoorRobotPlant  # noqa: E402
from cosim.door.plant_core import ENV as CORE_ENV  # noqa: E402
from cosim.door.plant_core_build import compile_core  # noqa: E402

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
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(n):
            fmu.doStep(k * H, H)
            if read:
                read()
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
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
        wall = cpu = 0.0
        tau = pull_inputs(np.array(fmu.getReal(vq)), f)
        for k in range(n):
            if k % 10 == 0:
                tau = pull_inputs(np.array(fmu.getReal(vq)), f)
                fmu.setReal(vt, list(tau))
            t0, c0 = time.perf_counter(), time.process_time()
            fmu.doStep(k * H, H)
            if read:
                read()
            wall += time.perf_counter() - t0
            cpu += time.process_time() - c0
        assert fmu.getBoolean([vr["grasped"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    return wall / seconds, cpu / seconds


def run_python(seconds, substep, case, read_outputs=False, core=None):
    p = DoorRobotPlant(core=core)
    p.params["substep"] = substep
    if case == "grasp":
        params, q = grasp_params(substep)
        p.params.update(params)
    p.initialize()
    outputs = getattr(p, "output_values", p.refresh)  # refresh(): plants before output_values()
    n = int(round(seconds / H))
    th = -math.radians(60.0)
    f = K_HANDLE * th / 0.1 * np.array([0.0, -math.sin(th), math.cos(th)]) + np.array([-4.0, 0.0, 0.0])
    wall = cpu = 0.0
    for k in range(n):
        if case == "grasp" and k % 10 == 0:
            p.tau[:] = pull_inputs(p.y[3:8], f)
        t0, c0 = time.perf_counter(), time.process_time()
        p.do_step(k * H, H)
        if read_outputs:
            outputs()
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
    return wall / seconds, cpu / seconds


PIN_LAYERS = (
    ("DoorRobot.fmu (Pinocchio, RK4), fmpy, doStep only", "fmu", None),
    ("DoorRobot.fmu, fmpy, doStep + all outputs (fmpy get*)", "fmu", "fmpy"),
    ("DoorRobot.fmu, fmpy, doStep + all outputs (raw fmi2Get*)", "fmu", "raw"),
    ("plain Python plant", "python", False),
    ("plain Python plant + all outputs", "python", True),
)


def pinocchio_rows(fmu2, core_lib, args, case):
    """The Pinocchio plant's rows, each on its Python path and on its native core
    (``$DOORROBOT_PLANT_CORE=python`` / ``plant_core``), interleaved, best of ``--repeat``."""
    best: dict = {}
    for _ in range(args.repeat):
        for layer, kind, read in PIN_LAYERS:
            for core in ("python path", "native core"):
                saved = os.environ.get(CORE_ENV)
                os.environ[CORE_ENV] = "python" if core == "python path" else ""
                try:
                    if kind == "fmu":
                        r = run_fmu(fmu2, args.seconds, args.substep, case, read)
                    else:
                        lib = False if core == "python path" else core_lib
                        r = run_python(args.seconds, args.substep, case, read, lib)
                finally:
                    if saved is None:
                        os.environ.pop(CORE_ENV)
                    else:
                        os.environ[CORE_ENV] = saved
                key = (layer, core)
                best[key] = min(best.get(key, r), r)
    return [(f"{layer} [{core}]", w) for (layer, core), w in best.items()]


def native_params(case, model, substep, integrator=0):
    p = {"model": {"contact": 0, "ideal": 1}[model], "substep": substep, "integrator": integrator}
    if case == "grasp":
        th = -math.radians(60.0)
        tip = np.array([0.66, -0.19 + 0.1 * math.cos(th), 0.76 + 0.1 * math.sin(th)])
        gamma = math.pi / 2 + th if model == "contact" else 0.0
        q = robot.inverse_kinematics(tip, math.pi / 2, gamma)
        p.update({f"q0[{i + 1}]": q[i] for i in range(5)}, handle_angle0=th, grasp0=True)
    return p


def open_native(path, params):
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
        elif isinstance(v, int):
            fmu.setInteger([vr[k]], [v])
        else:
            fmu.setReal([vr[k]], [float(v)])
    fmu.exitInitializationMode()
    return fmu, vr, (outs, bouts), d, md


def run_native(path, seconds, substep, case, model, read_outputs, integrator=0):
    n = int(round(seconds / H))
    fmu, vr, outs, _, _ = open_native(path, native_params(case, model, substep, integrator))
    read = output_reader(fmu, outs, read_outputs) if read_outputs else None
    wall = cpu = 0.0
    if case == "grasp":
        fmu.setBoolean([vr["grasp"]], [True])
        vq = [vr[f"q[{i}]"] for i in range(1, 6)]
        vt = [vr[f"tau[{i}]"] for i in range(1, 6)]
        th = -math.radians(60.0)
        f = K_HANDLE * th / 0.1 * np.array([0.0, -math.sin(th), math.cos(th)]) + np.array([-4.0, 0.0, 0.0])
        fingers = np.array([0.0, 0.0, 0.1 * 9.81]) if model == "contact" else np.zeros(3)
    vqd = [vr[f"qd[{i}]"] for i in range(1, 6)]
    for k in range(n):
        if case == "grasp" and k % 10 == 0:
            q = np.array(fmu.getReal(vq))
            tau = pull_inputs(q, f) + ARM.position_jacobian(q).T @ fingers
            if model == "contact":  # the pads transmit no moment to speak of: damp the wrist
                tau = tau - np.array([0.0, 0.0, 0.0, 1.0, 0.02]) * np.array(fmu.getReal(vqd))
            fmu.setReal(vt, list(tau))
        t0, c0 = time.perf_counter(), time.process_time()
        fmu.doStep(k * H, H)
        if read:
            read()
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
    grasped = fmu.getBoolean([vr["grasped"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    return (wall / seconds, cpu / seconds), grasped


def run_c_host(path, seconds, substep, case, model, integrator=0):
    """The plain C host: zero inputs (the grasp case holds the pull torques of the start pose)."""
    import subprocess
    import tempfile

    from cosim.door.native.build import HERE as NATIVE
    from cosim.testing.cfmu import fmi_headers_dir

    with tempfile.TemporaryDirectory() as td:
        exe = pathlib.Path(td) / "host"
        subprocess.run(
            [
                "gcc",
                "-O2",
                f"-I{fmi_headers_dir()}",
                str(NATIVE / "host" / "fmi2_host.c"),
                "-o",
                str(exe),
                "-ldl",
            ],
            check=True,
        )
        prm = native_params(case, model, substep, integrator)
        fmu, vr, (reals, _), d, md = open_native(path, prm)
        fmu.terminate()
        fmu.freeInstance()
        args = [str(exe), d, md.coSimulation.modelIdentifier, md.guid, str(int(round(seconds / H)))]
        for k, v in prm.items():
            args.append(
                f"b{vr[k]}={int(v)}"
                if isinstance(v, bool)
                else f"i{vr[k]}={v}"
                if isinstance(v, int)
                else f"r{vr[k]}={float(v)!r}"
            )
        if case == "grasp":
            q = np.array([prm[f"q0[{i + 1}]"] for i in range(5)])
            th = -math.radians(60.0)
            f = K_HANDLE * th / 0.1 * np.array([0.0, -math.sin(th), math.cos(th)]) + np.array(
                [-4.0, 0.0, 0.0]
            )
            fingers = np.array([0.0, 0.0, 0.1 * 9.81]) if model == "contact" else np.zeros(3)
            tau = pull_inputs(q, f) + ARM.position_jacobian(q).T @ fingers
            args += [f"r{vr[f'tau[{i + 1}]']}={tau[i]!r}" for i in range(5)] + [f"b{vr['grasp']}=1"]
        args += ["each"] + [f"o{r}" for r in reals]
        proc = subprocess.run(args, capture_output=True, text=True, check=True)
        wall = float(next(ln.split()[1] for ln in proc.stderr.splitlines() if ln.startswith("wall ")))
        cpu = float(next(ln.split()[1] for ln in proc.stderr.splitlines() if ln.startswith("cpu ")))
    return wall / seconds, cpu / seconds


NATIVE_LAYERS = ("fmpy, doStep only", "fmpy, doStep + all outputs", "plain C host, doStep + all outputs")


def run_native_layer(layer, path, args, case, model, integ):
    """((wall, cpu) per simulated second, grasped at the end) of one native row."""
    if layer.startswith("plain C host"):
        return run_c_host(path, args.seconds, args.substep, case, model, integ), True
    read = "raw" if "outputs" in layer else None
    return run_native(path, args.seconds, args.substep, case, model, read, integ)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per case")
    ap.add_argument("--substep", type=float, default=1e-3, help="RK4 sub-step (s)")
    ap.add_argument("--no-pinocchio", action="store_true", help="only the native plant")
    ap.add_argument("--compare", type=pathlib.Path, help="another DoorRobotNative.fmu: its native rows too")
    ap.add_argument("--repeat", type=int, default=3, help="best of N for each native and Pinocchio row")
    ap.add_argument("--no-mujoco", action="store_true", help="only the Pinocchio plant")
    args = ap.parse_args(argv)
    global ARM
    ARM = robot.ArmModel()
    fmu2, _ = build_door_fmus(REPO / "fmus")
    native, _ = build_native_fmus(REPO / "fmus")
    try:
        load = " (load average {:.2f} {:.2f} {:.2f})".format(*os.getloadavg())
    except OSError:
        load = ""
    print(
        f"communication step {H * 1e3:g} ms, sub-step {args.substep * 1e3:g} ms, "
        f"{args.seconds:g} s simulated per case, {os.cpu_count()} cores{load}"
    )
    print(
        f"{'case':<14}{'plant / layer':<66}{'wall s/sim s':>13}{'x real time':>12}{'CPU s/sim s':>13}{'x (CPU)':>9}"
    )
    core_lib = compile_core()
    for case, label in (("zero", "zero inputs"), ("grasp", "grasped pull")):
        rows = []
        if not args.no_pinocchio:
            rows += pinocchio_rows(fmu2, core_lib, args, case)
        if args.no_mujoco:
            builds = []
        else:
            builds = [("", native)] + ([("[compare] ", args.compare)] if args.compare else [])
        for model, integ, iname in (
            ()
            if args.no_mujoco
            else (
                ("contact", 0, "implicitfast, default"),
                ("contact", 2, "RK4"),
                ("ideal", 0, "implicitfast, default"),
                ("ideal", 2, "RK4"),
            )
        ):
            # best of N, the builds interleaved (the native runs are short; a shared machine
            # scatters single runs)
            best: dict = {}
            for _ in range(args.repeat):
                for b, path in builds:
                    for layer in NATIVE_LAYERS:
                        (w, ok) = run_native_layer(layer, path, args, case, model, integ)
                        key = (b, layer)
                        best[key] = min(best.get(key, w), w)
                        if case == "grasp" and not ok:
                            print(
                                f"  ({b}{model}, {iname}, {layer}: the open-loop pull worked the lever out of the pads)"
                            )
            for (b, layer), w in best.items():
                rows.append((f"{b}DoorRobotNative.fmu ({model}, {iname}), {layer}", w))
        for layer, (w, c) in rows:
            print(f"{label:<14}{layer:<66}{w:>13.4f}{1.0 / w:>12.1f}{c:>13.4f}{1.0 / max(c, 1e-9):>9.1f}")


if __name__ == "__main__":
    main()
