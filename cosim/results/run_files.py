"""The files of one variant's run, written by an observer: ``run.log``, ``run.json``, the store
(``signals.rows`` + ``signals.heap``) and ``signals.csv``.

The files reach the disk *during* the run, so a run that is killed (SIGKILL, a segfault,
``abort()`` or ``exit()`` in native code, the OOM killer) leaves every row up to its last
finished communication step readable by ``cosim report`` and ``cosim.load_run``:

* ``run.json`` exists from the start with ``status: running`` (plus the writer's pid and
  host), and is rewritten at the end with how the run ended. A folder whose ``run.json``
  still says ``running`` while its writer is gone is read as ``incomplete`` ("stopped
  unexpectedly", see :func:`cosim.results.store.effective_status`).
* The recorder gathers every row straight into ``signals.rows``, a memory-mapped file whose
  row counter is stored after each row (``cosim.results.rows``): the kernel keeps the pages
  when the process dies. Space is reserved a segment ahead (``posix_fallocate``), so a full
  disk fails the run cleanly with every whole row kept.
* ``signals.csv`` (by default when it would be under 100 MB; ``--format`` chooses) gets its
  header at the start and the new rows, read back from the store, appended at least every
  ``FLUSH_S`` seconds of wall time on a background thread, and at the end: whole rows, one
  ``write`` per chunk (truncated back if the disk fills mid-write). After a crash the
  supervisor completes it from the store. Parquet / MAT (``--format``) are written at the end.
* The breadcrumb's simulation time (``cosim.runtime.breadcrumb``) is set at every communication point,
  and the run-level wall-clock limit and per-component ``timeout:`` are enforced here with
  the watchdog thread (``cosim.runtime.watchdog``).

Every file is opened inside the variant folder with ``O_NOFOLLOW`` (``cosim.results.outdir``):
a symbolic link planted in the output folder is refused, never written through. A disk that
fills or a folder that cannot be written stops the run with a clear message (``resource_error``
on the outcome), never a traceback.
"""

from __future__ import annotations

import errno
import logging
import os
import socket
import threading
import time as _time
from pathlib import Path
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from cosim.checks import size_text
from cosim.runtime import breadcrumb, signals
from cosim.errors import ComponentError, CosimError
from cosim.execution.observers import Observer
from cosim.execution.recorder import decode_block
from cosim.results.export import csv_chunk, export_store
from cosim.results.outdir import CSV_AUTO_LIMIT, OutputError, csv_bytes_estimate, open_folder, open_in, write_in
from cosim.results.rows import ROWS_FILE, RowFile, StoreReader
from cosim.results.store import Results, json_bytes
from cosim.scenario.schema import scenario_fingerprint
from cosim.runtime.watchdog import Watchdog
from cosim.runtime import watchdog

if TYPE_CHECKING:
    from cosim.execution.observers import Outcome
    from cosim.execution.recorder import Recorder
    from cosim.scenario.schema import LoadedScenario
    from cosim.system.build import System
    from cosim.runtime.watchdog import Watchdog

log = logging.getLogger("cosim")

#: seconds of wall time between two flushes of signals.csv (at most)
FLUSH_S = 0.5
#: rows formatted at a time when signals.csv is appended
CSV_CHUNK_ROWS = 65536
#: aim for this many clock checks per second
_CHECKS_PER_S = 20
#: warn once when the process's RSS grew by more than this during one run (a leaking FMU)
MEMORY_WARN_MB = 1024.0
RESOURCE_ERRNOS = {
    errno.ENOSPC,
    errno.EDQUOT,
    errno.EACCES,
    errno.EROFS,
    errno.EPERM,
    errno.EIO,
    errno.EMFILE,
    errno.ENFILE,
    errno.ENOMEM,
}


def is_resource_error(exc: BaseException) -> bool:
    return isinstance(exc, OSError) and exc.errno in RESOURCE_ERRNOS


def describe_os_error(exc: OSError, what: str) -> str:
    where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
    hints: dict[int | None, str] = {
        errno.ENOSPC: "the disk is full",
        errno.EDQUOT: "the disk quota is exceeded",
        errno.EACCES: "permission denied",
        errno.EPERM: "permission denied",
        errno.EROFS: "the file system is read-only",
    }
    hint = hints.get(exc.errno, exc.strerror or str(exc))
    code = errno.errorcode.get(exc.errno, exc.errno)  # type: ignore[arg-type]  # errno may be None: the default
    return f"cannot {what}{where}: {hint} [{code}]"


