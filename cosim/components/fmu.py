"""FMU component: FMI 2.0 / 3.0 co-simulation through fmpy, with an allocation-free hot path.

Value references, ctypes arrays and buffer pointers are resolved once in ``bind``; per
step there is one get call and one set call per FMI data type, straight into the shared
signal bus. Status codes are checked on every call: Warning is logged, anything worse
stops the run with the component, the call, the time and the FMU's last log message.
"""

from __future__ import annotations

import ctypes
import logging
import shutil
from ctypes import POINTER, byref, c_uint
from pathlib import Path

import numpy as np
from fmpy import extract
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64
from fmpy import calloc, free

from ..errors import ComponentError, ScenarioError
from ..ports import Port
from .base import TYPE_ORDER, Component
from .fmu_description import closest, fmu_ports, read_description

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

#: Set once an FMU that embeds Python (pythonfmu) has been loaded into this process; the CLI
#: then ends the process without interpreter finalization (see ``cosim.cli.main``).
embedded_python_loaded = False

# FMI type -> (ctypes type, numpy dtype, getter suffix)
FMI2_TYPES = {
    "Real": (ctypes.c_double, np.float64, "Real"),
    "Integer": (ctypes.c_int, np.int32, "Integer"),
    "Enumeration": (ctypes.c_int, np.int32, "Integer"),
    "Boolean": (ctypes.c_int, np.int32, "Boolean"),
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
}


class _Transfer:
    """One batched get or set of the variables of one FMI type (buffers fixed at bind time)."""

    def __init__(self, fn, fn_name, instance, vrs, ctype, dtype, fmi3, view=None):
        n = len(vrs)
        self.fn, self.name, self.n = fn, fn_name, n
        self.vr = (c_uint * n)(*vrs)
        # A Float64 output group reads straight into the bus slice (``view``) -- no copy.
        self.direct = view is not None and view.dtype == dtype
        self.buf = view if self.direct else np.zeros(n, dtype=dtype)
        self.view = view
        ptr = self.buf.ctypes.data_as(POINTER(ctype))
        self.args = (instance, self.vr, n, ptr, n) if fmi3 else (instance, self.vr, n, ptr)


