"""``isolation: process``: an FMU that lives in its own process, behind the same Component interface.

The parent side (:class:`IsolatedFmu`) takes the FMU model (:class:`cosim.fmi.model.FmuModel`:
description, ports, parameter checks; no library is loaded in the parent) and starts ``python -m cosim.components.fmu_host``
at ``initialize``. The two share one anonymous memory block (``memfd_create``, passed as a file
descriptor, so nothing is left on disk whatever happens)::

    page 0     the host's breadcrumb (FMI call in progress, time) + [t, dt] of the step
    page 1..   the component's inputs (n_in float64), then its outputs (n_out float64),

    then the Int64/UInt64 inputs and outputs (int64, the wide bus's bit patterns)

The parent's input buffer *is* the shared input block (the master gathers inputs straight into
it), so a step costs one byte through a pipe each way -- the host pushes the inputs, calls
``doStep``, pulls the outputs into the shared block -- plus one small copy of the outputs into
the bus. String and Binary values (the object bus) do not fit in fixed slots: an FMU that has
them sends its inputs with the step (``P``, pickled) and gets its outputs back before the ``K``
(``O``). Other calls (initialize, events, terminate) are framed JSON messages on the same
pipes; the host's FMU log messages ride along with the replies into the parent's log.

A crash of the host (segfault, abort, ``exit()``) is seen as the pipe closing: the parent reads
the host's breadcrumb and raises a ComponentError naming the component, the FMI call, the time
and the signal, so the run stops cleanly (the other components terminate, the samples are
written). ``timeout:`` bounds every call: the parent waits that long, then kills the host.
"""

from __future__ import annotations

import ctypes
import json
import logging
import mmap
import os
import pickle
import select
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from cosim.components.fmu import FmuComponent
from cosim.components.fmu_base import CoSimulationAdapter, show_event_value
from cosim.errors import ComponentError, FmuRefused
from cosim.fmi.model import FmuModel
from cosim.ports import OBJECT_BUS, WIDE_BUS
from cosim.runtime import breadcrumb

PAGE = mmap.PAGESIZE
CTRL_T, CTRL_DT = 8, 9  # float64 slots of page 0 (0..3 are the host's breadcrumb)
TERMINATE_TIMEOUT_S = 5.0
START_TIMEOUT_S = 60.0
#: a host serves this many runs of its FMU file, then is replaced (bounds what a leaking FMU
#: -- pythonfmu leaks ~70 kB per instance -- can accumulate)
MAX_HOST_RUNS = 200
#: idle hosts kept per FMU file (more are ended)
MAX_IDLE_HOSTS = 2


def _spin_budget_s() -> float:
    """How long a side waiting for the other one polls (yielding the CPU) before it sleeps in
    the kernel. A process that sleeps between steps leaves its CPU idle, and waking an idle CPU
    (an interrupt across cores; on a virtual machine a halted vCPU) costs more than a small
    step: the door plant stepped 2.5x slower in its host than in process before this. Spinning
    only pays with a spare core for every waiting side (see ``run_spin_s``); none in sweep
    workers (``no_spare_cpu``). ``COSIM_SPIN_US`` sets it (0: never spin)."""
    text = os.environ.get("COSIM_SPIN_US")
    if text is not None:
        try:
            return max(0.0, float(text)) * 1e-6
        except ValueError:
            global _SPIN_BAD_TEXT
            _SPIN_BAD_TEXT = text  # said once, by the run that uses it (run_spin_s)
    return 1e-3


_SPIN_BAD_TEXT: str | None = None
SPIN_S = _spin_budget_s()
#: isolated FMUs initialized in this process and not yet terminated (this run's hosts)
_LIVE: set[int] = set()


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _idle_cpus(interval_s: float = 0.02) -> float:
    """CPUs' worth of idle time on this machine over ``interval_s`` (from /proc/stat); the
    number of CPUs where that cannot be read."""

    def sample() -> tuple[int, int]:
        with open("/proc/stat") as f:
            fields = [int(x) for x in f.readline().split()[1:]]
        return fields[3] + fields[4], sum(fields[:8])  # idle + iowait, total (no guest time)

    try:
        idle0, total0 = sample()
        time.sleep(interval_s)
        idle1, total1 = sample()
    except (OSError, ValueError, IndexError):
        return float(_cpus())
    total = total1 - total0
    return _cpus() * (idle1 - idle0) / total if total > 0 else float(_cpus())


_RUN_SPIN: float | None = None  # this run's decision (reset when its last host terminates)


