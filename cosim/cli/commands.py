"""``cosim`` command line: a thin layer over ``cosim.api``.

Exit codes: 0 success, 1 a run failed part-way (results written; also a crash in an FMU, or
results that could not be written: disk full...), 2 bad input (nothing written), 3 internal
error (a bug), 128 + signal when interrupted (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path
from typing import Any

from cosim import api
from cosim.builders import build_fmus, builders
from cosim.cli import supervise
from cosim.components import fmu
from cosim.components.fmu_me import describe_me_fmu
from cosim.components.python import describe_block
from cosim.errors import CosimError
from cosim.fmi import cache as fmu_cache
from cosim.fmi.description import describe_fmu, peek_description
from cosim.report import write_index, write_report
from cosim.report.status import BAD, OK, classify_results
from cosim.results.export import export_results
from cosim.results.outdir import write_error_message
from cosim.runtime import signals, watchdog
from cosim.scenario import ssp
from cosim.scenario.loader import load_scenario, load_ssp_scenario
from cosim.scenario.schema import deep_merge, parse_assignment
from cosim.sweep.cli import run_sweep_command
from cosim.system import factory

EPILOG = """examples:
  cosim run examples/two_masses.yaml                   run every variant, write results + report
  cosim run some.fmu --stop 2                          one FMU on its default experiment (results/<model>/)
  cosim run scenarios/paper_numerical.yaml --variant robust_adaptive --out /tmp/ra
  cosim run system.ssp --step 0.001                    run an SSP file on its default experiment
  cosim validate scenarios/door_opening.yaml           check a scenario without running it
  cosim inspect fmus/MassSpringDamper.fmu              list an FMU's ports and parameters
  cosim inspect cosim.blocks:Gain                      the same for a Python block
  cosim build-fmus                                     (re)build the registered FMUs into fmus/
  cosim build-fmus --list                              which builders there are, what each writes
  cosim report results/door_opening                    regenerate the HTML report of a results folder
  cosim export results/door_opening --to mat           every variant's signals as signals.mat
  cosim sweep examples/sweeps/NAME.yaml --workers 2     a parameter sweep / Monte Carlo study
