"""What differs between FMI 2 and FMI 3 for cosim's adapters, in one small object per version.

An adapter asks its :class:`FmiCalls` (``Fmi2Calls`` or ``Fmi3Calls``, from :func:`calls_for`)
instead of branching on the version: the FMI type table (C type, numpy dtype, the suffix of the
getter and setter), the raw function names, the argument tuples of the batched get/set calls,
how to instantiate, initialize, update discrete states, step and free an instance.

Everything here runs at build or initialization time. The per-version step objects
(:class:`Fmi2Step`, :class:`Fmi3Step`) hold the raw ``doStep`` function and its fixed
arguments, which the adapter calls itself on the hot path, and the version's way of saying
"the FMU ended the simulation".

Layer: imports only the base layer (ports), ``cosim.fmi.status`` and fmpy.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, byref
from typing import Any, ClassVar

import numpy as np
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave, fmi3Boolean, fmi3Float64

from cosim.fmi import calllog
from cosim.fmi.status import DISCARD, FmuLog, fmi2_callbacks
from cosim.ports import Port, coerce_value

#: FMI type -> (ctypes type, numpy dtype, suffix of its getter / setter); String and Binary
#: move Python objects (dtype ``object``)
TypeTable = dict[str, tuple[Any, Any, str]]

FMI2_TYPES: TypeTable = {
    "Real": (ctypes.c_double, np.float64, "Real"),
    "Integer": (ctypes.c_int, np.int32, "Integer"),
    "Enumeration": (ctypes.c_int, np.int32, "Integer"),
    "Boolean": (ctypes.c_int, np.int32, "Boolean"),
    "String": (ctypes.c_char_p, object, "String"),
}
FMI3_TYPES: TypeTable = {
    "Float64": (ctypes.c_double, np.float64, "Float64"),
    "Float32": (ctypes.c_float, np.float32, "Float32"),
    "Int8": (ctypes.c_int8, np.int8, "Int8"),
    "UInt8": (ctypes.c_uint8, np.uint8, "UInt8"),
    "Int16": (ctypes.c_int16, np.int16, "Int16"),
    "UInt16": (ctypes.c_uint16, np.uint16, "UInt16"),
    "Int32": (ctypes.c_int32, np.int32, "Int32"),
    "UInt32": (ctypes.c_uint32, np.uint32, "UInt32"),
    "Int64": (ctypes.c_int64, np.int64, "Int64"),
    "UInt64": (ctypes.c_uint64, np.uint64, "UInt64"),
    "Enumeration": (ctypes.c_int64, np.int64, "Int64"),
    "Boolean": (ctypes.c_bool, np.bool_, "Boolean"),
    "String": (ctypes.c_char_p, object, "String"),
    "Binary": (POINTER(ctypes.c_uint8), object, "Binary"),
}


class FmiCalls:
    """The calls of one FMI version (stateless: one shared instance per version)."""

    version: ClassVar[str]
    prefix: ClassVar[str]  # of the raw C functions: fmi2 / fmi3
    fmi3: ClassVar[bool]
    types: ClassVar[TypeTable]
    #: the C boolean of output flags (completedIntegratorStep, doStep)
    flag_type: ClassVar[Any]
    #: the raw function returning the state derivatives (Model Exchange)
    derivatives: ClassVar[str]

    # -- variables ----------------------------------------------------------------------
    def function_name(self, kind: str, fmi_type: str) -> str:
        """``fmi2GetReal``, ``fmi3SetInt64``, ... (``kind``: Get or Set)."""
        return f"{self.prefix}{kind}{self.types[fmi_type][2]}"

    def array_args(self, instance, vr, nvr: int, values, n: int) -> tuple:
        """Arguments of a batched get/set of ``nvr`` variables holding ``n`` elements."""
        raise NotImplementedError

    def setter(self, fmu, fmi_type: str):
        """fmpy's high-level setter of ``fmi_type`` (``setReal``, ``setFloat64``, ...)."""
        return getattr(fmu, "set" + self.types[fmi_type][2])

    def set_port(self, fmu, port: Port, values: list, guard) -> None:
        """Set every variable of a port (typed values, one per element), each call through
        ``guard(call name, fn, *args)``; not on the hot path."""
        setter, k = self.setter(fmu, port.fmi_type), 0
        for ref, size in zip(port.refs, port.sizes()):
            guard(f"set {port.name}", setter, [ref], list(values[k : k + size]))
            k += size

    def set_variable(self, fmu, var, value, guard) -> None:
        """Set one model variable (scalar, or every element of an FMI 3 array)."""
        values = value if isinstance(value, (list, tuple)) else [value]
        values = [coerce_value(var.type, v) for v in values]
        guard(f"set {var.name}", self.setter(fmu, var.type), [var.valueReference], values)

    # -- life cycle -----------------------------------------------------------------------
    def slave(self, **kwargs) -> Any:
        """fmpy's co-simulation instance wrapper (not instantiated yet)."""
        raise NotImplementedError

    def model(self, **kwargs) -> Any:
        """fmpy's Model Exchange instance wrapper (not instantiated yet)."""
        raise NotImplementedError

    def instantiate(self, fmu, log: FmuLog, logging_on: bool) -> Any:
        """Instantiate ``fmu`` (co-simulation or Model Exchange) with its messages going to
        ``log``; returns what must stay alive as long as the instance (the callbacks)."""
        raise NotImplementedError

    def setup_experiment(self, fmu, guard, tolerance: float | None, t0: float, t_stop: float) -> None:
        """FMI 2's ``setupExperiment`` (FMI 3 passes the same to ``enterInitializationMode``)."""

    def enter_initialization(self, fmu, guard, tolerance: float | None, t0: float, t_stop: float) -> None:
        raise NotImplementedError

    def update_discrete_states(self, fmu) -> tuple:
        """(needed, terminate, nominals changed, values changed, next time defined, next time)."""
        raise NotImplementedError

    def terminate_name(self) -> str:
        return f"{self.prefix}Terminate"

    def free_instance(self, fmu) -> None:
        getattr(fmu, f"{self.prefix}FreeInstance")(fmu.component)

    def step(self, functions: dict, instance) -> Fmi2Step | Fmi3Step:
        """The per-step ``doStep`` call of a co-simulation instance, arguments bound."""
        raise NotImplementedError


