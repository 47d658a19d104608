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
