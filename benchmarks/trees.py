"""One benchmark script, run alternately with an older tree and with this one: figures in one run.

    python benchmarks/trees.py --ref a0c0c24 [--repeat 5] [--pattern REGEX] -- benchmarks/overhead.py --repeat 1

``--ref`` is exported with ``git archive`` into a temporary folder; each tree runs its own copy of
the script (the same measurement written against that tree's module paths; give an absolute path
to run one file in both), with ``PYTHONPATH`` set to that tree, in a fresh process each time,
alternating, so that both see the same machine load. Every number the
script prints on a line that matches ``--pattern`` (default: lines ending in ``us/step``) is a
figure; the best (lowest) of ``--repeat`` runs per figure and tree is printed with the ratio
new / old. Lower is better for time-per-step figures; use ``--higher`` for rates (x real time).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def export(ref: str, dest: pathlib.Path) -> None:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    fmus = ROOT / "fmus"
    if fmus.is_dir() and not (dest / "fmus").exists():
        (dest / "fmus").symlink_to(fmus)  # the same FMU binaries for both trees


def figures(output: str, pattern: re.Pattern) -> dict[str, float]:
    """``{label: value}`` for every matching line: the label is the text before the first number."""
    out = {}
    for line in output.splitlines():
        if pattern.search(line):
            m = NUMBER.search(line.split(":", 1)[-1]) if ":" in line else NUMBER.search(line)
            if m:
                out[line.split(":", 1)[0].strip() if ":" in line else line[: m.start()].strip()] = float(m[0])
    return out


def run_once(tree: pathlib.Path, script: list[str]) -> str:
    """The script as that tree has it (a relative path is taken inside the tree)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    path = tree / script[0] if not pathlib.Path(script[0]).is_absolute() else pathlib.Path(script[0])
    cmd = [sys.executable, str(path), *script[1:]]
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(script)} failed in {tree}:\n{proc.stderr[-2000:]}")
    return proc.stdout


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--ref", required=True, help="the older tree: a git commit, tag or branch")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--pattern", default=r"us/step\s*$")
    parser.add_argument("--higher", action="store_true", help="figures are rates: the best is the highest")
    parser.add_argument(
        "script", nargs=argparse.REMAINDER, help="-- SCRIPT [ARGS]: a path relative to the root"
    )
    args = parser.parse_args()
    script = [a for a in args.script if a != "--"]
    pattern = re.compile(args.pattern)
    best = max if args.higher else min
    with tempfile.TemporaryDirectory(prefix="cosim-trees-") as tmp:
        old = pathlib.Path(tmp)
        export(args.ref, old)
        seen: dict[str, dict[str, list[float]]] = {"old": {}, "new": {}}
        for i in range(args.repeat):
            for name, tree in (("old", old), ("new", ROOT)) if i % 2 == 0 else (("new", ROOT), ("old", old)):
                for label, value in figures(run_once(tree, script), pattern).items():
                    seen[name].setdefault(label, []).append(value)
            print(f"round {i + 1}/{args.repeat} done", file=sys.stderr)
    print(f"{' '.join(args.script)}: best of {args.repeat}, old = {args.ref}, new = this tree")
    for label, values in seen["new"].items():
        o, n = best(seen["old"].get(label, [float("nan")])), best(values)
        print(f"  {label:40s} old {o:10.3f}  new {n:10.3f}  new/old {n / o:6.3f}")


if __name__ == "__main__":
    main()