def rss_mb(pid: int | str = "self") -> float:
    """Resident set size of a process, from /proc (0 where unavailable)."""
    try:
        with open(f"/proc/{pid}/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return 0.0


class _SafeLog(logging.FileHandler):
    """run.log, opened inside the variant folder without following a link."""

    def __init__(self, dir_fd: int, folder: Path):
        self._dir_fd, self._folder = dir_fd, folder
        super().__init__(folder / "run.log", mode="w", encoding="utf-8", delay=True)
        self.stream = self._open()

    def _open(self):
        return os.fdopen(open_in(self._dir_fd, "run.log", "w", self._folder), "w", encoding="utf-8")


class RunFiles(Observer):
    """Writes one variant's folder; ``results`` holds the recorded signals after ``finish``."""

    def __init__(
        self,
        folder: Path,
        loaded: LoadedScenario,
        variant: str | None,
        recorder: Recorder,
        write_report: Callable[[Path], object] | None = None,
        formats: list[str] | None = None,
    ):
        """``write_report(out)`` is called when the watchdog ends a hung run (the report comes from
        a layer above this one, so the caller hands it in). ``formats`` (``csv``, ``parquet``,
        ``mat``) are written besides the store; None: CSV when it would be under 100 MB."""
        self.folder = Path(folder)
        self._write_report = write_report
        self.loaded, self.variant, self.recorder = loaded, variant, recorder
        self.formats = formats
        self.name = variant or "base"
        self.handler: logging.Handler | None = None
        self.system: System | None = None
        self.meta: dict = {}
        self.results: Results | None = None
        self.resource_error: str | None = None
        self.store: RowFile | None = None
        self._dir_fd: int | None = None
        self._csv_fd: int | None = None
        self._written = 0  # store rows already in signals.csv
        self._writer: threading.Thread | None = None  # the chunk being written, if any
        self._writer_error: BaseException | None = None
        self._next = 1  # next tick at which the clock is read
        self._stride = 1
        self._last_flush = 0.0
        self._last_check = 0.0
        self._pending: ComponentError | None = None  # set by the watchdog thread
        self._raised: ComponentError | None = None
        self._watchdog: Watchdog | None = None
        self._rss_warned = True  # until start
        self._csv = self.folder / "signals.csv"
        import pyarrow.csv  # noqa: F401  (imported here, not inside the timed run)

    # -- start ---------------------------------------------------------------------------
    def start(self, system: System) -> None:
        self.system = system
        try:
            self._dir_fd = open_folder(self.folder)
            self.handler = _SafeLog(self._dir_fd, self.folder)
            self.handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
            logging.getLogger("cosim").addHandler(self.handler)
            self._choose_formats(system)
            self.meta = self._static_meta(system)
            self._write_json({**self.meta, "status": "running"})
            self._start_store(system)
            self._start_csv()
        except OutputError as exc:  # a link planted in the output folder after the checks
            self.resource_error = str(exc)
            raise ComponentError(self.resource_error, where=f"results folder {self.folder}") from None
        except OSError as exc:
            if not is_resource_error(exc) and not isinstance(exc, (FileNotFoundError, NotADirectoryError)):
                raise
            self.resource_error = describe_os_error(exc, "write the results")
            raise ComponentError(self.resource_error, where=f"results folder {self.folder}") from None
        breadcrumb.set_info(
            folder=str(self.folder),
            variant=self.name,
            start=system.scenario.time.start,
            stop=system.scenario.time.stop,
        )
        now = _time.monotonic()
        self._last_flush = self._last_check = now
        self._t0 = now
        self._rss0 = rss_mb()
        self._rss_warned = False
        self._start_watchdog(system)

    def _choose_formats(self, system: System) -> None:
        if self.formats is None:
            size = csv_bytes_estimate(system.n_steps, len(system.record_names))
            self.formats = ["csv"] if size < CSV_AUTO_LIMIT else []
            if not self.formats:
                log.info(
                    "signals.csv is not written (about %s): the rows are in %s; "
                    "'cosim export %s --to csv' (or parquet, mat) writes it",
                    size_text(size),
                    ROWS_FILE,
                    self.folder,
                )

    def _start_store(self, system: System) -> None:
        rec = self.recorder
        self.store = RowFile(
            self.folder,
            rec.names,
            rec.cells,
            (rec.n_float, rec.n_wide, rec.n_object),
            units=dict(system.record_units),
            n_rows_hint=system.n_steps + 1,
            dir_fd=self._dir_fd,
        )
        rec.attach(self.store)

    def _start_csv(self) -> None:
        assert self.system is not None and self._dir_fd is not None, "set by start"
        if "csv" not in (self.formats or []):
            return
        names = self.system.record_names
        self._csv_fd = open_in(self._dir_fd, "signals.csv", "x", self.folder)
        self._append(csv_chunk(np.empty(0), names, [np.empty(0)] * len(names), header=True))
        self._written = 0

    def _start_watchdog(self, system: System) -> None:
        sc = system.scenario
        timeouts: dict[str, float] = {
            name: spec.timeout  # type: ignore[misc]  # only truthy timeouts (the getattr filter below)
            for name, spec in sc.components.items()
            if getattr(spec, "timeout", None) and getattr(spec, "isolation", None) != "process"
        }
        wall = getattr(sc, "timeout", None)
        if not timeouts and not wall:
            return

        self._watchdog = Watchdog(timeouts, wall, self._on_flag, self._on_hang)
        self._watchdog.start()

    # -- during the run ----------------------------------------------------------------
    def step_complete(self, k: int, t: float, bus: np.ndarray) -> None:
        breadcrumb.CRUMB[1] = t
        breadcrumb.CRUMB[0] = 0.0
        if k >= self._next:
            self._tick(k)

    def _tick(self, k: int) -> None:
        now = _time.monotonic()
        if self._pending is not None:
            self._raised, self._pending = self._pending, None
            raise self._raised
        # read the clock about _CHECKS_PER_S times a second
        elapsed = now - self._last_check
        if elapsed > 0:
            rate = self._stride / elapsed
            self._stride = max(1, min(10_000, int(rate / _CHECKS_PER_S)))
        self._last_check = now
        self._next = k + self._stride
        if now - self._last_flush >= FLUSH_S:
            self.flush(wait=False)
            self._check_memory()

    def _check_memory(self) -> None:
        """Warn once when this process grew by more than MEMORY_WARN_MB during the run."""
        if self._rss_warned:
            return
        grown = rss_mb() - self._rss0
        if grown > MEMORY_WARN_MB:
            self._rss_warned = True
            t = float(breadcrumb.CRUMB[1])
            log.warning(
                "memory grew by %.0f MB during this run (now %.0f MB at t=%g): a component "
                "may leak (the results are on disk up to the last step, if the process "
                "is killed for it)",
                grown,
                self._rss0 + grown,
                t,
            )
            self.meta.setdefault("warnings", []).append(
                f"memory grew by {grown:.0f} MB during the run (by t={t:g})"
            )

    def _on_flag(self, message: str, where: str) -> None:
        """From the watchdog thread: fail the run at the next communication point."""
        self._pending = ComponentError(message, where=where, time=breadcrumb.CRUMB[1])
        self._hang_where = where
        self._next = 0
        log.error("%s: %s", where, message)

    def _on_hang(self, message: str) -> None:
        """From the watchdog thread: the main thread is stuck in native code for good."""

        try:
            self.flush()
        except Exception:
            pass
        reason = message + "; the call never returned"
        reason += ", so the process was ended" if watchdog.HARD_STOP else ""
        where = getattr(self, "_hang_where", "watchdog")
        reason = f"{where}: {reason}"
        if self.store is not None and self.store.rows:
            self.meta["last_step_t"] = float(self.store.block(self.store.rows - 1, self.store.rows)[0, 0])
        self.meta.update(
            self._end_meta("failed", reason, where, float(breadcrumb.CRUMB[1]), _time.monotonic() - self._t0)
        )
        try:
            self._write_json(self.meta)
        except OSError:
            pass
        log.error("%s", reason)
        if watchdog.HARD_STOP:
            print(
                f"{self.name}: FAILED: {reason}\n  results up to the last step written to {self.folder}",
                file=__import__("sys").stderr,
            )
            if self._write_report is not None:
                try:
                    self._write_report(self.folder.parent)
                except Exception:
                    pass
            breadcrumb.set_info(normal_exit=True, exit_code=1)  # run.json is written: not a crash
            watchdog.hard_stop(1)

    def stepping_done(self) -> None:
        """signals.csv complete before the components terminate (the store is already: a crash
        in an FMU's fmi2Terminate / fmi2FreeInstance then loses nothing)."""
        self.flush()

    def flush(self, wait: bool = True) -> None:
        """Append the rows stored since the last flush to signals.csv (whole rows, one write).

        ``wait=False`` (the periodic flush during the run) reads, formats and writes them on a
        background thread: pyarrow formats without the GIL, so the stepping goes on (on the
        other core, or in the time the master waits for an isolated FMU). One chunk at a time;
        a failure of the previous chunk is raised here, in the run's thread."""
        self._join_writer()
        lo, hi = self._written, self.recorder.rows
        self._last_flush = _time.monotonic()
        if hi <= lo or self.resource_error or self._csv_fd is None:
            return
        if wait:
            self._write_rows(lo, hi)
            return
        self._writer = threading.Thread(target=self._write_rows_caught, args=(lo, hi), daemon=True)
        self._writer.start()

    def _join_writer(self) -> None:
        writer = self._writer
        if writer is not None:
            writer.join()
            self._writer = None
        err, self._writer_error = self._writer_error, None
        if err is not None:
            raise err

    def _write_rows_caught(self, lo: int, hi: int) -> None:
        try:
            self._write_rows(lo, hi)
        except BaseException as exc:  # raised in the run's thread by the next flush
            self._writer_error = exc

    def _write_rows(self, lo: int, hi: int) -> None:
        """Rows lo:hi of the store (appended only, never rewritten) to signals.csv."""
        store, sysm = self.store, self.system
        assert store is not None and sysm is not None, "set by start"
        try:
            for a in range(lo, hi, CSV_CHUNK_ROWS):
                b = min(hi, a + CSV_CHUNK_ROWS)
                block = store.block(a, b)
                cols = decode_block(block, self.recorder.cells, store.get)
                self._append(csv_chunk(block[:, 0], sysm.record_names, cols, header=False))
                self._written = b
        except OSError as exc:
            if not is_resource_error(exc):
                raise
            self.resource_error = describe_os_error(exc, "write the results")
            raise ComponentError(self.resource_error, where=f"results folder {self.folder}") from None

    def _append(self, blob: bytes) -> None:
        """One write of whole rows to signals.csv, cut back if the disk fills half-way."""
        fd = self._csv_fd
        assert fd is not None
        size = os.fstat(fd).st_size
        try:
            n = os.write(fd, blob)
            if n != len(blob):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self._csv))
        except OSError as exc:
            os.ftruncate(fd, size)  # never leave half a row
            exc.filename = exc.filename or str(self._csv)
            raise

    def _write_json(self, data: dict) -> None:
        """run.json replaced atomically (temp file + rename): never half written."""
        if self._dir_fd is None:  # the folder could not be opened: nothing can be written
            return
        write_in(self._dir_fd, "run.json", json_bytes(data), self.folder)

    # -- end -----------------------------------------------------------------------------
    def finish(self, outcome: Outcome) -> None:
        if self._watchdog is not None:
            self._watchdog.stop()
        breadcrumb.CRUMB[0] = 0.0
        if hasattr(self, "_rss0"):
            self._check_memory()
        sysm = self.system
        assert sysm is not None, "finish before start"
        for c in sysm.components:  # problems while terminating (after the last step)
            self.meta.setdefault("warnings", []).extend(f"{c.name}: {w}" for w in c.warnings)
        err = self._raised
        if err is not None and outcome.status == "failed":
            outcome.stop_reason, outcome.error_where = str(err), err.where
        if outcome.status == "interrupted" and signals.received is not None:
            outcome.stop_reason = outcome.stop_reason.replace("by the user", f"by {signals.name()}")
        self._close_files()
        if self.resource_error:
            outcome.status = "failed"
            outcome.stop_reason = self.resource_error
            outcome.error_where = f"results folder {self.folder}"
            outcome.resource_error = self.resource_error  # type: ignore[attr-defined]  # ad hoc, read with getattr
        self.meta.update(
            self._end_meta(
                outcome.status,
                outcome.stop_reason,
                outcome.error_where,
                outcome.stopped_at,
                outcome.wall_time_s,
                outcome.steps,
            )
        )
        self.results = self._read_back(sysm)
        if self.results.time.size:
            self.meta["last_step_t"] = float(self.results.time[-1])
        self.results.meta = self.meta
        try:  # also after a resource error: there may be room for run.json still
            self._write_json(self.meta)
        except OSError as exc:
            if not is_resource_error(exc) and not self.resource_error:
                raise
            if not self.resource_error:
                self.resource_error = describe_os_error(exc, "write run.json")
                outcome.status, outcome.stop_reason = "failed", self.resource_error
                outcome.resource_error = self.resource_error  # type: ignore[attr-defined]  # ad hoc, read with getattr
                self.meta.update(status="failed", stop_reason=self.resource_error)
        if self.resource_error:
            log.error("%s", self.resource_error)
        self._close_folder()

    def _close_files(self) -> None:
        """The rest of signals.csv, the store closed (cut after its last row), the exports."""
        try:
            if not self.resource_error:
                self.flush()
        except (ComponentError, OSError) as exc:
            if not self.resource_error:
                self.resource_error = f"cannot write the results: {exc}"
        if self._csv_fd is not None:
            os.close(self._csv_fd)
            self._csv_fd = None
        if self.store is not None:
            self.store.close()
        if self.handler is not None:
            logging.getLogger("cosim").removeHandler(self.handler)
            self.handler.close()
            self.handler = None
        late = [f for f in self.formats or [] if f != "csv"]
        if late and self.store is not None and not self.resource_error:
            try:
                export_store(self.folder, late, dir_fd=self._dir_fd)
            except OSError as exc:
                self.resource_error = describe_os_error(exc, f"write the {'/'.join(late)} export")
            except CosimError as exc:
                self.meta.setdefault("warnings", []).append(str(exc))

    def _read_back(self, sysm: System) -> Results:
        """The run's Results, read from the store (views of the mapped file for a huge run)."""
        if self.store is None:
            times, data = self.recorder.filled()
            return Results(times, sysm.record_names, data, self.meta)
        with StoreReader(self.folder) as reader:
            time, names, cols = reader.columns()
        return Results(time, names, cols, self.meta)

    def _close_folder(self) -> None:
        if self._dir_fd is not None:
            os.close(self._dir_fd)
            self._dir_fd = None

    def _end_meta(self, status, reason, where, stopped_at, wall, steps=None) -> dict:
        assert self.system is not None, "set by start"
        tm = self.system.scenario.time
        sim_time = stopped_at - tm.start
        return {
            "status": status,
            "stop_reason": reason,
            "error_where": where,
            "stopped_at": stopped_at,
            "steps": steps if steps is not None else int(round(sim_time / tm.step)),
            "wall_time_s": wall,
            "real_time_factor": sim_time / wall if wall > 0 else None,
            "written_at": _time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }

    def _static_meta(self, system: System) -> dict:
        """What is known before the run: scenario, variant, wiring, recorded signals."""
        loaded, sc = self.loaded, system.scenario
        return {
            "scenario": {
                "name": loaded.name,
                "description": loaded.base.description,
                "variant_description": sc.description,
                "file": str(loaded.path),
                "hash": loaded.hash,
                "fingerprint": scenario_fingerprint(sc),
            },
            "variant": self.name,
            "overrides": loaded.overrides(self.variant),
            "algorithm": sc.algorithm,
            "time": sc.time.model_dump(),
            "components": [c.metadata() | {"every": c.every} for c in system.components],
            "order": [c.name for c in system.order],
            "connections": list(sc.connections),
            "signals": {
                n: {"unit": system.record_units.get(n, ""), "type": t}
                for n, t in zip(system.record_names, system.record_types or [""] * len(system.record_names))
            },
            "warnings": list(getattr(system, "warnings", [])),
            "phases": [p.model_dump() for p in sc.phases],
            "events": [e.model_dump() for e in sc.events],
            "report": sc.report.model_dump(),
            "store": ROWS_FILE,
            "formats": list(self.formats or []),
            "pid": os.getpid(),
            "host": socket.gethostname(),
        }
