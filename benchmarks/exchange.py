"""Per-step cost of the exchange: an oscillator driving a feedthrough FMU with ports of every type.

Both run the same chain in one process, 1 ms step, Jacobi: the C mass-spring-damper (FMI 3.0,
the oscillator) drives the C "all types" feedthrough (FMI 3.0, ``AllTypes3``: inputs and
outputs of every FMI 3 type, arrays, strings, binaries) through ``osc.x -> ft.Float64_in``;
``osc.x`` and ``ft.Float64_out`` are recorded.

(a) cosim: sets only the connected input, reads only the connected or recorded outputs;
(b) the same cosim system forced to the old behaviour: every input written and every output
    of every type read each step (``driven_inputs`` / ``read_outputs`` = everything, except
    the feedthrough's ``guarded_in``, which refuses to be set);
(c) a hand-written fmpy loop doing the same exchange as (a): setFloat64 / doStep x2 /
    getFloat64 x2, results in a preallocated numpy array.

Prints CPU time per step (thread time, so that other jobs on the machine matter less) and the
ratios a/c and b/c (target a/c <= 1).

    python benchmarks/exchange.py [--steps 20000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from cosim.execution.master import Master
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.testing import build_msd_fmu
from cosim.testing.types_fmu import build_types_fmu

STEP = 0.001


def scenario_file(folder: Path, osc: Path, ft: Path, steps: int) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for f in (osc, ft):
        shutil.copy(f, folder / f.name)
    data = {
        "name": "exchange",
        "time": {"start": 0.0, "stop": steps * STEP, "step": STEP},
        "components": {"osc": {"fmu": osc.name, "parameters": {"c": 0.0}}, "ft": {"fmu": ft.name}},
        "connections": ["osc.x -> ft.Float64_in"],
        "record": ["osc.x", "ft.Float64_out"],
    }
    path = folder / "exchange.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


CLOCK = time.thread_time  # CPU time of this thread: robust against other jobs on the machine


def run_cosim(path: Path, everything: bool) -> float:
    """CPU seconds of the master's run (initialization included, as in the fmpy loop)."""
    system = build_system(load_scenario(path))
    if everything:
        for c in system.components:
            c.read_outputs = None
            c.driven_inputs = {p: set(range(port.size)) for p, port in c.inputs.items() if p != "guarded_in"}
    master = Master(system, progress=False)
    t0 = CLOCK()
    outcome = master.run()
    cpu = CLOCK() - t0
    assert outcome.status == "completed", outcome.stop_reason
    return cpu


def run_fmpy(osc_fmu: Path, ft_fmu: Path, steps: int) -> float:
    slaves, unzips, vrs = [], [], []
    for fmu, name in ((osc_fmu, "osc"), (ft_fmu, "ft")):
        md = read_model_description(str(fmu))
        vrs.append({v.name: v.valueReference for v in md.modelVariables})
        unzip = extract(str(fmu))
        s = FMU3Slave(
            guid=md.guid,
            unzipDirectory=unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        slaves.append(s)
        unzips.append(unzip)
    osc, ft = slaves
    t0 = CLOCK()
    for s in slaves:
        s.instantiate()
    osc.setFloat64([vrs[0]["c"]], [0.0])
    for s in slaves:
        s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
    x_vr, in_vr, out_vr = [vrs[0]["x"]], [vrs[1]["Float64_in"]], [vrs[1]["Float64_out"]]
    rec = np.zeros((steps + 1, 2))
    x = osc.getFloat64(x_vr)
    rec[0] = x[0], ft.getFloat64(out_vr)[0]
    for k in range(steps):
        t = k * STEP
        ft.setFloat64(in_vr, x)
        osc.doStep(t, STEP)
        ft.doStep(t, STEP)
        x = osc.getFloat64(x_vr)
        rec[k + 1, 0] = x[0]
        rec[k + 1, 1] = ft.getFloat64(out_vr)[0]
    for s in slaves:
        s.terminate()
    wall = CLOCK() - t0
    for s in slaves:
        s.freeInstance()
    for u in unzips:
        shutil.rmtree(u, ignore_errors=True)
    return wall


def main():
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        osc, ft = build_msd_fmu(3, tmp / "build"), build_types_fmu(3, tmp / "build")
        path = scenario_file(tmp / "scenario", osc, ft, args.steps)
        a, b, c = [], [], []
        for _ in range(args.repeat):  # interleaved, so machine load hits all three alike
            a.append(run_cosim(path, everything=False))
            b.append(run_cosim(path, everything=True))
            c.append(run_fmpy(osc, ft, args.steps))
        a, b, c = min(a), min(b), min(c)
    us = 1e6 / args.steps
    print(
        f"oscillator -> all-types feedthrough (FMI 3.0), {args.steps} steps of {STEP} s, best of {args.repeat}"
    )
    print(f"(a) cosim, only what is connected/recorded : {a * us:7.2f} us/step")
    print(f"(b) cosim, every port every step (before)  : {b * us:7.2f} us/step")
    print(f"(c) hand-written fmpy loop                 : {c * us:7.2f} us/step")
    print(f"ratio a/c {a / c:6.3f} (target <= 1)   ratio b/c {b / c:6.3f}")


if __name__ == "__main__":
    main()
