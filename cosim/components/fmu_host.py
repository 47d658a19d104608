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


class _Server:
    """The host's side of the channel: one FMU component at a time, served until EOF."""

    def __init__(self, r: int, w: int, mm: mmap.mmap):
        import numpy as np  # after the parent-death signal is armed: the import takes a while

        self.np = np
        self.r, self.w, self.mm = r, w, mm
        self.page = mmap.PAGESIZE
        self.ctrl = np.ndarray((self.page // 8,), np.float64, mm, 0)
        self.collect = _Collect()
        log = logging.getLogger("cosim")
        log.addHandler(self.collect)
        log.setLevel(logging.INFO)
        log.propagate = False
        self.comp: FmuComponent | None = None
        self.obj_out = None  # String/Binary outputs (sent with every reply), or None
        self.spin_s = SPIN_S  # between runs; each run's start says its own

    # -- replies ---------------------------------------------------------------------------
    def send(self, tag: bytes, payload: dict | None = None) -> None:
        """A reply frame, with the log records collected since the last one."""
        if payload is None and not self.collect.records:
            os.write(self.w, tag)
            return
        payload = dict(payload or {})
        payload["logs"], self.collect.records = self.collect.records, []
        data = json.dumps(payload).encode()
        if tag == b"K":
            os.write(self.w, b"L" + struct.pack("<I", len(data)) + data + b"K")
        else:
            os.write(self.w, tag + struct.pack("<I", len(data)) + data)

    def ok(self) -> None:
        if self.obj_out is not None:
            os.write(self.w, pickled(b"O", self.obj_out.tolist()))
        if self.collect.records:
            self.send(b"K")
        else:
            os.write(self.w, b"K")

    def error(self, exc: ComponentError) -> None:
        msg = str(exc)
        if exc.where and msg.startswith(f"{exc.where}: "):
            msg = msg[len(exc.where) + 2 :]
        refused = isinstance(exc, FmuRefused)
        self.send(b"E", {"message": msg, "where": exc.where, "time": exc.time, "refused": refused})

    # -- requests --------------------------------------------------------------------------
    def serve(self) -> None:
        """Answer requests until the parent closes the pipe (``_read_exact`` then exits)."""
        poller = select.poll()
        poller.register(self.r, select.POLLIN | select.POLLHUP | select.POLLERR)
        while True:
            spin_until_readable(poller, self.spin_s)
            tag = _read_exact(self.r, 1)
            if tag in (b"P", b"Q"):  # String/Binary inputs: with a step (P), or at t0 (Q, no reply)
                self.object_inputs()
                if tag == b"Q":
                    continue
                tag = b"S"
            if tag == b"S":
                self.step()
            else:
                self.message()

    def object_inputs(self) -> None:
        (n,) = struct.unpack("<I", _read_exact(self.r, 4))
        assert self.comp is not None and self.comp.object_in is not None  # bound at 'init'
        self.comp.object_in[:] = pickle.loads(_read_exact(self.r, n))

    def step(self) -> None:
        """``S``: push the inputs, step, pull the outputs (all in shared memory)."""
        comp, t = self.comp, self.ctrl[CTRL_T]
        CRUMB[1] = t
        assert comp is not None  # the parent sends 'init' before any step
        try:
            comp.push_inputs()
            comp.do_step(t, self.ctrl[CTRL_DT])
            comp.pull_outputs()
        except ComponentError as exc:
            self.error(exc)
            return
        if comp.stop_request:  # the FMU ended the simulation itself: tell the parent
            self.send(b"T", {"reason": comp.stop_request})
        self.ok()

    def message(self) -> None:
        """A framed JSON request: init, start, set, terminate."""
        (n,) = struct.unpack("<I", _read_exact(self.r, 4))
        msg = json.loads(_read_exact(self.r, n))
        op = msg["op"]
        try:
            getattr(self, f"op_{op}")(msg)
        except ComponentError as exc:
            self.error(exc)
            return
        except Exception as exc:
            failure = {"message": f"{op} failed: {type(exc).__name__}: {exc}", "where": None}
            self.send(b"E", {**failure, "time": float(self.ctrl[CTRL_T])})
            return
        self.ok()

    def op_init(self, msg: dict) -> None:
        np, mm, page = self.np, self.mm, self.page
        comp = FmuComponent(msg["name"], msg["path"], msg["parameters"], msg["every"], msg["where"])
        self.comp = comp
        if msg.get("ports"):  # the same aliases as in the parent: the same layout
            apply_aliases(comp, msg["ports"], msg["where"])
        n_in, n_out = msg["n_in"], msg["n_out"]
        outs = np.ndarray((n_out,), np.float64, mm, page + 8 * n_in)
        ins = np.ndarray((n_in,), np.float64, mm, page)
        comp.bind(outs, 0, ins)
        self.obj_out = _bind_side(comp, mm, page, n_in, n_out, msg["n_wide"], msg["n_object"])
        if msg.get("driven") is not None:
            comp.driven_inputs = {k: set(v) for k, v in msg["driven"].items()}
        if msg.get("read") is not None:
            comp.read_outputs = set(msg["read"])
        CRUMB[1] = msg["t0"]
        comp.initialize(msg["t0"], msg["t_stop"])

    def op_start(self, msg: dict) -> None:
        self.spin_s = float(msg.get("spin_us", 0.0)) * 1e-6
        assert self.comp is not None  # after 'init'
        self.comp.start(msg["t0"])

    def op_set(self, msg: dict) -> None:
        assert self.comp is not None  # after 'init'
        self.comp.set_value(msg["name"], msg["value"])

    def op_terminate(self, msg: dict) -> None:
        """Then wait for the next run's init (or EOF: exit)."""
        if self.comp is not None:
            self.comp.terminate()
            self.comp = None
        self.obj_out = None


def main() -> None:
    r, w, memfd, parent = (int(a) for a in sys.argv[1:5])
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides
    size = os.fstat(memfd).st_size
    mm = mmap.mmap(memfd, size, mmap.MAP_SHARED)
    _Server(r, w, mm).serve()  # never returns: the parent closing the pipe ends it (_read_exact)


if __name__ == "__main__":
    main()
