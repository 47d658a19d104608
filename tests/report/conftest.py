"""Fixtures for the report tests: synthetic results folders, written once per session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from _synthetic import write_results  # noqa: E402


@pytest.fixture(scope="session")
def full_results(tmp_path_factory) -> Path:
    """Two completed variants, 40 s at 1 ms, 60 columns: the size target's case."""
    return write_results(tmp_path_factory.mktemp("full") / "door")


@pytest.fixture(scope="session")
def failed_results(tmp_path_factory) -> Path:
    """Two completed variants and one that fails at 31.2 s, 40 s at 1 ms."""
    return write_results(tmp_path_factory.mktemp("failed") / "door", failed=True)


@pytest.fixture(scope="session")
def small_results(tmp_path_factory) -> Path:
    """Two variants, 40 s at 20 ms, default plots (no report.plots), for quick checks."""
    return write_results(tmp_path_factory.mktemp("small") / "door", step=0.02, plots=[])
