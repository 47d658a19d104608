"""cosim: a co-simulation orchestrator for FMUs and Python components."""

__version__ = "0.1.0"
