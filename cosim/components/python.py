"""Python component: a ``cosim.block.Block`` subclass loaded from ``module:Class``."""

from __future__ import annotations

import importlib
import importlib.util
import logging
import sys
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from cosim.block import Block
from cosim.checks import describe, value_problem
from cosim.components.base import Component
from cosim.errors import ComponentError, ScenarioError
from cosim.fmi.description import closest
from cosim.fmi.inputs import check_regular
from cosim.ports import Port


def load_class(spec: str, folder: Path, where: str) -> type[Block]:
    """Import ``package.module:Class`` or ``path/to/file.py:Class`` (relative to the scenario)."""
    module_name, _, class_name = spec.rpartition(":")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name)
            path = path if path.is_absolute() else folder / path
            check_regular(path, "Python file", where)  # a FIFO would block the import
            mod_spec = importlib.util.spec_from_file_location(f"cosim_user_{path.stem}", path)
            if mod_spec is None or mod_spec.loader is None:
                raise ScenarioError(f"cannot import {path} as a Python module", where=where)
            module = importlib.util.module_from_spec(mod_spec)
            mod_spec.loader.exec_module(module)
        else:
            if str(folder) not in sys.path:
                sys.path.append(str(folder))
            module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise ScenarioError(f"cannot import module {module_name!r}: {exc}", where=where) from None
    except ScenarioError:
        raise
    except Exception as exc:
        raise ScenarioError(
            f"importing {module_name!r} failed: {type(exc).__name__}: {exc}", where=where
        ) from None
    cls = getattr(module, class_name, None)
    if cls is None:
        names = [
            n
            for n, v in vars(module).items()
            if isinstance(v, type) and issubclass(v, Block) and v is not Block
        ]
        raise ScenarioError(
            f"module {module_name!r} has no class {class_name!r}"
            f"{closest(class_name, names)}; blocks there: {', '.join(names) or '(none)'}",
            where=where,
        )
    if not (isinstance(cls, type) and issubclass(cls, Block)):
        raise ScenarioError(f"{spec} is not a cosim.block.Block subclass", where=where)
    return cls


def _user_frame(exc: BaseException) -> str:
    """'file.py:42 in step' for the innermost frame of the exception."""
    tb = traceback.extract_tb(exc.__traceback__)
    if not tb:
        return ""
    f = tb[-1]
    return f" (at {Path(f.filename).name}:{f.lineno} in {f.name})"


def describe_block(spec: str, folder: Path) -> str:
    """A human-readable summary of a Python block class for ``cosim inspect module:Class``."""
    cls = load_class(spec, folder, where=spec)
    doc = (cls.__doc__ or "").strip().split("\n")[0]
    lines = [
        spec,
        f"  class:        {cls.__name__}",
        f"  description:  {doc or '-'}",
        f"  direct feedthrough: {bool(getattr(cls, 'direct_feedthrough', False))}",
    ]
    ports = cls.port_declarations()
    for title, causality in (("inputs", "input"), ("outputs", "output")):
        group = [d for d in ports.values() if d.causality == causality]
        lines.append(f"  {title} ({len(group)}):")
        for d in group:
            size = f"[{d.size}]" if d.is_array else ""
            unit = f" [{d.unit}]" if d.unit else ""
            desc = f"  -- {d.description}" if d.description else ""
            lines.append(f"    {d.name}{size}: {d.dtype}{unit}{desc}")
    params = cls.parameter_declarations()
    lines.append(f"  parameters ({len(params)}):")
    for name, p in params.items():
        unit = f" [{p.unit}]" if p.unit else ""
        desc = f"  -- {p.description}" if p.description else ""
        lines.append(f"    {name} = {p.default!r}{unit}{desc}")
    return "\n".join(lines)


