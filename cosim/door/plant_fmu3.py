"""FMI 3.0 co-simulation wrapper (pythonfmu3) of the door-and-robot plant: ``DoorRobot3.fmu``.

Same model and the same scalar port names as ``DoorRobot.fmu`` (``plant_fmu.py``): inputs
tau[1..5], tau_wheel[1..2], grasp; outputs and parameters from ``doorrobot_model.plant``; units
are declared as FMI 3 unit definitions. All that does not depend on the FMI version is in
``doorrobot_model.fmu_common``. Built by ``cosim.door.build.build_door_fmus``.
"""

from __future__ import annotations

from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Status, Fmi3Variability
from pythonfmu3.variables import Boolean, Float64, Int32, String
from pythonfmu3.unit import Unit

from doorrobot_model.fmu_common import UNIT_DEFS, PlantSlaveMixin

_CLS = {"real": Float64, "bool": Boolean, "int": Int32, "str": String}


class DoorRobot3(PlantSlaveMixin, Fmi3Slave):
    author = "cosim"
    description = (
        "Differential-drive mobile manipulator (5-DOF arm) opening a latched door with a "
        "sprung lever handle; Pinocchio rigid-body dynamics, RK4 sub-steps (FMI 3.0)"
    )
    _STATUS = Fmi3Status

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_plant()
        self.time = 0.0
        self.register_variable(
            Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous)
        )
        used = set()
        for v in self.plant_variables():
            kw = {} if v.start is None else {"start": v.start}
            desc = v.description
            if v.kind == "real":
                # a known unit becomes a unit attribute (and definition); any other leads the
                # description, as in FMI 2
                if v.unit in UNIT_DEFS:
                    used.add(v.unit)
                    kw["unit"] = v.unit
                elif v.unit:
                    desc = f"[{v.unit}] {desc}"
            self.register_variable(
                _CLS[v.kind](
                    v.name,
                    causality=Fmi3Causality[v.causality],
                    variability=Fmi3Variability[v.variability],
                    description=desc,
                    getter=v.getter,
                    setter=v.setter,
                    **kw,
                )
            )
        self.register_units([Unit(u, **UNIT_DEFS[u]) for u in sorted(used)])
        self._init_fast_paths()

    def get_float64(self, vrs):
        return self._get_reals(vrs, super().get_float64)

    def set_float64(self, vrs, values):
        self._set_reals(vrs, values, super().set_float64)

    def setup_experiment(self, start_time):
        self._t0 = float(start_time or 0.0)
        self.time = self._t0

    def do_step(self, current_time, step_size):
        ok = super().do_step(current_time, step_size)  # errors are logged, not raised
        self.time = current_time + step_size
        return ok
