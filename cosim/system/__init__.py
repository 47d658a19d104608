"""Building a runnable system from a merged scenario: the component ``factory``, the bus
layout, wiring and order, the event plan (``build``), unit conversion and factor/offset
(``transforms``).

Layer: imports ``cosim.scenario``, ``cosim.components`` and below.
"""

from cosim.system.build import Event, System, build_system

__all__ = ["Event", "System", "build_system"]
