"""Per-step cost of ``isolation: process``: a chain of mass-spring-damper FMUs at 1 ms.

The same chain (m1.x -> m2.F -> ... , every output recorded) runs with every FMU in process and
with every FMU in its own host process, under both stepping rules: Jacobi (the isolated FMUs
are all started, then collected, so they step concurrently) and Gauss-Seidel (one after the
other: a strict ping-pong). The isolated runs are timed with the default (the waiting sides
poll for up to 1 ms before sleeping when every host and the master can have a CPU, else they
sleep at once), always spinning and never spinning (what sweep workers do). Prints the
stepping-loop wall time per step (results writing excluded; the host start-up is reported
apart) and the added cost per isolated FMU per step (target: under 20 us). ``--fmus 1`` is the
door study's case (one isolated plant).

    python benchmarks/isolation.py [--fmus 3] [--steps 20000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import yaml

from cosim.api import run_variant
from cosim.components import isolated
from cosim.scenario.loader import load_scenario
from cosim.testing import build_msd_fmu


def scenario(folder: Path, fmu: Path, n: int, steps: int, isolation: str, algorithm: str) -> Path:
    (folder / "fmus").mkdir(parents=True, exist_ok=True)
    shutil.copy(fmu, folder / "fmus" / fmu.name)
    comps = {
        f"m{i}": {"fmu": f"fmus/{fmu.name}", "isolation": isolation, "parameters": {"k": 1.0 + i, "c": 0.1}}
        for i in range(1, n + 1)
    }
    data = {
        "name": f"iso_{isolation}",
        "time": {"start": 0.0, "stop": steps * 0.001, "step": 0.001},
        "algorithm": algorithm,
        "components": comps,
        "connections": [
            {"from": f"m{i}.x", "to": f"m{i + 1}.F", "unit_conversion": False} for i in range(1, n)
        ],
    }
    path = folder / f"{isolation}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def timed(path: Path, out: Path) -> tuple[float, float]:
    """(stepping seconds, start-up seconds): the loop time is wall time minus initialization."""
    from cosim.execution.observers import Observer

    class Clock(Observer):
        def step_complete(self, k, t, bus):
            if k == 0:
                self.t0 = time.perf_counter()

        def finish(self, outcome):
            self.t1 = time.perf_counter()

    loaded = load_scenario(path)
    clock = Clock()
    t_start = time.perf_counter()
    r = run_variant(loaded, None, out, progress=False, observers=[clock])
    assert r.ok, r.outcome.stop_reason
    return clock.t1 - clock.t0, clock.t0 - t_start


def pipe_round_trip(n: int = 20000) -> float:
    """Seconds per one-byte ping-pong between two processes: the floor of the channel."""
    import os

    r1, w1 = os.pipe()
    r2, w2 = os.pipe()
    pid = os.fork()
    if pid == 0:
        for _ in range(n):
            os.read(r1, 1)
            os.write(w2, b"K")
        os._exit(0)
    t = time.perf_counter()
    for _ in range(n):
        os.write(w1, b"S")
        os.read(r2, 1)
    dt = time.perf_counter() - t
    os.waitpid(pid, 0)
    return dt / n


def best(folder: Path, fmu: Path, a, isolation: str, algorithm: str) -> tuple[float, float]:
    """(loop seconds, start-up seconds), the best of ``a.repeat`` runs."""
    path = scenario(folder, fmu, a.fmus, a.steps, isolation, algorithm)
    runs = [timed(path, folder / f"out{i}") for i in range(a.repeat)]
    return min(r[0] for r in runs), min(r[1] for r in runs)


def show(algorithm: str, label: str, res: tuple[float, float], a, extra: str = "") -> None:
    print(
        f"{algorithm:12s} {label:24s}: {1e6 * res[0] / a.steps:8.1f} us/step for {a.fmus} FMUs "
        f"(start-up {res[1]:.2f} s){extra}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmus", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fmu = build_msd_fmu(2, tmp / "build")
        for algorithm in ("jacobi", "gauss-seidel"):
            base = best(tmp / algorithm / "none", fmu, a, "none", algorithm)
            show(algorithm, "in process", base, a)
            for label, env in (("default", None), ("always spin", "1000"), ("never spin", "0")):
                isolated.shutdown_hosts()
                saved = isolated.SPIN_S, os.environ.get("COSIM_SPIN_US")
                if env is not None:
                    os.environ["COSIM_SPIN_US"] = env
                    isolated.SPIN_S = float(env) * 1e-6
                try:
                    res = best(tmp / algorithm / label.replace(" ", "_"), fmu, a, "process", algorithm)
                finally:
                    isolated.SPIN_S = saved[0]
                    if saved[1] is None:
                        os.environ.pop("COSIM_SPIN_US", None)
                    else:
                        os.environ["COSIM_SPIN_US"] = saved[1]
                extra = (res[0] - base[0]) / a.steps / a.fmus
                show(algorithm, f"isolated, {label}", res, a, f"  +{1e6 * extra:.1f} us per FMU per step")
        print("target: under 20 us added per isolated FMU per step")
        print(
            f"pipe round trip between two processes: {1e6 * pipe_round_trip():.1f} us "
            f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
        )


if __name__ == "__main__":
    main()
