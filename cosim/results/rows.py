"""The results store: ``signals.rows`` (a memory-mapped row buffer) and ``signals.heap``.

The recorder (``cosim.execution.recorder``) gathers each row straight into a page of
``signals.rows`` mapped ``MAP_SHARED``, then stores the row counter in the file's header. The
pages belong to the kernel's page cache, not to the process: when the process dies (SIGSEGV,
``abort()``, ``exit()`` in an FMU, SIGKILL, the OOM killer) every counted row is in the file.
Space is reserved ahead with ``posix_fallocate``, one segment at a time, so that a full disk is
an ``ENOSPC`` when a segment is reserved -- never a SIGBUS on a page that has no block behind it.
String and Binary values are appended to ``signals.heap`` with ``write`` (once per change of
value) before the row that refers to them is counted.

Byte layout (version 1, little-endian; also in ``docs/results_reports.md``)::

    header (header_bytes, a multiple of 4096)
      0  8  magic b"COSIMRW1"
      8  4  uint32 version (1)
     12  4  uint32 header_bytes: where row 0 starts
     16  4  uint32 row_bytes = 8 * n_cells
     20  4  uint32 n_float    22..: see below
     24  4  uint32 n_wide
     28  4  uint32 n_object
     32  8  uint64 rows: the row counter, stored after each row's cells (the only field that
                   changes during the run besides heap_bytes)
     40  8  uint64 heap_bytes: bytes of signals.heap in use, stored before the row that needs them
     48  8  uint64 seg_rows: rows per reserved segment (a multiple of 512)
     56  4  uint32 json_bytes; 60..: UTF-8 JSON {"columns": [{"name", "type", "unit", "bus",
                   "cell"}]} describing each recorded column
    row r at header_bytes + r * row_bytes: n_cells cells of 8 bytes
      cell 0                         float64 time
      cells 1 .. n_float             float64 (reals; Booleans 0/1; integers on the float bus)
      next n_wide cells              int64 (Int64; UInt64 as its bits)
      next n_object cells            int64 offset of the value's entry in signals.heap, -1: None
    signals.heap entry: uint32 length, uint32 kind (0 str as UTF-8, 1 bytes), the bytes,
                        zero padding to a multiple of 8

A reader takes ``rows`` and reads that many rows; bytes after them are not rows yet. At the
end of the run the file is truncated to ``header_bytes + rows * row_bytes``.
"""

from __future__ import annotations

import errno
import json
import mmap
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosim.execution.recorder import KIND_BYTES, KIND_STR, decode_block, segment_rows
from cosim.ports import FLOAT_BUS, OBJECT_BUS, WIDE_BUS

ROWS_FILE = "signals.rows"
HEAP_FILE = "signals.heap"
MAGIC = b"COSIMRW1"
VERSION = 1
PAGE = 4096
#: the header's fixed fields: magic, version, header_bytes, row_bytes, n_float, n_wide, n_object,
#: rows, heap_bytes, seg_rows, json_bytes
_FIXED = struct.Struct("<8sIIIIIIQQQI")
OFF_ROWS, OFF_HEAP = 32, 40
#: bytes reserved (and mapped) at a time
SEGMENT_BYTES = 4 * 2**20
#: columns of at most this many bytes are copied into contiguous arrays when read; larger runs
#: are read as (copy-on-write) views of the mapped file, so that reading a huge run costs no memory
COPY_LIMIT = 256 * 2**20

#: Linux 5.14's madvise(2) advice (not named by Python's mmap module)
MADV_POPULATE_WRITE = getattr(mmap, "MADV_POPULATE_WRITE", 23)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


class StoreError(ValueError):
    """A ``signals.rows`` that cannot be read (not one, another version, damaged)."""


def _fresh(name: str, dir_fd: int | None, folder: Path) -> int:
    """A new, empty file ``name`` (an old one is unlinked first: a reader that still maps it keeps
    its pages; a symlink in its place is removed, never followed)."""
    try:
        os.unlink(name if dir_fd is not None else folder / name, dir_fd=dir_fd)
    except FileNotFoundError:
        pass
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC
    try:
        return os.open(name if dir_fd is not None else folder / name, flags, 0o644, dir_fd=dir_fd)
    except OSError as exc:
        exc.filename = str(folder / name)
        raise


