"""Input checks shared by the scenario schema, the components and the system builder.

* ``real``: a number where the scenario means one -- not a boolean, a string or a list, finite.
* ``value_problem``: a parameter or event value against the port type and size it goes to.
* ``check_recording_memory``: a run's recording is preallocated; refuse one that cannot fit.
"""

from __future__ import annotations

import math
import os
import re
import shutil
from pathlib import Path

import numpy as np

from cosim.errors import ScenarioError

#: more communication steps than this is refused (the recorder keeps one row per step)
MAX_STEPS = 1_000_000_000
#: a sweep plan with more runs than this is refused before it is expanded
MAX_SWEEP_RUNS = 50_000
#: names that become folder names (scenario, variant, sweep)
SAFE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}$")


def describe(value) -> str:
    """``True (a boolean)``, ``'abc' (a string)``, ... for messages; long values are cut."""
    kind = (
        "a boolean"
        if isinstance(value, bool)
        else "a string"
        if isinstance(value, str)
        else "a list"
        if isinstance(value, (list, tuple))
        else "a mapping"
        if isinstance(value, dict)
        else "empty (null)"
        if value is None
        else type(value).__name__
    )
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({kind})" if value is not None else "empty (null)"


def real(value, what: str = "value") -> float:
    """A finite number (int or float, not bool); raise ValueError naming ``what`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = (
            " (YAML reads unquoted yes/no/on/off/true/false as booleans)" if isinstance(value, bool) else ""
        )
        raise ValueError(f"{what} must be a number, got {describe(value)}{hint}")
    try:
        f = float(value)
    except OverflowError:
        raise ValueError(f"{what} is too large: {describe(value)}") from None
    if not math.isfinite(f):
        raise ValueError(f"{what} must be a finite number, got {value}")
    return f


def safe_name_problem(name, what: str) -> str | None:
    """Why ``name`` cannot be a folder name, or None."""
    if not isinstance(name, str):
        return f"{what} must be a name, got {describe(name)}"
    if not SAFE_NAME.match(name) or ".." in name:
        return (
            f"{what} {name[:60]!r} must be 1-100 letters, digits, '_', '-' or '.', start with a "
            "letter, digit or '_', and not contain '..' (it becomes a folder name)"
        )
    return None


# -- values for ports and parameters ------------------------------------------------------
_INT_RANGES = {
    "Int8": (-(2**7), 2**7 - 1),
    "UInt8": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "Int32": (-(2**31), 2**31 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
    "Integer": (-(2**31), 2**31 - 1),
    "Enumeration": (-(2**31), 2**31 - 1),
}


def scalar_problem(value, fmi_type: str) -> str | None:
    """Why ``value`` cannot be set on a scalar of ``fmi_type`` (Real, Float64, Int32, Boolean...)."""
    if fmi_type == "Boolean":
        if isinstance(value, bool) or (isinstance(value, int) and value in (0, 1)):
            return None
        return f"expected a Boolean (true/false), got {describe(value)}"
    if fmi_type in _INT_RANGES:
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (isinstance(value, float) and not value.is_integer())
        ):
            return f"expected an integer ({fmi_type}), got {describe(value)}"
        lo, hi = _INT_RANGES[fmi_type]
        if not lo <= value <= hi:
            return f"{value} is out of the range of {fmi_type} [{lo}, {hi}]"
        return None
    if fmi_type in ("Real", "Float64", "Float32", "Float", ""):
        try:
            real(value)
        except ValueError:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"expected a number, got {describe(value)}"
            return f"expected a finite number, got {value}"
        return None
    return None


def value_problem(value, fmi_type: str, size: int, is_array: bool) -> str | None:
    """Why ``value`` cannot be set on a port/parameter (a scalar, or ``size`` elements)."""
    if isinstance(value, (list, tuple)):
        if not is_array:
            return f"expected one value, got {describe(value)}"
        if len(value) != size:
            return f"expected {size} elements, got {len(value)}"
        for i, v in enumerate(value, 1):
            problem = scalar_problem(v, fmi_type)
            if problem:
                return f"element [{i}]: {problem}"
        return None
    return scalar_problem(value, fmi_type)


# -- memory ---------------------------------------------------------------------------------
def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (MemAvailable on Linux), or None."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _limit_from_env() -> int | None:
    text = os.environ.get("COSIM_MEMORY_LIMIT")
    if not text:
        return None
    units = {"k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
    text = text.strip().lower().removesuffix("ib").removesuffix("b")
    try:
        if text and text[-1] in units:
            return int(float(text[:-1]) * units[text[-1]])
        return int(float(text))
    except ValueError:
        return None


def size_text(n: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{int(n)} bytes"


#: the recorder keeps one segment of rows in memory; the run's rows go to the store's file
#: (``cosim.results.rows``), checked against the free disk space instead
RECORDING_WINDOW_BYTES = 4 * 2**20


def recording_bytes(n_steps: int, n_signals: int) -> int:
    """The recorded rows: (steps + 1) x (signals x 8 bytes + an 8-byte time)."""
    return (n_steps + 1) * (n_signals + 1) * 8


def memory_budget() -> tuple[int | None, str]:
    """(bytes one allocation may take, how to name that budget): ``COSIM_MEMORY_LIMIT`` when
    set, else half the available memory; (None, '') when neither is known."""
    limit = _limit_from_env()
    if limit is not None:
        return limit, f"the COSIM_MEMORY_LIMIT of {size_text(limit)}"
    avail = available_memory()
    if avail is None:
        return None, ""
    return avail // 2, f"half of the {size_text(avail)} of memory available"


def check_array_memory(name: str, shape: tuple[int, ...], where: str | None = None) -> int:
    """The element count of an FMI 3 array variable of ``shape``, refused (naming the variable)
    when its values (16 bytes per element: the bus and the start values) would not fit in
    :func:`memory_budget`; checked before anything is allocated."""
    size = 1
    for d in shape:
        size *= d
    limit, budget = memory_budget()
    if limit is not None and size * 16 > limit:
        dims = " x ".join(str(d) for d in shape)
        raise ScenarioError(
            f"array variable {name!r} has dimensions {dims} = {size:,} elements, which need "
            f"{size_text(size * 16)} of memory, more than {budget} (COSIM_MEMORY_LIMIT)",
            where=where,
        )
    return size


def _free_disk(folder) -> tuple[int, str] | None:
    p = Path(os.path.abspath(folder or "."))
    while not p.exists() and p.parent != p:
        p = p.parent
    try:
        return shutil.disk_usage(p).free, str(p)
    except OSError:
        return None


def check_recording_memory(
    n_steps: int, n_signals: int, bus_size: int = 0, where: str | None = None, folder=None
) -> None:
    """Refuse a run whose recording cannot be kept: its rows (8 bytes per value) larger than the
    free disk space where they go (``folder``, default the working folder), or its recording
    window and bus larger than the memory budget: half the available memory
    (``COSIM_MEMORY_LIMIT``, e.g. ``8G``, replaces it). Memory does not grow with the run's
    length: rows are gathered into one segment at a time (about 4 MB) of the results store.
    """
    rows = recording_bytes(n_steps, n_signals)
    disk = _free_disk(folder)
    if disk is not None and rows > disk[0]:
        raise ScenarioError(
            f"recording {n_signals} signal(s) at {n_steps + 1:,} communication points needs "
            f"{size_text(rows)}; record fewer signals with 'record: [...]', use a larger 'step' "
            f"or a shorter run: only {size_text(disk[0])} is free on the disk of {disk[1]}",
            where=where,
        )
    need = min(rows, RECORDING_WINDOW_BYTES) + bus_size * 8
    limit, budget = memory_budget()
    if limit is not None and need > limit:
        raise ScenarioError(
            f"recording {n_signals} signal(s) needs {size_text(need)} of memory (a window of "
            f"rows and the bus), more than {budget}; record fewer signals with 'record: [...]'",
            where=where,
        )


def check_system_memory(system, where: str | None = None, folder=None) -> None:
    """``check_recording_memory`` for a built system (before it runs); ``folder``: where its
    results go."""
    check_recording_memory(
        int(system.n_steps), len(system.record_names), int(np.size(system.bus)), where=where, folder=folder
    )
