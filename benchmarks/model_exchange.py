"""Per-communication-step cost of cosim's Model Exchange adapter against fmpy's own ME loop.

Same FMU (the C test models, FMI 2.0), same solver (CVode, BDF, dense, same relative
tolerance, atol = rtol * nominal), same communication / output interval, no inputs. (a) cosim
runs the FMU alone through ``Master`` (recorder included); (b) ``fmpy.simulate_fmu(...,
fmi_type="ModelExchange", output_interval=step)``, which samples every output once per
interval. Both include instantiation; the run is long enough for that to be noise. Prints
microseconds per step and the ratio a / b (target <= 1.5). Also the RK4 solver per step.

    python benchmarks/model_exchange.py [--stop 20] [--step 0.001] [--repeat 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import fmpy
import yaml

from cosim.execution.master import Master
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.testing.mefmu import build_me_fmu


def cosim_run(fmu: Path, folder: Path, stop: float, step: float, **spec) -> float:
    sc = folder / f"{fmu.stem}-{spec.get('solver', 'cvode')}.yaml"
    sc.write_text(
        yaml.safe_dump(
            {
                "name": "bench",
                "time": {"start": 0.0, "stop": stop, "step": step},
                "components": {"m": {"fmu": str(fmu), "interface": "model-exchange", **spec}},
            }
        )
    )
    system = build_system(load_scenario(sc))
    t0 = time.perf_counter()
    outcome = Master(system, progress=False).run()
    wall = time.perf_counter() - t0
    assert outcome.status == "completed", outcome.stop_reason
    return wall


def fmpy_run(fmu: Path, stop: float, step: float, rtol: float) -> float:
    t0 = time.perf_counter()
    fmpy.simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        stop_time=stop,
        relative_tolerance=rtol,
        output_interval=step,
        record_events=False,
        validate=False,
    )
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--step", type=float, default=0.001)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rtol", type=float, default=1e-6)
    args = ap.parse_args()
    n = round(args.stop / args.step)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"{n} communication steps of {args.step} s, CVode rtol {args.rtol}; best of {args.repeat}")
        for model in ("vdp", "ball", "stair"):
            fmu = build_me_fmu(model, 2, folder, cs=False)
            a = min(
                cosim_run(fmu, folder, args.stop, args.step, tolerance=args.rtol) for _ in range(args.repeat)
            )
            b = min(fmpy_run(fmu, args.stop, args.step, args.rtol) for _ in range(args.repeat))
            r = min(cosim_run(fmu, folder, args.stop, args.step, solver="rk4") for _ in range(args.repeat))
            print(
                f"{model:6s} cosim CVode {a / n * 1e6:7.1f} us/step   fmpy CVode {b / n * 1e6:7.1f} us/step   "
                f"ratio {a / b:.2f} (target <= 1.5)   cosim RK4 {r / n * 1e6:6.1f} us/step"
            )


if __name__ == "__main__":
    main()
