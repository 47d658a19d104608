"""Model Exchange FMU component (FMI 2.0 and 3.0): the master integrates the FMU itself.

Same Component interface as :class:`cosim.components.fmu.FmuComponent` (ports from the
model description, batched raw get/set calls on preallocated buffers, every variable type on
its bus: Real/Integer/Boolean on the float bus, Int64/UInt64 on the wide bus, String/Binary on
the object bus; the connected inputs are set, an unconnected one only by its start or
``parameters:`` value and by events, as for co-simulation), plus its own ODE solver
(:mod:`cosim.components.solvers`: CVode by default, RK4 or Euler for deterministic runs).

Inside ``do_step(t, dt)``, as FMI 2.0 (sec. 3.1) and 3.0 (sec. 3.1) specify for an importer:

* the inputs, held over the step, were set by ``push_inputs``; when they changed the solver
  restarts at ``t`` (the right-hand side jumped). Changed inputs other than Real (Integer,
  Boolean, String, ...) are set in event mode, followed by event iteration;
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

from ctypes import byref
from pathlib import Path
from typing import Any

from cosim.components.base import Component
from cosim.components.fmu_base import FmuAdapter, show_event_value
from cosim.components.solvers import SOLVERS, OdeCalls, SolverError, make_solver
from cosim.errors import ComponentError, ScenarioError
from cosim.fmi.description import describe_me_fmu, peek_description
from cosim.fmi.model import FmuModel
from cosim.fmi.transfer import ObjectTransfer, Transfer, build_transfers
from cosim.ports import FLOAT_BUS, REAL

__all__ = ["FmuMEComponent", "describe_me_fmu", "wants_model_exchange"]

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


class FmuMEComponent(FmuAdapter):
    """A Model Exchange FMU instance, integrated by its own solver within each step."""

    kind = "fmu-me"
    #: as for a Python block without ``direct_feedthrough``: no output is taken to depend on
    #: an input within a step (the inputs are held over the step the solver integrates)
    feedthrough = Component.feedthrough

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
        model: FmuModel | None = None,
    ):
        super().__init__(name, every)
        self._use_model(model or FmuModel.model_exchange(Path(path), where), where)
        self._check_solver(solver, tolerance, solver_step)
        self._params = self.fmu_ports.check_parameters(parameters)
        self.nx = self.md.numberOfContinuousStates
        self.nz = self.md.numberOfEventIndicators
        self.fmu: Any = None  # fmpy FMU2Model / FMU3Model (their methods differ by version)
        self.solver: Any = None  # a solvers.make_solver result (only CVode has stop_at_targets)
        self._keep_alive: Any = None  # the instance's callbacks
        self.n_events = 0
        self.event_times: list[float] = []  # time, state and step events during the run

    # -- build time ---------------------------------------------------------------------
    def _check_solver(self, solver: str | None, tolerance: float | None, solver_step: float | None) -> None:
        where = self.where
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

    # -- status and logging ---------------------------------------------------------------
    def _error(self, msg: str, t: float | None = None) -> ComponentError:
        return self._flog.error(msg, self._t if t is None else t)

    # -- runtime ----------------------------------------------------------------------------
    def initialize(self, t0: float, t_stop: float) -> None:
        self._t = t0
        calls = self.calls
        tol = self.tolerance if self.solver_name == "cvode" else None
        self.fmu = calls.model(**self.model.instance_kwargs(self.model.extract(self), self.name))
        self._keep_alive = self._guard("instantiate", calls.instantiate, self.fmu, self._flog, False)
        self._state = "instantiated"
        calls.setup_experiment(self.fmu, self._guard, tol, t0, t_stop)  # FMI 2: before the parameters
        self._apply_parameters()
        calls.enter_initialization(self.fmu, self._guard, tol, t0, t_stop)
        self._guard("exitInitializationMode", self.fmu.exitInitializationMode)
        self._state = "step"
        self._next_event = None
        self._event_iteration(t0)  # FMI 2: after exitInitializationMode the FMU is in event mode
        self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self._prepare(t0)
        self.pull_outputs()

    def _apply_parameters(self):
        for port, values in self._params:
            self.calls.set_port(self.fmu, port, values, self._guard)

    def _event_iteration(self, t: float) -> bool:
        """newDiscreteStates / updateDiscreteStates until converged; True if states were changed."""
        changed = False
        for _ in range(1000):
            needed, terminate, nominals, values, defined, t_next = self._guard(
                "newDiscreteStates", self.calls.update_discrete_states, self.fmu
            )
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
        calls, f = self.calls, self.fmu._functions
        inst = self._inst = self.fmu.component
        driven = self.driven_inputs
        self._pulls: list[Transfer | ObjectTransfer] = build_transfers(
            calls, f, inst, "Get", self.output_layout(), self.out_offsets, lambda p: self._target(p, True)
        )
        self._pushes: list[Transfer | ObjectTransfer] = build_transfers(
            calls,
            f,
            inst,
            "Set",
            self.input_layout(),
            self.in_offsets,
            lambda p: self._target(p, False),
            lambda p, els: driven is None or any(e in driven.get(p.name, ()) for e in els),
        )
        pushed = {p.name for p in self.inputs.values() if driven is None or p.name in driven}
        # wide / object inputs are gathered from their buses only when one of them is set
        self._side_in = any(self.inputs[n].bus != FLOAT_BUS for n in pushed)
        self._last_in: object = None
        self._discrete_inputs = any(self.inputs[n].dtype != REAL for n in pushed)
        self._inputs_changed = False
        p = calls.prefix
        self._completed = (
            f[f"{p}CompletedIntegratorStep"] if self.md.modelExchange.needsCompletedIntegratorStep else None
        )
        self._flags = (calls.flag_type(), calls.flag_type())
        self._flag_refs = tuple(byref(x) for x in self._flags)
        ode = OdeCalls(
            inst,
            f[f"{p}SetTime"],
            f[f"{p}SetContinuousStates"],
            f[f"{p}GetContinuousStates"],
            f[calls.derivatives],
            f[f"{p}GetEventIndicators"],
            f[f"{p}GetNominalsOfContinuousStates"],
            self._check,
        )
        try:
            self.solver = make_solver(
                self.solver_name, ode, self.nx, self.nz, t0, rtol=self.tolerance, step=self.solver_step
            )
        except SolverError as exc:
            raise self._error(f"solver setup failed: {exc}", t0) from None
        self._input_sets = 0

    def _input_snapshot(self) -> object:
        """The values of every input buffer, to compare with the last set (cheaper than
        array_equal for a few values); the side buffers only when a side input is set."""
        assert self.in_buf is not None  # bound before start
        if not self._side_in:
            return self.in_buf.tobytes()
        self.gather_side_inputs()
        wide = self.wide_in.tobytes() if self.wide_in is not None else b""
        objects = tuple(self.object_in) if self.object_in is not None else ()
        return self.in_buf.tobytes(), wide, objects

    def push_inputs(self) -> None:
        if not self._pushes:
            return
        snapshot = self._input_snapshot()
        if snapshot == self._last_in:
            return
        self._last_in = snapshot
        if self._discrete_inputs:  # discrete inputs change only in event mode
            self._guard("enterEventMode", self.fmu.enterEventMode)
        for tr in self._pushes:
            tr.gather()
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
            tr.scatter()

    def set_value(self, name: str, value) -> None:
        """Events: tunable parameters and inputs change in event mode, then event iteration."""
        if self.fmu is None:
            raise self._error(f"cannot set {name} before initialization")
        port, values = self.fmu_ports.assign(name, value, self.where)
        self._guard("enterEventMode", self.fmu.enterEventMode)
        self.calls.set_port(self.fmu, port, values, self._guard)
        self._event_iteration(self._t)
        self._guard("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
        self.solver.reset(self.solver.t)
        show_event_value(self._const_slots, port.name, values)  # an unconnected input: recorded

    def terminate(self) -> None:
        """Terminate and free the instance as far as its state allows: never call an FMU that
        was not instantiated or that returned Fatal (FMI forbids it; some crash)."""
        if self.solver is not None:
            self.solver.free()
            self.solver = None
        fmu, state = self.fmu, self._state
        if fmu is not None and state not in ("none", "fatal"):
            try:
                fmu.terminate()
            except Exception as exc:  # noqa: BLE001 -- a failed FMU may refuse; free it regardless
                self.log.debug("terminate failed: %s", exc)
            try:
                self.calls.free_instance(fmu)
                if self.model.may_unload:
                    fmu.freeLibrary()
            except Exception as exc:  # noqa: BLE001
                self.log.debug("freeInstance failed: %s", exc)
        self.fmu = None
        self._state = "none"

    def metadata(self) -> dict:
        return super().metadata() | {
            "interface": "model-exchange",
            "solver": self.solver_name,
            "tolerance": self.tolerance if self.solver_name == "cvode" else None,
            "solver_step": self.solver_step,
        }
