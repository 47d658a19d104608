"""The scenario's hooks: ``metrics:`` and ``report: figures:`` functions.

Named like ``python:`` blocks: ``package.module:function``, or ``path/to/file.py:function``
(relative to the scenario's folder). :func:`load_hook` imports one and checks that it takes the
arguments it is called with, so a misspelt name or a wrong signature is an input error
before anything runs (``cosim run``, ``cosim validate`` and every sweep check them first).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import re
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from cosim.errors import ScenarioError

#: ``package.module:function`` or ``some/file.py:function``
HOOK_SPEC = re.compile(r"^(?:[A-Za-z_][A-Za-z0-9_.]*|[^:]+\.py):[A-Za-z_][A-Za-z0-9_]*$")
#: hook -> the arguments it is called with
CALLS = {
    "metrics": ("results", "scenario"),
    "report figures": ("results", "colours"),
}


def hook_spec_problem(spec: str, what: str) -> str | None:
    """Why ``spec`` cannot name a hook (for the schema), or None."""
    if HOOK_SPEC.match(spec):
        return None
    return f"{spec[:60]!r} must look like 'package.module:function' or 'file.py:function'"


def _import_file(path: Path, where: str) -> ModuleType:
    """A Python file as a module, once per file (named after its path)."""
    if not path.is_file():
        raise ScenarioError(f"Python file not found: {path}", where=where)
    name = f"cosim_hook_{path.stem}_{hashlib.sha1(str(path).encode()).hexdigest()[:8]}"
    module = sys.modules.get(name)
    if module is not None and getattr(module, "__file__", None) == str(path):
        return module
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ScenarioError(f"cannot import {path} as a Python module", where=where)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def _import(module_name: str, folder: Path, where: str) -> ModuleType:
    try:
        if module_name.endswith(".py"):
            path = Path(module_name).expanduser()
            return _import_file(path if path.is_absolute() else folder / path, where)
        if str(folder) not in sys.path:  # a module beside the scenario, as for python: blocks
            sys.path.append(str(folder))
        return importlib.import_module(module_name)
    except ScenarioError:
        raise
    except ModuleNotFoundError as exc:
        raise ScenarioError(f"cannot import module {module_name!r}: {exc}", where=where) from None
    except Exception as exc:
        raise ScenarioError(
            f"importing {module_name!r} failed: {type(exc).__name__}: {exc}", where=where
        ) from None


def load_hook(spec: str, folder: str | Path, what: str, where: str | None = None) -> Callable[..., Any]:
    """Import the hook ``spec`` (``what``: a key of :data:`CALLS`) and check its signature;
    ScenarioError naming ``spec`` and what is wrong."""
    where = where or str(folder)
    module_name, _, func_name = spec.rpartition(":")
    label = f"{what} {spec}"
    module = _import(module_name, Path(folder), f"{where}: {what}")
    fn = getattr(module, func_name, None)
    if fn is None:
        functions = [n for n, v in vars(module).items() if inspect.isfunction(v) and not n.startswith("_")]
        raise ScenarioError(
            f"{label}: {module_name} has no function {func_name!r}; functions there: "
            f"{', '.join(functions[:12]) or '(none)'}",
            where=where,
        )
    if not callable(fn):
        raise ScenarioError(f"{label}: {func_name} is a {type(fn).__name__}, not a function", where=where)
    args = CALLS[what]
    try:
        inspect.signature(fn).bind(*args)
    except TypeError as exc:
        raise ScenarioError(
            f"{label}: it is called as {func_name}({', '.join(args)}), but its signature "
            f"{func_name}{inspect.signature(fn)} does not take that ({exc})",
            where=where,
        ) from None
    except ValueError:  # no signature to read (a builtin): called and seen
        pass
    return fn


def check_hooks(sc: Any, folder: str | Path, where: str | None = None) -> None:
    """Import and check the ``metrics:`` and ``report: figures:`` hooks of ``sc`` (a merged
    ``cosim.scenario.schema.Scenario``; this module is below the schema, which uses it)."""
    if sc.metrics:
        load_hook(sc.metrics, folder, "metrics", where)
    if sc.report.figures:
        load_hook(sc.report.figures, folder, "report figures", where)
