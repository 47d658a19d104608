"""SIGTERM and SIGHUP end a run like Ctrl-C: status ``interrupted``, samples kept, temp folders removed.

``install()`` (called by the CLI and by sweep parents, main thread only) makes the first
SIGTERM or SIGHUP raise ``KeyboardInterrupt`` where the main thread is, which the master
turns into an interrupted run; later ones are only remembered, so they cannot break the
writing of the results that follows. ``received`` is the first signal number, and
``exit_code()`` the conventional 128 + signal (130 for Ctrl-C, 143 SIGTERM, 129 SIGHUP).

A Python signal handler runs only between bytecodes of the main thread: while native code
(an FMU's ``doStep``) hangs, no handler runs. ``cosim run`` therefore supervises its run from
a parent process that forwards the signal and, if the child does not stop within a grace
period, kills it and records the run as interrupted (see ``cosim.cli.supervise``).
"""

from __future__ import annotations

import signal
import threading

received: int | None = None
HANDLED = (signal.SIGTERM, signal.SIGHUP)


def _handler(signum, frame):
    global received
    if received is None:
        received = signum
        raise KeyboardInterrupt(signal.Signals(signum).name)


def install(include_sigint: bool = False) -> bool:
    """Handle SIGTERM/SIGHUP (and SIGINT if asked) like Ctrl-C; False off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return False
    for sig in HANDLED + ((signal.SIGINT,) if include_sigint else ()):
        signal.signal(sig, _handler)
    return True


def reset() -> None:
    global received
    received = None


def name() -> str:
    """'SIGTERM', or 'Ctrl-C (SIGINT)' when no handled signal arrived."""
    if received is None or received == signal.SIGINT:
        return "Ctrl-C (SIGINT)"
    return signal.Signals(received).name


def exit_code() -> int:
    return 128 + (received or signal.SIGINT)
