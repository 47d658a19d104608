"""Model Exchange FMU component (FMI 2.0 and 3.0): the master integrates the FMU itself.

Same Component interface as :class:`cosim.components.fmu.FmuComponent` (ports from the
model description, batched raw get/set calls on preallocated buffers), plus its own ODE
solver (:mod:`cosim.components.solvers`: CVode by default, RK4 or Euler for deterministic runs).

Inside ``do_step(t, dt)``, as FMI 2.0 (sec. 3.1) and 3.0 (sec. 3.1) specify for an importer:

* the inputs, held over the step, were set by ``push_inputs``; when they changed the solver
  restarts at ``t`` (the right-hand side jumped). Changed Integer/Boolean inputs are set in
  event mode, followed by event iteration;
* the solver integrates towards ``min(t + dt, nextEventTime)``, stopping early at a state
  event (an event indicator changing sign; CVode root finding or bisection);
* after every solver return: ``completedIntegratorStep`` (when the FMU needs it), and on a
  time, state or step event: ``enterEventMode``, ``newDiscreteStates`` /
  ``updateDiscreteStates`` until no new discrete states are needed,
  ``enterContinuousTimeMode``, then the solver restarts from the (possibly re-initialized)
  states;
* the outputs are read at ``t + dt``.
"""

from __future__ import annotations

import ctypes
import logging
import shutil
from ctypes import POINTER, byref, c_uint
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import extract
from fmpy.fmi2 import (
    FMU2Model,
)
from fmpy.fmi3 import FMU3Model, fmi3Boolean

from cosim.components.base import TYPE_ORDER, Component
from cosim.components.fmu import FmuComponent
from cosim.components.solvers import SOLVERS, OdeCalls, SolverError, make_solver
from cosim.errors import ComponentError, ScenarioError
from cosim.fmi.description import closest, fmu_metadata, fmu_ports, peek_description
from cosim.ports import REAL, Port

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

# FMI type -> (ctypes type, numpy dtype, getter/setter suffix)
_FMI2 = {
    "Real": (ctypes.c_double, np.float64, "Real"),
    "Integer": (ctypes.c_int, np.int32, "Integer"),
    "Enumeration": (ctypes.c_int, np.int32, "Integer"),
    "Boolean": (ctypes.c_int, np.int32, "Boolean"),
}
_FMI3 = {
    "Float64": (ctypes.c_double, np.float64, "Float64"),
    "Float32": (ctypes.c_float, np.float32, "Float32"),
    **{
        t: (getattr(ctypes, f"c_{t.lower()}"), getattr(np, t.lower()), t)
        for t in ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
    },
    "Enumeration": (ctypes.c_int64, np.int64, "Int64"),
    "Boolean": (ctypes.c_bool, np.bool_, "Boolean"),
}

INTERFACES = ("co-simulation", "model-exchange")


def wants_model_exchange(path: Path, interface: str | None, where: str) -> bool:
    """Whether the component runs as Model Exchange: asked for, or the FMU has only that.

    An FMU with both interfaces runs as co-simulation unless ``interface: model-exchange``.
    """
    if interface not in (None, *INTERFACES):
        raise ScenarioError(f"interface {interface!r}: use 'co-simulation' or 'model-exchange'", where=where)
    md = peek_description(path)
    if interface == "model-exchange":
        if md is not None and md.modelExchange is None:
            raise ScenarioError(
                f"{path} has no Model Exchange interface (interface: model-exchange "
                "was asked for); drop 'interface:' to run it as co-simulation",
                where=where,
            )
        return md is not None
    if interface == "co-simulation" or md is None:
        return False
    return md.coSimulation is None and md.modelExchange is not None


class _Transfer:
    """One batched get or set of the variables of one FMI type, on fixed buffers."""

    def __init__(self, fn, name, inst, vrs, ctype, dtype, fmi3, view):
        n = len(vrs)
        self.fn, self.name, self.view = fn, name, view
        self.vr = (c_uint * n)(*vrs)
        self.direct = view.dtype == dtype
        self.buf = view if self.direct else np.zeros(n, dtype=dtype)
        ptr = self.buf.ctypes.data_as(POINTER(ctype))
        self.args = (inst, self.vr, n, ptr, n) if fmi3 else (inst, self.vr, n, ptr)


