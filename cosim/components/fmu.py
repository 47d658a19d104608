"""FMU component: FMI 2.0 / 3.0 co-simulation through fmpy, with an allocation-free hot path.

Value references, ctypes arrays and buffer pointers are resolved once in ``bind``; per
step there is one get call and one set call per FMI data type, straight into the shared
signal bus (:mod:`cosim.fmi.transfer`). Status codes are checked on every call
(:mod:`cosim.fmi.status`): Warning is logged, anything worse stops the run with the
component, the call, the time and the FMU's last log message. What differs between FMI 2
and 3 is asked of the model's calls object (:mod:`cosim.fmi.calls`).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from cosim.components.embedded_python import forget_imports_from
from cosim.components.fmu_base import CoSimulationAdapter, show_event_value
from cosim.errors import FmuRefused
from cosim.fmi.model import FmuModel
from cosim.fmi.transfer import ObjectTransfer, Transfer, build_transfers
from cosim.ports import Port
from cosim.runtime import breadcrumb as _bc
from cosim.runtime.breadcrumb import CRUMB as _CRUMB

__all__ = ["FmuComponent", "embedded_python_loaded", "show_event_value"]

#: Set once an FMU that embeds Python (pythonfmu) has been loaded into this process; the CLI
#: then ends the process without interpreter finalization (see ``cosim.cli.commands``).
embedded_python_loaded = False


class FmuComponent(CoSimulationAdapter):
    """An FMU instance stepped by the master."""

    def __init__(
        self,
        name: str,
        path: Path,
        parameters: dict,
        every: int,
        where: str,
        interface: str | None = None,
        model: FmuModel | None = None,
    ):
        super().__init__(name, every)
        self._use_model(model or FmuModel.co_simulation(Path(path), where, interface), where)
        self._params = self.fmu_ports.check_parameters(parameters)
        self.fmu: Any = None  # FMU2Slave | FMU3Slave once instantiated
        self._keep_alive: Any = None  # the instance's callbacks
        self._crumb_index = _bc.register(name, self.path.name)  # names the FMI call in progress
        (
            self._crumb_init,
            self._crumb_push,
            self._crumb_step,
            self._crumb_pull,
            self._crumb_event,
            self._crumb_term,
        ) = (_bc.code(self._crumb_index, c) for c in _bc.fmu_calls(self.fmi3))
        self.stop_request: str | None = None  # set when the FMU ends the simulation itself

    # -- runtime ----------------------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        """Instantiate, set up the experiment (FMI 2), apply parameters, enter initialization
        mode; outputs (init-mode values) go into the bus. ``start`` sets the inputs, leaves initialization mode, reads outputs."""
        self._t = t0
        self.stop_request = None
        global embedded_python_loaded
        _CRUMB[0] = self._crumb_init
        # one extraction per file, reused, owned by the cache (shared by instances): never removed here
        self._extracted = self.model.extract(self)
        if not self.model.may_unload:
            embedded_python_loaded = True
        self._instantiate()
        # as fmpy and libcosim: the values after fmi2SetupExperiment (some exporters, 20-sim,
        # reset their parameters there), before initialization mode; FMI 3 has no setup call
        self.calls.setup_experiment(self.fmu, self._guard, None, t0, t_stop)
        self._apply_parameters()
        self.calls.enter_initialization(self.fmu, self._guard, None, t0, t_stop)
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
        self._flog.keep = []
        try:
            self.fmu = self.calls.slave(**self.model.instance_kwargs(self._extracted, self.name))
            self._keep_alive = self.calls.instantiate(self.fmu, self._flog, logging_on=True)
        except Exception as exc:
            self._state = "none"
            raise FmuRefused(
                self._instantiate_failure(exc),
                where=f"component {self.name!r} ({self.path.name})",
                time=self._t,
            ) from None
        self._state = "instantiated"
        self._flog.keep = None
        self._debug_logging()

    def _instantiate_failure(self, exc: Exception) -> str:
        lines = self._flog.keep or []
        msg = f"instantiating the FMU failed ({exc})"
        if lines:
            msg += "; the FMU logged:\n    " + "\n    ".join(ln.replace("\n", "\n    ") for ln in lines[-20:])
        else:
            msg += "; it logged nothing"
        if self.model.python_hosted:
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
                self._flog.last_message = ""
                continue
            if copy is not None:
                copy.scatter()

    def _apply_parameters(self):
        for port, values in self._params:
            self._set_port(port, values)

    def _set_port(self, port: Port, values: list) -> None:
        """Set every variable of a port (typed values, one per element); not on the hot path."""
        self.calls.set_port(self.fmu, port, values, self._guard)

    def set_variable(self, var, value):
        """Set one model variable (scalar, or every element of an FMI 3 array)."""
        self.calls.set_variable(self.fmu, var, value, self._guard)

    def set_value(self, name: str, value) -> None:
        """A scenario event: set a tunable parameter or an unconnected input now (one set call),
        and show an input's new value in its bus slots so that it is recorded."""
        _CRUMB[0] = self._crumb_event
        port, values = self.fmu_ports.assign(name, value, self.where)
        self._set_port(port, values)
        show_event_value(self._const_slots, port.name, values)

    def _prepare_transfers(self):
        """Batched transfers for what the scenario uses: connected inputs (``driven_inputs``) and
        connected or recorded outputs (``read_outputs``); one call per FMI type and direction."""
        funcs, inst = self.fmu._functions, self.fmu.component
        read, driven = self.read_outputs, self.driven_inputs
        pulls = build_transfers(
            self.calls,
            funcs,
            inst,
            "Get",
            self.output_layout(),
            self.out_offsets,
            lambda port: self._target(port, True),
            lambda p, els: read is None or p.name in read,
        )
        pushes = build_transfers(
            self.calls,
            funcs,
            inst,
            "Set",
            self.input_layout(),
            self.in_offsets,
            lambda port: self._target(port, False),
            lambda p, els: driven is None or any(e in driven.get(p.name, ()) for e in els),
        )
        self._pulls = [t for t in pulls if isinstance(t, Transfer)]
        self._obj_pulls = [t for t in pulls if isinstance(t, ObjectTransfer)]
        self._pushes = [t for t in pushes if isinstance(t, Transfer)]
        self._obj_pushes = [t for t in pushes if isinstance(t, ObjectTransfer)]
        # wide / object inputs are gathered from their buses only when one of them is set
        self._side_in = any(
            t.target is self.wide_in or (self.wide_in is not None and t.target.base is self.wide_in)
            for t in self._pushes
        ) or bool(self._obj_pushes)
        step = self._step = self.calls.step(funcs, inst)
        self._step_fn, self._step_tail, self._step_flag = step.fn, step.tail, step.flag
        self._inst = inst
        self._bind_hot_path()

    def _bind_hot_path(self) -> None:
        """Per-step push and pull as flat tuples (fn, args, transfer to copy through or None, name);
        a component with nothing to set gets a push that does nothing."""
        pushes: list[Transfer | ObjectTransfer] = [*self._pushes, *self._obj_pushes]
        pulls: list[Transfer | ObjectTransfer] = [*self._pulls, *self._obj_pulls]
        self._push_plan = tuple((t.fn, t.args, t if t.mode else None, t.name) for t in pushes)
        self._pull_plan = tuple((t.fn, t.args, t if t.mode else None, t.name) for t in pulls)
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
        status = self._step_fn(self._inst, t, dt, *self._step_tail)
        if status or self._step_flag.value:
            step = self._step
            if step.ended(status):  # the FMU ended the simulation with this step
                return self._stopped_by_fmu(t, dt, step.end_time(t + dt))
            if status:
                self._check(status, step.name)

    def _stopped_by_fmu(self, t: float, dt: float, t_end: float) -> None:
        """Keep the outputs of the step the FMU completed; the master ends the run after it."""
        self._state = "stopped"
        self._t = t_end
        self.stop_request = (
            f"stopped by the FMU at t = {t_end:g} s (component {self.name!r}, {self.path.name})"
            f"{self._flog.detail()}"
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
                        self.warnings.append(f"{self.calls.terminate_name()} failed: {exc}")
            try:
                self.calls.free_instance(fmu)
                if self.model.may_unload:
                    fmu.freeLibrary()
            except Exception as exc:
                self.log.debug("freeInstance failed: %s", exc)
        self.fmu = None
        self._state = "none"
        extracted = getattr(self, "_extracted", None)
        if extracted and self.model.python_hosted:  # its model and its pythonfmu copy: not ours
            forget_imports_from(extracted)

    def _python_hosted(self) -> bool:
        return self.model.python_hosted

    def _may_unload(self) -> bool:
        """Whether the FMU's library may be unloaded (see ``FmuModel.may_unload``); the
        factory isolates FMUs that must stay loaded."""
        return self.model.may_unload
