"""FMI 2.0 co-simulation wrapper (pythonfmu) of the door-and-robot plant: ``DoorRobot.fmu``.

Built by ``cosim.door.build.build_door_fmus``, which stages this script next to a package
``doorrobot_model`` (copies of ``plant.py``, ``robot.py``, ``fmu_common.py``, ``urdf/``) that
travels in the FMU's resources. At run time the FMU needs a host Python with numpy, scipy and
pinocchio (``pin``); pythonfmu itself is embedded by the build.

Ports: inputs tau[1..5], tau_wheel[1..2], grasp; outputs and parameters as listed in
``doorrobot_model.plant.OUTPUT_PORTS`` / ``PARAMETERS`` (units in each description). All that
does not depend on the FMI version is in ``doorrobot_model.fmu_common``.
"""

from __future__ import annotations

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from doorrobot_model.fmu_common import PlantSlaveMixin

_CLS = {"real": Real, "bool": Boolean, "int": Integer, "str": String}


class DoorRobot(PlantSlaveMixin, Fmi2Slave):
    author = "cosim"
    description = (
        "Differential-drive mobile manipulator (5-DOF arm) opening a latched door with a "
        "sprung lever handle; Pinocchio rigid-body dynamics, RK4 sub-steps"
    )
    _STATUS = Fmi2Status

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_plant()
        for v in self.plant_variables():
            # FMI 2 (pythonfmu 0.7) has no units of its own: "[unit] " leads the description
            # (build.py turns it into unit attributes and definitions)
            kw = {} if v.start is None else {"start": v.start}
            self.register_variable(
                _CLS[v.kind](
                    v.name,
                    causality=Fmi2Causality[v.causality],
                    variability=Fmi2Variability[v.variability],
                    description=f"[{v.unit}] {v.description}" if v.unit else v.description,
                    getter=v.getter,
                    setter=v.setter,
                    **kw,
                )
            )
        self._init_fast_paths()

    def get_real(self, vrs):
        return self._get_reals(vrs, super().get_real)

    def set_real(self, vrs, values):
        self._set_reals(vrs, values, super().set_real)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._t0 = float(start_time or 0.0)
