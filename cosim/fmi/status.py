"""FMI status codes and the log of an FMU instance, shared by every FMU adapter.

One table says what each status means to cosim (FMI 2.0 sec. 2.1.3, FMI 3.0 sec. 2.2.3):

========  =====================  ==============================================
status    log level (FMU log)    a call that returns it
========  =====================  ==============================================
OK        INFO                   goes on
Warning   WARNING                is logged, and the run goes on
Discard   ERROR                  stops the run (see below)
Error     ERROR                  stops the run
Fatal     ERROR                  stops the run; the instance is not called again
Pending   ERROR                  stops the run (cosim never asks for async steps)
========  =====================  ==============================================

**Discard is an error here, not a warning.** Warning is the one status after which "the
computation can continue" (FMI 2.0 sec. 2.1.3). Discard means the call was not carried out:
a co-simulation ``doStep`` computed only part of the step, a Model Exchange evaluation is
outside the model's domain. The standard leaves the importer two ways on: redo the step with
a smaller size from a saved FMU state, or end the simulation. cosim saves no FMU state, so a
Discard ends the run -- as a failure, or, when the FMU says it ended the simulation itself
(FMI 2 ``fmi2Terminated``, FMI 3 ``terminateSimulation``), as completed early. The messages
an FMU logs with status Discard explain exactly that call, so they are logged at ERROR level
like the failure they go with (the co-simulation adapter used to log them as warnings, the
Model Exchange one as errors).

FMI 2 logging goes through fmpy's C logger proxy (it formats the varargs), which keeps ONE
logger for the whole process: the last one registered. Every FMI 2 instance therefore
registers the same module-level dispatcher (:func:`fmi2_callbacks`), which lives as long as
the process and routes each message by its ``componentEnvironment``; a message for an
instance that is gone goes to the ``cosim.fmu`` logger.

Layer: imports only the base layer (errors) and fmpy.
"""

from __future__ import annotations

import itertools
import logging
import weakref
from ctypes import byref
from typing import Any

from fmpy import calloc, free
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from cosim.errors import ComponentError

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def status_name(status: int) -> str:
    """``Discard`` for 2, ``illegal status 9`` for a number FMI does not define."""
    return STATUS[status] if 0 <= status < len(STATUS) else f"illegal status {status}"


def log_tag(status: int) -> str:
    """The ``[...]`` tag of a logged FMU message: the status name, or the bare number."""
    return STATUS[status] if 0 <= status < len(STATUS) else str(status)


def log_level(status: int) -> int:
    """The Python log level of a message the FMU logged with ``status`` (see the table above)."""
    if status == OK:
        return logging.INFO
    return logging.WARNING if status == WARNING else logging.ERROR


class FmuLog:
    """The log of one FMU instance: its messages (with the last non-OK one kept for errors),
    and the errors its calls turn into.

    ``where`` names the component in errors (``component 'm' (model.fmu)``). While
    ``keep`` is a list (during instantiation) every message is also appended to it, so that
    a failed instantiation can quote what the FMU said.
    """

    def __init__(self, name: str, where: str):
        self.log = logging.getLogger(f"cosim.fmu.{name}")
        self.where = where
        self.last_message = ""
        self.keep: list[str] | None = None

    def message(self, status: int, category: bytes | None, message: bytes | None) -> None:
        """The FMU's logger callback (FMI 2 through the dispatcher, FMI 3 directly)."""
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        if status >= WARNING:
            self.last_message = text
        tag = log_tag(status)
        if self.keep is not None:
            self.keep.append(f"[{tag}] {text}")
        self.log.log(log_level(status), "[%s] %s%s", tag, f"{cat}: " if cat else "", text)

    def fmi3_logger(self):
        """The ``logMessage`` callback of an FMI 3 instance (fmpy wraps it in a C function)."""
        return lambda env, status, category, message: self.message(status, category, message)

    def detail(self) -> str:
        """``': <the FMU's last message>'``, or '' when it logged nothing worth quoting."""
        return f": {self.last_message}" if self.last_message else ""

    def error(self, text: str, t: float) -> ComponentError:
        """A ComponentError ``<text> at t=<t>: <last message>`` naming the component."""
        return ComponentError(f"{text} at t={t:g}{self.detail()}", where=self.where, time=t)

    def returned(self, status: int, call: str, t: float) -> ComponentError | None:
        """What a call's ``status`` means: None for OK and after a Warning (logged, the
        message consumed), else the error that stops the run (Discard included: see the module)."""
        if status == OK:
            return None
        if status == WARNING:
            self.log.warning("%s returned Warning at t=%g%s", call, t, self.detail())
            self.last_message = ""
            return None
        return self.error(f"{call} returned {status_name(status)}", t)

    def failed(self, call: str, exc: Exception, t: float) -> ComponentError:
        """An fmpy high-level call raised (fmpy raises on status Error or worse)."""
        return ComponentError(f"{call} failed at t={t:g}: {exc}{self.detail()}", where=self.where, time=t)


# -- the process-wide FMI 2 logger ----------------------------------------------------------
_LOG_TARGETS: dict[int, weakref.ref] = {}
_ENV_IDS = itertools.count(1)


def _dispatch_log(env, instance, status, category, message) -> None:
    ref = _LOG_TARGETS.get(env or 0)
    target = ref() if ref is not None else None
    if target is not None:
        target.message(status, category, message)
        return
    text = message.decode("utf-8", "replace") if message else ""
    logging.getLogger("cosim.fmu").log(log_level(status), "%s", text)


_DISPATCH_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_log)


def fmi2_callbacks(log: FmuLog) -> Any:
    """FMI 2 callbacks whose logger is the process-wide dispatcher; ``componentEnvironment``
    says which instance's log a message belongs to. Keep the result alive with the instance."""
    from fmpy.logging import addLoggerProxy  # fmpy's C proxy, loaded with its library

    env = next(_ENV_IDS)
    _LOG_TARGETS[env] = weakref.ref(log)
    cb = fmi2CallbackFunctions()
    cb.logger = _DISPATCH_LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = env
    addLoggerProxy(byref(cb))
    return cb
