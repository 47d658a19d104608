"""Opening input files that may be hostile: regular files only, bounded reads, checked archives.

Every file cosim reads from a user (scenario, FMU, SSP, SSD/SSV/SSM, OSP file) goes through
:func:`check_regular` / :func:`open_regular` / :func:`read_bounded`: a FIFO, a device
(``/dev/zero``), a socket or a folder is refused from ``os.stat`` before anything opens it (a
FIFO would block the open, ``/dev/zero`` never ends), and no read is larger than a stated limit.

FMUs and SSPs are zip archives. :func:`check_members` looks at the central directory only
(names, kinds, duplicates, sizes) and is what ``cosim validate`` refuses; :func:`safe_extract`
repeats the checks and extracts member by member into a private folder, counting the bytes it
really writes. The limits come from environment variables (see docs/input-checks.md) and every
refusal names the file, the member and the limit with its variable.
"""

from __future__ import annotations

import os
import stat
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from cosim.checks import size_text
from cosim.errors import ScenarioError

MIB = 2**20

#: name -> (default, what it limits); all sizes in bytes, all read when used
DEFAULTS: dict[str, tuple[int, str]] = {
    "COSIM_ARCHIVE_MAX_BYTES": (4 * 2**30, "total uncompressed size of an FMU or SSP archive"),
    "COSIM_ARCHIVE_MAX_MEMBERS": (100_000, "members of an FMU or SSP archive"),
    "COSIM_ARCHIVE_MAX_RATIO": (200, "compression ratio of one archive member above 16 MiB"),
    "COSIM_XML_MAX_BYTES": (128 * MIB, "size of one XML file (modelDescription.xml, SSD, SSV, SSM, OSP)"),
    "COSIM_MAX_VARIABLES": (100_000, "model variables of one FMU"),
}
#: members smaller than this are not held to the compression ratio (XML compresses 20-50x)
RATIO_FLOOR = 16 * MIB
_CHUNK = MIB

_KINDS = {
    stat.S_IFLNK: "a symbolic link",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFSOCK: "a socket",
    stat.S_IFDIR: "a folder",
}


