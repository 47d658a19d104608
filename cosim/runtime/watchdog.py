"""Timeouts without isolation: a thread that watches the FMI call in progress and the run's wall clock.

It polls (20 times a second or faster for short timeouts) the breadcrumb the FMU adapters
write before every FMI call (``cosim.runtime.breadcrumb``) and the main thread's current Python frame:
when the same call of a component with ``timeout:`` has been in progress for longer than that
timeout, or the run exceeds its wall-clock ``timeout:``, it *flags* the run. The next
communication point (the call returned late) then fails the run cleanly with the samples kept.

A call that never returns cannot be interrupted inside the process: Python cannot unwind
native code. After a grace period the watchdog writes what was recorded, marks ``run.json``
as failed with a message saying so and, when ``HARD_STOP`` is set (the CLI sets it, the Python
API does not), ends the process with exit code 1. With ``isolation: process`` the hung FMU
lives in its own process and is killed instead, and the run goes on to terminate cleanly.
"""

from __future__ import annotations

import logging
import os
import sys
import threading
import time

from cosim.runtime import breadcrumb

log = logging.getLogger("cosim")

#: End the process when a call hangs past its timeout plus the grace period (CLI only).
HARD_STOP = False
GRACE_S = 1.0


def _in_fmi_call(main_ident: int) -> bool:
    frame = sys._current_frames().get(main_ident)
    depth = 0
    while frame is not None and depth < 6:  # fmu.py, or fmpy's wrappers called from it
        name = frame.f_code.co_filename.replace("\\", "/")
        if name.endswith("components/fmu.py"):
            return True
        frame, depth = frame.f_back, depth + 1
    return False


class Watchdog(threading.Thread):
    """``timeouts``: component name -> seconds per FMI call; ``wall_limit``: seconds per run."""

    def __init__(self, timeouts: dict[str, float], wall_limit: float | None, on_flag, on_hang):
        super().__init__(name="cosim-watchdog", daemon=True)
        self.timeouts = {k: v for k, v in timeouts.items() if v}
        self.wall_limit = wall_limit
        self.on_flag, self.on_hang = on_flag, on_hang
        ident = threading.main_thread().ident
        assert ident is not None  # the main thread is always started
        self.main_ident: int = ident
        shortest = min([*self.timeouts.values(), wall_limit or 1.0, 1.0])
        self.poll = max(0.005, min(0.05, shortest / 10))
        self._stop_event = threading.Event()
        self.flagged: str | None = None

    def stop(self) -> None:
        self._stop_event.set()

    _flag_key = None
    _hung_call = False
    _grace = GRACE_S

    def run(self) -> None:
        t0 = time.monotonic()
        last, since = None, t0
        flagged_at = 0.0
        while not self._stop_event.wait(self.poll):
            now = time.monotonic()
            key = (breadcrumb.CRUMB[0], breadcrumb.CRUMB[1])
            if key != last:
                last, since = key, now
            if self.flagged is None:
                found = self._check(key, now - since, now - t0)
                if found:
                    self.flagged, flagged_at = found[0], now
                    self.on_flag(*found)
            elif (
                self._hung_call
                and key == self._flag_key
                and now - flagged_at > self._grace
                and _in_fmi_call(self.main_ident)
            ):
                self.on_hang(self.flagged)
                return

    def _check(self, key, in_call_s: float, run_s: float) -> tuple[str, str] | None:
        """(message, where) when the run must stop."""
        if self.wall_limit and run_s > self.wall_limit:
            self._flag_key, self._hung_call = key, _in_fmi_call(self.main_ident)
            self._grace = GRACE_S
            return (
                f"wall-clock limit of {self.wall_limit:g} s reached at t={key[1]:g} (timeout: of the run)",
                "run",
            )
        if not self.timeouts:
            return None
        comps = breadcrumb._components
        entry, call = breadcrumb.decode(key[0], comps)
        if entry is None or call == "idle":
            return None
        limit = self.timeouts.get(entry["name"])
        if limit and in_call_s > limit and _in_fmi_call(self.main_ident):
            self._flag_key, self._hung_call = key, True
            self._grace = max(GRACE_S, limit)
            return (
                f"{call} did not return within its timeout of {limit:g} s at t={key[1]:g}; "
                "a call that never returns cannot be interrupted inside the process: use "
                "'isolation: process' to contain it",
                f"component {entry['name']!r} ({entry['source']})",
            )
        return None


def hard_stop(code: int = 1) -> None:
    """End the process at once (the results were written by the caller)."""
    logging.shutdown()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(code)
