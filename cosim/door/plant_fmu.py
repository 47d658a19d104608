"""FMI 2.0 co-simulation wrapper (pythonfmu) of the door-and-robot plant: ``DoorRobot.fmu``.

Built by ``cosim.door.build.build_door_fmus``, which stages this script next to a package
``doorrobot_model`` (copies of ``plant.py``, ``robot.py``, ``urdf/``) that travels in the FMU's
resources. At run time the FMU needs a host Python with numpy, scipy and pinocchio (``pin``);
pythonfmu itself is embedded by the build.

Ports: inputs tau[1..5], tau_wheel[1..2], grasp; outputs and parameters as listed in
``doorrobot_model.plant.OUTPUT_PORTS`` / ``PARAMETERS`` (units in each description).
"""
from __future__ import annotations

import pathlib
import sys

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from doorrobot_model.plant import (INPUT_PORTS, OUTPUT_PORTS, PARAMETERS, DoorRobotPlant)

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

        self._real_getters = {vr: v.getter for vr, v in self.vars.items() if isinstance(v, Real)}

    def get_real(self, vrs):
        """Fast path of pythonfmu's get_real (one dict lookup per reference, outputs refreshed once)."""
        g = self._real_getters
        try:
            if self.plant.initialized:
                self.plant.refresh()
            return [float(g[vr]()) for vr in vrs]
        except KeyError:
            return super().get_real(vrs)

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