def limit(name: str) -> int:
    """The limit ``name`` (a key of DEFAULTS): its environment variable (``2G``, ``512M``,
    ``100000``), else its default."""
    default = DEFAULTS[name][0]
    text = os.environ.get(name, "").strip().lower().removesuffix("ib").removesuffix("b")
    if not text:
        return default
    units = {"k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
    try:
        if text[-1] in units:
            return int(float(text[:-1]) * units[text[-1]])
        return int(float(text))
    except ValueError:
        raise ScenarioError(f"{name}={os.environ[name]!r} is not a number (e.g. 2G, 512M, 100000)") from None


def _fmt(name: str, value: int) -> str:
    """'the limit (NAME)' as a message names it."""
    shown = size_text(value) if name.endswith("_BYTES") else f"{value:,}"
    return f"{shown} ({name})"


def kind_of(mode: int) -> str:
    """'a FIFO (named pipe)', 'a character device', ... for a stat mode."""
    return _KINDS.get(stat.S_IFMT(mode), "not a regular file")


def check_regular(path: str | Path, what: str = "file", where: str | None = None) -> os.stat_result:
    """``os.stat`` of ``path`` if it is a regular file (symlinks followed); else a ScenarioError
    naming what it is. Never opens the file, so a FIFO cannot block."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ScenarioError(f"{what} not found: {path}", where=where) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} {path}: {exc.strerror}", where=where) from None
    if not stat.S_ISREG(st.st_mode):
        raise ScenarioError(f"{what} {path} is {kind_of(st.st_mode)}, not a regular file", where=where)
    return st


def open_regular(path: str | Path, what: str = "file", where: str | None = None):
    """A binary file object of the regular file ``path``: checked with ``os.stat``, opened with
    ``O_NONBLOCK`` (a FIFO swapped in after the check cannot block) and checked again with
    ``fstat`` on the open descriptor."""
    check_regular(path, what, where)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ScenarioError(f"cannot open {what} {path}: {exc.strerror}", where=where) from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise ScenarioError(f"{path} is {kind_of(st.st_mode)}, not a regular file", where=where)
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb")


def read_bounded(
    path: str | Path, what: str, where: str | None = None, max_bytes: int | None = None
) -> bytes:
    """The bytes of the regular file ``path``, refused above ``max_bytes`` (default the XML
    limit) before reading."""
    name, cap = "COSIM_XML_MAX_BYTES", max_bytes
    if cap is None:
        cap = limit(name)
    with open_regular(path, what, where) as fh:
        size = os.fstat(fh.fileno()).st_size
        if size > cap:
            raise ScenarioError(
                f"{path} is {size_text(size)}; a {what} is limited to {_fmt(name, cap)}", where=where
            )
        data = fh.read(cap + 1)
    if len(data) > cap:
        raise ScenarioError(f"{path} grew past the limit of {_fmt(name, cap)} while read", where=where)
    return data


# -- zip archives -----------------------------------------------------------------------------
class ArchiveError(ScenarioError):
    """An FMU or SSP archive cosim refuses to open (ambiguous, hostile or too large)."""


@dataclass(frozen=True)
class Member:
    """One checked archive member: its zip entry and its normalized relative path."""

    info: zipfile.ZipInfo
    parts: tuple[str, ...]
    is_dir: bool


def _normalized(name: str) -> tuple[tuple[str, ...] | None, str | None]:
    """(path parts, None) of a member name, or (None, why it is refused)."""
    if "\x00" in name:
        return None, "contains a NUL character"
    unified = name.replace("\\", "/")
    if unified.startswith("/") or (len(unified) > 1 and unified[1] == ":" and unified[0].isalpha()):
        return None, "is an absolute path"
    parts = tuple(p for p in PurePosixPath(unified).parts if p not in ("", "."))
    if ".." in parts:
        return None, "contains '..' (it would be written outside the extraction folder)"
    if not parts:
        return None, "is empty"
    return parts, None


def _entry_count(fh) -> int | None:
    """Entries the end-of-central-directory record declares (before zipfile reads them all)."""
    try:
        rec = zipfile._EndRecData(fh)  # type: ignore[attr-defined]
    except (OSError, AttributeError):
        return None
    return None if rec is None else int(rec[zipfile._ECD_ENTRIES_TOTAL])  # type: ignore[attr-defined]


@contextmanager
def open_zip(path: str | Path, what: str, where: str | None = None) -> Iterator[zipfile.ZipFile]:
    """The zip archive ``path`` (a regular file), its member count checked before zipfile reads
    the central directory; ArchiveError if it is no zip."""
    with open_regular(path, what, where) as fh:
        count = _entry_count(fh)
        cap = limit("COSIM_ARCHIVE_MAX_MEMBERS")
        if count is not None and count > cap:
            raise ArchiveError(
                f"{path} has {count:,} archive members, more than {_fmt('COSIM_ARCHIVE_MAX_MEMBERS', cap)}",
                where=where,
            )
        fh.seek(0)
        try:
            zf = zipfile.ZipFile(fh)
        except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
            raise ArchiveError(
                f"{path} is not a valid {what} (not a zip archive: {exc})", where=where
            ) from None
        with zf:
            yield zf


def check_members(zf: zipfile.ZipFile, label: str, where: str | None = None) -> list[Member]:
    """The members of ``zf``, or ArchiveError for the first that cosim refuses: an absolute
    name, ``..``, a NUL, a symlink / device / FIFO entry, an encrypted member, a duplicate name
    (the archive would mean different things to different tools), too many members, a total
    size or a compression ratio above the limits."""
    infos = zf.infolist()
    max_members, max_bytes, max_ratio = (
        limit("COSIM_ARCHIVE_MAX_MEMBERS"),
        limit("COSIM_ARCHIVE_MAX_BYTES"),
        limit("COSIM_ARCHIVE_MAX_RATIO"),
    )
    if len(infos) > max_members:
        raise ArchiveError(
            f"{label} has {len(infos):,} members, more than {_fmt('COSIM_ARCHIVE_MAX_MEMBERS', max_members)}",
            where=where,
        )
    members: list[Member] = []
    seen: dict[str, str] = {}
    total = 0
    for info in infos:
        member = _check_member(info, label, where, max_ratio)
        key = "/".join(member.parts)
        if key in seen:
            raise ArchiveError(
                f"{label} is ambiguous: member {info.filename!r} is in the archive twice "
                f"(also as {seen[key]!r}); tools disagree on which one counts",
                where=where,
            )
        seen[key] = info.filename
        total += info.file_size
        if total > max_bytes:
            raise ArchiveError(
                f"{label} unpacks to more than {_fmt('COSIM_ARCHIVE_MAX_BYTES', max_bytes)} "
                f"(at member {info.filename!r})",
                where=where,
            )
        members.append(member)
    _check_file_folder_clash(members, label, where)
    return members


def _check_file_folder_clash(members: list[Member], label: str, where: str | None) -> None:
    """A file member whose name is also a folder of another member (``a`` and ``a/b``)."""
    files = {m.parts: m for m in members if not m.is_dir}
    for m in members:
        for i in range(1, len(m.parts)):
            clash = files.get(m.parts[:i])
            if clash is not None:
                raise ArchiveError(
                    f"{label} is ambiguous: member {m.info.filename!r} is inside "
                    f"{clash.info.filename!r}, which is a file",
                    where=where,
                )


def _check_member(info: zipfile.ZipInfo, label: str, where: str | None, max_ratio: int) -> Member:
    parts, problem = _normalized(info.filename)
    if problem is not None or parts is None:
        raise ArchiveError(f"{label}: archive member {info.filename!r} {problem}", where=where)
    mode = info.external_attr >> 16
    if stat.S_IFMT(mode) not in (0, stat.S_IFREG, stat.S_IFDIR):
        raise ArchiveError(
            f"{label}: archive member {info.filename!r} is {kind_of(mode)}; only files and "
            "folders are extracted",
            where=where,
        )
    if info.flag_bits & 0x1:
        raise ArchiveError(f"{label}: archive member {info.filename!r} is encrypted", where=where)
    if info.file_size > RATIO_FLOOR and info.file_size > max_ratio * max(info.compress_size, 1):
        raise ArchiveError(
            f"{label}: archive member {info.filename!r} expands {size_text(info.compress_size)} to "
            f"{size_text(info.file_size)}, a compression ratio above "
            f"{_fmt('COSIM_ARCHIVE_MAX_RATIO', max_ratio)}",
            where=where,
        )
    is_dir = info.filename.endswith(("/", "\\")) or stat.S_ISDIR(mode)
    return Member(info, parts, is_dir)


def read_member(
    zf: zipfile.ZipFile, name: str, label: str, where: str | None = None, max_bytes: int | None = None
) -> bytes | None:
    """The bytes of member ``name`` (None when absent), refused above the XML limit from its
    declared size (zipfile stops at the declared size and checks the CRC)."""
    cap = limit("COSIM_XML_MAX_BYTES") if max_bytes is None else max_bytes
    try:
        info = zf.getinfo(name)
    except KeyError:
        return None
    if info.file_size > cap:
        raise ArchiveError(
            f"{label}!{name} is {size_text(info.file_size)}; an XML file is limited to "
            f"{_fmt('COSIM_XML_MAX_BYTES', cap)}",
            where=where,
        )
    try:
        with zf.open(info) as fh:
            data = fh.read(cap + 1)
    except (zipfile.BadZipFile, NotImplementedError, RuntimeError, OSError, EOFError) as exc:
        raise ArchiveError(f"{label}!{name} cannot be read: {exc}", where=where) from None
    if len(data) > cap:
        raise ArchiveError(f"{label}!{name} is larger than {_fmt('COSIM_XML_MAX_BYTES', cap)}", where=where)
    return data


def safe_extract(path: str | Path, dest: Path, what: str, where: str | None = None) -> None:
    """Extract the archive ``path`` into the existing, empty, private folder ``dest``.

    Member by member after :func:`check_members`: folders with ``mkdir``, files created with
    ``O_CREAT | O_EXCL | O_NOFOLLOW`` (nothing in ``dest`` can be a link: link entries are
    refused, and a member cannot be written twice), the bytes written counted against the
    archive limit whatever the headers declare."""
    label = str(path)
    max_bytes = limit("COSIM_ARCHIVE_MAX_BYTES")
    with open_zip(path, what, where) as zf:
        members = check_members(zf, label, where)
        written = 0
        for m in members:
            target = dest.joinpath(*m.parts)
            try:
                _make_parents(dest, m.parts[:-1])
                if m.is_dir:
                    target.mkdir(exist_ok=True)
                    continue
                written = _extract_one(zf, m, target, written, max_bytes, label, where)
            except (NotADirectoryError, FileExistsError, IsADirectoryError):
                raise ArchiveError(
                    f"{label}: archive member {m.info.filename!r} collides with another member "
                    "(a file and a folder of the same name)",
                    where=where,
                ) from None
            except (zipfile.BadZipFile, NotImplementedError, RuntimeError, EOFError, ValueError) as exc:
                raise ArchiveError(
                    f"{label}: archive member {m.info.filename!r} cannot be extracted: {exc}", where=where
                ) from None


def _make_parents(dest: Path, parts: tuple[str, ...]) -> None:
    here = dest
    for part in parts:
        here = here / part
        if not here.is_dir():  # is_dir follows no link here: none can exist below dest
            here.mkdir()


def _extract_one(zf, m: Member, target: Path, written: int, max_bytes: int, label, where) -> int:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(target, flags, 0o644)
    with os.fdopen(fd, "wb") as out, zf.open(m.info) as src:
        while True:
            chunk = src.read(_CHUNK)
            if not chunk:
                break
            written += len(chunk)
            if written > max_bytes:
                raise ArchiveError(
                    f"{label} unpacks to more than {_fmt('COSIM_ARCHIVE_MAX_BYTES', max_bytes)} "
                    f"(at member {m.info.filename!r})",
                    where=where,
                )
            out.write(chunk)
    return written