class PythonComponent(Component):
    """Adapter that binds a Block's ports to the shared buffers and calls its methods."""

    kind = "python"

    def __init__(self, name: str, spec: str, folder: Path, parameters: dict, every: int, where: str):
        super().__init__(name, every)
        self.spec = spec
        self.where = where
        self.log = logging.getLogger(f"cosim.python.{name}")
        cls = load_class(spec, folder, where)
        declared = cls.parameter_declarations()
        unknown = [k for k in parameters if k not in declared]
        if unknown:
            key = unknown[0]
            raise ScenarioError(
                f"{cls.__name__} has no parameter {key!r}{closest(key, declared)}; "
                f"valid: {', '.join(declared) or '(none)'}",
                where=f"{where}.parameters",
            )
        for key, value in parameters.items():  # a number where the block declares one
            default = declared[key].default
            if (
                isinstance(default, (int, float))
                and not isinstance(default, bool)
                and (isinstance(value, (bool, str, dict, list)) or value is None)
            ):
                raise ScenarioError(
                    f"parameter {key!r} of {cls.__name__} is a number (default "
                    f"{default!r}), got {describe(value)}",
                    where=f"{where}.parameters",
                )
        try:
            self.block: Block = cls(**parameters)
        except ScenarioError:
            raise
        except Exception as exc:
            raise ScenarioError(
                f"creating {cls.__name__} failed: {type(exc).__name__}: {exc}{_user_frame(exc)}", where=where
            ) from None
        self.direct_feedthrough = bool(getattr(self.block, "direct_feedthrough", False))
        for pname, decl in cls.port_declarations().items():
            port = Port(
                name=pname,
                dtype=decl.dtype,
                causality=decl.causality,
                size=decl.size,
                unit=decl.unit,
                description=decl.description,
                is_array=decl.is_array,
                start=list(np.broadcast_to(decl.start, decl.size)),
            )
            (self.inputs if decl.causality == "input" else self.outputs)[pname] = port
        for pname, pdecl in declared.items():
            self.parameters[pname] = Port(
                name=pname,
                dtype="Real",
                causality="parameter",
                unit=pdecl.unit,
                description=pdecl.description,
            )
        self._t = 0.0

    def bind(self, bus: np.ndarray, out_start: int, in_buf: np.ndarray) -> None:
        super().bind(bus, out_start, in_buf)
        slots = {}
        for pname, port in self.outputs.items():
            a = self.out_offsets[pname]
            slots[pname] = (bus, a, a + port.size)
            bus[a : a + port.size] = port.start
        for pname, port in self.inputs.items():
            a = self.in_offsets[pname]
            slots[pname] = (in_buf, a, a + port.size)
        self.block._bind(slots)

    def _call(self, what: str, fn, *args):
        try:
            fn(*args)
        except ComponentError:
            raise
        except Exception as exc:
            raise ComponentError(
                f"{what} raised {type(exc).__name__}: {exc}{_user_frame(exc)}",
                where=f"component {self.name!r} ({self.spec})",
                time=self._t,
            ) from exc

    def initialize(self, t0: float, t_stop: float) -> None:
        self._t = t0

    def start(self, t0: float) -> None:
        self._call("setup", self.block.setup, t0)

    def push_inputs(self) -> None:
        pass  # inputs are read straight from the input buffer

    def do_step(self, t: float, dt: float) -> None:
        self._t = t
        try:
            self.block.step(t, dt)
        except Exception as exc:
            raise ComponentError(
                f"step raised {type(exc).__name__}: {exc}{_user_frame(exc)}",
                where=f"component {self.name!r} ({self.spec})",
                time=t,
            ) from exc

    def pull_outputs(self) -> None:
        pass  # outputs are written straight into the bus

    def check_value(self, name: str, value: Any, where: str) -> None:
        """As for any component; a parameter whose current value is a number or an array takes
        a value of the same size."""
        if name not in self.parameters:
            super().check_value(name, value, where)
            return
        current = getattr(self.block, name, None)
        if isinstance(current, (int, float, np.ndarray)) and not isinstance(current, bool):
            port = self.parameters[name]
            size = int(np.size(current))
            problem = value_problem(value, port.fmi_type or port.dtype, size, isinstance(current, np.ndarray))
            if problem:
                raise ScenarioError(
                    f"event target {f'{self.name}.{name}'!r} ({port.dtype}): {problem}", where=where
                )

    def set_value(self, name: str, value: Any) -> None:
        if name in self.parameters:
            setattr(self.block, name, np.asarray(value, float) if isinstance(value, list) else value)
        else:
            port = self.inputs[name]
            a = self.in_offsets[name]
            assert self.in_buf is not None, "set_value before bind"
            self.in_buf[a : a + port.size] = value

    def terminate(self) -> None:
        try:
            self.block.finish()
        except Exception as exc:
            self.log.warning("finish raised %s: %s", type(exc).__name__, exc)

    def metadata(self) -> dict:
        return {
            "name": self.name,
            "kind": "python",
            "source": self.spec,
            "class": type(self.block).__name__,
            "description": (type(self.block).__doc__ or "").strip().split("\n")[0],
        }