"""


def _chosen_ssd(args):
    """The scenario to run: with ``--ssd NAME``, that system structure of the SSP archive."""
    if not getattr(args, "ssd", None):
        return args.scenario
    if Path(args.scenario).suffix.lower() != ".ssp":
        raise CosimError("--ssd chooses within an .ssp archive; in a scenario, use the key ssd:")
    return load_ssp_scenario(args.scenario, ssd=args.ssd)


def _start_values(args) -> dict[str, str]:
    words = list(getattr(args, "start_values", None) or [])
    if len(words) % 2:
        raise CosimError(
            f"--start-values takes NAME VALUE pairs, got an odd number of words: "
            f"{' '.join(words[:6])}{' ...' if len(words) > 6 else ''}"
        )
    return dict(zip(words[::2], words[1::2]))


def _cmd_run(args) -> int:

    overrides: dict = {}
    for assignment in args.set or []:
        overrides = deep_merge(overrides, parse_assignment(assignment))
    if getattr(args, "timeout", None) is not None:
        overrides = deep_merge(overrides, {"timeout": args.timeout})
    if getattr(args, "isolate", False):
        factory.DEFAULT_ISOLATION = "process"
    quiet = bool(getattr(args, "quiet", 0))
    progress = not (args.no_progress or quiet)
    fmpy_style: dict[str, Any] = {  # getattr: main() may get a namespace built in code (tests)
        "start_values": _start_values(args) or None,
        "output_variables": getattr(args, "output_variables", None) or None,
        "output_interval": getattr(args, "output_interval", None),
        "force": getattr(args, "force", False),
    }
    stop, step = getattr(args, "stop", None), getattr(args, "step", None)
    if api.is_fmu_file(args.scenario):
        if args.variant:
            raise CosimError("--variant needs a scenario file; an FMU runs on its own as 'base'")
        runs = api.run_fmu(
            args.scenario,
            out=args.out,
            stop=stop,
            step=step,
            progress=progress,
            report=not args.no_report,
            overrides=overrides or None,
            **fmpy_style,
            formats=getattr(args, "format", None),
        )
    else:
        for key, value in (("stop", stop), ("step", step)):
            if value is not None:
                overrides = deep_merge(overrides, {"time": {key: value}})
        runs = api.run_scenario(
            _chosen_ssd(args),
            variant=args.variant,
            out=args.out,
            progress=progress,
            report=not args.no_report,
            overrides=overrides or None,
            **fmpy_style,
            formats=getattr(args, "format", None),
        )
    code = 0
    for r in runs:
        code = _say_how_it_ended(r, code, quiet)
    out = runs[0].folder.parent if runs else None
    if out is not None and (out / "report.html").exists():
        if not quiet:
            print(f"report: {out / 'report.html'}")
    elif out is not None and not args.no_report:
        print(
            f"error: {out / 'report.html'} could not be written (see above); the results are "
            "in place: 'cosim report' rewrites it",
            file=sys.stderr,
        )
        code = code or 1
    return code


def _say_how_it_ended(r: api.RunResult, code: int, quiet: bool) -> int:
    """One run's summary line (a success only without -q); returns the exit code so far."""
    o = r.outcome
    sim = o.stopped_at
    rtf = (
        f"{(sim - r.results.meta['time']['start']) / o.wall_time_s:.1f}x real time"
        if o.wall_time_s > 0
        else ""
    )
    verdict = classify_results(r.results, r.metrics)  # the report's banner says the same
    if verdict.level != BAD:
        if verdict.level == OK and quiet:
            return code
        stream = sys.stdout if verdict.level == OK else sys.stderr
        label = verdict.label if verdict.label == "completed" else f"{verdict.label.upper()}:"
        print(
            f"{r.variant}: {label} {o.steps} steps to t={sim:g} s in {o.wall_time_s:.2f} s ({rtf}) -> {r.folder}",
            file=stream,
        )
        for reason in verdict.reasons:
            print(f"  {'note' if verdict.level == OK else 'warning'}: {reason}", file=stream)
    else:
        code = signals.exit_code() if o.status == "interrupted" else 2 if o.refused else max(code, 1)
        if o.refused:  # the FMU cannot run here: bad input, nothing was simulated
            print(f"{r.variant}: cannot run: {o.stop_reason}\n  (recorded in {r.folder})", file=sys.stderr)
            return code
        print(
            f"{r.variant}: {o.status.upper()} at t={sim:g} s after {o.steps} steps: {o.stop_reason}\n"
            f"  results up to the failure written to {r.folder}",
            file=sys.stderr,
        )
    for w in r.results.meta.get("warnings") or []:
        print(f"  warning: {w}", file=sys.stderr)
    return code


def _cmd_validate(args) -> int:
    import tempfile

    if api.is_fmu_file(args.scenario):  # the FMU on its own, as 'cosim run model.fmu' would run it
        with tempfile.TemporaryDirectory(prefix="cosim-validate-") as tmp:
            loaded = load_scenario(api.fmu_scenario(args.scenario, tmp))
            for line in api.check_scenario(loaded):
                print(f"ok  {line}")
        print(f"{args.scenario}: valid (an FMU; 'cosim run {args.scenario}' simulates it on its own)")
        return 0
    loaded = load_scenario(args.scenario)
    variants = [args.variant] if args.variant else None
    check = api.check_without_import if args.no_import else api.check_scenario
    for line in check(loaded, variants):
        print(f"ok  {line}")
    print(f"{args.scenario}: valid")
    return 0


def _cmd_inspect(args) -> int:

    target = args.fmu
    if ":" in target and not Path(target).exists():  # a Python block: module:Class
        print(describe_block(target, Path.cwd()))
    else:
        md = peek_description(Path(target))
        if md is not None and md.coSimulation is None and md.modelExchange is not None:
            print(describe_me_fmu(Path(target)))  # Model Exchange only
        else:
            print(describe_fmu(Path(target)))
    return 0


