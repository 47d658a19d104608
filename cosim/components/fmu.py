"""FMU component: FMI 2.0 / 3.0 co-simulation through fmpy, with an allocation-free hot path.

Value references, ctypes arrays and buffer pointers are resolved once in ``bind``; per
step there is one get call and one set call per FMI data type, straight into the shared
signal bus. Status codes are checked on every call: Warning is logged, anything worse
stops the run with the component, the call, the time and the FMU's last log message.
"""

from __future__ import annotations

import ctypes
import itertools
import logging
import shutil
import weakref
from ctypes import POINTER, byref, c_uint
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from cosim.checks import value_problem
from cosim.components.base import TYPE_ORDER, Component
from cosim.components.embedded_python import forget_imports_from
from cosim.errors import ComponentError, FmuRefused, ScenarioError
from cosim.fmi import cache as fmu_cache
from cosim.fmi.description import closest, fmu_interface, fmu_metadata, output_dependencies, read_description
from cosim.ports import (
    BINARY,
    BOOLEAN,
    FLOAT_BUS,
    INTEGER,
    REAL,
    STRING,
    WIDE_BUS,
    Port,
    coerce_value,
    split_element,
)
from cosim.runtime import breadcrumb as _bc
from cosim.runtime.breadcrumb import CRUMB as _CRUMB

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

# fmpy's FMI 2 logger proxy (it formats the varargs in C) keeps ONE logger for the whole
# process: the last one registered. Every FmuComponent therefore registers the same module-level
# dispatcher, which lives as long as the process and routes each message by its
# componentEnvironment; a message for a component that is gone goes to "cosim.fmu".
_LOG_TARGETS: dict[int, weakref.ref] = {}
_ENV_IDS = itertools.count(1)


def _dispatch_log(env, instance, status, category, message) -> None:
    ref = _LOG_TARGETS.get(env or 0)
    comp = ref() if ref is not None else None
    if comp is not None:
        comp._on_log(status, category, message)
        return
    text = message.decode("utf-8", "replace") if message else ""
    logging.getLogger("cosim.fmu").log(logging.INFO if status == 0 else logging.WARNING, "%s", text)


_DISPATCH_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_log)


def show_event_value(const_slots: dict, port_name: str, values: list) -> None:
    """An event set an unconnected input: write its new value into the bus slots that record it."""
    if port_name in const_slots:
        target, slots = const_slots[port_name]
        for slot, v in zip(slots, values):
            target[slot] = float(v) if target.dtype == np.float64 else v


#: Set once an FMU that embeds Python (pythonfmu) has been loaded into this process; the CLI
#: then ends the process without interpreter finalization (see ``cosim.cli.commands``).
embedded_python_loaded = False

# FMI type -> (ctypes type, numpy dtype, function suffix); String/Binary move Python objects
FMI2_TYPES = {
    "Real": (ctypes.c_double, np.float64, "Real"),
    "Integer": (ctypes.c_int, np.int32, "Integer"),
    "Enumeration": (ctypes.c_int, np.int32, "Integer"),
    "Boolean": (ctypes.c_int, np.int32, "Boolean"),
    "String": (ctypes.c_char_p, object, "String"),
}
FMI3_TYPES = {
    "Float64": (ctypes.c_double, np.float64, "Float64"),
    "Float32": (ctypes.c_float, np.float32, "Float32"),
    "Int8": (ctypes.c_int8, np.int8, "Int8"),
    "UInt8": (ctypes.c_uint8, np.uint8, "UInt8"),
    "Int16": (ctypes.c_int16, np.int16, "Int16"),
    "UInt16": (ctypes.c_uint16, np.uint16, "UInt16"),
    "Int32": (ctypes.c_int32, np.int32, "Int32"),
    "UInt32": (ctypes.c_uint32, np.uint32, "UInt32"),
    "Int64": (ctypes.c_int64, np.int64, "Int64"),
    "UInt64": (ctypes.c_uint64, np.uint64, "UInt64"),
    "Enumeration": (ctypes.c_int64, np.int64, "Int64"),
    "Boolean": (ctypes.c_bool, np.bool_, "Boolean"),
    "String": (ctypes.c_char_p, object, "String"),
    "Binary": (POINTER(ctypes.c_uint8), object, "Binary"),
}

