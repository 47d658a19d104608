"""FMI 2.0 co-simulation wrapper (pythonfmu) of the door-and-robot plant: ``DoorRobot.fmu``.

Built by ``cosim.door.build.build_door_fmus``, which stages this script next to a package
``doorrobot_model`` (copies of ``plant.py``, ``robot.py``, ``urdf/``) that travels in the FMU's
resources. At run time the FMU needs a host Python with numpy, scipy and pinocchio (``pin``);
pythonfmu itself is embedded by the build.

Ports: inputs tau[1..5], tau_wheel[1..2], grasp; outputs and parameters as listed in
``doorrobot_model.plant.OUTPUT_PORTS`` / ``PARAMETERS`` (units in each description).
"""
from __future__ import annotations

import operator
import pathlib
import sys

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from doorrobot_model.plant import (BOOL_OUTPUTS, INPUT_PORTS, OUTPUT_PORTS, PARAMETERS, REAL_OUTPUTS,
                                   DoorRobotPlant)

_LEVEL = {"info": Fmi2Status.ok, "warning": Fmi2Status.warning, "error": Fmi2Status.error}
_CLS = {"real": Real, "bool": Boolean, "int": Integer, "str": String}


def _dedupe_sys_path():
    """The pythonfmu C wrapper appends the resources folder to sys.path on every instantiation;
    drop the repeats so that a long-running host does not accumulate them."""
    seen = set()
    sys.path[:] = [p for p in sys.path if not (p in seen or seen.add(p))]


def _units(unit: str, n: int):
    parts = unit.split("|") if unit else [""]
    return [parts[min(i, len(parts) - 1)] for i in range(max(n, 1))]


class DoorRobot(Fmi2Slave):
    author = "cosim"
    description = ("Differential-drive mobile manipulator (5-DOF arm) opening a latched door with a "
                   "sprung lever handle; Pinocchio rigid-body dynamics, RK4 sub-steps")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _dedupe_sys_path()
        urdf_dir = None
        if self.resources:
            cand = pathlib.Path(self.resources) / "doorrobot_model" / "urdf"
            if cand.is_dir():
                urdf_dir = cand
        self.plant = DoorRobotPlant(urdf_dir=urdf_dir, log=self._plant_log)
        self._t0 = 0.0
        P = self.plant

        for name, n, typ, unit, desc in INPUT_PORTS:
            units = _units(unit, n)
            if n == 0:
                self.register_variable(Boolean(
                    name, causality=Fmi2Causality.input, variability=Fmi2Variability.discrete,
                    start=False, description=desc,
                    getter=lambda: P.grasp, setter=lambda v: setattr(P, "grasp", bool(v))))
            else:
                for i in range(n):
                    self.register_variable(Real(
                        f"{name}[{i + 1}]", causality=Fmi2Causality.input,
                        variability=Fmi2Variability.continuous, start=0.0,
                        description=f"[{units[i]}] {desc} ({i + 1})",
                        getter=lambda a=name, i=i: getattr(P, a)[i],
                        setter=lambda v, a=name, i=i: getattr(P, a).__setitem__(i, v)))

        for name, n, typ, unit, desc in OUTPUT_PORTS:
            units = _units(unit, n)
            cls = _CLS[typ]
            var = Fmi2Variability.discrete if typ == "bool" else Fmi2Variability.continuous
            if n == 0:
                self.register_variable(cls(
                    name, causality=Fmi2Causality.output, variability=var,
                    description=f"[{units[0]}] {desc}" if units[0] else desc,
                    getter=lambda a=name: getattr(self._out(), a)))
            else:
                for i in range(n):
                    self.register_variable(cls(
                        f"{name}[{i + 1}]", causality=Fmi2Causality.output, variability=var,
                        description=f"[{units[i]}] {desc} ({i + 1})",
                        getter=lambda a=name, i=i: getattr(self._out(), a)[i]))

        for p in PARAMETERS:
            cls = _CLS[p.kind]
            var = Fmi2Variability.tunable if p.tunable else Fmi2Variability.fixed
            desc = f"[{p.unit}] {p.description}" if p.unit else p.description
            self.register_variable(cls(
                p.name, causality=Fmi2Causality.parameter, variability=var, start=p.default,
                description=desc,
                getter=lambda n=p.name: P.params[n],
                setter=lambda v, n=p.name: P.set_param(n, v)))

        # fast paths for the per-step traffic: outputs are served from the lists the plant builds
        # once per step (plant.output_values()), array inputs are written straight into the
        # plant's input arrays; everything else goes through the registered getters/setters
        by_name = {v.name: vr for vr, v in self.vars.items()}
        self._real_out = {by_name[n]: k for k, n in enumerate(REAL_OUTPUTS)}
        self._bool_out = {by_name[n]: k for k, n in enumerate(BOOL_OUTPUTS)}
        self._real_in = {by_name[f"{name}[{i + 1}]"]: (name, i)
                         for name, n, typ, _, _ in INPUT_PORTS if typ == "real" for i in range(n)}
        self._real_index_cache = {}

    def _values(self):
        if not self.plant.initialized:   # outputs asked for during initialisation
            self._out()
        return self.plant.output_values()

    def get_real(self, vrs):
        """Every requested output from the plant's per-step list (one index per reference)."""
        key = tuple(vrs)
        pick = self._real_index_cache.get(key)
        if pick is None:
            out = self._real_out
            if not all(vr in out for vr in key):
                return super().get_real(vrs)      # other variables among them: the registered getters
            idx = [out[vr] for vr in key]
            if idx == list(range(len(self._real_out))):
                pick = list.copy                        # all outputs in declaration order
            elif len(idx) < 2:
                pick = (lambda vals, idx=idx: [vals[k] for k in idx])
            else:
                getter = operator.itemgetter(*idx)
                pick = (lambda vals: list(getter(vals)))
            if len(self._real_index_cache) > 256:
                self._real_index_cache.clear()
            self._real_index_cache[key] = pick
        return pick(self._values()[0])

    def get_boolean(self, vrs):
        out = self._bool_out
        if not all(vr in out for vr in vrs):
            return super().get_boolean(vrs)
        vals = self._values()[1]
        return [vals[out[vr]] for vr in vrs]

    def set_real(self, vrs, values):
        """Array inputs written directly; anything else (parameters) through the setters."""
        inp = self._real_in
        P = self.plant
        for vr, value in zip(vrs, values):
            target = inp.get(vr)
            if target is None:
                super().set_real([vr], [value])
            else:
                getattr(P, target[0])[target[1]] = value

    # --------------------------------------------------------------- helpers
    def _plant_log(self, msg, level="info"):
        self.log(msg, _LEVEL.get(level, Fmi2Status.ok))

    def _out(self):
        if not self.plant.initialized:   # outputs asked for during initialisation
            self.plant.initialize(self._t0)
            self.plant.initialized = False
        return self.plant.refresh()

    # ------------------------------------------------------------ FMI calls
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time or 0.0)

    def exit_initialization_mode(self):
        self.plant.initialized = False
        self.plant.initialize(self._t0)

    def do_step(self, current_time, step_size):
        try:
            return self.plant.do_step(current_time, step_size)
        except Exception as exc:  # report through the FMU logger, not a crash
            self.log(f"doStep failed at t={current_time}: {exc!r}", Fmi2Status.error)
            return False
