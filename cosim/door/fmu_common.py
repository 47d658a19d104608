"""What the FMI 2.0 (``plant_fmu.py``) and FMI 3.0 (``plant_fmu3.py``) wrappers of the plant share.

Copied with ``plant.py`` into the package ``doorrobot_model`` inside each FMU's resources (see
``cosim.door.build``), so it imports nothing but its sibling ``plant`` (relative import) and the
standard library. ``PlantSlaveMixin`` holds everything that does not depend on the FMI version:
the plant instance, the list of scalar variables, the fast paths of the per-step traffic, logging,
initialisation and the step. Each wrapper keeps only its variable classes, units and the names of
its FMI entry points.
"""

from __future__ import annotations

import operator
import pathlib
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

from .plant import BOOL_OUTPUTS, INPUT_PORTS, OUTPUT_PORTS, PARAMETERS, REAL_OUTPUTS, DoorRobotPlant
from .units import UNIT_DEFS  # noqa: F401  (the wrappers and build.py read it from here)


def _dedupe_sys_path():
    """The pythonfmu C wrapper appends the resources folder to sys.path on every instantiation;
    drop the repeats so that a long-running host does not accumulate them."""
    sys.path[:] = list(dict.fromkeys(sys.path))  # the first of each, in order


def _units(unit: str, n: int):
    """Per-element units of a port: ``"m|m|rad"`` lists them, a single unit holds for all."""
    parts = unit.split("|") if unit else [""]
    return [parts[min(i, len(parts) - 1)] for i in range(max(n, 1))]


class PlantVariable(NamedTuple):
    """One scalar FMU variable, FMI-neutral: causality and variability are the enum member names
    (the same in FMI 2 and 3), ``kind`` a key of the wrapper's variable classes."""

    name: str
    causality: str  # "input" | "output" | "parameter"
    variability: str  # "continuous" | "discrete" | "fixed" | "tunable"
    kind: str  # "real" | "bool" | "int" | "str"
    unit: str
    description: str  # without the unit
    start: Any | None  # None: no start value
    getter: Callable
    setter: Callable | None


if TYPE_CHECKING:

    class _Slave:
        """What the mixin uses of the slave class it is combined with (pythonfmu's ``Fmi2Slave``,
        pythonfmu3's ``Fmi3Slave``); for the type checker only: at run time the mixin's base is
        ``object``, the slave class comes after it in the wrapper's bases."""

        resources: str | None  # the FMU's resources folder
        vars: dict[int, Any]  # value reference -> registered variable

        def log(self, msg: str, status: Any = ..., category: str | None = None, debug: Any = ...) -> None: ...

        def get_boolean(self, vrs: list[int]) -> list[bool]: ...

else:
    _Slave = object


