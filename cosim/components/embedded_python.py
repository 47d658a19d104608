"""What an FMU that embeds Python (pythonfmu, pythonfmu3) leaves in this interpreter.

Instantiated in process, such an FMU puts its unzipped ``resources`` folder at the front of
``sys.path`` and imports its model from there -- and with it the copy of ``pythonfmu`` that it
carries. Afterwards a plain ``import pythonfmu`` (building an FMU in the same notebook, say)
would get that copy, which cannot build anything. ``forget_imports_from`` undoes this once
the FMU is freed: the folder leaves ``sys.path`` and the modules it shadowed (packages that
are also installed) leave ``sys.modules``. Its own model modules stay imported: pythonfmu puts
the folder back and reuses them for the next instance (re-importing them every run grows the
process by about 20 MB per 1000 runs more).
"""

from __future__ import annotations

import importlib
import os
import sys
from importlib.machinery import PathFinder


def _under(path: str, roots: tuple[str, ...]) -> bool:
    return any(path == r or path.startswith(r + os.sep) for r in roots)


def forget_imports_from(folder: str | os.PathLike) -> list[str]:
    """Take ``folder`` off ``sys.path`` and drop the modules imported from it that shadow an
    installed package; the names of the dropped modules. Objects already created keep
    working (they hold their modules)."""
    roots = tuple({os.path.abspath(folder), os.path.realpath(folder)})
    sys.path[:] = [p for p in sys.path if not (p and _under(os.path.abspath(p), roots))]
    from_folder = [
        name
        for name, module in list(sys.modules.items())
        if isinstance(file := getattr(module, "__file__", None), str) and _under(os.path.abspath(file), roots)
    ]
    tops = {name.partition(".")[0] for name in from_folder}
    shadowing = {top for top in tops if PathFinder.find_spec(top, sys.path) is not None}
    gone = [name for name in from_folder if name.partition(".")[0] in shadowing]
    for name in gone:
        del sys.modules[name]
    if gone:
        importlib.invalidate_caches()
    return gone