class Fmi2Step:
    """``fmi2DoStep(t, dt, newStep=true)``; the FMU ended the simulation when it returns
    Discard and ``fmi2GetBooleanStatus(fmi2Terminated)`` is true (FMI 2.0 sec. 4.2.3).

    The adapter makes the call itself, on the hot path: ``fn(instance, t, dt, *tail)``;
    when the status is not OK or ``flag`` is set it asks :meth:`ended` (a method call per
    step would cost more than the rest of ``do_step``).
    """

    def __init__(self, functions: dict, instance):
        self.fn, self.functions, self.instance = functions["fmi2DoStep"], functions, instance
        self.name = "fmi2DoStep"
        self.tail: tuple = (1,)
        self.flag = ctypes.c_int(0)  # never set: FMI 2 says it with the status

    def ended(self, status: int) -> bool:
        """Did the FMU end the simulation with this step?"""
        if status != DISCARD:
            return False
        value = ctypes.c_int(0)
        fn = self.functions.get("fmi2GetBooleanStatus")
        try:
            result = fn(self.instance, 3, byref(value)) if fn else 3  # fmi2Terminated
        except Exception:  # an FMU that does not implement it: no stop
            return False
        return result == 0 and bool(value.value)

    def end_time(self, default: float) -> float:
        """After :meth:`ended`: ``fmi2GetRealStatus(fmi2LastSuccessfulTime)``, else ``default``."""
        value = ctypes.c_double(default)
        fn = self.functions.get("fmi2GetRealStatus")
        try:
            if fn is None or fn(self.instance, 2, byref(value)) != 0:
                return default
        except Exception:
            return default
        return value.value