def _cmd_build_fmus(args: argparse.Namespace) -> int:
    """Run the registered FMU builders (entry points ``cosim.fmu_builders``; see cosim.builders)."""

    if args.list:
        for name, b in sorted(builders().items()):
            made = ", ".join(b.produces) or "(cannot be loaded: missing optional dependencies?)"
            print(f"{name:<10} {b.target:<40} {made}")
        return 0
    # what the builders say while they work (a compile that takes a minute says so when it starts)
    progress = logging.StreamHandler(sys.stderr)
    progress.setLevel(logging.INFO)
    progress.setFormatter(logging.Formatter("%(message)s"))
    progress.addFilter(lambda record: record.levelno < logging.WARNING)  # warnings: the root handler
    logging.getLogger("cosim").addHandler(progress)
    try:
        for name, paths in build_fmus(args.out, args.only, force=args.force).items():
            for path in paths:
                print(f"ready ({name}): {path}")
    finally:
        logging.getLogger("cosim").removeHandler(progress)
    return 0


def _cmd_report(args) -> int:

    folder = Path(args.results)
    if not folder.is_dir():
        raise CosimError(f"results folder not found: {folder}")
    path = write_report(folder)
    print(f"report: {path}")
    if args.index:
        print(f"index: {write_index(args.index)}")
    return 0


def _cmd_export(args) -> int:
    """``cosim export RESULTS --to FORMAT``: a run's store as CSV, Parquet or MAT."""
    written = export_results(Path(args.results), args.to, out=args.out, signals=args.signals)
    for path in written:
        print(f"wrote {path}")
    return 0


def _add_export_parser(sub) -> None:
    e = sub.add_parser(
        "export",
        help="write a run's results (a variant folder, or every variant of a results folder) as "
        "CSV, Parquet or MAT",
    )
    e.add_argument(
        "results", help="a variant folder (<out>/<variant>/) or a results folder written by 'cosim run'"
    )
    e.add_argument("--to", required=True, choices=["csv", "parquet", "mat"], help="the format to write")
    e.add_argument("--out", help="folder to write into (default: beside the store, in each variant folder)")
    e.add_argument(
        "--signals",
        action="append",
        metavar="GLOB",
        help="only the signals matching this glob, e.g. 'plant.*' (repeatable, or comma-separated)",
    )
    e.set_defaults(func=_cmd_export)


def _cmd_sweep(args) -> int:

    return run_sweep_command(args)


