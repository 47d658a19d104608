"""Fixtures of the fault tests: the Faulty C FMU, scenario writing, running the CLI as a user does.

Every subprocess runs with a timeout and is killed (with its process group) if it overruns,
so a regression can fail a test but never hang the suite or leave processes behind.
"""

from __future__ import annotations

import pytest

from cosim.testing.faults import build_fault_fmu

# the helpers (scenario writing, running the CLI, process checks) are in fault_helpers.py


@pytest.fixture(scope="session")
def faulty_fmu(fmu_dir):
    return build_fault_fmu(fmu_dir)
