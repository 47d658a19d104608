"""Test FMUs that were not written with cosim in mind.

They exercise the orchestrator against real, independently built binaries:

* :func:`build_msd_fmu` -- a mass-spring-damper in C (FMI 2.0 or 3.0),
  compiled with gcc at test time against the FMI headers shipped in fmpy.
  Exact for piecewise-constant input; has fault-injection parameters
  (``fail_at``, ``nan_at``, ``warn_at``) and Integer/Boolean outputs.
* :func:`build_vdp_fmu` -- a Van der Pol oscillator built with pythonfmu
  (FMI 2.0), with array-style outputs ``xs[1]``, ``xs[2]``.

Both builders cache their result in the given directory.
"""

from .cfmu import MSD_VALUE_REFERENCES, MSD_VARIABLES, build_msd_fmu, msd_exact
from .pyfmu import build_vdp_fmu

__all__ = ["build_msd_fmu", "build_vdp_fmu", "msd_exact", "MSD_VARIABLES", "MSD_VALUE_REFERENCES"]
