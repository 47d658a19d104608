"""Parameter sweeps and Monte Carlo studies over a scenario, on a local pool or a Dask cluster.

``run_sweep(path, out=None, workers=None, scheduler=None)`` expands a sweep file into runs
(variant x grid point x sample), runs the ones not yet finished, and writes ``runs.parquet``,
``runs.csv`` and ``report.html`` into the output folder. See ``SWEEP.md``.
"""

__all__ = ["run_sweep", "load_sweep", "SweepResult"]


def __getattr__(name):  # lazy: worker processes import cosim.sweep.worker only
    if name in ("run_sweep", "SweepResult"):
        from . import run

        return getattr(run, name)
    if name == "load_sweep":
        from .spec import load_sweep

        return load_sweep
    raise AttributeError(name)