def run_spin_s() -> float:
    """The spin budget of this run, decided once when it starts: ``SPIN_S`` when the machine
    has an idle CPU for every waiting side (the master and each host, up to the number of CPUs),
    else 0. On an idle machine spinning wins even with more hosts than cores (their yields keep
    the cores from halting); beside other work it only steals that work's time, and the cores
    are awake anyway."""
    global _RUN_SPIN, _SPIN_BAD_TEXT
    if _SPIN_BAD_TEXT is not None:
        logging.getLogger("cosim").warning(
            "COSIM_SPIN_US=%r is not a number of microseconds: using %g", _SPIN_BAD_TEXT, SPIN_S * 1e6
        )
        _SPIN_BAD_TEXT = None
    if "COSIM_SPIN_US" in os.environ:
        return SPIN_S
    if SPIN_S <= 0:
        return SPIN_S
    if _RUN_SPIN is None:
        sides = min(len(_LIVE) + 1, _cpus())
        _RUN_SPIN = SPIN_S if _idle_cpus() >= sides - 0.5 else 0.0
    return _RUN_SPIN


def no_spare_cpu() -> None:
    """Sweep workers keep every core busy with runs: waiting hosts and masters must sleep, not
    spin (unless ``COSIM_SPIN_US`` says otherwise)."""
    global SPIN_S
    if "COSIM_SPIN_US" not in os.environ:
        SPIN_S = 0.0


def spin_until_readable(poller: select.poll, budget_s: float) -> bool:
    """Poll ``poller`` without blocking for up to ``budget_s``, yielding the CPU in between; True
    as soon as it is readable, False when the budget ran out (then block as usual)."""
    if budget_s <= 0:
        return False
    end = time.perf_counter() + budget_s
    while not poller.poll(0):
        if time.perf_counter() > end:
            return False
        os.sched_yield()
    return True


class _Host:
    """One host process and its shared block; idle hosts wait in ``_POOL`` for the next run of
    the same FMU file (saving the process start, ~0.3-2 s, per run of a sweep)."""

    def __init__(self, size: int, label: str):
        self.size = size
        self.fd = os.memfd_create(f"cosim-{label}", 0)
        os.ftruncate(self.fd, size)
        self.mm = mmap.mmap(self.fd, size, mmap.MAP_SHARED)
        self.proc: subprocess.Popen | None = None
        self.r = self.w = -1
        self.poll: select.poll | None = None
        self.runs = 0

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def close(self, wait: float = TERMINATE_TIMEOUT_S) -> None:
        """Close the pipes (an idle host exits on EOF); kill it if it does not."""
        for fd in (self.r, self.w):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.r = self.w = -1
        if self.proc is not None:
            try:
                self.proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                try:
                    self.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    pass
            self.proc = None

    def release(self) -> None:
        self.close()
        try:
            self.mm.close()
        except Exception:
            pass
        try:
            os.close(self.fd)
        except OSError:
            pass
        self.fd = -1


_POOL: dict[str, list[_Host]] = {}


def _take(path: str, size: int, label: str) -> _Host:
    idle = _POOL.get(path) or []
    for i, host in enumerate(idle):
        if host.size >= size and host.alive():
            return idle.pop(i)
    return _Host(size, label)


def _give_back(path: str, host: _Host) -> None:
    idle = _POOL.setdefault(path, [])
    if host.alive() and host.runs < MAX_HOST_RUNS and len(idle) < MAX_IDLE_HOSTS:
        idle.append(host)
    else:
        host.release()


def shutdown_hosts() -> None:
    """End every idle host (also at exit; hosts die with this process anyway: PDEATHSIG)."""
    for hosts in _POOL.values():
        for host in hosts:
            host.release()
    _POOL.clear()


import atexit  # noqa: E402

atexit.register(shutdown_hosts)


def _frame(tag: bytes, payload) -> bytes:
    data = json.dumps(payload, default=_default).encode()
    return tag + struct.pack("<I", len(data)) + data


def pickled(tag: bytes, values: list) -> bytes:
    """A frame of String/Binary values: tag, length, pickle (both sides of the channel)."""
    data = pickle.dumps(values, protocol=pickle.HIGHEST_PROTOCOL)
    return tag + struct.pack("<I", len(data)) + data


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot send {type(obj).__name__}")


