"""cosim: a co-simulation orchestrator for FMUs and Python components.

The common job is one call::

    import cosim
    [run] = cosim.run_scenario("examples/two_masses.yaml", variant="jacobi")
    run.results["m1.x"]          # a recorded signal as a numpy array, by name

``run_scenario``, ``load_scenario`` and ``Block`` are imported on first use, so importing a
submodule (``cosim.ports``, say) stays light. The door-opening application in ``cosim.door``
is built on top of the core; the core never imports it.
"""

__version__ = "0.1.0"

_LAZY = {
    "run_scenario": ("cosim.api", "run_scenario"),
    "run_variant": ("cosim.api", "run_variant"),
    "load_scenario": ("cosim.scenario", "load_scenario"),
    "load_run": ("cosim.results", "load_run"),
    "open_system": ("cosim.interactive", "open_system"),
    "Observer": ("cosim.execution.observers", "Observer"),
    "load_results": ("cosim.results", "load_results"),
    "Results": ("cosim.results", "Results"),
    "ResultsFolder": ("cosim.results", "ResultsFolder"),
    "Block": ("cosim.block", "Block"),
    "Input": ("cosim.block", "Input"),
    "Output": ("cosim.block", "Output"),
    "Parameter": ("cosim.block", "Parameter"),
}

__all__ = list(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
