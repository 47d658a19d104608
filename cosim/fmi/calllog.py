"""cosim's own FMI call log: every call into an FMU's library, in order, for tests.

fmpy's ``fmiCallLogger`` sees only the calls made through fmpy's methods; cosim's hot path
calls the raw ctypes functions itself (``fmu._functions``, see :mod:`cosim.fmi.transfer`).
With the log on, :func:`attach` replaces every function of a new fmpy instance wrapper by a
:class:`_Logged` one (before ``instantiate``), so fmpy's methods and cosim's raw calls both
go through it. Off (the default) nothing is wrapped and nothing costs.

The log is a file named by ``COSIM_FMI_CALL_LOG``: processes started with that variable
(isolated FMUs, ``isolation: process``) append to the same file. One line per call::

    <instance>  fmi2SetReal(vr=[4], value=[5.0]) -> OK

:func:`recording` turns it on for a block of code and gives the lines back as
:class:`Call` records (instance, function, value references, values, status).

Layer: imports nothing of cosim.
"""

from __future__ import annotations

import ctypes
import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

ENV = "COSIM_FMI_CALL_LOG"
_STATUS = {0: "OK", 1: "WARNING", 2: "DISCARD", 3: "ERROR", 4: "FATAL", 5: "PENDING"}
#: get / set of variables: (instance, vr[], nvr, values[]) (+ nValues in FMI 3)
_VARIABLE_CALL = re.compile(r"^fmi[23](Get|Set)(Real|Integer|Boolean|String|Float\d+|U?Int\d+|Binary|Clock)$")
_files: dict[str, object] = {}


@dataclass(frozen=True)
class Call:
    """One logged call."""

    instance: str
    function: str
    vrs: tuple[int, ...] = ()
    values: tuple = ()
    status: str = ""


def enabled() -> bool:
    return bool(os.environ.get(ENV))


def _write(line: str) -> None:
    path = os.environ.get(ENV)
    if not path:
        return
    f = _files.get(path)
    if f is None:
        f = _files[path] = open(path, "a", buffering=1, encoding="utf-8")  # noqa: SIM115 -- kept open
    f.write(line + "\n")  # type: ignore[attr-defined]


def _count(value) -> int:
    v = _plain(value)
    return int(v) if isinstance(v, (int, float)) else 0


def _plain(value) -> object:
    if isinstance(value, (int, float, bool, str)) or value is None:
        return value
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, ctypes._SimpleCData):
        return _plain(value.value)
    return None  # pointers, structures: not shown


class _Logged:
    """A library function that writes one line per call, then returns the call's result.
    Carries the ctypes attributes fmpy's ``_call`` reads (``restype``, ``argnames``, ``argtypes``)."""

    def __init__(self, fn, name: str, instance: str):
        self.fn, self.name, self.instance = fn, name, instance
        self.restype = fn.restype
        self.argnames = getattr(fn, "argnames", [])
        self.argtypes = fn.argtypes
        self.variables = _VARIABLE_CALL.match(name) is not None

    def __call__(self, *args):
        res = self.fn(*args)
        if self.variables and len(args) >= 4:
            nvr = _count(args[2])
            vrs = [int(args[1][i]) for i in range(nvr)]
            n = (_count(args[4]) or nvr) if len(args) >= 5 and not self.name.endswith("Binary") else nvr
            try:
                values = [_plain(args[3][i]) for i in range(n)]
            except (TypeError, ValueError):
                values = []
            text = f"vr={vrs}, value={values}"
        else:
            text = ", ".join(f"{v!r}" for v in (_plain(a) for a in args[1:]) if v is not None)
        status = f" -> {_STATUS.get(res, res)}" if self.restype is ctypes.c_int else ""
        _write(f"{self.instance}\t{self.name}({text}){status}")
        return res


def attach(fmu, instance: str):
    """With the log on, wrap every library function of fmpy instance wrapper ``fmu``; returns ``fmu``."""
    if enabled():
        fmu._functions = {name: _Logged(fn, name, instance) for name, fn in fmu._functions.items()}
    return fmu


_LINE = re.compile(r"^(?P<inst>[^\t]*)\t(?P<fn>\w+)\((?P<args>.*)\)(?: -> (?P<status>\w+))?$")
_VR_VALUES = re.compile(r"^vr=\[(?P<vrs>[^\]]*)\], value=\[(?P<values>.*)\]$")


def parse(line: str) -> Call:
    m = _LINE.match(line)
    if m is None:
        raise ValueError(f"not a call log line: {line!r}")
    vrs: tuple[int, ...] = ()
    values: tuple = ()
    args = _VR_VALUES.match(m["args"])
    if args is not None:
        vrs = tuple(int(v) for v in args["vrs"].split(",") if v.strip())
        values = tuple(v.strip() for v in args["values"].split(",") if v.strip())
    return Call(m["inst"], m["fn"], vrs, values, m["status"] or "")


class CallLog:
    """The calls logged while :func:`recording` was active."""

    def __init__(self, path: Path):
        self.path = path
        self._kept: list[str] | None = None  # read when the recording ends (the file is removed)

    def _close(self) -> None:
        self._kept = self.lines()
        self.path.unlink(missing_ok=True)

    def lines(self) -> list[str]:
        if self._kept is not None:
            return list(self._kept)
        f = _files.get(str(self.path))
        if f is not None:
            f.flush()  # type: ignore[attr-defined]
        return self.path.read_text(encoding="utf-8").splitlines() if self.path.exists() else []

    def calls(self, instance: str | None = None) -> list[Call]:
        out = [parse(line) for line in self.lines()]
        return [c for c in out if instance is None or c.instance == instance]


@contextmanager
def recording() -> Iterator[CallLog]:
    """Log every FMI call of the FMUs instantiated inside the block (also in child processes)."""
    old = os.environ.get(ENV)
    fd, name = tempfile.mkstemp(prefix="cosim-fmi-calls-", suffix=".log")
    os.close(fd)
    os.environ[ENV] = name
    log = CallLog(Path(name))
    try:
        yield log
    finally:
        f = _files.pop(name, None)
        if f is not None:
            f.close()  # type: ignore[attr-defined]
        log._close()
        if old is None:
            os.environ.pop(ENV, None)
        else:
            os.environ[ENV] = old