class _Parser(argparse.ArgumentParser):
    """A usage error is one line on stderr and exit code 2 (no usage block)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        ns, extra = self.parse_known_args(args, namespace)
        if extra:  # name the subcommand whose options these are not
            prog = f"{self.prog} {ns.command}" if getattr(ns, "command", None) else self.prog
            self.exit(2, f"{prog}: error: unrecognized arguments: {' '.join(extra)} (see '{prog} --help')\n")
        return ns


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    def of(package: str) -> str:
        try:
            return version(package)
        except PackageNotFoundError:
            return "not installed"

    return f"cosim {of('cosim')} (fmpy {of('fmpy')}, Python {sys.version.split()[0]})"


def _add_verbosity(p: argparse.ArgumentParser, prefix: str = "") -> None:
    """``-v``/``-q`` on the top-level parser and on every subcommand (counted together)."""
    p.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        dest=f"{prefix}verbose",
        help="more log output (-v: FMU info messages, -vv: debug and tracebacks)",
    )
    p.add_argument(
        "-q",
        "--quiet",
        action="count",
        default=0,
        dest=f"{prefix}quiet",
        help="only errors and failures: no progress bar, no warnings, no summary of a run that succeeded",
    )


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cosim",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
        description="Co-simulation of FMUs and Python components at fixed communication steps.",
    )
    _add_verbosity(p)
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    _subcommands(sub)
    for sp in sub.choices.values():
        _add_verbosity(sp, "sub_")
    return p


def _subcommands(sub) -> None:
    """The subcommands and their options."""
    r = sub.add_parser(
        "run",
        help="run a scenario (every variant, or one), an SSP system, or one FMU on its own; "
        "write results + report",
    )
    r.add_argument(
        "scenario",
        help="scenario YAML file, an SSP file (system.ssp, run on its default experiment), or an "
        ".fmu (simulated on its default experiment, every output recorded, like 'fmpy simulate')",
    )
    r.add_argument("--stop", type=float, metavar="T", help="stop time (same as --set time.stop=T)")
    r.add_argument(
        "--step",
        type=float,
        metavar="H",
        help="communication step (same as --set time.step=H; for an SSP default: the FMUs' smallest default step)",
    )
    r.add_argument(
        "--ssd", metavar="NAME", help="an SSP archive's system structure NAME.ssd (default SystemStructure)"
    )
    r.add_argument("--variant", help="run only this variant (default: all, one after another)")
    r.add_argument(
        "--out",
        help="results folder (default: results/<scenario name>/, results/<model>/ for an FMU, "
        "results/<model>_fmi3/ for an FMI 3 one); results cosim wrote there before are replaced",
    )
    r.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a scenario value for every variant, e.g. "
        "--set components.controller.parameters.model_error=0.0 "
        "or --set time.stop=5 (repeatable)",
    )
    r.add_argument(
        "--start-values",
        nargs="+",
        action="extend",
        metavar="NAME VALUE",
        help="start values, like fmpy's: --start-values mu 2 x0 1.5 (an FMU's variable names; in a "
        "scenario component.variable, or a bare variable of its only FMU; values read as YAML)",
    )
    r.add_argument(
        "--output-variables",
        nargs="+",
        action="extend",
        metavar="GLOB",
        help="record only these signals (the same as record: [...]): an FMU's variable names, or in a "
        "scenario component.port patterns, e.g. --output-variables 'plant.*' ctrl.u",
    )
    r.add_argument(
        "--output-interval",
        type=float,
        metavar="T",
        help="seconds between recorded rows (as record_interval: T; a whole number of steps); "
        "the components still step at the communication step",
    )
    r.add_argument(
        "--force",
        action="store_true",
        help="write into a non-empty --out folder that cosim did not write (a folder cosim wrote "
        "is replaced without it)",
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--no-report", action="store_true", help="do not write report.html")
    r.add_argument(
        "--isolate",
        action="store_true",
        help="run every FMU in its own process (as 'isolation: process'): a crash or "
        "hang of one is contained",
    )
    r.add_argument(
        "--timeout",
        type=float,
        metavar="SECONDS",
        help="wall-clock limit of each run (a clean failure, samples kept)",
    )
    _allow_external(r)
    r.add_argument(
        "--format",
        metavar="LIST",
        help="files written besides the results store (signals.rows): csv, parquet, mat, comma-"
        "separated, or none (default: signals.csv when it would be under 100 MB)",
    )
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser("validate", help="check a scenario file (or an FMU) and its wiring without running it")
    v.add_argument("scenario", help="scenario YAML file, or an .fmu")
    v.add_argument("--variant", help="check only this variant")
    v.add_argument(
        "--no-import",
        action="store_true",
        help="do not import the scenario's Python (python: components, metrics and report hooks run "
        "code from its folder): check the file, the FMUs and the connection ends only",
    )
    _allow_external(v)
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
        help="build the registered FMUs into fmus/ (only those missing or older than their sources)",
    )
    b.add_argument("--out", default="fmus", help="output folder (default: fmus/)")
    b.add_argument("--force", action="store_true", help="rebuild even if up to date")
    b.add_argument(
        "--only", action="append", metavar="BUILDER", help="run only this builder (repeatable; see --list)"
    )
    b.add_argument("--list", action="store_true", help="list the builders and the FMUs each writes")
    b.set_defaults(func=_cmd_build_fmus)

    rp = sub.add_parser("report", help="(re)write report.html for a results folder")
    rp.add_argument("results", help="results folder written by 'cosim run'")
    rp.add_argument("--index", metavar="DIR", help="also rewrite DIR/index.html (e.g. reports)")
    rp.set_defaults(func=_cmd_report)

    _add_export_parser(sub)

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


def parse_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The parsed command line, ``-v``/``-q`` counted wherever they were given (a usage error
    exits 2 with one line)."""
    args = parser.parse_args(argv)
    args.verbose += getattr(args, "sub_verbose", 0)
    args.quiet += getattr(args, "sub_quiet", 0)
    if args.verbose and args.quiet:
        parser.error("give -v or -q, not both")
    return args


