"""The FMI call in progress, kept where a supervising process can read it after a crash.

A crash in native code (segfault, abort, ``exit()``) takes the process down before any
Python can run, so what the run was doing must already be written somewhere that outlives
it. ``CRUMB`` is four float64 slots::

    CRUMB[0]   code of the call in progress: component index * 64 + call index (see CALLS)
    CRUMB[1]   simulation time of the communication step in progress
    CRUMB[2]   pid of the process writing it
    CRUMB[3]   spare

Writing one slot costs about 40 ns (a ctypes array store), so the FMU adapter writes the code
before each batched FMI call on the hot path. When the environment variable ``COSIM_CRUMB``
names a file (the ``cosim run`` supervisor and the isolated-FMU host set it), the slots are
mapped onto that file (MAP_SHARED), so the parent reads them after the child died; the
component table (index -> name, FMU file) and the current run folder go to ``<file>.json``,
written only when they change (never per step). Without it, the slots live in private
memory and only the in-process watchdog reads them.
"""

from __future__ import annotations

import ctypes
import json
import mmap
import os
import signal
from pathlib import Path

#: Call names by index; the FMU adapter names the one in progress with ``code(comp, call)``.
CALLS = (
    "idle",  # 0
    "instantiate / initialization",  # 1
    "fmi2SetXXX (inputs)",  # 2
    "fmi2DoStep",  # 3
    "fmi2GetXXX (outputs)",  # 4
    "fmi2SetXXX (event)",  # 5
    "fmi2Terminate / fmi2FreeInstance",  # 6
    "fmi3SetXXX (inputs)",  # 7
    "fmi3DoStep",  # 8
    "fmi3GetXXX (outputs)",  # 9
    "fmi3SetXXX (event)",  # 10
    "fmi3Terminate / fmi3FreeInstance",  # 11
)
CALL_INDEX = {name: i for i, name in enumerate(CALLS)}
_SIZE = 4 * 8
_PATH = os.environ.get("COSIM_CRUMB") or None


def _make():
    if _PATH:
        try:
            fd = os.open(_PATH, os.O_RDWR | os.O_CREAT, 0o600)
            try:
                if os.fstat(fd).st_size < mmap.PAGESIZE:
                    os.ftruncate(fd, mmap.PAGESIZE)
                mm = mmap.mmap(fd, mmap.PAGESIZE, mmap.MAP_SHARED)
            finally:
                os.close(fd)
            arr = (ctypes.c_double * 4).from_buffer(mm)
            return arr, mm
        except OSError:
            pass
    return (ctypes.c_double * 4)(), None


CRUMB, _MMAP = _make()
CRUMB[2] = os.getpid()
_components: list[dict] = []
_info: dict = {}


def _write_table() -> None:
    if not _PATH:
        return
    tmp = f"{_PATH}.json.tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({**_info, "components": _components, "pid": os.getpid()}, f)
        os.replace(tmp, f"{_PATH}.json")
    except OSError:
        pass


def register(name: str, source: str = "", timeout: float | None = None) -> int:
    """The index of component ``name`` (added once per process, per name and source)."""
    for i, c in enumerate(_components):
        if c["name"] == name and c["source"] == source:
            if c.get("timeout") != timeout:
                c["timeout"] = timeout
                _write_table()
            return i
    _components.append({"name": name, "source": source, "timeout": timeout})
    _write_table()
    return len(_components) - 1


def code(component: int, call: str) -> float:
    return float(component * 64 + CALL_INDEX[call])


def set_info(**info) -> None:
    """Run-level facts for the supervisor (current run folder, variant); not on the hot path."""
    _info.update(info)
    _write_table()


def decode(value: float, components: list[dict]) -> tuple[dict | None, str]:
    """(component entry or None, call name) of a CRUMB[0] value."""
    c = int(value)
    comp, call = divmod(c, 64)
    entry = components[comp] if 0 <= comp < len(components) else None
    return entry, CALLS[call] if 0 <= call < len(CALLS) else f"call {call}"


def read(path: str | Path) -> dict:
    """What a (dead) child left: {code, time, pid, components, info...}; {} if nothing."""
    path = Path(path)
    out: dict = {}
    try:
        raw = path.read_bytes()[:_SIZE]
        if len(raw) == _SIZE:
            vals = (ctypes.c_double * 4).from_buffer_copy(raw)
            out.update(code=vals[0], time=vals[1], pid=int(vals[2]))
    except OSError:
        pass
    try:
        out.update(json.loads(Path(f"{path}.json").read_text(encoding="utf-8")))
    except (OSError, ValueError):
        pass
    return out


def describe(state: dict) -> tuple[str | None, str, float | None]:
    """(component name, FMI call, time) from ``read``'s result; the call is "idle" when none."""
    if "code" not in state:
        return None, "unknown", None
    entry, call = decode(state["code"], state.get("components") or [])
    name = entry["name"] if entry else None
    where = (
        f"component {name!r} ({entry['source']})"
        if entry and entry.get("source")
        else (f"component {name!r}" if name else None)
    )
    return where, call, state.get("time")


def signal_name(returncode: int) -> str:
    """'SIGSEGV (signal 11)' for a negative return code, 'exit code 3' otherwise."""
    if returncode < 0:
        try:
            return f"{signal.Signals(-returncode).name} (signal {-returncode})"
        except ValueError:
            return f"signal {-returncode}"
    return f"exit code {returncode}"


def fmu_calls(fmi3: bool) -> tuple[str, ...]:
    """The call names of an FMU adapter: init, push, step, pull, event, terminate."""
    v = "fmi3" if fmi3 else "fmi2"
    return (
        "instantiate / initialization",
        f"{v}SetXXX (inputs)",
        f"{v}DoStep",
        f"{v}GetXXX (outputs)",
        f"{v}SetXXX (event)",
        f"{v}Terminate / {v}FreeInstance",
    )
