"""Component adapters: one interface for FMUs and Python blocks, as the master sees them.

``build_component`` (in ``factory``) also dispatches ``isolation: process`` to
``isolated.IsolatedFmu``. Imported lazily, so the isolated-FMU host process
(``fmu_host``) loads only the FMU adapter, not the scenario schema.
"""

from .base import Component

__all__ = ["Component", "build_component"]


def __getattr__(name):
    if name == "build_component":
        from .factory import build_component

        return build_component
    raise AttributeError(f"module 'cosim.components' has no attribute {name!r}")