class PlantSlaveMixin(_Slave):
    """The FMI-independent part of both wrappers; put it before ``Fmi2Slave`` / ``Fmi3Slave`` in
    the bases so that its ``get_boolean`` and the ``super()`` fallbacks reach the slave class.

    ``_STATUS`` (the FMI status enum, set by each wrapper) gives the log levels. In ``__init__`` a
    wrapper calls ``_init_plant()``, registers ``plant_variables()`` in order, then
    ``_init_fast_paths()``."""

    _STATUS: Any = None  # Fmi2Status / Fmi3Status, set by the wrapper

    def _init_plant(self):
        _dedupe_sys_path()
        urdf_dir = None
        if self.resources:
            cand = pathlib.Path(self.resources) / "doorrobot_model" / "urdf"
            if cand.is_dir():  # the URDFs that travel with the FMU (else the plant's default)
                urdf_dir = cand
        self.plant = DoorRobotPlant(urdf_dir=urdf_dir, log=self._plant_log)
        self._t0 = 0.0

    def plant_variables(self):
        """Inputs, outputs, parameters in declaration order (the order fixes the value
        references); array ports become ``name[1..n]`` with the element number in the description."""
        P = self.plant
        for name, n, typ, unit, desc in INPUT_PORTS:
            units = _units(unit, n)
            if n == 0:
                yield PlantVariable(
                    name,
                    "input",
                    "discrete",
                    typ,
                    unit,
                    desc,
                    False,
                    lambda a=name: getattr(P, a),
                    lambda v, a=name: setattr(P, a, bool(v)),
                )
            else:
                for i in range(n):
                    yield PlantVariable(
                        f"{name}[{i + 1}]",
                        "input",
                        "continuous",
                        typ,
                        units[i],
                        f"{desc} ({i + 1})",
                        0.0,
                        lambda a=name, i=i: getattr(P, a)[i],
                        lambda v, a=name, i=i: getattr(P, a).__setitem__(i, v),
                    )
        for name, n, typ, unit, desc in OUTPUT_PORTS:
            units = _units(unit, n)
            var = "discrete" if typ == "bool" else "continuous"
            if n == 0:
                yield PlantVariable(
                    name,
                    "output",
                    var,
                    typ,
                    units[0],
                    desc,
                    None,
                    lambda a=name: getattr(self._out(), a),
                    None,
                )
            else:
                for i in range(n):
                    yield PlantVariable(
                        f"{name}[{i + 1}]",
                        "output",
                        var,
                        typ,
                        units[i],
                        f"{desc} ({i + 1})",
                        None,
                        lambda a=name, i=i: getattr(self._out(), a)[i],
                        None,
                    )
        for p in PARAMETERS:
            yield PlantVariable(
                p.name,
                "parameter",
                "tunable" if p.tunable else "fixed",
                p.kind,
                p.unit,
                p.description,
                p.default,
                lambda n=p.name: P.params[n],
                lambda v, n=p.name: P.set_param(n, v),
            )

    def _init_fast_paths(self):
        """Per-step traffic bypasses the registered getters/setters: outputs are served from the
        lists the plant builds once per step (``plant.output_values()``), array inputs are written
        straight into the plant's input arrays."""
        by_name = {v.name: vr for vr, v in self.vars.items()}
        self._real_out = {by_name[n]: k for k, n in enumerate(REAL_OUTPUTS)}
        self._bool_out = {by_name[n]: k for k, n in enumerate(BOOL_OUTPUTS)}
        self._real_in = {
            by_name[f"{name}[{i + 1}]"]: (name, i)
            for name, n, typ, _, _ in INPUT_PORTS
            if typ == "real"
            for i in range(n)
        }
        self._real_index_cache = {}

    # ------------------------------------------------------------ fast paths
    def _values(self):
        if not self.plant.initialized:  # outputs asked for during initialisation
            self._out()
        return self.plant.output_values()

    def _get_reals(self, vrs, fallback):
        """Every requested output from the plant's per-step list (one index per reference);
        ``fallback`` (the slave's own real getter) when other variables are among them."""
        key = tuple(vrs)
        pick = self._real_index_cache.get(key)
        if pick is None:
            out = self._real_out
            if not all(vr in out for vr in key):
                return fallback(vrs)
            idx = [out[vr] for vr in key]
            if idx == list(range(len(self._real_out))):
                pick = list.copy  # all outputs in declaration order
            elif len(idx) < 2:
                pick = lambda vals, idx=idx: [vals[k] for k in idx]
            else:
                getter = operator.itemgetter(*idx)
                pick = lambda vals: list(getter(vals))
            if len(self._real_index_cache) > 256:
                self._real_index_cache.clear()
            self._real_index_cache[key] = pick
        return pick(self._values()[0])

    def _set_reals(self, vrs, values, fallback):
        """Array inputs written directly; anything else (parameters) through ``fallback`` (the
        slave's own real setter), one reference at a time so that the order is kept."""
        inp = self._real_in
        P = self.plant
        for vr, value in zip(vrs, values):
            target = inp.get(vr)
            if target is None:
                fallback([vr], [value])
            else:
                getattr(P, target[0])[target[1]] = value

    def get_boolean(self, vrs):
        out = self._bool_out
        if not all(vr in out for vr in vrs):
            return super().get_boolean(vrs)
        vals = self._values()[1]
        return [vals[out[vr]] for vr in vrs]

    # --------------------------------------------------------------- helpers
    def _plant_log(self, msg, level="info"):
        S = self._STATUS
        self.log(msg, {"info": S.ok, "warning": S.warning, "error": S.error}.get(level, S.ok))

    def _out(self):
        if not self.plant.initialized:  # outputs asked for during initialisation
            self.plant.initialize(self._t0)
            self.plant.initialized = False
        return self.plant.refresh()

    # ------------------------------------------------------------ FMI calls
    def exit_initialization_mode(self):
        self.plant.initialized = False
        self.plant.initialize(self._t0)

    def do_step(self, current_time, step_size):
        try:
            return self.plant.do_step(current_time, step_size)
        except Exception as exc:  # report through the FMU logger, not a crash
            self.log(f"doStep failed at t={current_time}: {exc!r}", self._STATUS.error)
            return False
