"""CPU time per step of the door study's controllers and planner alone, before and after, in one run.

    python benchmarks/controller.py [--ref GIT_REF] [--stop SECONDS] [--repeat N] [--block STEPS]

A run of ``scenarios/paper_numerical.yaml`` (model-based, this tree, plant in process) records the
controller's inputs at every 1 ms step. Each controller variant (``ModelBased``,
``RobustAdaptive``) and the planner are then replayed on those recorded inputs, through the same
``PythonComponent`` adapter and buffer layout as in a scenario (``do_step``), once with the code of
``--ref`` (exported with ``git archive``; default ``HEAD``) and once with this working tree, each
in a fresh process, alternately ``--repeat`` times. The controllers' outputs do not feed back, so
both versions see the same inputs; their outputs are compared (largest difference of ``tau`` and
``tau_wheel`` relative to the largest torque).

Per-step figures are CPU time (``time.process_time``) of blocks of ``--block`` steps, the best
block per phase class: free (approach, m = 0), turn (handle turned and held, m = 2), pull
(m = 1); the planner's is the best block over the run.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PY = sys.executable
SCENARIO = "scenarios/paper_numerical.yaml"
CLASSES = {"turn": "rotate & clench (m = 2)", "pull": "pull (m = 1)", "free": "approach (m = 0)"}
VARIANTS = {"model_based": "ModelBased", "robust_adaptive": "RobustAdaptive"}


def _record(stop: float, dest: pathlib.Path) -> pathlib.Path:
    """Run the scenario with this tree and save the controller's inputs per step (npz)."""
    sys.path.insert(0, str(ROOT))
    import yaml

    import cosim
    from cosim.results.store import read_signals

    [r] = cosim.run_scenario(
        str(ROOT / SCENARIO),
        variant="model_based",
        out=str(dest / "rec"),
        progress=False,
        report=False,
        overrides={"time": {"stop": stop}},
        isolation="none",
    )
    if not r.ok:
        raise SystemExit("the recording run failed")
    _, names, data = read_signals(dest / "rec" / "model_based" / "signals.csv")
    col = {n: i for i, n in enumerate(names)}
    scenario = yaml.safe_load((ROOT / SCENARIO).read_text())
    sources = {}
    for conn in scenario["connections"]:
        src, _, dst = (s.strip() for s in conn.partition("->"))
        if dst.startswith("controller."):
            sources[dst.split(".", 1)[1]] = src
    inputs = {}
    for port, src in sources.items():
        cols = [i for n, i in col.items() if n == src or n.startswith(src + "[")]
        inputs[port] = data[:, cols]
    path = dest / "inputs.npz"
    np.savez(path, dt=float(scenario["time"]["step"]), **inputs)
    return path