def _allow_external(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--allow-external",
        action="store_true",
        help="let an SSP's references (component sources, .ssv, .ssm) name files outside its "
        "archive or .ssd folder (refused by default)",
    )


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parse_args(parser, argv)
    level = (
        logging.ERROR
        if args.quiet
        else logging.WARNING
        if args.verbose == 0
        else logging.INFO
        if args.verbose == 1
        else logging.DEBUG
    )
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    for handler in logging.getLogger().handlers:
        handler.setLevel(level)
    logging.getLogger("cosim").setLevel(min(level, logging.INFO))  # run.log keeps INFO
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    import signal as _signal

    saved = {s: _signal.getsignal(s) for s in signals.HANDLED}
    signals.reset()
    signals.install()  # SIGTERM / SIGHUP end a run like Ctrl-C
    watchdog.HARD_STOP = True  # a call hung past its timeout ends the process (results written)
    ssp.ALLOW_EXTERNAL = getattr(args, "allow_external", False)
    try:
        return args.func(args)
    except CosimError as exc:
        print(f"error: {screenful(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted by {signals.name()}", file=sys.stderr)
        return signals.exit_code()
    except OSError as exc:  # writing results failed part-way (disk full, folder removed...)
        print(f"error: {screenful(write_error_message(exc))}", file=sys.stderr)
        return 1
    except (RecursionError, MemoryError) as exc:
        print(
            f"error: the input is too large or too deeply nested to process ({type(exc).__name__})",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:  # a bug: one line, the traceback with -vv
        if args.verbose >= 2:
            raise
        print(
            f"error: internal error, a bug in cosim: {type(exc).__name__}: "
            f"{screenful(str(exc), 3)} (run with -vv for the traceback)",
            file=sys.stderr,
        )
        return 3
    finally:  # main() may be called in-process (tests, notebooks)
        watchdog.HARD_STOP = False
        ssp.ALLOW_EXTERNAL = False
        for sig, previous in saved.items():
            try:
                _signal.signal(sig, previous)
            except (ValueError, TypeError):
                pass


def screenful(text: str, max_lines: int = 20, width: int = 300) -> str:
    """At most ``max_lines`` lines of at most ``width`` characters: one screen."""
    lines = [line if len(line) <= width else line[: width - 3] + "..." for line in text.splitlines()]
    if len(lines) > max_lines:
        lines = lines[: max_lines - 1] + [f"... ({len(lines) - max_lines + 1} more lines)"]
    return "\n".join(lines)


def _exit_fast_if_embedded_python(code: int) -> None:
    """End the process without interpreter finalization after pythonfmu FMUs were loaded.

    Still needed with isolation: by default (``isolation: auto``) pythonfmu FMUs run in a host
    process (which ends with ``os._exit`` itself), so this triggers only when one ran in this
    process (``isolation: none``), where the following applies.

    Their libraries keep Python objects that point into native code; tearing the interpreter
    down afterwards has been seen (rarely) to abort with heap corruption *after* all results
    were written, turning a good run into a crash. Results, logs and reports are complete and
    flushed at this point, so skipping finalization loses nothing.
    """

    if fmu.embedded_python_loaded:
        fmu_cache.cleanup()  # os._exit skips atexit
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def entry_point() -> None:
    """Console-script entry: run ``main`` and exit with its code.

    ``cosim run`` runs the scenario in a supervised child process (``cosim.cli.supervise``), so a
    crash in an FMU's native code is reported with the component, call and time, not suffered.
    """

    argv = sys.argv[1:]
    if supervise.wanted(argv):
        parse_args(build_parser(), argv)  # a usage error: one line, exit 2, no child started
        sys.exit(supervise.run_supervised(argv))
    child = os.environ.get(supervise.CHILD_ENV) == "child"
    if child:
        supervise.child_setup()
    code = main()
    if child:
        supervise.child_done(code)
    _exit_fast_if_embedded_python(code)
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
