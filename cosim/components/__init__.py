"""Component adapters: one interface (``base.Component``) for FMUs and Python blocks, as the
master sees them: ``fmu`` (co-simulation), ``fmu_me`` (Model Exchange, with ``solvers``),
``isolated`` + ``fmu_host`` (an FMU in its own process), all three on ``fmu_base`` (one
``cosim.fmi.model.FmuModel`` and its ports), ``python`` (Python blocks), ``aliases``.

Layer: imports the base layer (errors, ports, block, checks), ``cosim.runtime`` and
``cosim.fmi``; never the scenario, the system or anything above. Which adapter a scenario's
component gets is decided by ``cosim.system.factory``.
"""

from cosim.components.base import Component

__all__ = ["Component"]