def _worker(inputs: str, block: int) -> None:
    """In the tree on PYTHONPATH: replay the recorded inputs; print per-step figures as JSON."""
    import time

    from cosim.components.python import PythonComponent

    rec = np.load(inputs)
    dt = float(rec["dt"])
    n = len(rec["q"])
    result: dict = {}
    folder = ROOT / "scenarios"

    def bound(spec, params):
        comp = PythonComponent(spec.rsplit(":", 1)[1], spec, folder, params, 1, spec)
        comp.assign_offsets(0)
        bus = np.zeros(sum(p.size for p in comp.outputs.values()))
        comp.bind(bus, 0, np.zeros(sum(p.size for p in comp.inputs.values())))
        return comp, bus

    for variant, cls in VARIANTS.items():
        comp, bus = bound(f"cosim.door.controllers:{cls}", {"model_error": 0.1})
        rows = np.zeros((n, len(comp.in_buf)))
        for name, port in comp.inputs.items():
            a = comp.in_offsets[name]
            rows[:, a : a + port.size] = rec[name]
        comp.in_buf[:] = rows[0]
        comp.initialize(0.0, n * dt)
        comp.start(0.0)
        outs = [comp.out_offsets[p] for p in ("tau", "tau_wheel")]
        sel = np.r_[outs[0] : outs[0] + 5, outs[1] : outs[1] + 2]
        m_col = comp.out_offsets["n_constraints"]
        best = dict.fromkeys(CLASSES, float("inf"))
        in_buf, clock, do_step = comp.in_buf, time.process_time, comp.do_step
        for k0 in range(1, n - block + 1, block):
            ms = set()
            c0 = clock()
            for k in range(k0, k0 + block):
                in_buf[:] = rows[k]
                do_step((k - 1) * dt, dt)
                ms.add(bus[m_col])
            c1 = clock()
            if len(ms) == 1:
                m = int(ms.pop())
                cls_name = {0: "free", 1: "pull", 2: "turn"}[m]
                best[cls_name] = min(best[cls_name], (c1 - c0) / block)
        result[variant] = {"us": {k: v * 1e6 for k, v in best.items()}}
        # a second, untimed replay keeps the outputs for the comparison of versions
        comp, bus = bound(f"cosim.door.controllers:{cls}", {"model_error": 0.1})
        comp.in_buf[:] = rows[0]
        comp.initialize(0.0, n * dt)
        comp.start(0.0)
        tau = np.zeros((n, 7))
        tau[0] = bus[sel]
        for k in range(1, n):
            comp.in_buf[:] = rows[k]
            comp.do_step((k - 1) * dt, dt)
            tau[k] = bus[sel]
        np.save(f"{inputs}.{variant}.{os.getpid()}.npy", tau)
        result[variant]["outputs"] = f"{inputs}.{variant}.{os.getpid()}.npy"
    planner, _ = bound(
        "cosim.door.planner:DoorPlanner",
        {
            "t_approach": [0.0, 4.0],
            "t_rotate": [5.0, 11.0],
            "t_pull": [12.0, 22.0],
            "lambda_ad": [0.5, 0.5],
            "base_excursion": 0.03,
            "base_excursion_time": [0.0, 3.5],
        },
    )
    planner.initialize(0.0, n * dt)
    planner.start(0.0)
    best_p = float("inf")
    for k0 in range(1, n - block + 1, block):
        c0 = time.process_time()
        for k in range(k0, k0 + block):
            planner.do_step((k - 1) * dt, dt)
        best_p = min(best_p, (time.process_time() - c0) / block)
    result["planner"] = best_p * 1e6
    print(json.dumps(result))


def _export(ref: str, dest: pathlib.Path) -> None:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


def _run(tree: pathlib.Path, inputs: pathlib.Path, block: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    proc = subprocess.run(
        [PY, str(pathlib.Path(__file__).resolve()), "--worker", str(inputs), "--block", str(block)],
        cwd=tree,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="HEAD")
    ap.add_argument("--stop", type=float, default=24.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--block", type=int, default=250)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        _worker(args.worker, args.block)
        return 0
    with tempfile.TemporaryDirectory(prefix="controller_bench_") as td:
        td = pathlib.Path(td)
        inputs = _record(args.stop, td)
        old = td / "old"
        old.mkdir()
        _export(args.ref, old)
        trees = {"before": old, "after": ROOT}
        best: dict = {}
        outputs: dict = {}
        for _ in range(args.repeat):
            for label, tree in trees.items():
                r = _run(tree, inputs, args.block)
                for variant in VARIANTS:
                    outputs[(variant, label)] = r[variant]["outputs"]
                    for c, us in r[variant]["us"].items():
                        key = (variant, c, label)
                        best[key] = min(best.get(key, float("inf")), us)
                best[("planner", label)] = min(best.get(("planner", label), float("inf")), r["planner"])
        print(
            f"{SCENARIO} inputs of 0..{args.stop:g} s replayed; before = {args.ref}; CPU time per step, "
            f"best block of {args.block} steps over {args.repeat} runs per version"
        )
        print(
            f"{'block':<16}{'phase':<26}{'before us':>10}{'after us':>10}{'speed-up':>10}   outputs max rel. diff"
        )
        for variant in VARIANTS:
            a = np.load(outputs[(variant, "after")])
            b = np.load(outputs[(variant, "before")])
            diff = float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
            for c, title in CLASSES.items():
                ub, ua = best[(variant, c, "before")], best[(variant, c, "after")]
                print(f"{variant:<16}{title:<26}{ub:>10.1f}{ua:>10.1f}{ub / ua:>9.2f}x   {diff:.1e}")
        ub, ua = best[("planner", "before")], best[("planner", "after")]
        print(f"{'planner':<16}{'all':<26}{ub:>10.1f}{ua:>10.1f}{ub / ua:>9.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
