"""Parameter sweeps and Monte Carlo studies over a scenario, on a local pool or a Dask cluster.

``run_sweep(path, out=None, workers=None, scheduler=None)`` expands a sweep file into runs
(variant x grid point x sample), runs the ones not yet finished, and writes ``runs.parquet``,
``runs.csv`` and ``report.html`` into the output folder. See ``docs/sweeps.md``.

Layer: above ``cosim.api`` (a sweep runs scenarios through it); only ``cosim.cli`` imports it.
"""

from cosim.sweep.run import SweepResult, run_sweep
from cosim.sweep.spec import load_sweep

__all__ = ["run_sweep", "load_sweep", "SweepResult"]
