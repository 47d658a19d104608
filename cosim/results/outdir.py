"""Output-folder checks, before anything is written.

``check_output_folder`` is called once the input is known to be valid and before any file or
folder is created: the folder (or the first of its parents that exists) must be a writable
folder, every child folder a run will write must stay inside it, and the disk must have room
for the estimated results. Problems are ``OutputError`` (exit code 2, nothing written).
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from pathlib import Path

from cosim.checks import size_text
from cosim.errors import CosimError


class OutputError(CosimError):
    """The output folder cannot be used (a file is in the way, read-only, full)."""


def _first_existing(path: Path) -> Path:
    p = path
    while not os.path.lexists(p):
        if p.parent == p:
            break
        p = p.parent
    return p


def check_output_folder(out, children=(), need_bytes: int = 0, what: str = "--out") -> Path:
    """Raise OutputError if results cannot be written to ``out``; return its absolute path.

    ``children`` are the sub-folders (variant names) the runs write; each must resolve inside
    ``out``. ``need_bytes`` is the estimated size of everything written.
    """
    out = Path(out)
    try:
        absolute = Path(os.path.abspath(out))
        if os.path.lexists(out) and not out.is_dir():
            raise OutputError(f"{out} exists and is not a folder; give a folder for the results", where=what)
        base = _first_existing(absolute)
        if not base.is_dir():
            raise OutputError(f"cannot create the folder {out}: {base} is a file, not a folder", where=what)
        if not os.access(base, os.W_OK | os.X_OK):
            raise OutputError(
                f"cannot write into {base}: permission denied or a read-only file system", where=what
            )
        try:  # root passes os.access on read-only mode bits; a real file creation tells
            fd, probe = tempfile.mkstemp(prefix=".cosim-write-test-", dir=base)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise OutputError(f"cannot write into {base}: {exc.strerror}", where=what) from None
        resolved = absolute.resolve()
        for child in children:
            target = absolute / child
            if os.path.lexists(target) and not target.is_dir():
                raise OutputError(f"{target} exists and is not a folder", where=what)
            real = target.resolve()
            if real != resolved and resolved not in real.parents:
                raise OutputError(
                    f"{target} leads outside {out} (to {real}); results are only written inside {out}",
                    where=what,
                )
        if need_bytes:
            free = shutil.disk_usage(base).free
            if need_bytes > free:
                raise OutputError(
                    f"the results need about {size_text(need_bytes)} but only "
                    f"{size_text(free)} is free on the disk of {base}; free some space, "
                    "record fewer signals ('record: [...]') or use a larger step",
                    where=what,
                )
    except OSError as exc:
        raise OutputError(f"cannot use {out}: {exc.strerror or exc}", where=what) from None
    return absolute


#: report.html embeds plotly.js (about 4.6 MB) plus the thinned traces
REPORT_BYTES = 6 * 2**20


def results_bytes(n_steps: int, n_signals: int) -> int:
    """A rough size of one run's files: ~20 characters per value of signals.csv, plus
    run.json and run.log."""
    return (n_steps + 1) * (n_signals + 1) * 20 + 64 * 1024


def write_error_message(exc: OSError) -> str:
    """A one-line message for an OSError raised while writing results."""
    name = f" {exc.filename}" if getattr(exc, "filename", None) else ""
    full = exc.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", -1)) or "errno 28" in str(exc)
    if full:
        name = name or " the results"
        return f"cannot write{name}: the disk is full ({exc.strerror or exc}); the results may be incomplete"
    if name:
        return f"cannot write or read{name}: {exc.strerror or exc}"
    return f"{type(exc).__name__}: {exc.strerror or exc}"
