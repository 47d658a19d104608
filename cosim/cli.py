"""``cosim`` command line: a thin layer over ``cosim.api``.

Exit codes: 0 success, 1 a run failed part-way (results written), 2 bad input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from .errors import CosimError

EPILOG = """examples:
  cosim run examples/two_masses.yaml                   run every variant, write results + report
  cosim run scenarios/paper_numerical.yaml --variant robust_adaptive --out /tmp/ra
  cosim validate scenarios/door_opening.yaml           check a scenario without running it
  cosim inspect fmus/DoorRobot.fmu                     list an FMU's ports and parameters
  cosim inspect cosim.door.controllers:ModelBased      the same for a Python block
  cosim build-fmus                                     (re)build the project's own FMUs into fmus/
  cosim report results/door_opening                    regenerate the HTML report of a results folder
  cosim sweep examples/sweeps/NAME.yaml --workers 2     a parameter sweep / Monte Carlo study
"""


def _cmd_run(args) -> int:
    from .api import run_scenario
    from .scenario import deep_merge, parse_assignment

    overrides: dict = {}
    for assignment in args.set or []:
        overrides = deep_merge(overrides, parse_assignment(assignment))
    runs = run_scenario(
        args.scenario,
        variant=args.variant,
        out=args.out,
        progress=not args.no_progress,
        report=not args.no_report,
        overrides=overrides or None,
    )
    code = 0
    for r in runs:
        o = r.outcome
        sim = o.stopped_at
        rtf = (
            f"{(sim - r.results.meta['time']['start']) / o.wall_time_s:.1f}x real time"
            if o.wall_time_s > 0
            else ""
        )
        if r.ok:
            print(
                f"{r.variant}: completed {o.steps} steps to t={sim:g} s in {o.wall_time_s:.2f} s "
                f"({rtf}) -> {r.folder}"
            )
        else:
            code = 130 if o.status == "interrupted" else 1
            print(
                f"{r.variant}: {o.status.upper()} at t={sim:g} s after {o.steps} steps: {o.stop_reason}\n"
                f"  results up to the failure written to {r.folder}",
                file=sys.stderr,
            )
    out = runs[0].folder.parent if runs else None
    if out is not None and (out / "report.html").exists():
        print(f"report: {out / 'report.html'}")
    return code


def _cmd_validate(args) -> int:
    from .api import check_scenario
    from .scenario import load_scenario

    loaded = load_scenario(args.scenario)
    variants = [args.variant] if args.variant else None
    for line in check_scenario(loaded, variants):
        print(f"ok  {line}")
    print(f"{args.scenario}: valid")
    return 0


def _cmd_inspect(args) -> int:
    from .components.fmu_description import describe_fmu
    from .components.python import describe_block

    target = args.fmu
    if ":" in target and not Path(target).exists():  # a Python block: module:Class
        print(describe_block(target, Path.cwd()))
    else:
        print(describe_fmu(Path(target)))
    return 0


def _cmd_build_fmus(args) -> int:
    """The door-and-robot plant (FMI 2.0 and 3.0) and the examples' mass-spring-damper FMUs."""
    from .door.build import build_door_fmus
    from .testing import build_msd_fmu

    paths = build_door_fmus(args.out, force=args.force)
    paths += [build_msd_fmu(2, args.out), build_msd_fmu(3, args.out)]
    for path in paths:
        print(f"ready: {path}")
    return 0


def _cmd_report(args) -> int:
    from .report import write_index, write_report

    folder = Path(args.results)
    if not folder.is_dir():
        raise CosimError(f"results folder not found: {folder}")
    path = write_report(folder)
    print(f"report: {path}")
    if args.index:
        print(f"index: {write_index(args.index)}")
    return 0


def _cmd_sweep(args) -> int:
    from .sweep.cli import run_sweep_command

    return run_sweep_command(args)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cosim",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
        description="Co-simulation of FMUs and Python components at fixed communication steps.",
    )
    p.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="more log output (-v: FMU info messages, -vv: debug)",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help="run a scenario (every variant, or one) and write results + report")
    r.add_argument("scenario", help="scenario YAML file")
    r.add_argument("--variant", help="run only this variant (default: all, one after another)")
    r.add_argument("--out", help="results folder (default: results/<scenario name>/)")
    r.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a scenario value for every variant, e.g. "
        "--set components.controller.parameters.model_error=0.0 "
        "or --set time.stop=5 (repeatable)",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--no-report", action="store_true", help="do not write report.html")
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser("validate", help="check a scenario file and its wiring without running it")
    v.add_argument("scenario")
    v.add_argument("--variant", help="check only this variant")
    v.set_defaults(func=_cmd_validate)

    i = sub.add_parser("inspect", help="show the ports and parameters of an FMU or a Python block")
    i.add_argument(
        "fmu",
        metavar="FMU_OR_BLOCK",
        help="an .fmu file, or a Python block as module:Class (e.g. cosim.blocks:Gain)",
    )
    i.set_defaults(func=_cmd_inspect)

    b = sub.add_parser(
        "build-fmus",
        help="build the project's FMUs into fmus/ (only those missing or older than their sources)",
    )
    b.add_argument("--out", default="fmus", help="output folder (default: fmus/)")
    b.add_argument("--force", action="store_true", help="rebuild even if up to date")
    b.set_defaults(func=_cmd_build_fmus)

    rp = sub.add_parser("report", help="(re)write report.html for a results folder")
    rp.add_argument("results", help="results folder written by 'cosim run'")
    rp.add_argument("--index", metavar="DIR", help="also rewrite DIR/index.html (e.g. reports)")
    rp.set_defaults(func=_cmd_report)

    s = sub.add_parser("sweep", help="parameter sweep / Monte Carlo study, local or on Dask")
    s.add_argument("sweep", help="sweep YAML file")
    s.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    s.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--out", help="output folder (default: results/sweeps/<sweep name>/)")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--no-report", action="store_true", help="do not write report.html")
    s.add_argument(
        "--retry-failed",
        action="store_true",
        help="also rerun runs recorded as failed (finished runs are skipped otherwise)",
    )
    s.set_defaults(func=_cmd_sweep)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING if args.verbose == 0 else logging.INFO if args.verbose == 1 else logging.DEBUG
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    for handler in logging.getLogger().handlers:
        handler.setLevel(level)
    logging.getLogger("cosim").setLevel(min(level, logging.INFO))  # run.log keeps INFO
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except CosimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def _exit_fast_if_embedded_python(code: int) -> None:
    """End the process without interpreter finalization after pythonfmu FMUs were loaded.

    Their libraries keep Python objects that point into native code; tearing the interpreter
    down afterwards has been seen (rarely) to abort with heap corruption *after* all results
    were written, turning a good run into a crash. Results, logs and reports are complete and
    flushed at this point, so skipping finalization loses nothing.
    """
    from .components import fmu

    if fmu.embedded_python_loaded:
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def entry_point() -> None:
    """Console-script entry: run ``main`` and exit with its code."""
    code = main()
    _exit_fast_if_embedded_python(code)
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
