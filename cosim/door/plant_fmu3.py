"""FMI 3.0 co-simulation wrapper (pythonfmu3) of the door-and-robot plant: ``DoorRobot3.fmu``.

Same model and the same scalar port names as ``DoorRobot.fmu`` (``plant_fmu.py``): inputs
tau[1..5], tau_wheel[1..2], grasp; outputs and parameters from ``doorrobot_model.plant``; units
are declared as FMI 3 unit definitions. Built by ``cosim.door.build.build_door_fmus``.
"""
from __future__ import annotations

import operator
import pathlib
import sys

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3Variability
from pythonfmu3.variables import Boolean, Float64, Int32, String
from pythonfmu3.unit import Unit

from doorrobot_model.plant import (BOOL_OUTPUTS, INPUT_PORTS, OUTPUT_PORTS, PARAMETERS, REAL_OUTPUTS,
                                   DoorRobotPlant)

_LEVEL = {"info": Fmi3Status.ok, "warning": Fmi3Status.warning, "error": Fmi3Status.error}
_CLS = {"bool": Boolean, "int": Int32, "str": String}
# SI decomposition of the units used by the plant (exponents of kg, m, s, rad)
_UNIT_DEFS = {
    "m": dict(m=1), "rad": dict(rad=1), "s": dict(s=1), "kg": dict(kg=1), "J": dict(kg=1, m=2, s=-2),
    "N": dict(kg=1, m=1, s=-2), "N.m": dict(kg=1, m=2, s=-2), "m/s": dict(m=1, s=-1),
    "rad/s": dict(rad=1, s=-1), "1/s": dict(s=-1), "N.s/m": dict(kg=1, s=-1),
    "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1), "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1),
    "1": dict(),
}


def _dedupe_sys_path():
    """The pythonfmu C wrapper appends the resources folder to sys.path on every instantiation;
    drop the repeats so that a long-running host does not accumulate them."""
    seen = set()
    sys.path[:] = [p for p in sys.path if not (p in seen or seen.add(p))]


def _units(unit: str, n: int):
    parts = unit.split("|") if unit else [""]
    return [parts[min(i, len(parts) - 1)] for i in range(max(n, 1))]


class DoorRobot3(Fmi3Slave):
    author = "cosim"
    description = ("Differential-drive mobile manipulator (5-DOF arm) opening a latched door with a "
                   "sprung lever handle; Pinocchio rigid-body dynamics, RK4 sub-steps (FMI 3.0)")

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
        self.time = 0.0
        P = self.plant
        used = set()

        def real(name, causality, variability, desc, unit, getter, setter=None, start=None):
            kw = {}
            if unit and unit in _UNIT_DEFS:
                used.add(unit)
                kw["unit"] = unit
            elif unit:
                desc = f"[{unit}] {desc}"
            if start is not None:
                kw["start"] = start
            self.register_variable(Float64(name, causality=causality, variability=variability,
                                           description=desc, getter=getter, setter=setter, **kw))

        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for name, n, typ, unit, desc in INPUT_PORTS:
            units = _units(unit, n)
            if n == 0:
                self.register_variable(Boolean(
                    name, causality=Fmi3Causality.input, variability=Fmi3Variability.discrete,
                    start=False, description=desc,
                    getter=lambda: P.grasp, setter=lambda v: setattr(P, "grasp", bool(v))))
            else:
                for i in range(n):
                    real(f"{name}[{i + 1}]", Fmi3Causality.input, Fmi3Variability.continuous,
                         f"{desc} ({i + 1})", units[i],
                         getter=lambda a=name, i=i: getattr(P, a)[i],
                         setter=lambda v, a=name, i=i: getattr(P, a).__setitem__(i, v), start=0.0)

        for name, n, typ, unit, desc in OUTPUT_PORTS:
            units = _units(unit, n)
            names = [name] if n == 0 else [f"{name}[{i + 1}]" for i in range(n)]
            for i, vname in enumerate(names):
                if n == 0:
                    getter = (lambda a=name: getattr(self._out(), a))
                else:
                    getter = (lambda a=name, i=i: getattr(self._out(), a)[i])
                if typ == "bool":
                    self.register_variable(Boolean(
                        vname, causality=Fmi3Causality.output, variability=Fmi3Variability.discrete,
                        description=desc, getter=getter))
                else:
                    real(vname, Fmi3Causality.output, Fmi3Variability.continuous,
                         desc if n == 0 else f"{desc} ({i + 1})", units[i], getter=getter)

        for p in PARAMETERS:
            var = Fmi3Variability.tunable if p.tunable else Fmi3Variability.fixed
            getter = (lambda n=p.name: P.params[n])
            setter = (lambda v, n=p.name: P.set_param(n, v))
            if p.kind == "real":
                real(p.name, Fmi3Causality.parameter, var, p.description, p.unit, getter, setter,
                     start=p.default)
            else:
                self.register_variable(_CLS[p.kind](
                    p.name, causality=Fmi3Causality.parameter, variability=var, start=p.default,
                    description=p.description, getter=getter, setter=setter))

        self.register_units([Unit(u, **_UNIT_DEFS[u]) for u in sorted(used)])

        # fast paths for the per-step traffic (see plant_fmu.py): outputs from the plant's
        # per-step lists, array inputs written straight into the plant's input arrays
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

    def get_float64(self, vrs):
        """Every requested output from the plant's per-step list (one index per reference)."""
        key = tuple(vrs)
        pick = self._real_index_cache.get(key)
        if pick is None:
            out = self._real_out
            if not all(vr in out for vr in key):
                return super().get_float64(vrs)      # other variables among them: the registered getters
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

    def set_float64(self, vrs, values):
        """Array inputs written directly; anything else (parameters) through the setters."""
        inp = self._real_in
        P = self.plant
        for vr, value in zip(vrs, values):
            target = inp.get(vr)
            if target is None:
                super().set_float64([vr], [value])
            else:
                getattr(P, target[0])[target[1]] = value

    def _plant_log(self, msg, level="info"):
        self.log(msg, _LEVEL.get(level, Fmi3Status.ok))

    def _out(self):
        if not self.plant.initialized:
            self.plant.initialize(self._t0)
            self.plant.initialized = False
        return self.plant.refresh()

    def setup_experiment(self, start_time):
        self._t0 = float(start_time or 0.0)
        self.time = self._t0

    def exit_initialization_mode(self):
        self.plant.initialized = False
        self.plant.initialize(self._t0)

    def do_step(self, current_time, step_size):
        try:
            ok = self.plant.do_step(current_time, step_size)
        except Exception as exc:
            self.log(f"doStep failed at t={current_time}: {exc!r}", Fmi3Status.error)
            ok = False
        self.time = current_time + step_size
        return ok