class FmuMEComponent(Component):
    """A Model Exchange FMU instance, integrated by its own solver within each step."""

    kind = "fmu-me"  # not "fmu": inputs set by events travel on the bus, as for blocks

    def __init__(
        self,
        name: str,
        path: Path,
        parameters: dict,
        every: int,
        where: str,
        solver: str | None = None,
        tolerance: float | None = None,
        solver_step: float | None = None,
    ):
        super().__init__(name, every)
        self.path = Path(path).resolve()
        self.where = where
        md = peek_description(self.path)
        if md is None:
            raise ScenarioError(f"cannot read the model description of {self.path}", where=where)
        if md.fmiVersion not in ("2.0", "3.0"):
            raise ScenarioError(
                f"{self.path} is an FMI {md.fmiVersion} FMU; cosim supports FMI 2.0 and 3.0", where=where
            )
        if md.modelExchange is None:
            raise ScenarioError(f"{self.path} has no Model Exchange interface", where=where)
        self.md = md
        self.fmi3 = md.fmiVersion.startswith("3")
        self.solver_name = (solver or "cvode").lower()
        if self.solver_name not in SOLVERS:
            raise ScenarioError(
                f"solver {solver!r}: use one of {', '.join(SOLVERS)}", where=f"{where}.solver"
            )
        if tolerance is not None and not (0 < tolerance < 1):
            raise ScenarioError(f"tolerance {tolerance} must be between 0 and 1", where=f"{where}.tolerance")
        if solver_step is not None and not solver_step > 0:
            raise ScenarioError(f"solver_step {solver_step} must be > 0", where=f"{where}.solver_step")
        self.tolerance = 1e-6 if tolerance is None else float(tolerance)
        self.solver_step = solver_step
        self.inputs, self.outputs, self.parameters, self._settable = fmu_ports(md)
        self._params = self._check_parameters(parameters)
        self.nx = md.numberOfContinuousStates
        self.nz = md.numberOfEventIndicators
        self.log = logging.getLogger(f"cosim.fmu.{name}")
        self._last_message = ""
        self._t = 0.0
        self.fmu: Any = None  # fmpy FMU2Model / FMU3Model (their methods differ by version)
        self.solver: Any = None  # a solvers.make_solver result (only CVode has stop_at_targets)
        self._unzipdir = None
        self.n_events = 0
        self.event_times: list[float] = []  # time, state and step events during the run

    # -- build time ---------------------------------------------------------------------
    def _check_parameters(self, parameters: dict):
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
                resolved += [(self._settable[f"{key}[{i}]"], v) for i, v in enumerate(values, 1)]
            elif key in self._settable:
                resolved.append((self._settable[key], value))
            else:
                unknown.append(key)
        if unknown:
            valid = sorted(set(self.parameters) | set(self.inputs))
            hint = closest(unknown[0], valid) if len(unknown) == 1 else ""
            raise ScenarioError(
                f"{self.md.modelName} has no parameter or input "
                f"{', '.join(repr(k) for k in unknown)}{hint}; valid: {', '.join(valid) or '(none)'}",
                where=f"{self.where}.parameters",
            )
        return resolved

    def output_layout(self) -> list[Port]:
        return sorted(self.outputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    def input_layout(self) -> list[Port]:
        return sorted(self.inputs.values(), key=lambda p: (TYPE_ORDER[p.dtype], p.fmi_type))

    # -- status and logging ---------------------------------------------------------------
    def _on_log(self, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        if status >= 1:
            self._last_message = text
        level = logging.INFO if status == 0 else logging.WARNING if status == 1 else logging.ERROR
        self.log.log(level, "[%s] %s", STATUS[status] if 0 <= status < 6 else status, text)

    def _error(self, msg: str, t: float | None = None) -> ComponentError:
        t = self._t if t is None else t
        detail = f": {self._last_message}" if self._last_message else ""
        return ComponentError(
            f"{msg} at t={t:g}{detail}", where=f"component {self.name!r} ({self.path.name})", time=t
        )

    def _check(self, status: int, call: str):
        if status == 0:
            return
        if status == 1:
            self.log.warning("%s returned Warning at t=%g", call, self._t)
            return
        label = STATUS[status] if 0 <= status < 6 else f"illegal status {status}"
        raise self._error(f"{call} returned {label}")

    def _guard(self, call: str, fn, *args):
        try:
            return fn(*args)
        except ComponentError:
            raise
        except Exception as exc:  # fmpy raises on status >= Error
            raise self._error(f"{call} failed: {exc}") from None

    # -- runtime ----------------------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        self._t = t0
        self._unzipdir = extract(str(self.path))
        me = self.md.modelExchange
        kwargs = dict(
            guid=self.md.guid,
            unzipDirectory=self._unzipdir,
            modelIdentifier=me.modelIdentifier,
            instanceName=self.name,
        )
        tol = self.tolerance if self.solver_name == "cvode" else None
        if self.fmi3:
            self.fmu = FMU3Model(**kwargs)
            self._guard(
                "instantiate",
                self.fmu.instantiate,
                False,
                False,
                lambda env, status, category, message: self._on_log(status, category, message),
            )
            self._apply_parameters()
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode, tol, t0, t_stop)
            self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        else:
            self.fmu = FMU2Model(**kwargs)

            # the process-wide FMI 2 logger (fmpy's proxy keeps one): see fmu._dispatch_log
            cb = FmuComponent._fmi2_callbacks(self)  # type: ignore[arg-type]
            self._guard("instantiate", self.fmu.instantiate, False, cb, False)
            self._guard("setupExperiment", self.fmu.setupExperiment, tol, t0, t_stop)
            self._apply_parameters()
            self._guard("enterInitializationMode", self.fmu.enterInitializationMode)
            self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        self._next_event = None
        self._event_iteration(t0)  # FMI 2: after exitInitializationMode the FMU is in event mode
        self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self._prepare(t0)
        self.pull_outputs()

    def _apply_parameters(self):
        for var, value in self._params:
            self._set_variable(var, value)

    def _set_variable(self, var, value):
        kind = var.type
        value = (
            float(value)
            if kind in ("Real", "Float64", "Float32")
            else bool(value)
            if kind == "Boolean"
            else int(value)
        )
        suffix = (_FMI3 if self.fmi3 else _FMI2)[kind][2]
        self._guard(f"set {var.name}", getattr(self.fmu, "set" + suffix), [var.valueReference], [value])

    def _event_iteration(self, t: float) -> bool:
        """newDiscreteStates / updateDiscreteStates until converged; True if states were changed."""
        update = self.fmu.updateDiscreteStates if self.fmi3 else self.fmu.newDiscreteStates
        changed = False
        for _ in range(1000):
            needed, terminate, nominals, values, defined, t_next = self._guard("newDiscreteStates", update)
            changed = changed or values or nominals
            if terminate:
                raise self._error("the FMU asked to terminate the simulation", t)
            if not needed:
                break
        else:
            raise self._error("event iteration did not converge in 1000 iterations", t)
        self._next_event = t_next if defined else None
        self.n_events += 1
        return changed

    def _prepare(self, t0: float) -> None:
        """Raw function pointers, transfers, the solver."""
        assert self.bus is not None and self.in_buf is not None  # bound before start
        f = self.fmu._functions
        p = "fmi3" if self.fmi3 else "fmi2"
        table = _FMI3 if self.fmi3 else _FMI2
        inst = self.fmu.component
        self._inst = inst

        def groups(layout, offsets):
            out: dict[str, list[Port]] = {}
            for port in layout:
                out.setdefault(port.fmi_type, []).append(port)
            for fmi_type, ports in out.items():
                yield fmi_type, [r for q in ports for r in q.refs], offsets[ports[0].name]

        self._pulls = []
        for fmi_type, vrs, start in groups(self.output_layout(), self.out_offsets):
            ctype, dtype, suffix = table[fmi_type]
            self._pulls.append(
                _Transfer(
                    f[f"{p}Get{suffix}"],
                    f"{p}Get{suffix}",
                    inst,
                    vrs,
                    ctype,
                    dtype,
                    self.fmi3,
                    self.bus[start : start + len(vrs)],
                )
            )
        self._pushes = []
        for fmi_type, vrs, start in groups(self.input_layout(), self.in_offsets):
            ctype, dtype, suffix = table[fmi_type]
            self._pushes.append(
                _Transfer(
                    f[f"{p}Set{suffix}"],
                    f"{p}Set{suffix}",
                    inst,
                    vrs,
                    ctype,
                    dtype,
                    self.fmi3,
                    self.in_buf[start : start + len(vrs)],
                )
            )
        self._last_in: bytes | None = None
        self._discrete_inputs = any(q.dtype != REAL for q in self.inputs.values())
        self._inputs_changed = False
        self._completed = (
            f[f"{p}CompletedIntegratorStep"] if self.md.modelExchange.needsCompletedIntegratorStep else None
        )
        if self.fmi3:
            self._flags = (fmi3Boolean(), fmi3Boolean())
        else:
            self._flags = (ctypes.c_int(), ctypes.c_int())
        self._flag_refs = tuple(byref(x) for x in self._flags)
        calls = OdeCalls(
            inst,
            f[f"{p}SetTime"],
            f[f"{p}SetContinuousStates"],
            f[f"{p}GetContinuousStates"],
            f[f"{p}GetContinuousStateDerivatives" if self.fmi3 else "fmi2GetDerivatives"],
            f[f"{p}GetEventIndicators"],
            f[f"{p}GetNominalsOfContinuousStates"],
            self._check,
        )
        try:
            self.solver = make_solver(
                self.solver_name, calls, self.nx, self.nz, t0, rtol=self.tolerance, step=self.solver_step
            )
        except SolverError as exc:
            raise self._error(f"solver setup failed: {exc}", t0) from None
        self._input_sets = 0

    def push_inputs(self) -> None:
        if not self._pushes:
            return
        assert self.in_buf is not None  # bound before start
        snapshot = self.in_buf.tobytes()  # cheaper than array_equal for a few values
        if snapshot == self._last_in:
            return
        self._last_in = snapshot
        if self._discrete_inputs:  # discrete inputs change only in event mode
            self._guard("enterEventMode", self.fmu.enterEventMode)
        for tr in self._pushes:
            if not tr.direct:
                tr.buf[:] = tr.view
            status = tr.fn(*tr.args)
            if status:
                self._check(status, tr.name)
        if self._discrete_inputs:
            self._event_iteration(self._t)
            self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self._inputs_changed = True

    def do_step(self, t: float, dt: float) -> None:
        solver, t_end = self.solver, t + dt
        eps = 1e-12 * max(1.0, abs(t_end))
        self._t = t
        if self._inputs_changed:
            # The first set (at t0) and the first change restart the solver at t (CVode may have
            # stepped past t with the old inputs). From the first change on, CVode stops exactly
            # at every communication point and keeps its history across input changes: its error
            # test absorbs the jump of the right-hand side, far cheaper than restarting every step.
            self._inputs_changed = False
            self._input_sets += 1
            cvode = hasattr(solver, "stop_at_targets")
            if not cvode or self._input_sets <= 2:
                solver.reset(t)  # fixed-step: no history, but re-read the event indicators
            if cvode and self._input_sets >= 2:
                solver.stop_at_targets = True
        t_now, events = solver.t, 0
        while t_now < t_end - eps:
            te = self._next_event
            if te is not None and te <= t_now + eps:  # a time event due now
                self._handle_event(t_now)
                events += 1
                if events > 10000:
                    raise self._error("more than 10000 events in one communication step")
                continue
            target = te if te is not None and te < t_end - eps else t_end
            try:
                t_now, state_event = solver.advance(target)
            except SolverError as exc:
                raise self._error(str(exc), solver.t) from None
            self._t = t_now
            step_event = False
            if self._completed is not None:
                status = self._completed(self._inst, 1, *self._flag_refs)
                if status:
                    self._check(status, "completedIntegratorStep")
                step_event = bool(self._flags[0].value)
                if self._flags[1].value:
                    raise self._error("the FMU asked to terminate the simulation", t_now)
            time_event = te is not None and t_now >= te - eps
            if state_event or time_event or step_event:
                self._handle_event(t_now)
                events += 1
                if events > 10000:
                    raise self._error("more than 10000 events in one communication step")
        self._t = t_end

    def _handle_event(self, t: float) -> None:
        self.event_times.append(t)
        self._guard("enterEventMode", self.fmu.enterEventMode)
        self._event_iteration(t)
        self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self.solver.reset(t)

    def pull_outputs(self) -> None:
        for tr in self._pulls:
            status = tr.fn(*tr.args)
            if status:
                self._check(status, tr.name)
            if not tr.direct:
                tr.view[:] = tr.buf

    def set_value(self, name: str, value) -> None:
        """Events: tunable parameters and inputs change in event mode, then event iteration."""
        port = self.parameters.get(name) or self.inputs.get(name)
        if self.fmu is None:
            raise self._error(f"cannot set {name} before initialization")
        self._guard("enterEventMode", self.fmu.enterEventMode)
        if port is not None and port.is_array:
            values = list(value) if isinstance(value, (list, tuple)) else [value] * port.size
            for i, v in enumerate(values, 1):
                self._set_variable(self._settable[f"{name}[{i}]"], v)
        else:
            self._set_variable(self._settable[name], value)
        self._event_iteration(self._t)
        self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self.solver.reset(self.solver.t)

    def terminate(self) -> None:
        if self.solver is not None:
            self.solver.free()
            self.solver = None
        if self.fmu is not None:
            try:
                self.fmu.terminate()
            except Exception as exc:  # noqa: BLE001 -- a failed FMU may refuse; free it regardless
                self.log.debug("terminate failed: %s", exc)
            try:
                (self.fmu.fmi3FreeInstance if self.fmi3 else self.fmu.fmi2FreeInstance)(self.fmu.component)
                if "pythonfmu" not in (self.md.generationTool or "").lower():
                    self.fmu.freeLibrary()
            except Exception as exc:  # noqa: BLE001
                self.log.debug("freeInstance failed: %s", exc)
            self.fmu = None
        if self._unzipdir:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def metadata(self) -> dict:
        return fmu_metadata(self.name, self.path, self.md) | {
            "interface": "model-exchange",
            "solver": self.solver_name,
            "tolerance": self.tolerance if self.solver_name == "cvode" else None,
            "solver_step": self.solver_step,
        }


def describe_me_fmu(path: Path) -> str:
    """``cosim inspect`` for an FMU without a Co-Simulation interface."""
    md = peek_description(Path(path))
    if md is None:
        raise ScenarioError(f"cannot read the model description of {path}", where=str(path))
    inputs, outputs, params, _ = fmu_ports(md)
    me = md.modelExchange
    lines = [
        f"{path}",
        f"  model:        {md.modelName}",
        f"  FMI version:  {md.fmiVersion}",
        f"  GUID/token:   {md.guid}",
        f"  generator:    {md.generationTool or '-'}",
        f"  model exchange: {md.numberOfContinuousStates} states, {md.numberOfEventIndicators} event "
        f"indicators, needsCompletedIntegratorStep={me.needsCompletedIntegratorStep} "
        "(cosim integrates it: solver cvode | rk4 | euler)",
    ]
    for title, group in (("inputs", inputs), ("outputs", outputs), ("parameters", params)):
        lines.append(f"  {title} ({len(group)}):")
        for p in group.values():
            size = f"[{p.size}]" if p.is_array else ""
            unit = f" [{p.unit}]" if p.unit else ""
            lines.append(f"    {p.name}{size}: {p.fmi_type}{unit}")
    return "\n".join(lines)
