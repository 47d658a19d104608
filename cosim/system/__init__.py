"""Building a runnable system from a merged scenario, in stages (``build.build_system`` is the
pipeline): the component ``factory``; ``connections`` resolved from the scenario's text; the
bus ``layout``; the ``wiring`` (bindings and gathers); ``records`` selection; the ``events``
plan (typed actions the master applies); the dependency ``order``; ``transforms`` (unit
conversion and factor/offset).

Layer: imports ``cosim.scenario``, ``cosim.components`` and below.
"""

from cosim.system.build import System, build_system
from cosim.system.events import Event, SetValue, WriteInput

__all__ = ["Event", "SetValue", "System", "WriteInput", "build_system"]
