"""``cosim run`` as a supervisor: the run happens in a child process; a crash is reported, not suffered.

A segfault, ``abort()`` or ``exit()`` in an FMU's native code ends the process that loaded it
before any Python can run. So the ``cosim run`` command (the console script, not the Python
API) starts the real run as a child, ``python -m cosim.cli run ...`` with the same
arguments, and waits for it:

* The child keeps the FMI call in progress (component, call, simulation time) in a small
  file-backed shared-memory block (``cosim.runtime.breadcrumb``) and streams its results to disk
  (``cosim.results.run_files``). When the child dies without saying it finished normally, the parent
  reads the breadcrumb, marks the variant's ``run.json`` as failed with a message naming the
  component, the FMI call, the time and the signal or exit code, completes ``signals.csv``
  (and any ``--format``) from the results store, which holds every row up to the crash,
  writes the report, runs the variants that were still to come (each in a fresh child) and exits 1.
* SIGINT, SIGTERM and SIGHUP are forwarded to the child once (it ends the run as
  ``interrupted``, keeping the samples). If the child has not ended ``GRACE_S`` seconds later
  (hung in native code: a Python handler cannot run), it is killed and the run is recorded as
  interrupted by the parent. Exit code 128 + signal (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
* The child gets a private ``TMPDIR`` (FMU extractions, isolated FMU hosts' files), removed
  by the parent whatever happened; ones left by a supervisor that was itself SIGKILLed are
  removed by the next ``cosim run``. The child asks the kernel for SIGTERM should the parent
  die (``PR_SET_PDEATHSIG``), so it never outlives it.

Set ``COSIM_NO_SUPERVISE=1`` to run in-process (then a native crash kills ``cosim`` itself).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cosim.api import write_report_safely
from cosim.errors import CosimError
from cosim.results.export import complete_exports
from cosim.results.rows import last_row_time
from cosim.results.store import write_json
from cosim.runtime import breadcrumb
from cosim.scenario.loader import load_scenario

GRACE_S = float(os.environ.get("COSIM_GRACE_S", "10"))
CHILD_ENV = "COSIM_SUPERVISED"
NORMAL_EXIT = "normal_exit"


def wanted(argv: list[str]) -> bool:
    """Supervise ``cosim run`` unless this is the child, or it is switched off."""
    if os.environ.get(CHILD_ENV) == "child" or os.environ.get("COSIM_NO_SUPERVISE"):
        return False
    return bool(argv) and "run" in argv[:3] and not any(a in ("-h", "--help") for a in argv)


def child_setup() -> None:
    """In the child: die with the parent; remember nothing else (breadcrumb maps itself)."""
    parent = int(os.environ.get("COSIM_PARENT_PID", "0") or 0)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:
        pass
    if parent and os.getppid() != parent:  # the parent died before prctl
        os._exit(143)


def child_done(code: int) -> None:
    """In the child: say the run ended normally (anything else is a crash for the parent)."""
    breadcrumb.set_info(**{NORMAL_EXIT: True, "exit_code": code})


def _clean_stale_tmp() -> None:
    base = Path(tempfile.gettempdir())
    for p in base.glob("cosim-run-*"):
        try:
            pid = int(p.name.split("-")[2])
        except (IndexError, ValueError):
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(p, ignore_errors=True)
        except OSError:
            pass


def _last_time(csv: Path) -> float | None:
    """Time of the last whole row of signals.csv (read from its end)."""
    try:
        with csv.open("rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 65536))
            lines = f.read().splitlines()
        for line in reversed(lines[1:] if size <= 65536 else lines):
            try:
                return float(line.split(b",", 1)[0])
            except ValueError:
                continue
    except OSError:
        pass
    return None


def _mark(folder: Path, status: str, reason: str, where: str | None) -> dict | None:
    """Rewrite a run.json left ``running`` by a dead child; returns the new meta."""
    path = folder / "run.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        meta = {"variant": folder.name}
    if meta.get("status") not in (None, "running"):
        return None
    stopped = last_row_time(folder)
    if stopped is None:
        stopped = _last_time(folder / "signals.csv")
    tm = meta.get("time") or {}
    meta.update(
        status=status,
        stop_reason=reason,
        error_where=where,
        stopped_at=stopped,
        written_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    )
    if stopped is not None and tm.get("step"):
        meta["steps"] = int(round((stopped - tm.get("start", 0.0)) / tm["step"]))
    try:
        tmp = folder / ".run.json.tmp"
        write_json(tmp, meta)
        os.replace(tmp, path)
        fd = os.open(
            folder / "run.log", os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
        )
        with os.fdopen(fd, "a", encoding="utf-8") as log:
            log.write(f"ERROR cosim: {reason}\n")
    except OSError:
        pass
    try:  # signals.csv (and any --format) complete from the store: every row up to the crash
        complete_exports(folder)
    except (OSError, CosimError) as exc:
        print(f"warning: could not complete the exports of {folder}: {exc}", file=sys.stderr)
    return meta


def _variants_after(argv: list[str], variant: str | None) -> list[str]:
    """The variants the crashed child did not get to (none if it ran just one)."""
    if "--variant" in argv or any(a.startswith("--variant=") for a in argv) or variant is None:
        return []
    try:
        i = argv.index("run")

        names = list(load_scenario(argv[i + 1]).variants)
    except Exception:
        return []
    return names[names.index(variant) + 1 :] if variant in names else []


class _Forward:
    """Signal handler of the parent: forward once, then kill after the grace period."""

    def __init__(self):
        self.child: subprocess.Popen | None = None
        self.signum: int | None = None
        self.deadline: float | None = None

    def __call__(self, signum, frame):
        if self.signum is None:
            self.signum = signum
            self.deadline = time.monotonic() + GRACE_S
            if self.child is not None and self.child.poll() is None:
                try:
                    self.child.send_signal(signum)
                except OSError:
                    pass
        elif self.child is not None:  # a second signal: do not wait any longer
            self.deadline = 0.0


def run_supervised(argv: list[str]) -> int:
    _clean_stale_tmp()
    tmp = Path(tempfile.mkdtemp(prefix=f"cosim-run-{os.getpid()}-"))
    forward = _Forward()
    old = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        pending = [argv]
        code = 0
        while pending:
            args = pending.pop(0)
            rc, info = _run_child(args, tmp, forward)
            if forward.signum is not None:
                return 128 + forward.signum
            if info.get(NORMAL_EXIT):
                code = max(code, rc) if rc in (0, 1) else rc
                continue
            # the child died: say why, from what it left
            code = max(code, 1)
            folder = info.get("folder")
            where, call, t = breadcrumb.describe(info)
            how = breadcrumb.signal_name(rc)
            what = f"the run's process ended abruptly ({how})"
            if where:
                detail = f"{where}: crashed in {call} at t={t:g} ({how}); every row up to the crash kept"
            else:
                detail = f"{what} before any FMI call; every row up to the crash kept"
            if folder:
                meta = _mark(Path(folder), "failed", detail, where)
                stopped = (meta or {}).get("stopped_at")
                print(
                    f"{info.get('variant', '?')}: FAILED{'' if stopped is None else f' at t={stopped:g} s'}: "
                    f"{detail}\n  results up to the failure written to {folder}",
                    file=sys.stderr,
                )

                out = Path(folder).parent
                if "--no-report" not in args:
                    write_report_safely(out)
                    if (out / "report.html").exists():
                        print(f"report: {out / 'report.html'}")
                rest = _variants_after(args, info.get("variant"))
                pending = [_with_variant(args, v) for v in rest] + pending
            else:
                print(f"error: {what}; nothing was written", file=sys.stderr)
        return code
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        shutil.rmtree(tmp, ignore_errors=True)


def _with_variant(argv: list[str], variant: str) -> list[str]:
    return [*argv, "--variant", variant]


def _run_child(argv: list[str], tmp: Path, forward: _Forward) -> tuple[int, dict]:
    crumb = tmp / f"crumb-{time.monotonic_ns()}"
    env = dict(
        os.environ,
        **{
            CHILD_ENV: "child",
            "COSIM_CRUMB": str(crumb),
            "TMPDIR": str(tmp),
            "COSIM_PARENT_PID": str(os.getpid()),
        },
    )
    child = subprocess.Popen([sys.executable, "-m", "cosim.cli", *argv], env=env, start_new_session=True)
    forward.child = child
    killed = False
    while True:
        try:
            rc = child.wait(timeout=0.1)
            break
        except subprocess.TimeoutExpired:
            if forward.deadline is not None and time.monotonic() > forward.deadline and not killed:
                child.kill()
                killed = True
    forward.child = None
    info = breadcrumb.read(crumb)
    if forward.signum is not None and not info.get(NORMAL_EXIT):
        folder = info.get("folder")
        where, call, t = breadcrumb.describe(info)
        sig = signal.Signals(forward.signum).name
        reason = (
            f"interrupted by {sig}; the run did not stop within {GRACE_S:g} s "
            f"(in {call}{'' if t is None else f' at t={t:g}'}"
            f"{'' if not where else ', ' + where}), so its process was killed"
        )
        if folder:
            _mark(Path(folder), "interrupted", reason, where)
            print(
                f"{info.get('variant', '?')}: INTERRUPTED: {reason}\n  results up to the last "
                f"step written to {folder}",
                file=sys.stderr,
            )
    return rc, info