_DEFAULTS = {REAL: 0.0, INTEGER: 0, BOOLEAN: False, STRING: "", BINARY: b""}


def _contiguous(slots) -> bool:
    return len(slots) > 0 and list(slots) == list(range(slots[0], slots[0] + len(slots)))


class _Transfer:
    """One batched get or set of the variables of one numeric FMI type (buffers fixed at bind).

    ``vrs`` are the variables' value references, ``n`` their elements (more than ``len(vrs)``
    for FMI 3 arrays). ``target`` is the bus (outputs) or the input buffer (inputs) and
    ``slots`` the elements' positions in it. ``mode``: 0 the FMU reads/writes ``target``
    directly (contiguous, same dtype: no copy), 1 a contiguous slice copy, 2 gather/scatter.
    """

    def __init__(self, fn, fn_name, instance, vrs, n, ctype, dtype, fmi3, target, slots):
        self.fn, self.name, self.n = fn, fn_name, n
        self.vr = (c_uint * len(vrs))(*vrs)
        slots = list(slots)
        contiguous = _contiguous(slots)
        self.view = target[slots[0] : slots[0] + n] if contiguous else None
        self.slots = np.asarray(slots, dtype=np.intp)
        self.target = target
        if contiguous and target.dtype == dtype:
            self.mode, self.buf = 0, self.view
        else:
            self.mode, self.buf = (1 if contiguous else 2), np.zeros(n, dtype=dtype)
        # gathers into a buffer of the input's own dtype first when the dtypes differ
        self.scratch = np.zeros(n, dtype=target.dtype) if self.mode == 2 else None
        ptr = self.buf.ctypes.data_as(POINTER(ctype))
        self.args = (instance, self.vr, len(vrs), ptr, n) if fmi3 else (instance, self.vr, len(vrs), ptr)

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


class _ObjectTransfer:
    """A batched get or set of String (FMI 2 / 3) or Binary (FMI 3) variables: Python objects."""

    def __init__(self, fn, fn_name, instance, vrs, n, fmi_type, fmi3, target, slots):
        self.fn, self.name, self.n, self.target = fn, fn_name, n, target
        self.mode = 2  # always copied through (encode / decode)
        self.slots = list(slots)
        self.vr = (c_uint * len(vrs))(*vrs)
        self.binary = fmi_type == "Binary"
        if self.binary:
            self.values = (POINTER(ctypes.c_uint8) * n)()
            self.sizes = (ctypes.c_size_t * n)()
            self.args = (instance, self.vr, len(vrs), self.sizes, self.values, n)
        else:
            self.values = (ctypes.c_char_p * n)()
            self.args = (
                (instance, self.vr, len(vrs), self.values, n)
                if fmi3
                else (instance, self.vr, len(vrs), self.values)
            )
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