class FmuComponent(Component):
    """An FMU instance stepped by the master."""

    kind = "fmu"

    def __init__(self, name: str, path: Path, parameters: dict, every: int, where: str):
        super().__init__(name, every)
        self.path = Path(path).resolve()
        self.where = where
        self.md = read_description(self.path, where)
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.inputs, self.outputs, self.parameters, self._settable = fmu_ports(self.md)
        self._params = self._check_parameters(parameters)
        self.log = logging.getLogger(f"cosim.fmu.{name}")
        self._last_message = ""
        self._t = 0.0
        self.fmu = None
        self._unzipdir = None

    # -- build time ---------------------------------------------------------------------
    def _check_parameters(self, parameters: dict) -> list[tuple[object, object]]:
        """Resolve ``parameters:`` to (variable, value) pairs; arrays expand element-wise."""
        resolved, unknown = [], []
        for key, value in parameters.items():
            port = self.parameters.get(key) or self.inputs.get(key)
            if port is not None and port.is_array:
                values = list(value) if isinstance(value, (list, tuple)) else [value] * port.size
                if len(values) != port.size:
                    raise ScenarioError(
                        f"parameter {key!r} has {port.size} elements, got {len(values)}",
                        where=f"{self.where}.parameters",
                    )
                for i, v in enumerate(values, 1):
                    resolved.append((self._settable[f"{key}[{i}]"], v))
            elif key in self._settable:
                resolved.append((self._settable[key], value))
            else:
                unknown.append(key)
        if unknown:
            valid = sorted(set(self.parameters) | set(self.inputs))
            names = ", ".join(repr(k) for k in unknown)
            hint = closest(unknown[0], valid) if len(unknown) == 1 else ""
            raise ScenarioError(
                f"{self.md.modelName} has no parameter or input {names}{hint}; "
                f"valid: {', '.join(valid) or '(none)'}",
                where=f"{self.where}.parameters",
            )
        return resolved

    def output_layout(self) -> list[Port]:
        # contiguous per FMI type so each type is one batched get call
        return sorted(self.outputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    def input_layout(self) -> list[Port]:
        return sorted(self.inputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    # -- logging callbacks -----------------------------------------------------------------
    def _on_log(self, status: int, category: bytes, message: bytes):
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        level = logging.INFO if status == 0 else logging.WARNING if status == 1 else logging.ERROR
        if status >= 1:
            self._last_message = text
        self.log.log(
            level, "[%s] %s%s", STATUS[status] if 0 <= status < 6 else status, f"{cat}: " if cat else "", text
        )

    def _fmi2_callbacks(self):
        def logger(env, instance, status, category, message):
            self._on_log(status, category, message)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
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
        self._t = t0
        global embedded_python_loaded
        self._unzipdir = extract(str(self.path))
        if not self._may_unload():
            embedded_python_loaded = True
        kwargs = dict(
            guid=self.md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        if self.fmi3:
            self.fmu = FMU3Slave(**kwargs)
            self._guard(
                "instantiate",
                self.fmu.instantiate,
                False,
                True,
                False,
                False,
                lambda env, status, category, message: self._on_log(status, category, message),
            )
            self._apply_parameters()
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode, None, t0, t_stop)
            self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        else:
            self.fmu = FMU2Slave(**kwargs)
            self._guard("instantiate", self.fmu.instantiate, False, self._fmi2_callbacks(), True)
            self._apply_parameters()
            self._guard("setupExperiment", self.fmu.setupExperiment, None, t0, t_stop)
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode)
            self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        self._prepare_transfers()
        self.pull_outputs()

    def _apply_parameters(self):
        for var, value in self._params:
            self.set_variable(var, value)

    def set_variable(self, var, value):
        """Set one scalar by its model variable (not on the hot path)."""
        kind = var.type
        if kind in ("Real", "Float64", "Float32"):
            value = float(value)
        elif kind == "Boolean":
            value = bool(value)
        else:
            value = int(value)
        if self.fmi3:
            setter = getattr(self.fmu, "set" + FMI3_TYPES[kind][2])
        else:
            setter = getattr(self.fmu, "set" + FMI2_TYPES[kind][2])
        self._guard(f"set {var.name}", setter, [var.valueReference], [value])

    def set_value(self, name: str, value) -> None:
        port = self.parameters.get(name) or self.inputs.get(name)
        if port is not None and port.is_array:
            values = list(value) if isinstance(value, (list, tuple)) else [value] * port.size
            for i, v in enumerate(values, 1):
                self.set_variable(self._settable[f"{name}[{i}]"], v)
        else:
            self.set_variable(self._settable[name], value)

    def _prepare_transfers(self):
        table = FMI3_TYPES if self.fmi3 else FMI2_TYPES
        prefix = "fmi3" if self.fmi3 else "fmi2"
        funcs = self.fmu._functions
        inst = self.fmu.component

        def groups(layout, offsets):
            out = {}
            for port in layout:
                out.setdefault(port.fmi_type, []).append(port)
            for fmi_type, ports in out.items():
                vrs = [r for p in ports for r in p.refs]
                yield fmi_type, vrs, offsets[ports[0].name]

        self._pulls = []
        for fmi_type, vrs, start in groups(self.output_layout(), self.out_offsets):
            ctype, dtype, suffix = table[fmi_type]
            view = self.bus[start : start + len(vrs)]
            name = f"{prefix}Get{suffix}"
            self._pulls.append(_Transfer(funcs[name], name, inst, vrs, ctype, dtype, self.fmi3, view))
        self._pushes = []
        for fmi_type, vrs, start in groups(self.input_layout(), self.in_offsets):
            ctype, dtype, suffix = table[fmi_type]
            view = self.in_buf[start : start + len(vrs)]
            name = f"{prefix}Set{suffix}"
            self._pushes.append(_Transfer(funcs[name], name, inst, vrs, ctype, dtype, self.fmi3, view))
        if self.fmi3:
            self._do_step_fn = funcs["fmi3DoStep"]
            self._flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()]
            self._flag_refs = tuple(byref(f) for f in self._flags)
        else:
            self._do_step_fn = funcs["fmi2DoStep"]
        self._inst = inst

    def push_inputs(self) -> None:
        for tr in self._pushes:
            if not tr.direct:
                tr.buf[:] = tr.view
            status = tr.fn(*tr.args)
            if status:
                self._check(status, tr.name)

    def do_step(self, t: float, dt: float) -> None:
        self._t = t
        if self.fmi3:
            status = self._do_step_fn(self._inst, t, dt, True, *self._flag_refs)
            if status:
                self._check(status, "fmi3DoStep")
            if self._flags[1].value:
                raise ComponentError(
                    f"the FMU asked to terminate the simulation at t={t + dt:g}",
                    where=f"component {self.name!r} ({self.path.name})",
                    time=t + dt,
                )
        else:
            status = self._do_step_fn(self._inst, t, dt, 1)
            if status:
                self._check(status, "fmi2DoStep")

    def pull_outputs(self) -> None:
        for tr in self._pulls:
            status = tr.fn(*tr.args)
            if status:
                self._check(status, tr.name)
            if not tr.direct:
                tr.view[:] = tr.buf

    def terminate(self) -> None:
        if self.fmu is not None:
            try:
                self.fmu.terminate()
            except Exception as exc:  # a failed FMU may refuse; free it regardless
                self.log.debug("terminate failed: %s", exc)
            try:
                free = self.fmu.fmi3FreeInstance if self.fmi3 else self.fmu.fmi2FreeInstance
                free(self.fmu.component)
                if self._may_unload():
                    self.fmu.freeLibrary()
            except Exception as exc:
                self.log.debug("freeInstance failed: %s", exc)
            self.fmu = None
        if self._unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def _may_unload(self) -> bool:
        """FMUs that embed a Python interpreter (pythonfmu, pythonfmu3) stay loaded: unloading
        their library leaves Python objects pointing into freed code, which can crash the host
        at exit. The cost is one loaded library per instance for the life of the process."""
        return "pythonfmu" not in (self.md.generationTool or "").lower()

    def metadata(self) -> dict:
        return {
            "name": self.name,
            "kind": "fmu",
            "source": str(self.path),
            "model_name": self.md.modelName,
            "guid": self.md.guid,
            "fmi_version": self.md.fmiVersion,
            "generation_tool": self.md.generationTool,
        }
