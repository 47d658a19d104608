"""A run's results: the files a run writes as it goes (``run_files``, an observer of the
master), reading them back (``store``: ``Results``, ``ResultsFolder``, ``load_run``) and the
output-folder checks (``outdir``).

Layer: imports ``cosim.execution`` and below; the report and the API build on it.
"""

from cosim.results.store import (
    Results,
    ResultsFolder,
    load_results,
    load_run,
    update_metrics,
    write_json,
    write_signals,
)

__all__ = [
    "Results",
    "ResultsFolder",
    "load_results",
    "load_run",
    "update_metrics",
    "write_json",
    "write_signals",
]