class RowFile:
    """The recorder's row buffer as ``signals.rows`` + ``signals.heap`` in ``folder``."""

    def __init__(
        self,
        folder: Path,
        names: list[str],
        cells: list[tuple[str, int, str]],
        n_counts: tuple[int, int, int],
        units: dict[str, str] | None = None,
        n_rows_hint: int | None = None,
        dir_fd: int | None = None,
    ):
        """``cells``: (bus, cell, type) per name (``Recorder.cells``); ``n_counts``: (n_float,
        n_wide, n_object). ``dir_fd`` is ``folder`` opened (the files are created relative to it)."""
        self.folder = Path(folder)
        self.path = self.folder / ROWS_FILE
        n_float, n_wide, n_object = n_counts
        self.n_cells = 1 + n_float + n_wide + n_object
        self.row_bytes = 8 * self.n_cells
        self.seg_rows = segment_rows(self.row_bytes, SEGMENT_BYTES, n_rows_hint)
        units = units or {}
        desc = {
            "columns": [
                {"name": n, "type": t, "unit": units.get(n, ""), "bus": bus, "cell": cell}
                for n, (bus, cell, t) in zip(names, cells)
            ]
        }
        blob = json.dumps(desc, separators=(",", ":")).encode()
        self.header_bytes = -(-(_FIXED.size + len(blob)) // PAGE) * PAGE
        self._fd = _fresh(ROWS_FILE, dir_fd, self.folder)
        self._heap_fd = _fresh(HEAP_FILE, dir_fd, self.folder)
        self.heap_bytes = 0
        self._cache: dict[int, object] = {}
        self._maps: list[mmap.mmap] = []
        head = _FIXED.pack(
            MAGIC, VERSION, self.header_bytes, self.row_bytes, n_float, n_wide, n_object, 0, 0, self.seg_rows, len(blob)
        )
        self._reserve(0, self.header_bytes)
        os.pwrite(self._fd, head + blob, 0)
        self._head = mmap.mmap(self._fd, self.header_bytes, mmap.MAP_SHARED, mmap.PROT_READ | mmap.PROT_WRITE)
        self._words = np.frombuffer(self._head, dtype=np.uint64, count=8)
        #: the row counter, in the mapped header: the recorder stores it after each row
        self.counter = self._words[OFF_ROWS // 8 : OFF_ROWS // 8 + 1]
        self.closed = False

    def _reserve(self, offset: int, length: int) -> None:
        try:
            os.posix_fallocate(self._fd, offset, length)
        except OSError as exc:
            if exc.errno in (errno.EOPNOTSUPP, errno.EINVAL):  # no fallocate here: extend only
                if os.fstat(self._fd).st_size < offset + length:
                    os.ftruncate(self._fd, offset + length)
                return
            exc.filename = str(self.path)
            raise

    def segment(self, k: int) -> np.ndarray:
        """Reserve segment ``k`` on the disk and map it (the previous one is unmapped once the
        recorder drops its views)."""
        length = self.seg_rows * self.row_bytes
        offset = self.header_bytes + k * length
        self._reserve(offset, length)
        mm = mmap.mmap(self._fd, length, mmap.MAP_SHARED, mmap.PROT_READ | mmap.PROT_WRITE, offset=offset)
        try:  # the segment's pages made writable in one call, not one page fault per 4 kB
            mm.madvise(MADV_POPULATE_WRITE)
        except (OSError, ValueError, AttributeError):  # before Linux 5.14: fault them one by one
            pass
        self._maps = [mm]  # the old map goes when the recorder's views of it go
        return np.frombuffer(mm, dtype=np.float64).reshape(self.seg_rows, self.n_cells)

    def put(self, value: object) -> int:
        """Append a String / Binary value to signals.heap; its offset."""
        if isinstance(value, (bytes, bytearray, memoryview)):
            data, kind = bytes(value), KIND_BYTES
        else:
            data, kind = str(value).encode("utf-8", "surrogatepass"), KIND_STR
        entry = struct.pack("<II", len(data), kind) + data
        entry += b"\0" * (-len(entry) % 8)
        ref = self.heap_bytes
        try:
            n = os.pwrite(self._heap_fd, entry, ref)
        except OSError as exc:
            exc.filename = str(self.folder / HEAP_FILE)
            raise
        if n != len(entry):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.folder / HEAP_FILE))
        self.heap_bytes = ref + len(entry)
        self._words[OFF_HEAP // 8] = self.heap_bytes
        self._cache[ref] = value
        return ref

    def get(self, ref: int) -> object:
        if ref not in self._cache:
            self._cache[ref] = _heap_value(os.pread(self._heap_fd, 8, ref), self._heap_fd, ref)
        return self._cache[ref]

    @property
    def rows(self) -> int:
        return int(self.counter[0])

    def block(self, lo: int, hi: int) -> np.ndarray:
        """Rows lo:hi (read with ``pread``: also from another thread while rows are appended)."""
        hi = min(hi, self.rows)
        if hi <= lo:
            return np.empty((0, self.n_cells))
        data = os.pread(self._fd, (hi - lo) * self.row_bytes, self.header_bytes + lo * self.row_bytes)
        return np.frombuffer(data, dtype=np.float64).reshape(-1, self.n_cells)

    def close(self) -> None:
        """Unmap, cut the file after the last counted row, close (the rows stay on disk)."""
        if self.closed:
            return
        self.closed = True
        rows = self.rows
        self._maps = []
        del self.counter, self._words
        try:
            self._head.close()
        except BufferError:  # a view is still alive somewhere: the map goes with it
            pass
        try:
            os.ftruncate(self._fd, self.header_bytes + rows * self.row_bytes)
        except OSError:
            pass
        os.close(self._fd)
        os.close(self._heap_fd)


def _heap_value(head: bytes, fd: int, ref: int) -> object:
    length, kind = struct.unpack("<II", head)
    data = os.pread(fd, length, ref + 8)
    return data if kind == KIND_BYTES else data.decode("utf-8", "surrogatepass")


@dataclass
class StoreInfo:
    """The header of a ``signals.rows``."""

    header_bytes: int
    row_bytes: int
    counts: tuple[int, int, int]
    rows: int
    heap_bytes: int
    columns: list[dict]

    @property
    def n_cells(self) -> int:
        return self.row_bytes // 8

    @property
    def names(self) -> list[str]:
        return [c["name"] for c in self.columns]


def read_header(fd: int, path: Path) -> StoreInfo:
    head = os.pread(fd, _FIXED.size, 0)
    if len(head) < _FIXED.size:
        raise StoreError(f"{path.name} is too short to be a results store")
    magic, version, header_bytes, row_bytes, nf, nw, no, rows, heap, _seg, jlen = _FIXED.unpack(head)
    if magic != MAGIC:
        raise StoreError(f"{path.name} is not a cosim results store")
    if version != VERSION:
        raise StoreError(f"{path.name} is version {version} of the store; this cosim reads {VERSION}")
    if row_bytes != 8 * (1 + nf + nw + no) or header_bytes % PAGE or _FIXED.size + jlen > header_bytes:
        raise StoreError(f"{path.name}: a damaged header")
    try:
        columns = json.loads(os.pread(fd, jlen, _FIXED.size).decode())["columns"]
    except (ValueError, KeyError, UnicodeDecodeError) as exc:
        raise StoreError(f"{path.name}: a damaged column description ({exc})") from None
    size = os.fstat(fd).st_size
    whole = max(0, (size - header_bytes) // row_bytes)
    return StoreInfo(header_bytes, row_bytes, (nf, nw, no), min(rows, whole), heap, columns)


class StoreReader:
    """A ``signals.rows`` (and its heap) opened for reading: what the results API reads."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / ROWS_FILE
        self._fd = os.open(self.path, os.O_RDONLY | _CLOEXEC)
        try:
            self.info = read_header(self._fd, self.path)
        except BaseException:
            os.close(self._fd)
            raise
        self._heap: bytes | None = None

    def __enter__(self) -> StoreReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    @property
    def rows(self) -> int:
        return self.info.rows

    def cells(self) -> list[tuple[str, int, str]]:
        return [(c["bus"], int(c["cell"]), c.get("type", "")) for c in self.info.columns]

    def _get(self, ref: int) -> object:
        if self._heap is None:
            try:
                with open(self.folder / HEAP_FILE, "rb") as f:
                    self._heap = f.read(self.info.heap_bytes or -1)
            except OSError as exc:
                raise StoreError(f"{HEAP_FILE} could not be read: {exc}") from None
        length, kind = struct.unpack_from("<II", self._heap, ref)
        data = self._heap[ref + 8 : ref + 8 + length]
        return data if kind == KIND_BYTES else data.decode("utf-8", "surrogatepass")

    def all_rows(self) -> np.ndarray:
        """Every counted row as a (rows, n_cells) float64 array: a copy-on-write map of the file
        (changing it changes nothing on disk)."""
        n, info = self.rows, self.info
        if n == 0:
            return np.empty((0, info.n_cells))
        mm = mmap.mmap(self._fd, n * info.row_bytes, access=mmap.ACCESS_COPY, offset=info.header_bytes)
        return np.frombuffer(mm, dtype=np.float64).reshape(n, info.n_cells)

    def block(self, lo: int, hi: int) -> np.ndarray:
        hi = min(hi, self.rows)
        if hi <= lo:
            return np.empty((0, self.info.n_cells))
        rb = self.info.row_bytes
        data = os.pread(self._fd, (hi - lo) * rb, self.info.header_bytes + lo * rb)
        return np.frombuffer(data, dtype=np.float64).reshape(-1, self.info.n_cells)

    def decode(self, block: np.ndarray, only: list[int] | None = None) -> list[np.ndarray]:
        cells = self.cells()
        if only is not None:
            cells = [cells[i] for i in only]
        return decode_block(block, cells, self._get)

    def columns(self, copy: bool | None = None) -> tuple[np.ndarray, list[str], list[np.ndarray]]:
        """(time, names, columns) of every counted row. ``copy`` (default: when the run is at
        most ``COPY_LIMIT`` bytes) gives contiguous arrays; otherwise views of the mapped file."""
        rows = self.all_rows()
        if copy is None:
            copy = rows.nbytes <= COPY_LIMIT
        cols = self.decode(rows)
        time = rows[:, 0]
        if copy:
            time = np.array(time)
            cols = [np.array(c) for c in cols]
        return time, self.info.names, cols

    def last_time(self) -> float | None:
        n = self.rows
        if n == 0:
            return None
        return float(self.block(n - 1, n)[0, 0])


def has_store(folder: Path) -> bool:
    return (Path(folder) / ROWS_FILE).is_file()


def last_row_time(folder: Path) -> float | None:
    """The time of the last counted row of ``folder/signals.rows`` (None: no store or no row)."""
    try:
        with StoreReader(folder) as reader:
            return reader.last_time()
    except (OSError, StoreError):
        return None


BUSES = (FLOAT_BUS, WIDE_BUS, OBJECT_BUS)
