"""Port descriptions shared by every component kind.

A port is a named, typed, fixed-size vector of scalars. FMU scalars named ``q[1]`` ...
``q[5]`` form one port ``q`` of size 5; a Python block declares its ports directly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

#: Canonical data types. FMI 2 Real / FMI 3 Float64 and Float32 are "Real"; all integer
#: kinds are "Integer"; Boolean is "Boolean".
REAL, INTEGER, BOOLEAN = "Real", "Integer", "Boolean"
DTYPES = (REAL, INTEGER, BOOLEAN)

_TYPE_ALIASES = {
    "real": REAL,
    "float": REAL,
    "float64": REAL,
    "float32": REAL,
    "double": REAL,
    "integer": INTEGER,
    "int": INTEGER,
    "enumeration": INTEGER,
    **{f"int{n}": INTEGER for n in (8, 16, 32, 64)},
    **{f"uint{n}": INTEGER for n in (8, 16, 32, 64)},
    "boolean": BOOLEAN,
    "bool": BOOLEAN,
}


def canonical_type(name: str) -> str:
    """Map an FMI or Python type name onto Real / Integer / Boolean."""
    try:
        return _TYPE_ALIASES[name.lower()]
    except KeyError:
        raise ValueError(f"unsupported type {name!r}; use one of {', '.join(DTYPES)}") from None


@dataclass
class Port:
    """One port of a component, as the system builder sees it."""

    name: str
    dtype: str  # Real / Integer / Boolean
    causality: str  # input / output / parameter
    size: int = 1
    unit: str = ""
    description: str = ""
    refs: list = field(default_factory=list)  # FMU value references, one per element
    start: list | None = None
    fmi_type: str = ""  # the FMU's own type name (Float64, Int32, ...), if any

    def element_names(self, component: str) -> list[str]:
        """Column names: ``comp.port`` for scalars, ``comp.port[i]`` (1-based) for arrays."""
        if self.size == 1 and not self.is_array:
            return [f"{component}.{self.name}"]
        return [f"{component}.{self.name}[{i}]" for i in range(1, self.size + 1)]

    is_array: bool = False


_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")


def split_element(name: str) -> tuple[str, int | None]:
    """``'q[3]'`` -> ``('q', 3)``; ``'x'`` -> ``('x', None)``."""
    m = _ELEMENT.match(name)
    if not m:
        return name, None
    return m.group("base"), int(m.group("index"))
