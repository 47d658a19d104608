"""One extraction per FMU file (and per simultaneous instance), reused by every run of a process.

Extracting an FMU into a fresh temporary folder for every run made every run load a fresh
copy of its shared library (``dlopen`` keys libraries by path). FMUs that embed Python
(pythonfmu) are never unloaded, so a process running thousands of runs gained a library copy,
its memory maps and about 300 kB per run until the kernel's map limit stopped it. Here the
n-th *simultaneous* instance of a file always gets the n-th extraction of that file, so a
later run loads the same path again: ``dlopen`` hands back the library already loaded (a
pythonfmu one) or maps it afresh after ``dlclose`` (a C one) -- either way nothing
accumulates. Two instances of one FMU in the same run still get two folders (two library
copies), as before, for FMUs with global state.

The folders live under ``<tmp>/cosim-fmus-<pid>/`` and are removed at exit; folders of
processes that died without cleaning up (SIGKILL, a crash) are removed by the next process
that uses the cache. ``cosim run``'s supervisor also gives its child a private ``TMPDIR`` and
removes it whatever happens to the child.

Extraction is :func:`cosim.fmi.inputs.safe_extract` (member by member, names, kinds and sizes
checked, into a private ``mkdtemp`` folder), not fmpy's ``extract``.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import stat
import tempfile
import threading
import weakref
from pathlib import Path

from cosim.fmi.inputs import check_regular, safe_extract

_LOCK = threading.Lock()
# key (path, size, mtime) -> list of [folder, weakref to owner or None]
_SLOTS: dict[tuple, list[list]] = {}
_ROOT: Path | None = None
_ROOT_PID: int | None = None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(tmp: str | None = None) -> None:
    """Remove ``cosim-fmus-<pid>`` folders of processes that no longer exist."""
    base = Path(tmp or tempfile.gettempdir())
    try:
        entries = list(base.glob("cosim-fmus-*"))
    except OSError:
        return
    for p in entries:
        try:
            pid = int(p.name.rsplit("-", 1)[1])
        except ValueError:
            continue
        if pid != os.getpid() and not _pid_alive(pid):
            shutil.rmtree(p, ignore_errors=True)


def root() -> Path:
    global _ROOT, _ROOT_PID
    if _ROOT is None or _ROOT_PID != os.getpid():  # a forked child gets its own
        clean_stale()
        _ROOT = _private_root(Path(tempfile.gettempdir()), os.getpid())
        _ROOT_PID = os.getpid()
        _SLOTS.clear()
    return _ROOT


def _private_root(tmp: Path, pid: int) -> Path:
    """``<tmp>/cosim-fmus-<pid>``, created 0700; if that name is taken by something that is
    not our own folder (a symlink planted in a shared /tmp, another user's folder), a fresh
    ``mkdtemp`` folder instead."""
    folder = tmp / f"cosim-fmus-{pid}"
    try:
        folder.mkdir(mode=0o700)
        return folder
    except FileExistsError:
        st = os.lstat(folder)
        if stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid():
            return folder
    return Path(tempfile.mkdtemp(prefix="cosim-fmus-x", suffix=f"-{pid}", dir=tmp))


def cleanup() -> None:
    """Remove this process's extractions (loaded libraries stay mapped; the files go)."""
    global _ROOT
    if _ROOT is not None and _ROOT_PID == os.getpid():
        shutil.rmtree(_ROOT, ignore_errors=True)
        _ROOT = None
        _SLOTS.clear()


atexit.register(cleanup)


def _in_use(slot: list) -> bool:
    ref = slot[1]
    owner = ref() if ref is not None else None
    return owner is not None and getattr(owner, "fmu", None) is not None


def extract(path: str | Path, owner=None) -> str:
    """The folder of an extraction of ``path`` that no live instance is using.

    ``owner`` (the FMU adapter) holds the folder while ``owner.fmu`` is not None, i.e. from
    its instantiation to its ``terminate``.
    """
    path = Path(path).resolve()
    st = check_regular(path, "FMU")
    key = (str(path), st.st_size, st.st_mtime_ns)
    with _LOCK:
        base = root()
        slots = _SLOTS.setdefault(key, [])
        for slot in slots:
            if not _in_use(slot) and Path(slot[0]).is_dir():
                slot[1] = weakref.ref(owner) if owner is not None else None
                return slot[0]
        digest = hashlib.sha1(repr(key).encode()).hexdigest()[:10]
        folder = base / f"{path.stem}-{digest}-{len(slots)}"
        if folder.exists():
            shutil.rmtree(folder, ignore_errors=True)
        part = Path(tempfile.mkdtemp(prefix=".part-", dir=base))
        try:
            safe_extract(path, part, "FMU")
        except BaseException:
            shutil.rmtree(part, ignore_errors=True)
            raise
        os.replace(part, folder)
        slots.append([str(folder), weakref.ref(owner) if owner is not None else None])
        return str(folder)
