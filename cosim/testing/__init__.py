"""Test FMUs that were not written with cosim in mind.

They exercise the orchestrator against real, independently built binaries:

* :func:`build_msd_fmu` -- a mass-spring-damper in C (FMI 2.0 or 3.0),
  compiled with gcc at test time against the FMI headers shipped in fmpy.
  Exact for piecewise-constant input; has fault-injection parameters
  (``fail_at``, ``nan_at``, ``warn_at``) and Integer/Boolean outputs.
* :func:`build_vdp_fmu` -- a Van der Pol oscillator built with pythonfmu
  (FMI 2.0), with array-style outputs ``xs[1]``, ``xs[2]``.

Both builders cache their result in the given directory. :func:`build_example_fmus` is the
``examples`` builder of ``cosim build-fmus`` (the mass-spring-damper in both FMI versions, used
by ``examples/``).
"""

from __future__ import annotations

from pathlib import Path

from ..builders import produces
from .cfmu import MSD_VALUE_REFERENCES, MSD_VARIABLES, build_msd_fmu, msd_exact
from .pyfmu import build_vdp_fmu

__all__ = [
    "build_msd_fmu",
    "build_vdp_fmu",
    "build_example_fmus",
    "msd_exact",
    "MSD_VARIABLES",
    "MSD_VALUE_REFERENCES",
]


@produces("MassSpringDamper.fmu", "MassSpringDamper3.fmu")
def build_example_fmus(out_dir: str | Path = "fmus", force: bool = False) -> list[Path]:
    """``MassSpringDamper.fmu`` (FMI 2.0) and ``MassSpringDamper3.fmu`` (FMI 3.0) into out_dir."""
    out = Path(out_dir)
    if force:
        for name in ("MassSpringDamper.fmu", "MassSpringDamper3.fmu"):
            (out / name).unlink(missing_ok=True)
    return [build_msd_fmu(2, out), build_msd_fmu(3, out)]
