"""Shared pytest fixtures.

The test FMUs are built once per session into a temporary directory, so the
suite needs only gcc and the pip packages, and never reuses stale binaries.
"""

import pytest

from cosim.testing import build_msd_fmu, build_vdp_fmu


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Session-wide build directory for the test FMUs."""
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def msd2_fmu(fmu_dir):
    """Path to MassSpringDamper.fmu (C, FMI 2.0 Co-Simulation)."""
    return build_msd_fmu(2, fmu_dir)


@pytest.fixture(scope="session")
def msd3_fmu(fmu_dir):
    """Path to MassSpringDamper3.fmu (C, FMI 3.0 Co-Simulation)."""
    return build_msd_fmu(3, fmu_dir)


@pytest.fixture(scope="session")
def vdp_fmu(fmu_dir):
    """Path to VanDerPol.fmu (pythonfmu, FMI 2.0 Co-Simulation)."""
    return build_vdp_fmu(fmu_dir)


@pytest.fixture(autouse=True)
def _no_embedded_python_left_behind():
    """A pythonfmu FMU loaded in this process by another importer (fmpy, libcosim) puts its
    resources folder on sys.path and imports its model and its own pythonfmu copy from it;
    cosim's own FMU component forgets them when it frees the FMU, the other importers do not.
    Forget them after each test, so that a later test's ``import pythonfmu`` gets the real one."""
    import sys

    from cosim.components.embedded_python import forget_imports_from

    before = set(sys.path)
    yield
    for entry in [p for p in sys.path if p and p not in before]:
        forget_imports_from(entry)


# -- process exit -------------------------------------------------------------------------
# Still needed after isolation (issue #12): cosim runs now host pythonfmu FMUs in separate
# processes by default, but the door tests load the pythonfmu plant into *this* process
# directly (fmpy's FMU2Slave, libcosim) and tests with `isolation: none` do too.
# pythonfmu FMUs run Python inside native libraries that fmpy / libcosim load and unload in
# this process; tearing the interpreter down afterwards has been seen (about once in 20 full
# runs, never reproduced on demand) to abort with "corrupted double-linked list" *after* every
# test passed and pytest had printed its summary. The same workaround as the CLI's: once the
# session is reported, end the process with pytest's own exit status, skipping finalization.
# Test outcomes are unaffected: a crash during a test still fails it.
_exit_status = None


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


def pytest_unconfigure(config):
    import os
    import sys

    if _exit_status is not None and not hasattr(config, "workerinput"):
        sys.stdout.flush()
        sys.stderr.flush()
        from cosim.fmi import cache as fmu_cache

        fmu_cache.cleanup()  # os._exit skips atexit
        os._exit(_exit_status)