class FmuComponent(Component):
    """An FMU instance stepped by the master."""

    kind = "fmu"
    sets_event_inputs = True  # an event sets an unconnected input once (never every step)

    def __init__(
        self, name: str, path: Path, parameters: dict, every: int, where: str, interface: str | None = None
    ):
        super().__init__(name, every)
        self.path = Path(path).resolve()
        self.where = where
        self.md = read_description(self.path, where, interface)
        self.fmi3 = self.md.fmiVersion.startswith("3")
        iface = fmu_interface(self.md)
        self.inputs, self.outputs, self.parameters = iface.inputs, iface.outputs, iface.parameters
        self._settable = iface.settable
        self.not_carried = [f"{n.name} ({n.type}, {n.causality}): {n.reason}" for n in iface.not_carried]
        self.not_carried_by_name = {n.name: line for n, line in zip(iface.not_carried, self.not_carried)}
        self._current = {
            n: [(_DEFAULTS[p.dtype] if v is None else v) for v in (p.start or [None] * p.size)]
            for n, p in self._settable.items()
        }
        self._const_slots: dict[str, tuple[np.ndarray, list[int]]] = {}
        self._dependencies = output_dependencies(self.md, self.inputs, self.outputs)
        self.direct_feedthrough = any(deps for deps, _ in self._dependencies.values())
        self._params = self._check_parameters(parameters)
        self.log = logging.getLogger(f"cosim.fmu.{name}")
        self._last_message = ""
        self._t = 0.0
        self.fmu: Any = None  # FMU2Slave | FMU3Slave once instantiated
        self._unzipdir = None
        self._crumb_index = _bc.register(name, self.path.name)  # names the FMI call in progress
        (
            self._crumb_init,
            self._crumb_push,
            self._crumb_step,
            self._crumb_pull,
            self._crumb_event,
            self._crumb_term,
        ) = (_bc.code(self._crumb_index, c) for c in _bc.fmu_calls(self.fmi3))
        self._state = "none"  # none | instantiated | initialization | step | failed | fatal
        self._instantiate_log: list[str] | None = None
        self.stop_request: str | None = None  # set when the FMU ends the simulation itself

    def feedthrough(self) -> dict[str, tuple[set[str], bool]]:
        """From the model description's ModelStructure (an output it omits may depend on all)."""
        return {name: self._dependencies.get(name, (set(self.inputs), False)) for name in self.outputs}

    # -- build time ---------------------------------------------------------------------
    def _resolve(self, key: str, value, where: str, label: str = "") -> tuple[Port, list]:
        """``key`` (a port, or one element ``q[2]`` of one) and a scenario value -> (port, values
        of the whole port, typed). Raises KeyError for an unknown key, ScenarioError for a bad value."""
        port, index = self._settable.get(key), None
        if port is None:
            base, index = split_element(key)
            port = self._settable.get(base) if index is not None else None
            if port is None or index is None or not (1 <= index <= port.size):
                raise KeyError(key)
        whole = index is None
        flat = value
        if isinstance(value, (list, tuple)) and any(isinstance(v, (list, tuple)) for v in value):
            flat = np.asarray(value, dtype=object).ravel().tolist()  # a 2-D array, row-major
        problem = value_problem(
            flat, port.fmi_type or port.dtype, port.size if whole else 1, port.is_array and whole
        )
        if problem:
            raise ScenarioError(f"{label or f'parameter {key!r}'}: {problem}", where=where)
        try:
            if index is not None:
                values = list(self._current[port.name])
                values[index - 1] = coerce_value(port.fmi_type, value)
            else:
                if isinstance(value, (list, tuple, np.ndarray)):
                    flat = np.asarray(value, dtype=object).ravel().tolist()
                else:
                    flat = [value] * port.size
                if len(flat) != port.size:
                    raise ValueError(f"{port.name} has {port.size} elements, got {len(flat)}")
                values = [coerce_value(port.fmi_type, v) for v in flat]
        except (ValueError, TypeError) as exc:
            raise ScenarioError(f"{key!r} is {port.type_name}: {exc}", where=where) from None
        return port, values

    def _check_parameters(self, parameters: dict) -> list[tuple[Port, list]]:
        """Resolve ``parameters:`` to (port, typed values of every element) pairs."""
        resolved, unknown = [], []
        where = f"{self.where}.parameters"
        for key, value in parameters.items():
            try:
                port, values = self._resolve(key, value, where)
            except KeyError:
                unknown.append(key)
                continue
            self._current[port.name] = values
            resolved.append((port, values))
        if unknown:
            valid = sorted(self._settable)
            names = ", ".join(repr(k) for k in unknown)
            hint = closest(unknown[0], valid) if len(unknown) == 1 else ""
            why = "".join(
                f"; not carried: {self.not_carried_by_name[k]}"
                for k in unknown
                if k in self.not_carried_by_name
            )
            raise ScenarioError(
                f"{self.md.modelName} has no parameter or input {names}{hint}{why}; "
                f"valid: {', '.join(valid) or '(none)'}",
                where=where,
            )
        return resolved

    def check_value(self, name: str, value, where: str) -> None:
        """Build-time check of an event's value for a parameter or input (ScenarioError if bad)."""
        if name in self.parameters and self.parameters[name].variability != "tunable":
            raise ScenarioError(
                f"event target {f'{self.name}.{name}'!r} is a {self.parameters[name].variability} "
                "parameter; only tunable parameters can change during a run",
                where=where,
            )
        port = self._settable.get(name)
        kind = f" ({port.dtype})" if port is not None else ""
        self._resolve(name, value, where, label=f"event target '{self.name}.{name}'{kind}")

    def initial_value(self, name: str) -> list:
        """The value an input holds before the run: its ``parameters:`` value, else its start."""
        return list(self._current.get(name) or self.inputs[name].start or [])

    def show_event_inputs(self, port: Port, target: np.ndarray, slots: list[int]) -> None:
        self._const_slots[port.name] = (target, slots)  # written by set_value

    def output_layout(self) -> list[Port]:
        # contiguous per FMI type so each type is one batched get call
        return sorted(self.outputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    def input_layout(self) -> list[Port]:
        return sorted(self.inputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    # -- logging callbacks -----------------------------------------------------------------
    def _on_log(self, status: int, category: bytes, message: bytes):
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        level = logging.INFO if status == 0 else logging.WARNING if status <= 2 else logging.ERROR
        if status >= 1:
            self._last_message = text
        if self._instantiate_log is not None:
            self._instantiate_log.append(f"[{STATUS[status] if 0 <= status < 6 else status}] {text}")
        self.log.log(
            level, "[%s] %s%s", STATUS[status] if 0 <= status < 6 else status, f"{cat}: " if cat else "", text
        )

    def _fmi2_callbacks(self):
        """FMI 2 callbacks whose logger is the process-wide dispatcher (see ``_dispatch_log``);
        ``componentEnvironment`` says which component a message belongs to."""
        env = next(_ENV_IDS)
        _LOG_TARGETS[env] = weakref.ref(self)
        cb = fmi2CallbackFunctions()
        cb.logger = _DISPATCH_LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.componentEnvironment = env
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(cb))
        self._callbacks = cb  # keep alive
        return cb

    # -- status handling ------------------------------------------------------------------
    def _check(self, status: int, call: str):
        if status == 0:
            return
        label = STATUS[status] if 0 <= status < 6 else f"illegal status {status}"
        detail = f": {self._last_message}" if self._last_message else ""
        if status == 1:
            self.log.warning("%s returned Warning at t=%g%s", call, self._t, detail)
            self._last_message = ""
            return
        self._state = "fatal" if status == 4 else "failed"
        raise ComponentError(
            f"{call} returned {label} at t={self._t:g}{detail}",
            where=f"component {self.name!r} ({self.path.name})",
            time=self._t,
        )

    def _guard(self, call: str, fn, *args):
        """Run an fmpy high-level call, turning its exceptions into ComponentError."""
        try:
            return fn(*args)
        except ComponentError:
            raise
        except Exception as exc:
            detail = f": {self._last_message}" if self._last_message else ""
            raise ComponentError(
                f"{call} failed at t={self._t:g}: {exc}{detail}",
                where=f"component {self.name!r} ({self.path.name})",
                time=self._t,
            ) from None

    # -- runtime ----------------------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        """Instantiate, apply parameters, enter initialization mode; outputs (init-mode values)
        go into the bus. ``start`` sets the inputs, leaves initialization mode, reads outputs."""
        self._t = t0
        self.stop_request = None
        global embedded_python_loaded
        _CRUMB[0] = self._crumb_init
        unzipdir = fmu_cache.extract(self.path, self)  # one extraction per file, reused (fmu_cache)
        if not self._may_unload():
            embedded_python_loaded = True
        self._extracted = unzipdir  # owned by fmu_cache (shared by instances): never removed here
        self._instantiate()
        self._apply_parameters()
        if self.fmi3:
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode, None, t0, t_stop)
        else:
            self._guard("setupExperiment", self.fmu.setupExperiment, None, t0, t_stop)
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode)
        self._state = "initialization"
        self._prepare_transfers()
        self._pull_initial()

    def start(self, t0: float) -> None:
        """The inputs hold their t0 values (sources before targets): set them while still in
        initialization mode, so direct-feedthrough outputs at t0 reflect them, then leave it."""
        self.push_inputs()
        self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        self._state = "step"
        self.pull_outputs()

    def _instantiate(self) -> None:
        """Create the instance with a logger that keeps every message; a failure names the
        FMU's own log lines (a Python-hosted FMU explains a failed import only there)."""
        kwargs = dict(
            guid=self.md.guid,
            unzipDirectory=self._extracted,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self._instantiate_log = []
        try:
            if self.fmi3:
                self.fmu = FMU3Slave(**kwargs)
                self.fmu.instantiate(
                    False,
                    True,
                    False,
                    False,
                    lambda env, status, category, message: self._on_log(status, category, message),
                )
            else:
                self.fmu = FMU2Slave(**kwargs)
                self.fmu.instantiate(False, self._fmi2_callbacks(), True)
        except Exception as exc:
            self._state = "none"
            raise FmuRefused(
                self._instantiate_failure(exc),
                where=f"component {self.name!r} ({self.path.name})",
                time=self._t,
            ) from None
        self._state = "instantiated"
        self._instantiate_log = None
        self._debug_logging()

    def _instantiate_failure(self, exc: Exception) -> str:
        lines = self._instantiate_log or []
        msg = f"instantiating the FMU failed ({exc})"
        if lines:
            msg += "; the FMU logged:\n    " + "\n    ".join(ln.replace("\n", "\n    ") for ln in lines[-20:])
        else:
            msg += "; it logged nothing"
        if self._python_hosted():
            msg += (
                "\n  (a Python-hosted FMU: it runs in this Python interpreter, which must "
                "provide every module its code imports)"
            )
        return msg

    def _debug_logging(self) -> None:
        """With debug logging (``-vv``) ask for every log category; otherwise the FMU keeps
        its defaults (loggingOn was given at instantiation; errors are always logged)."""
        if not self.log.isEnabledFor(logging.DEBUG):
            return
        try:
            self.fmu.setDebugLogging(True, [])
        except Exception as exc:  # optional for the FMU; its refusal is not an error
            self.log.debug("setDebugLogging refused: %s", exc)

    def _pull_initial(self) -> None:
        """Outputs in initialization mode (FMI allows getting initial unknowns); an FMU that
        refuses keeps its start values until it leaves initialization mode."""
        for fn, args, copy, name in self._pull_plan:
            if fn(*args) > 1:
                self.log.debug("%s refused in initialization mode", name)
                self._last_message = ""
                continue
            if copy is not None:
                copy.scatter()

    def _apply_parameters(self):
        for port, values in self._params:
            self._set_port(port, values)

    def _setter(self, fmi_type: str):
        suffix = (FMI3_TYPES if self.fmi3 else FMI2_TYPES)[fmi_type][2]
        return getattr(self.fmu, "set" + suffix)

    def _set_port(self, port: Port, values: list) -> None:
        """Set every variable of a port (typed values, one per element); not on the hot path."""
        setter, k = self._setter(port.fmi_type), 0
        for ref, size in zip(port.refs, port.sizes()):
            self._guard(f"set {port.name}", setter, [ref], list(values[k : k + size]))
            k += size

    def set_variable(self, var, value):
        """Set one model variable (scalar, or every element of an FMI 3 array)."""
        values = value if isinstance(value, (list, tuple)) else [value]
        values = [coerce_value(var.type, v) for v in values]
        self._guard(f"set {var.name}", self._setter(var.type), [var.valueReference], values)

    def set_value(self, name: str, value) -> None:
        """A scenario event: set a tunable parameter or an unconnected input now (one set call),
        and show an input's new value in its bus slots so that it is recorded."""
        _CRUMB[0] = self._crumb_event
        port, values = self._resolve(name, value, self.where)
        self._current[port.name] = values
        self._set_port(port, values)
        show_event_value(self._const_slots, port.name, values)

    def _prepare_transfers(self):
        """Batched transfers for what the scenario uses: connected inputs (``driven_inputs``) and
        connected or recorded outputs (``read_outputs``); one call per FMI type and direction."""
        table = FMI3_TYPES if self.fmi3 else FMI2_TYPES
        prefix = "fmi3" if self.fmi3 else "fmi2"
        funcs = self.fmu._functions
        inst = self.fmu.component
        wide_u = self.wide_bus.view(np.uint64) if self.wide_bus is not None else None
        win_u = self.wide_in.view(np.uint64) if self.wide_in is not None else None

        def target(port, output):
            if port.bus == FLOAT_BUS:
                return self.bus if output else self.in_buf
            if port.bus == WIDE_BUS:
                if port.fmi_type == "UInt64":
                    return wide_u if output else win_u
                return self.wide_bus if output else self.wide_in
            return self.object_bus if output else self.object_in

        def make(kind, fmi_type, vrs, slots, tgt):
            ctype, dtype, suffix = table[fmi_type]
            name = f"{prefix}{kind}{suffix}"
            if dtype is object:
                return _ObjectTransfer(
                    funcs[name], name, inst, vrs, len(slots), fmi_type, self.fmi3, tgt, slots
                )
            return _Transfer(funcs[name], name, inst, vrs, len(slots), ctype, dtype, self.fmi3, tgt, slots)

        def build(layout, offsets, wanted, kind, output):
            groups: dict[str, tuple[list, list, object]] = {}
            for port in layout:
                base, k = offsets[port.name], 0
                for ref, size in zip(port.refs, port.sizes()):
                    elements = range(k, k + size)
                    if wanted(port, elements):
                        vrs, slots, _ = groups.setdefault(port.fmi_type, ([], [], target(port, output)))
                        vrs.append(ref)
                        slots.extend(base + e for e in elements)
                    k += size
            return [make(kind, t, vrs, slots, tgt) for t, (vrs, slots, tgt) in groups.items()]

        read, driven = self.read_outputs, self.driven_inputs
        pulls = build(
            self.output_layout(), self.out_offsets, lambda p, els: read is None or p.name in read, "Get", True
        )
        pushes = build(
            self.input_layout(),
            self.in_offsets,
            lambda p, els: driven is None or any(e in driven.get(p.name, ()) for e in els),
            "Set",
            False,
        )
        self._pulls = [t for t in pulls if isinstance(t, _Transfer)]
        self._obj_pulls = [t for t in pulls if isinstance(t, _ObjectTransfer)]
        self._pushes = [t for t in pushes if isinstance(t, _Transfer)]
        self._obj_pushes = [t for t in pushes if isinstance(t, _ObjectTransfer)]
        # wide / object inputs are gathered from their buses only when one of them is set
        self._side_in = any(
            t.target is self.wide_in or (self.wide_in is not None and t.target.base is self.wide_in)
            for t in self._pushes
        ) or bool(self._obj_pushes)
        if self.fmi3:
            self._do_step_fn = funcs["fmi3DoStep"]
            self._flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()]
            self._flag_refs = tuple(byref(f) for f in self._flags)
        else:
            self._do_step_fn = funcs["fmi2DoStep"]
        self._inst = inst
        self._bind_hot_path()

    def _bind_hot_path(self) -> None:
        """Per-step push and pull as flat tuples (fn, args, transfer to copy through or None, name);
        a component with nothing to set gets a push that does nothing."""
        self._push_plan = tuple(
            (t.fn, t.args, t if t.mode else None, t.name) for t in self._pushes + self._obj_pushes
        )
        self._pull_plan = tuple(
            (t.fn, t.args, t if t.mode else None, t.name) for t in self._pulls + self._obj_pulls
        )
        if not self._push_plan:
            self.push_inputs = self._push_nothing  # type: ignore[method-assign]  # per-instance fast path
        if not self._pull_plan:
            self.pull_outputs = self._push_nothing  # type: ignore[method-assign]  # per-instance fast path

    def _push_nothing(self) -> None:
        pass

    def push_inputs(self) -> None:
        _CRUMB[0] = self._crumb_push
        if self._side_in:
            self.gather_side_inputs()
        for fn, args, copy, name in self._push_plan:
            if copy is not None:
                copy.gather()
            status = fn(*args)
            if status:
                self._check(status, name)

    def do_step(self, t: float, dt: float) -> None:
        _CRUMB[0] = self._crumb_step
        self._t = t
        if self.fmi3:
            status = self._do_step_fn(self._inst, t, dt, True, *self._flag_refs)
            if self._flags[1].value:  # terminateSimulation (with OK, Warning or Discard)
                if status <= 2:
                    return self._stopped_by_fmu(t, dt, self._flags[3].value if status == 2 else t + dt)
            if status:
                self._check(status, "fmi3DoStep")
        else:
            status = self._do_step_fn(self._inst, t, dt, 1)
            if status == 2 and self._fmi2_terminated():
                return self._stopped_by_fmu(t, dt, self._fmi2_last_successful_time(t + dt))
            if status:
                self._check(status, "fmi2DoStep")

    def _fmi2_terminated(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated) after a Discard: the FMU ends the simulation."""
        value = ctypes.c_int(0)
        fn = self.fmu._functions.get("fmi2GetBooleanStatus")
        try:
            status = fn(self._inst, 3, byref(value)) if fn else 3
        except Exception:
            return False
        return status == 0 and bool(value.value)

    def _fmi2_last_successful_time(self, default: float) -> float:
        value = ctypes.c_double(default)
        fn = self.fmu._functions.get("fmi2GetRealStatus")
        try:
            if fn is None or fn(self._inst, 2, byref(value)) != 0:
                return default
        except Exception:
            return default
        return value.value

    def _stopped_by_fmu(self, t: float, dt: float, t_end: float) -> None:
        """Keep the outputs of the step the FMU completed; the master ends the run after it."""
        self._state = "stopped"
        self._t = t_end
        detail = f": {self._last_message}" if self._last_message else ""
        self.stop_request = (
            f"stopped by the FMU at t = {t_end:g} s (component {self.name!r}, {self.path.name}){detail}"
        )
        self.log.info("%s", self.stop_request)

    def pull_outputs(self) -> None:
        _CRUMB[0] = self._crumb_pull
        for fn, args, copy, name in self._pull_plan:
            status = fn(*args)
            if status:
                self._check(status, name)
            if copy is not None:
                copy.scatter()

    def terminate(self) -> None:
        """Terminate and free the instance as far as its state allows: never call an FMU
        that was not instantiated or that returned Fatal (FMI forbids it; some crash)."""
        _CRUMB[0] = self._crumb_term
        fmu, state = self.fmu, self._state
        if fmu is not None and state not in ("none", "fatal"):
            if state in ("step", "stopped"):
                try:
                    fmu.terminate()
                except Exception as exc:  # a failed FMU may refuse; free it regardless
                    self.log.debug("terminate failed: %s", exc)
                    if state == "step":  # after a clean run: worth saying
                        self.warnings.append(f"{'fmi3' if self.fmi3 else 'fmi2'}Terminate failed: {exc}")
            try:
                free = fmu.fmi3FreeInstance if self.fmi3 else fmu.fmi2FreeInstance
                free(fmu.component)
                if self._may_unload():
                    fmu.freeLibrary()
            except Exception as exc:
                self.log.debug("freeInstance failed: %s", exc)
        self.fmu = None
        self._state = "none"
        extracted = getattr(self, "_extracted", None)
        if extracted and self._python_hosted():  # its model and its pythonfmu copy: not ours
            forget_imports_from(extracted)
        if self._unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def _python_hosted(self) -> bool:
        tool = (self.md.generationTool or "").lower()
        return "pythonfmu" in tool

    def _may_unload(self) -> bool:
        """FMUs that embed a Python interpreter (pythonfmu, pythonfmu3) stay loaded: unloading
        their library leaves Python objects pointing into freed code, which can crash the host
        at exit. The cost is one loaded library per instance for the life of the process."""
        return not self._python_hosted()

    def metadata(self) -> dict:
        return fmu_metadata(self.name, self.path, self.md)
