"""Output-folder checks, before anything is written, and safe writing inside it.

``check_output_folder`` is called once the input is known to be valid and before any file or
folder is created: the folder (or the first of its parents that exists) must be a writable
folder on an ordinary file system (not ``/proc``, ``/sys``, ``/dev`` or another kernel file
system), every child folder a run will write must stay inside it, no folder or file a run
writes below it may be a symbolic link (a planted ``base/signals.csv -> elsewhere`` is refused,
named), and the disk must have room for the estimated results. Problems are ``OutputError``
(exit code 2, nothing written).

While the run writes, the same holds at each open: :func:`open_folder` opens a variant folder
with ``O_NOFOLLOW`` and the files are opened relative to it (:func:`open_in`, ``O_NOFOLLOW``,
``dir_fd``), so a link planted after the check is refused too, never followed.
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


#: file systems results are never written to (kernel interfaces, not storage)
SPECIAL_FILE_SYSTEMS = {
    "proc", "sysfs", "devtmpfs", "devpts", "cgroup", "cgroup2", "debugfs", "tracefs",
    "securityfs", "pstore", "bpf", "configfs", "fusectl", "mqueue", "efivarfs", "binfmt_misc",
    "selinuxfs", "hugetlbfs", "autofs", "rpc_pipefs", "nsfs",
}  # fmt: skip
SPECIAL_PREFIXES = (Path("/proc"), Path("/sys"), Path("/dev"))
#: the files a run writes in its variant folder, and beside the variant folders
RUN_FILES = (
    "run.json", ".run.json.tmp", "run.log", "signals.rows", "signals.heap", "signals.csv",
    "signals.parquet", "signals.mat",
)  # fmt: skip
OUT_FILES = ("metrics.json", "metrics_meta.json", "report.html", "journal.jsonl")
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


def _file_system(path: Path) -> str | None:
    """The type of the file system holding ``path`` (from /proc/self/mountinfo), if known."""
    try:
        lines = Path("/proc/self/mountinfo").read_text().splitlines()
    except OSError:
        return None
    best, kind = -1, None
    for line in lines:
        left, _, right = line.partition(" - ")
        fields = left.split()
        if len(fields) < 5 or not right:
            continue
        point = Path(fields[4].replace("\\040", " "))
        if (path == point or point in path.parents) and len(point.parts) > best:
            best, kind = len(point.parts), right.split()[0]
    return kind


def check_not_special(path: Path, what: str = "--out") -> None:
    """Refuse an output folder under /proc, /sys, /dev or on a kernel file system."""
    real = Path(os.path.realpath(_first_existing(Path(os.path.abspath(path)))))
    for prefix in SPECIAL_PREFIXES:
        if real == prefix or prefix in real.parents:
            raise OutputError(
                f"cannot write into {prefix}: {path} is in {prefix}, a kernel file system, not "
                "storage; give a folder on a disk",
                where=what,
            )
    kind = _file_system(real)
    if kind in SPECIAL_FILE_SYSTEMS:
        raise OutputError(
            f"cannot write into {path}: it is on a {kind} file system (a kernel interface, not "
            "storage); give a folder on a disk",
            where=what,
        )


def _refuse_link(path: Path, what: str) -> None:
    if os.path.islink(path):
        raise OutputError(
            f"{path} is a symbolic link (to {os.readlink(path)}); cosim does not write through links "
            "in the output folder: remove it or choose another --out",
            where=what,
        )


def check_no_links(out: Path, children=(), what: str = "--out") -> None:
    """No folder or file a run writes below ``out`` may be a symbolic link (``out`` itself may)."""
    for name in OUT_FILES:
        _refuse_link(out / name, what)
    for child in children:
        parts = Path(child).parts
        for i in range(1, len(parts) + 1):
            _refuse_link(out.joinpath(*parts[:i]), what)
        for name in RUN_FILES:
            _refuse_link(out / child / name, what)


def open_folder(folder: Path, create: bool = True) -> int:
    """``folder`` (created with its parents if needed) opened as a directory file descriptor; the
    last component must not be a symbolic link."""
    folder = Path(folder)
    if create:
        folder.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.mkdir(folder)
        except FileExistsError:
            pass
    try:
        return os.open(folder, os.O_RDONLY | os.O_DIRECTORY | _NOFOLLOW | _CLOEXEC)
    except OSError as exc:
        if exc.errno == errno.ELOOP or os.path.islink(folder):
            raise OutputError(
                f"{folder} is a symbolic link; cosim does not write through links in the output folder",
                where="--out",
            ) from None
        exc.filename = str(folder)
        raise


def open_in(dir_fd: int, name: str, mode: str = "w", folder: Path | None = None) -> int:
    """A file descriptor for ``name`` in the opened folder ``dir_fd``, never through a link:
    ``w`` truncates (or creates), ``a`` appends, ``x`` makes a fresh file (an old one, or a link in
    its place, is unlinked first)."""
    flags = {"w": os.O_WRONLY | os.O_CREAT | os.O_TRUNC, "a": os.O_WRONLY | os.O_APPEND | os.O_CREAT}
    if mode == "x":
        try:
            os.unlink(name, dir_fd=dir_fd)
        except FileNotFoundError:
            pass
        flag = os.O_RDWR | os.O_CREAT | os.O_EXCL
    else:
        flag = flags[mode]
    try:
        return os.open(name, flag | _NOFOLLOW | _CLOEXEC, 0o644, dir_fd=dir_fd)
    except OSError as exc:
        where = (folder / name) if folder is not None else Path(name)
        if exc.errno == errno.ELOOP:
            raise OutputError(
                f"{where} is a symbolic link; cosim does not write through links in the output folder",
                where="--out",
            ) from None
        exc.filename = str(where)
        raise


def write_in(dir_fd: int, name: str, data: bytes, folder: Path | None = None) -> None:
    """``name`` replaced atomically with ``data`` (a temporary file renamed over it)."""
    tmp = f".{name}.tmp"
    fd = open_in(dir_fd, tmp, "w", folder)
    try:
        view = memoryview(data)
        while view:
            n = os.write(fd, view)
            view = view[n:]
    finally:
        os.close(fd)
    os.replace(tmp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)


def check_output_folder(out, children=(), need_bytes: int = 0, what: str = "--out") -> Path:
    """Raise OutputError if results cannot be written to ``out``; return its absolute path.

    ``children`` are the sub-folders (variant names) the runs write; each must resolve inside
    ``out``. ``need_bytes`` is the estimated size of everything written.
    """
    out = Path(out)
    check_not_special(out, what)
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
        if os.path.isdir(absolute):
            check_no_links(absolute, children, what)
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


#: signals.csv is written by default when it would be smaller than this
CSV_AUTO_LIMIT = 100 * 2**20


def csv_bytes_estimate(n_steps: int, n_signals: int) -> int:
    """About 20 characters per value of signals.csv."""
    return (n_steps + 1) * (n_signals + 1) * 20


def results_bytes(n_steps: int, n_signals: int, csv: bool | None = None) -> int:
    """A rough size of one run's files: the store (8 bytes per value, reserved 512 rows at a time),
    signals.csv (when written: by default below ``CSV_AUTO_LIMIT``), run.json and run.log."""
    store = -(-(n_steps + 1) // 512) * 512 * (n_signals + 1) * 8 + 2 * 4096
    text = csv_bytes_estimate(n_steps, n_signals)
    if csv is None:
        csv = text < CSV_AUTO_LIMIT
    return store + (text if csv else 0) + 64 * 1024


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
