"""Batched get / set calls on buffers fixed at bind time: the hot path of every FMU adapter.

:func:`build_transfers` groups the ports an adapter uses by FMI type: one raw get (or set)
call per type and direction, its value references, C buffer and argument tuple resolved
once. Per step the adapter calls ``fn(*args)`` and, where the FMU cannot read or write the
bus directly, copies through the transfer (``gather`` before a set, ``scatter`` after a get).

Layer: imports only the base layer (ports) and ``cosim.fmi.calls``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from ctypes import POINTER, c_uint

import numpy as np

from cosim.fmi.calls import FmiCalls
from cosim.ports import Port


def _contiguous(slots) -> bool:
    return len(slots) > 0 and list(slots) == list(range(slots[0], slots[0] + len(slots)))


class Transfer:
    """One batched get or set of the variables of one numeric FMI type (buffers fixed at bind).

    ``vrs`` are the variables' value references, ``n`` their elements (more than ``len(vrs)``
    for FMI 3 arrays). ``target`` is the bus (outputs) or the input buffer (inputs) and
    ``slots`` the elements' positions in it. ``mode``: 0 the FMU reads/writes ``target``
    directly (contiguous, same dtype: no copy), 1 a contiguous slice copy, 2 gather/scatter.
    """

    def __init__(self, fn, fn_name: str, calls: FmiCalls, instance, vrs, n: int, ctype, dtype, target, slots):
        self.fn, self.name, self.n = fn, fn_name, n
        self.vr = (c_uint * len(vrs))(*vrs)
        slots = list(slots)
        contiguous = _contiguous(slots)
        self.view: np.ndarray = target[slots[0] : slots[0] + n] if contiguous else target[:0]
        self.slots = np.asarray(slots, dtype=np.intp)
        self.target = target
        self.buf: np.ndarray
        if contiguous and target.dtype == dtype:
            self.mode, self.buf = 0, self.view
        else:
            self.mode, self.buf = (1 if contiguous else 2), np.zeros(n, dtype=dtype)
        # gathers into a buffer of the input's own dtype first when the dtypes differ
        self.scratch: np.ndarray = np.zeros(n if self.mode == 2 else 0, dtype=target.dtype)
        ptr = self.buf.ctypes.data_as(POINTER(ctype))
        self.args = calls.array_args(instance, self.vr, len(vrs), ptr, n)

    def gather(self) -> None:
        """Input buffer -> transfer buffer (before a set call)."""
        if self.mode == 1:
            self.buf[:] = self.view
        elif self.mode == 2:
            np.take(self.target, self.slots, out=self.scratch)
            self.buf[:] = self.scratch

    def scatter(self) -> None:
        """Transfer buffer -> bus (after a get call)."""
        if self.mode == 1:
            self.view[:] = self.buf
        elif self.mode == 2:
            np.put(self.target, self.slots, self.buf)


class ObjectTransfer:
    """A batched get or set of String (FMI 2 / 3) or Binary (FMI 3) variables: Python objects."""

    def __init__(
        self, fn, fn_name: str, calls: FmiCalls, instance, vrs, n: int, fmi_type: str, target, slots
    ):
        self.fn, self.name, self.n, self.target = fn, fn_name, n, target
        self.mode = 2  # always copied through (encode / decode)
        self.slots = list(slots)
        self.vr = (c_uint * len(vrs))(*vrs)
        self.binary = fmi_type == "Binary"
        self.sizes = (ctypes.c_size_t * n)()
        self.values: ctypes.Array
        if self.binary:  # FMI 3 only: (instance, vrs, nvr, sizes, values, n)
            self.values = (POINTER(ctypes.c_uint8) * n)()
            self.args: tuple = (instance, self.vr, len(vrs), self.sizes, self.values, n)
        else:
            self.values = (ctypes.c_char_p * n)()
            self.args = calls.array_args(instance, self.vr, len(vrs), self.values, n)
        self._keep: list = []

    def gather(self) -> None:
        """Input objects -> C arrays (the encoded buffers stay alive until the next set)."""
        target, keep = self.target, []
        for k, slot in enumerate(self.slots):
            v = target[slot]
            if self.binary:
                b = bytes(v or b"")
                cbuf = ctypes.create_string_buffer(b, len(b) or 1)
                keep.append(cbuf)
                self.values[k] = ctypes.cast(cbuf, POINTER(ctypes.c_uint8))
                self.sizes[k] = len(b)
            else:
                self.values[k] = ("" if v is None else str(v)).encode("utf-8")
        self._keep = keep

    def scatter(self) -> None:
        """C arrays -> bus objects (str, bytes); copies, since the FMU owns its buffers."""
        target = self.target
        for k, slot in enumerate(self.slots):
            if self.binary:
                ptr = self.values[k]
                target[slot] = ctypes.string_at(ptr, self.sizes[k]) if ptr else b""
            else:
                v = self.values[k]
                target[slot] = v.decode("utf-8", "replace") if v is not None else ""


def build_transfers(
    calls: FmiCalls,
    functions: dict,
    instance,
    kind: str,
    layout: list[Port],
    offsets: dict[str, int],
    target: Callable[[Port], np.ndarray],
    wanted: Callable[[Port, range], bool] = lambda port, elements: True,
) -> list[Transfer | ObjectTransfer]:
    """One transfer per FMI type of the ports in ``layout`` (``kind``: Get or Set) whose
    ``wanted(port, elements)`` -- elements 0-based within the port, per value reference --
    is true; ``target(port)`` is the buffer the port's elements live in, from ``offsets``."""
    groups: dict[str, tuple[list, list, np.ndarray]] = {}
    for port in layout:
        base, k = offsets[port.name], 0
        for ref, size in zip(port.refs, port.sizes()):
            elements = range(k, k + size)
            if wanted(port, elements):
                vrs, slots, _ = groups.setdefault(port.fmi_type, ([], [], target(port)))
                vrs.append(ref)
                slots.extend(base + e for e in elements)
            k += size
    out: list[Transfer | ObjectTransfer] = []
    for fmi_type, (vrs, slots, buf) in groups.items():
        ctype, dtype, _ = calls.types[fmi_type]
        name = calls.function_name(kind, fmi_type)
        if dtype is object:
            out.append(
                ObjectTransfer(functions[name], name, calls, instance, vrs, len(slots), fmi_type, buf, slots)
            )
        else:
            out.append(
                Transfer(functions[name], name, calls, instance, vrs, len(slots), ctype, dtype, buf, slots)
            )
    return out