class Fmi3Step:
    """``fmi3DoStep``; the FMU ended the simulation when ``terminateSimulation`` comes back
    true with OK, Warning or Discard (FMI 3.0 sec. 4.2.1). Called as :class:`Fmi2Step`."""

    def __init__(self, functions: dict, instance):
        self.fn, self.instance = functions["fmi3DoStep"], instance
        self.name = "fmi3DoStep"
        # eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime
        self.flags = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())
        self.tail = (True, *(byref(f) for f in self.flags))
        self.flag = self.flags[1]
        self.status = 0

    def ended(self, status: int) -> bool:
        self.status = status
        return bool(self.flags[1].value) and status <= DISCARD

    def end_time(self, default: float) -> float:
        """After :meth:`ended`: ``lastSuccessfulTime`` when the step was discarded, else ``default``."""
        return self.flags[3].value if self.status == DISCARD else default


class Fmi2Calls(FmiCalls):
    version, prefix, fmi3 = "2.0", "fmi2", False
    types = FMI2_TYPES
    flag_type = ctypes.c_int
    derivatives = "fmi2GetDerivatives"

    def array_args(self, instance, vr, nvr: int, values, n: int) -> tuple:
        return (instance, vr, nvr, values)

    def slave(self, **kwargs) -> Any:
        return calllog.attach(FMU2Slave(**kwargs), kwargs.get("instanceName") or "")

    def model(self, **kwargs) -> Any:
        return calllog.attach(FMU2Model(**kwargs), kwargs.get("instanceName") or "")

    def instantiate(self, fmu, log: FmuLog, logging_on: bool) -> Any:
        callbacks = fmi2_callbacks(log)  # the process-wide logger: see cosim.fmi.status
        fmu.instantiate(False, callbacks, logging_on)
        return callbacks

    def setup_experiment(self, fmu, guard, tolerance: float | None, t0: float, t_stop: float) -> None:
        guard("setupExperiment", fmu.setupExperiment, tolerance, t0, t_stop)

    def enter_initialization(self, fmu, guard, tolerance: float | None, t0: float, t_stop: float) -> None:
        guard("enterInitializationMode", fmu.enterInitializationMode)

    def update_discrete_states(self, fmu) -> tuple:
        return fmu.newDiscreteStates()

    def step(self, functions: dict, instance) -> Fmi2Step:
        return Fmi2Step(functions, instance)


class Fmi3Calls(FmiCalls):
    version, prefix, fmi3 = "3.0", "fmi3", True
    types = FMI3_TYPES
    flag_type = fmi3Boolean
    derivatives = "fmi3GetContinuousStateDerivatives"

    def array_args(self, instance, vr, nvr: int, values, n: int) -> tuple:
        return (instance, vr, nvr, values, n)

    def slave(self, **kwargs) -> Any:
        return calllog.attach(FMU3Slave(**kwargs), kwargs.get("instanceName") or "")

    def model(self, **kwargs) -> Any:
        return calllog.attach(FMU3Model(**kwargs), kwargs.get("instanceName") or "")

    def instantiate(self, fmu, log: FmuLog, logging_on: bool) -> Any:
        logger = log.fmi3_logger()
        if isinstance(fmu, FMU3Slave):  # no event mode, no early return
            fmu.instantiate(False, logging_on, False, False, logger)
        else:
            fmu.instantiate(False, logging_on, logger)
        return logger

    def enter_initialization(self, fmu, guard, tolerance: float | None, t0: float, t_stop: float) -> None:
        guard("enterInitializationMode", fmu.enterInitializationMode, tolerance, t0, t_stop)

    def update_discrete_states(self, fmu) -> tuple:
        return fmu.updateDiscreteStates()

    def step(self, functions: dict, instance) -> Fmi3Step:
        return Fmi3Step(functions, instance)


FMI2 = Fmi2Calls()
FMI3 = Fmi3Calls()


def calls_for(fmi_version: str) -> FmiCalls:
    """The calls of an FMU's ``fmiVersion`` (2.0 or 3.0; checked when it was read)."""
    return FMI3 if fmi_version.startswith("3") else FMI2
