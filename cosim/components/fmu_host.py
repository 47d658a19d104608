"""The child process of an isolated FMU (``isolation: process``); see ``cosim.components.isolated``.

    python -m cosim.components.fmu_host READ_FD WRITE_FD MEMFD PARENT_PID

Loads the FMU with the ordinary in-process adapter (``FmuComponent``), its outputs and inputs
bound to the shared memory block, and serves the parent: ``S`` steps (push inputs, doStep,
pull outputs), framed JSON messages initialize, set a value at an event, terminate. Its
breadcrumb (``COSIM_CRUMB``, set by the parent to the shared block) names the FMI call in
progress for the parent when this process dies. It dies with its parent (PR_SET_PDEATHSIG),
leaves Ctrl-C to it, and ends without interpreter finalization (embedded-Python FMUs).
"""

from __future__ import annotations

import json
import logging
import mmap
import os
import pickle
import select
import signal
import struct
import sys

from cosim.components.aliases import apply_aliases
from cosim.components.fmu import FmuComponent
from cosim.components.isolated import CTRL_DT, CTRL_T, SPIN_S, pickled, spin_until_readable
from cosim.errors import ComponentError, FmuRefused
from cosim.fmi import cache as fmu_cache
from cosim.runtime.breadcrumb import CRUMB


def _die_with_parent(parent: int) -> None:
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:
        pass
    if os.getppid() != parent:
        os._exit(1)


class _Collect(logging.Handler):
    """FMU log records, sent to the parent with the next reply."""

    def __init__(self):
        super().__init__(logging.DEBUG)
        self.records: list = []

    def emit(self, record):
        try:
            self.records.append((record.levelno, record.getMessage()))
        except Exception:
            pass


def _read_exact(fd: int, n: int) -> bytes:
    out = b""
    while len(out) < n:
        chunk = os.read(fd, n - len(out))
        if not chunk:
            os._exit(0)  # the parent is gone
        out += chunk
    return out


def _bind_side(comp, mm, page, n_in, n_out, n_wide, n_object):
    """Int64 inputs and outputs in shared memory after the float ones (as the parent laid them
    out), String/Binary ones in this process; returns the String/Binary output array or None."""
    import numpy as np

    n_win, n_wout = n_wide
    n_oin, n_oout = n_object
    if not (n_win or n_wout or n_oin or n_oout):
        return None
    at = page + 8 * (n_in + n_out)
    wide_out = np.ndarray((n_wout,), np.int64, mm, at + 8 * n_win)
    obj_out = np.empty(n_oout, dtype=object)
    obj_out[:] = ""
    comp.bind_side(wide_out, obj_out, [], [], ())
    comp.wide_in = np.ndarray((n_win,), np.int64, mm, at)  # the parent gathers into it
    comp.object_in = np.empty(n_oin, dtype=object)
    comp.object_in[:] = ""
    return obj_out if n_oout else None


def main() -> None:
    r, w, memfd, parent = (int(a) for a in sys.argv[1:5])
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides
    import numpy as np

    size = os.fstat(memfd).st_size
    mm = mmap.mmap(memfd, size, mmap.MAP_SHARED)
    page = mmap.PAGESIZE
    ctrl = np.ndarray((page // 8,), np.float64, mm, 0)
    collect = _Collect()
    log = logging.getLogger("cosim")
    log.addHandler(collect)
    log.setLevel(logging.INFO)
    log.propagate = False
    comp: FmuComponent | None = None

    def send(tag: bytes, payload: dict | None = None) -> None:
        if payload is None and not collect.records:
            os.write(w, tag)
            return
        payload = dict(payload or {})
        payload["logs"], collect.records = collect.records, []
        data = json.dumps(payload).encode()
        if tag == b"K":
            os.write(w, b"L" + struct.pack("<I", len(data)) + data + b"K")
        else:
            os.write(w, tag + struct.pack("<I", len(data)) + data)

    obj_out = None  # String/Binary outputs (sent with every reply), or None

    def ok() -> None:
        if obj_out is not None:
            os.write(w, pickled(b"O", obj_out.tolist()))
        if collect.records:
            send(b"K")
        else:
            os.write(w, b"K")

    def error(exc: ComponentError) -> None:
        msg = str(exc)
        if exc.where and msg.startswith(f"{exc.where}: "):
            msg = msg[len(exc.where) + 2 :]

        refused = isinstance(exc, FmuRefused)
        send(b"E", {"message": msg, "where": exc.where, "time": exc.time, "refused": refused})

    spin_s = SPIN_S  # between runs; each run's start says its own
    poller = select.poll()
    poller.register(r, select.POLLIN | select.POLLHUP | select.POLLERR)
    while True:
        spin_until_readable(poller, spin_s)
        tag = _read_exact(r, 1)
        if tag in (b"P", b"Q"):  # String/Binary inputs: with a step (P), or at t0 (Q, no reply)
            (n,) = struct.unpack("<I", _read_exact(r, 4))
            assert comp is not None and comp.object_in is not None  # bound at 'init'
            comp.object_in[:] = pickle.loads(_read_exact(r, n))
            if tag == b"Q":
                continue
            tag = b"S"
        if tag == b"S":
            t = ctrl[CTRL_T]
            CRUMB[1] = t
            assert comp is not None  # the parent sends 'init' before any step
            try:
                comp.push_inputs()
                comp.do_step(t, ctrl[CTRL_DT])
                comp.pull_outputs()
            except ComponentError as exc:
                error(exc)
                continue
            if comp.stop_request:  # the FMU ended the simulation itself: tell the parent
                send(b"T", {"reason": comp.stop_request})
            ok()
            continue
        (n,) = struct.unpack("<I", _read_exact(r, 4))
        msg = json.loads(_read_exact(r, n))
        op = msg["op"]
        try:
            if op == "init":
                comp = FmuComponent(msg["name"], msg["path"], msg["parameters"], msg["every"], msg["where"])
                if msg.get("ports"):  # the same aliases as in the parent: the same layout
                    apply_aliases(comp, msg["ports"], msg["where"])
                n_in, n_out = msg["n_in"], msg["n_out"]
                outs = np.ndarray((n_out,), np.float64, mm, page + 8 * n_in)
                ins = np.ndarray((n_in,), np.float64, mm, page)
                comp.bind(outs, 0, ins)
                obj_out = _bind_side(comp, mm, page, n_in, n_out, msg["n_wide"], msg["n_object"])
                if msg.get("driven") is not None:
                    comp.driven_inputs = {k: set(v) for k, v in msg["driven"].items()}
                if msg.get("read") is not None:
                    comp.read_outputs = set(msg["read"])
                CRUMB[1] = msg["t0"]
                comp.initialize(msg["t0"], msg["t_stop"])
            elif op == "start":
                spin_s = float(msg.get("spin_us", 0.0)) * 1e-6
                assert comp is not None  # after 'init'
                comp.start(msg["t0"])
            elif op == "set":
                assert comp is not None  # after 'init'
                comp.set_value(msg["name"], msg["value"])
            elif op == "terminate":  # then wait for the next run's init (or EOF: exit)
                if comp is not None:
                    comp.terminate()
                    comp = None
                obj_out = None
        except ComponentError as exc:
            error(exc)
            continue
        except Exception as exc:
            send(
                b"E",
                {
                    "message": f"{op} failed: {type(exc).__name__}: {exc}",
                    "where": None,
                    "time": float(ctrl[CTRL_T]),
                },
            )
            continue
        ok()
    try:
        fmu_cache.cleanup()
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(0)


if __name__ == "__main__":
    main()
