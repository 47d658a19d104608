"""One FMI status table for every FMU adapter (cosim.fmi.status): what a status logs and what
a call returning it does. Discard is an error (the call was not carried out; cosim cannot
redo a step), Warning the only non-OK status after which the run goes on."""

import logging

import pytest

from cosim.errors import ComponentError
from cosim.fmi.status import FmuLog, log_level, status_name


@pytest.mark.parametrize(
    "status,level",
    [(0, logging.INFO), (1, logging.WARNING), (2, logging.ERROR), (3, logging.ERROR), (4, logging.ERROR)],
)
def test_log_level_of_fmu_messages(status, level):
    assert log_level(status) == level


def test_status_names():
    assert [status_name(s) for s in range(6)] == ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
    assert status_name(9) == "illegal status 9"


def test_a_call_returning_warning_goes_on_discard_stops(caplog):
    log = FmuLog("m", "component 'm' (m.fmu)")
    with caplog.at_level(logging.INFO, logger="cosim.fmu.m"):
        log.message(2, b"logStatusDiscard", b"step size too large")
    assert [r.levelno for r in caplog.records] == [logging.ERROR]
    assert log.returned(0, "fmi2DoStep", 0.5) is None
    error = log.returned(2, "fmi2DoStep", 0.5)
    assert isinstance(error, ComponentError)
    assert "fmi2DoStep returned Discard at t=0.5: step size too large" in str(error)
    assert log.returned(1, "fmi2SetReal", 0.5) is None  # logged, and the message consumed
    assert log.last_message == ""
