"""Per-step overhead of the orchestrator against a hand-written fmpy loop.

Both run the same system in one process: two mass-spring-damper FMUs (the C test FMU,
FMI 2.0) coupled by a linear spring, Jacobi exchange, 1 ms step, every output recorded.
(a) ``cosim`` through the scenario file machinery; (b) the loop a user would write with
fmpy's FMU2Slave API: setReal / doStep / getReal, the spring in plain Python, results in a
preallocated numpy array. Prints wall time per step and the ratio a / b (target <= 1.3).

    python benchmarks/overhead.py [--steps 20000] [--repeat 5]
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
from fmpy.fmi2 import FMU2Slave

from cosim.api import run_variant
from cosim.scenario.loader import load_scenario
from cosim.testing import build_msd_fmu

M1 = dict(m=1.0, k=1.0, c=0.1, x0=1.0, v0=0.0)
M2 = dict(m=2.0, k=2.0, c=0.2, x0=0.0, v0=0.0)
KC, CC, STEP = 5.0, 0.5, 0.001


def scenario_file(folder: Path, fmu: Path, steps: int) -> Path:
    (folder / "fmus").mkdir(parents=True, exist_ok=True)
    shutil.copy(fmu, folder / "fmus" / fmu.name)
    data = {
        "name": "overhead",
        "time": {"start": 0.0, "stop": steps * STEP, "step": STEP},
        "components": {
            "m1": {"fmu": f"fmus/{fmu.name}", "parameters": M1},
            "m2": {"fmu": f"fmus/{fmu.name}", "parameters": M2},
            "spring": {"python": "cosim.blocks:Spring", "parameters": {"k": KC, "c": CC}},
        },
        "connections": [
            "m1.x -> spring.x1",
            "m1.v -> spring.v1",
            "m2.x -> spring.x2",
            "m2.v -> spring.v2",
            "spring.f1 -> m1.F",
            "spring.f2 -> m2.F",
        ],
    }
    path = folder / "overhead.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_cosim(path: Path, out: Path) -> float:
    """Wall seconds of the stepping loop only (results writing excluded, as in the baseline)."""
    loaded = load_scenario(path)
    result = run_variant(loaded, None, out, progress=False)
    assert result.ok, result.outcome.stop_reason
    return result.outcome.wall_time_s


def run_fmpy(fmu: Path, steps: int) -> float:
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu))
    masses = []
    for name, params in (("m1", M1), ("m2", M2)):
        s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzip,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        s.instantiate()
        s.setReal([vr[k] for k in params], list(params.values()))
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        masses.append(s)
    m1, m2 = masses
    out_vrs = [vr["x"], vr["v"], vr["a"]]
    int_vrs, bool_vrs, f_vr = [vr["steps"]], [vr["moving"]], [vr["F"]]
    rec = np.zeros((steps + 1, 12))
    t0 = time.perf_counter()
    y1, y2 = m1.getReal(out_vrs), m2.getReal(out_vrs)
    f = KC * (y2[0] - y1[0]) + CC * (y2[1] - y1[1])
    for k in range(steps):
        t = k * STEP
        m1.setReal(f_vr, [f])
        m2.setReal(f_vr, [-f])
        f_next = KC * (y2[0] - y1[0]) + CC * (y2[1] - y1[1])  # the spring sees x(t)
        m1.doStep(t, STEP)
        m2.doStep(t, STEP)
        y1, y2 = m1.getReal(out_vrs), m2.getReal(out_vrs)
        n1, n2 = m1.getInteger(int_vrs), m2.getInteger(int_vrs)
        b1, b2 = m1.getBoolean(bool_vrs), m2.getBoolean(bool_vrs)
        rec[k + 1, :3] = y1
        rec[k + 1, 3:6] = y2
        rec[k + 1, 6], rec[k + 1, 7], rec[k + 1, 8], rec[k + 1, 9] = n1[0], n2[0], b1[0], b2[0]
        rec[k + 1, 10], rec[k + 1, 11] = f_next, -f_next
        f = f_next
    wall = time.perf_counter() - t0
    for s in masses:
        s.terminate()
        s.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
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
        fmu = build_msd_fmu(2, tmp / "build")
        path = scenario_file(tmp / "scenario", fmu, args.steps)
        a = min(run_cosim(path, tmp / f"out{i}") for i in range(args.repeat))
        b = min(run_fmpy(fmu, args.steps) for _ in range(args.repeat))
    us = 1e6 / args.steps
    print(f"two FMUs + Python spring, {args.steps} steps of {STEP} s, best of {args.repeat}")
    print(f"(a) cosim orchestrator : {a * us:7.2f} us/step")
    print(f"(b) hand-written fmpy  : {b * us:7.2f} us/step")
    print(f"overhead ratio a/b     : {a / b:7.3f}   (target <= 1.3)")


if __name__ == "__main__":
    main()