class IsolatedFmu(CoSimulationAdapter):
    """An FMU stepped through a host process; same ports, parameters and metadata as in-process."""

    _poll: select.poll  # set by _spawn, before any call to the host

    def __init__(
        self,
        name: str,
        path: Path,
        parameters: dict,
        every: int,
        where: str,
        timeout: float | None = None,
        desc: FmuComponent | None = None,
        ports: dict[str, str] | None = None,
        model: FmuModel | None = None,
    ):
        super().__init__(name, every)
        # the model and ports of an in-process adapter already built (``desc``, which loaded
        # no library), else read and checked here
        if desc is not None:
            self._use_model(desc.model, where, desc.fmu_ports)
        else:
            self._use_model(model or FmuModel.co_simulation(Path(path), where), where)
            self.fmu_ports.check_parameters(parameters)
        self._parameters = dict(parameters)
        self._ports = dict(ports or {})  # aliases: the host renames its ports the same way
        self.timeout = timeout
        self.log = logging.getLogger(f"cosim.fmu.{name}")
        self._host: _Host | None = None
        self._mm: mmap.mmap | None = None
        self._fd = -1
        self._r = self._w = -1
        self._t = 0.0
        self._call = "idle"
        self._dead = False
        self._pending = False  # a step was started and its reply not read yet
        self._spin_s = 0.0  # how long to poll for a reply before sleeping (set at start)
        self._wait_ms = None if timeout is None else max(1, int(timeout * 1000))
        self.stop_request: str | None = None  # set when the host relays the FMU's stop (T)
        self._n_win, self._n_wout = self.n_in_on(WIDE_BUS), self.n_out_on(WIDE_BUS)
        self._n_oin, self._n_oout = self.n_in_on(OBJECT_BUS), self.n_out_on(OBJECT_BUS)
        self._obj_values: list | None = None  # String/Binary outputs of the last reply
        self._side_in = False  # Int64 / String / Binary inputs to gather each step
        self._obj_out: np.ndarray | None = None
        self._wide_out: np.ndarray | None = None

    # -- shared memory -------------------------------------------------------------------
    def bind(self, bus, out_start, in_buf):
        n_in, n_out, n_win, n_wout = self.n_in, self.n_out, self._n_win, self._n_wout
        size = PAGE + max(PAGE, -(-8 * (n_in + n_out + n_win + n_wout) // PAGE) * PAGE)
        if self._host is None:
            self._host = _take(str(self.path), size, self.name)
            self._mm, self._fd = self._host.mm, self._host.fd
        self._ctrl = np.ndarray((PAGE // 8,), np.float64, self._mm, 0)
        self._shm_in = np.ndarray((n_in,), np.float64, self._mm, PAGE)
        self._shm_out = np.ndarray((n_out,), np.float64, self._mm, PAGE + 8 * n_in)
        at = PAGE + 8 * (n_in + n_out)
        self._shm_win = np.ndarray((n_win,), np.int64, self._mm, at)
        self._shm_wout = np.ndarray((n_wout,), np.int64, self._mm, at + 8 * n_win)
        # the master gathers this component's inputs straight into shared memory
        super().bind(bus, out_start, self._shm_in)
        self._bus_out = bus[out_start : out_start + n_out]

    def bind_side(self, wide_bus, object_bus, wide_gather, object_gather, cross=()) -> None:
        """As for any component; the Int64 inputs are gathered straight into shared memory."""
        super().bind_side(wide_bus, object_bus, wide_gather, object_gather, cross)
        assert len(self._shm_win) == len(wide_gather), "one wide slot per Int64 input element"
        self.wide_in = self._shm_win
        self._side_in = bool(len(wide_gather) or len(object_gather))
        starts = self._side_starts
        w0, o0 = starts.get(WIDE_BUS, 0), starts.get(OBJECT_BUS, 0)
        self._wide_out = wide_bus[w0 : w0 + self._n_wout] if self._n_wout else None
        self._obj_out = object_bus[o0 : o0 + self._n_oout] if self._n_oout else None

    def _copy_outputs(self) -> None:
        """Outputs of the host's last call into the buses."""
        self._bus_out[:] = self._shm_out
        if self._wide_out is not None:
            self._wide_out[:] = self._shm_wout
        if self._obj_out is not None and self._obj_values is not None:
            self._obj_out[:] = self._obj_values

    # -- the host process ----------------------------------------------------------------
    @property
    def proc(self) -> subprocess.Popen | None:
        return self._host.proc if self._host is not None else None

    def _spawn(self) -> None:
        host = self._host
        assert host is not None  # taken in bind
        if host.alive():  # a pooled host, idle since its last run
            assert host.poll is not None  # set when it was spawned
            self._r, self._w, self._poll = host.r, host.w, host.poll
            return
        p_r, c_w = os.pipe()  # host -> parent
        c_r, p_w = os.pipe()  # parent -> host
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env["COSIM_CRUMB"] = f"/proc/self/fd/{self._fd}"
        try:
            host.proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "cosim.components.fmu_host",
                    str(c_r),
                    str(c_w),
                    str(self._fd),
                    str(os.getpid()),
                ],
                pass_fds=(c_r, c_w, self._fd),
                env=env,
            )
        finally:
            os.close(c_r)
            os.close(c_w)
        self._r, self._w = host.r, host.w = p_r, p_w
        self._poll = host.poll = select.poll()
        self._poll.register(self._r, select.POLLIN | select.POLLHUP | select.POLLERR)

    def _crash(self, call: str) -> ComponentError:
        """The host is gone: say which call it was in, at what time, and how it ended."""
        self._dead = True
        rc = None
        if self.proc is not None:
            try:
                rc = self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                rc = self.proc.wait()
        assert self._mm is not None  # mapped in bind
        crumb = (ctypes.c_double * 4).from_buffer_copy(self._mm[:32])
        _, in_call = breadcrumb.decode(crumb[0], [])
        if in_call == "idle":
            in_call = call
        how = breadcrumb.signal_name(rc) if rc is not None else "ended"
        t = crumb[1] if call in ("step",) else self._t
        return ComponentError(
            f"crashed in {in_call} at t={t:g} ({how}); the FMU ran in its own "
            "process (isolation: process), so the run stops cleanly",
            where=self._where(),
            time=t,
        )

    def _where(self) -> str:
        return f"component {self.name!r} ({self.path.name})"

    def _timed_out(self, call: str, limit: float) -> ComponentError:
        assert self._mm is not None  # mapped in bind
        crumb = (ctypes.c_double * 4).from_buffer_copy(self._mm[:32])
        _, in_call = breadcrumb.decode(crumb[0], [])
        self._kill()
        return ComponentError(
            f"{in_call if in_call != 'idle' else call} did not return within its "
            f"timeout of {limit:g} s at t={self._t:g}; the FMU's process "
            "(isolation: process) was killed",
            where=self._where(),
            time=self._t,
        )

    def _kill(self) -> None:
        self._dead = True
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass

    def _read(self, n: int, call: str, limit_s: float | None) -> bytes:
        out = b""
        deadline = None if limit_s is None else time.monotonic() + limit_s
        while len(out) < n:
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0 or not self._poll.poll(max(1, int(left * 1000))):
                    assert limit_s is not None  # the deadline comes from it
                    raise self._timed_out(call, limit_s)
            chunk = os.read(self._r, n - len(out))
            if not chunk:
                raise self._crash(call)
            out += chunk
        return out

    def _reply(self, call: str, limit_s: float | None, tag: bytes | None = None) -> None:
        tag = tag or self._read(1, call, limit_s)
        while tag != b"K":
            if tag not in (b"L", b"E", b"T", b"O"):
                raise self._crash(call)
            (size,) = struct.unpack("<I", self._read(4, call, limit_s))
            if tag == b"O":  # String/Binary outputs
                self._obj_values = pickle.loads(self._read(size, call, limit_s))
                tag = self._read(1, call, limit_s)
                continue
            payload = json.loads(self._read(size, call, limit_s))
            for level, msg in payload.get("logs", ()):
                self.log.log(level, "%s", msg)
            if tag == b"T":
                self.stop_request = payload.get("reason") or "stopped by the FMU"
            if tag == b"E":
                kind = FmuRefused if payload.get("refused") else ComponentError
                raise kind(
                    payload["message"], where=payload.get("where") or self._where(), time=payload.get("time")
                )
            tag = self._read(1, call, limit_s)

    def _request(self, payload: dict, call: str, limit_s: float | None) -> None:
        if self._dead:
            raise ComponentError(f"{call}: the FMU's process is gone", where=self._where(), time=self._t)
        if self._pending:  # a step started before another component failed: read its reply
            try:
                self.finish_step()
            except ComponentError:
                pass
        self._send(_frame(b"M", payload), call)
        self._reply(call, limit_s)

    def _send(self, data: bytes, call: str) -> None:
        try:
            os.write(self._w, data)
        except BrokenPipeError:
            raise self._crash(call) from None

    # -- Component protocol ------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        self._t = t0
        self._spawn()
        init = {
            "op": "init",
            "name": self.name,
            "path": str(self.path),
            "parameters": self._parameters,
            "every": self.every,
            "where": self.where,
            "t0": t0,
            "t_stop": t_stop,
            "ports": self._ports,
            "n_in": self.n_in,
            "n_out": self.n_out,
            "n_wide": [self._n_win, self._n_wout],
            "n_object": [self._n_oin, self._n_oout],
            "page": PAGE,
            # set only what the scenario drives, read only what it uses (as in-process)
            "driven": None
            if self.driven_inputs is None
            else {k: sorted(v) for k, v in self.driven_inputs.items()},
            "read": None if self.read_outputs is None else sorted(self.read_outputs),
        }
        # the host's start (Python, numpy, fmpy imports) is not the FMU's fault: a longer bound
        limit = max(START_TIMEOUT_S, self.timeout or 0) if self.timeout else None
        _LIVE.add(id(self))
        self._request(init, "instantiate / initialization", limit)
        self._copy_outputs()

    def start(self, t0: float) -> None:
        """The inputs at t0 are in shared memory: the host sets them and leaves initialization."""
        if self._side_in:
            self.gather_side_inputs()
            if self._n_oin:  # String/Binary inputs at t0: the host sets them with the others
                assert self.object_in is not None  # bound by bind_side
                self._send(pickled(b"Q", self.object_in.tolist()), "exitInitializationMode")
        # every component is initialized by now: this run's hosts are known
        self._spin_s = run_spin_s()
        start = {"op": "start", "t0": t0, "spin_us": self._spin_s * 1e6}
        self._request(start, "exitInitializationMode", self.timeout)
        self._copy_outputs()

    def push_inputs(self) -> None:
        if self._side_in:  # the float inputs are already in shared memory
            self.gather_side_inputs()

    steps_elsewhere = True

    def do_step(self, t: float, dt: float) -> None:
        self.start_step(t, dt)
        self.finish_step()

    def start_step(self, t: float, dt: float) -> None:
        self._t = t
        ctrl = self._ctrl
        ctrl[CTRL_T] = t
        ctrl[CTRL_DT] = dt
        try:
            if self._n_oin:
                assert self.object_in is not None  # bound by bind_side
                os.write(self._w, pickled(b"P", self.object_in.tolist()))
            else:
                os.write(self._w, b"S")
        except BrokenPipeError:
            raise self._crash("step") from None
        self._pending = True

    def finish_step(self) -> None:
        self._pending = False
        if (
            not spin_until_readable(self._poll, self._spin_s)
            and self._wait_ms is not None
            and not self._poll.poll(self._wait_ms)
        ):
            assert self.timeout is not None  # _wait_ms comes from it
            raise self._timed_out("doStep", self.timeout)
        tag = os.read(self._r, 1)
        if tag != b"K":
            if not tag:
                raise self._crash("step")
            self._reply("step", self.timeout, tag)

    def pull_outputs(self) -> None:
        self._copy_outputs()

    def set_value(self, name: str, value) -> None:
        self._request({"op": "set", "name": name, "value": value}, "set (event)", self.timeout)
        port, values = self.fmu_ports.assign(name, value, self.where)
        show_event_value(self._const_slots, port.name, values)

    def terminate(self) -> None:
        """FMU terminated and freed in the host; a healthy host goes back to the pool."""
        global _RUN_SPIN
        _LIVE.discard(id(self))
        if not _LIVE:
            _RUN_SPIN = None
        host, ok = self._host, False
        if host is None:
            return
        try:
            if host.alive() and not self._dead and self._r >= 0:
                try:
                    self._request(
                        {"op": "terminate"},
                        "terminate",
                        min(self.timeout or TERMINATE_TIMEOUT_S, TERMINATE_TIMEOUT_S),
                    )
                    ok = True
                except ComponentError as exc:
                    self.log.warning("terminate: %s", exc)
                    self.warnings.append(f"terminate: {exc}")
                except KeyboardInterrupt:
                    pass
        finally:
            self._r = self._w = -1
            self._host = None
            self._dead = False
            if ok:
                host.runs += 1
                _give_back(str(self.path), host)
            else:
                host.release()

    def metadata(self) -> dict:
        return super().metadata() | {"isolation": "process"}

    def __del__(self):
        try:  # built but never run (or never terminated): its block goes back, unused
            if self._host is not None:
                _give_back(str(self.path), self._host) if self._host.alive() else self._host.release()
        except Exception:
            pass
