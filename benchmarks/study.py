"""Speed of the door study's scenarios, before and after: x real time per variant, in one run.

    python benchmarks/study.py [--ref GIT_REF] [--scenario scenarios/paper_numerical.yaml]
                               [--stop SECONDS] [--repeat N] [--set KEY=VALUE ...]

``--ref`` (default: the commit before the study's speed work, ``e30e871``) is exported with
``git archive`` into a temporary folder, its plant FMUs are built there from its own sources, and
each variant runs alternately with that tree and with this working tree (each run in a fresh
process, so that both see the same machine load). Prints the real-time factors (simulated time
/ wall time of the stepping loop, from ``run.json``, and simulated time / CPU time of the run) of
the best of ``--repeat`` runs per variant and version, and checks that the metrics agree (to
the round-off of reordered floating point). ``--set components.plant.isolation=none`` (dotted
keys, JSON or plain-text values, repeatable) overrides the scenario in both versions' runs.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
PY = sys.executable


def _export(ref: str, dest: pathlib.Path) -> None:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    env = dict(os.environ, PYTHONPATH=str(dest))
    subprocess.run(
        [
            PY,
            "-c",
            "import sys; from cosim.cli import entry_point; sys.argv = ['cosim', 'build-fmus'];"
            " sys.exit(entry_point())",
        ],
        cwd=dest,
        env=env,
        check=True,
        capture_output=True,
    )


def _overrides(stop: float, settings: list[str]) -> dict:
    """The scenario overrides: the stop time and each ``--set dotted.key=value``."""
    over: dict = {"time": {"stop": stop}}
    for item in settings:
        key, _, text = item.partition("=")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        *path, last = key.split(".")
        node = over
        for part in path:
            node = node.setdefault(part, {})
        node[last] = value
    return over


def _run(tree: pathlib.Path, scenario: str, variant: str, over: dict, out: pathlib.Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    code = (
        "import json, sys, time, cosim; c0 = time.process_time(); "
        "[r] = cosim.run_scenario(sys.argv[1], variant=sys.argv[2], out=sys.argv[3], "
        "progress=False, report=False, overrides=json.loads(sys.argv[4])); "
        "print(time.process_time() - c0); sys.exit(0 if r.ok else 1)"
    )
    stop = float(over["time"]["stop"])
    proc = subprocess.run(
        [PY, "-c", code, scenario, variant, str(out), json.dumps(over)],
        cwd=tree,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    cpu = float(proc.stdout.strip().splitlines()[-1])
    run = json.loads((out / variant / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())[variant]
    return {
        "rtf": float(run.get("real_time_factor") or stop / float(run["wall_time_s"])),
        "cpu_rtf": stop / cpu,
        "metrics": metrics,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="e30e871")
    ap.add_argument("--scenario", default="scenarios/paper_numerical.yaml")
    ap.add_argument("--variants", nargs="*", default=["model_based", "robust_adaptive"])
    ap.add_argument("--stop", type=float, default=24.0)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override")
    args = ap.parse_args(argv)
    over = _overrides(args.stop, args.set)
    with tempfile.TemporaryDirectory(prefix="study_bench_") as td:
        td = pathlib.Path(td)
        old = td / "old"
        old.mkdir()
        _export(args.ref, old)
        trees = {"before": old, "after": ROOT}
        best: dict = {}
        for rep in range(args.repeat):
            for variant in args.variants:
                for label, tree in trees.items():
                    r = _run(tree, args.scenario, variant, over, td / f"{label}_{rep}")
                    key = (variant, label)
                    if key not in best or r["cpu_rtf"] > best[key]["cpu_rtf"]:
                        best[key] = r
        sets = f"; {', '.join(args.set)}" if args.set else ""
        print(f"{args.scenario}, t = 0..{args.stop:g} s, best of {args.repeat}; before = {args.ref}{sets}")
        print(
            "x RT = simulated time / time of the run (wall: the stepping loop, from run.json; CPU: the "
            "process's CPU time for the whole run_scenario call, set-up included, robust to a loaded machine)"
        )
        print(
            f"{'variant':<18}{'before wall':>12}{'after wall':>12}{'before CPU':>12}{'after CPU':>12}"
            f"{'speed-up (CPU)':>16}   metrics max rel. diff"
        )
        for variant in args.variants:
            b, a = best[(variant, "before")], best[(variant, "after")]
            diffs = []
            for k, vb in b["metrics"].items():
                va = a["metrics"].get(k)
                if (
                    isinstance(vb, (int, float))
                    and not isinstance(vb, bool)
                    and isinstance(va, (int, float))
                    and k not in ("wall_time_s",)
                ):
                    diffs.append(abs(va - vb) / max(abs(vb), 1e-12))
            print(
                f"{variant:<18}{b['rtf']:>12.2f}{a['rtf']:>12.2f}{b['cpu_rtf']:>12.2f}{a['cpu_rtf']:>12.2f}"
                f"{a['cpu_rtf'] / b['cpu_rtf']:>15.2f}x   {max(diffs) if diffs else 0.0:.1e}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
