"""Port descriptions shared by every component kind, and the FMI type table.

A port is a named, typed, fixed-size vector of scalars. FMU scalars named ``q[1]`` ...
``q[5]`` form one port ``q`` of size 5; an FMI 3 array variable (``<Dimension>``) is one
port of size prod(dims) with one value reference; a Python block declares its ports directly.

Every port lives on one of three buses (see ``cosim.system``):

* the **float** bus (float64): every type a float64 holds exactly -- Float64, Float32,
  Int8..Int32, UInt8..UInt32, Enumeration, Boolean (0/1), and Python blocks' ports;
* the **wide** bus (int64): Int64 and UInt64 (UInt64 stored as its bit pattern), exact
  beyond 2^53;
* the **object** bus (Python objects): String (``str``) and Binary (``bytes``).
"""

from __future__ import annotations

import fnmatch
import re
from dataclasses import dataclass, field

#: Canonical data types. FMI 2 Real / FMI 3 Float64 and Float32 are "Real"; all integer
#: kinds (and Enumeration) are "Integer"; then Boolean, String, Binary.
REAL, INTEGER, BOOLEAN, STRING, BINARY = "Real", "Integer", "Boolean", "String", "Binary"
DTYPES = (REAL, INTEGER, BOOLEAN)  # what a Python block port may be
ALL_DTYPES = (REAL, INTEGER, BOOLEAN, STRING, BINARY)

FLOAT_BUS, WIDE_BUS, OBJECT_BUS = "float", "wide", "object"
BUSES = (FLOAT_BUS, WIDE_BUS, OBJECT_BUS)


@dataclass(frozen=True)
class TypeInfo:
    """What cosim knows about one FMI (or Python) variable type."""

    name: str
    dtype: str  # canonical: Real / Integer / Boolean / String / Binary
    bus: str  # float / wide / object
    lo: int | None = None  # integer range (inclusive), None for non-integers
    hi: int | None = None


def _int(name, bits, signed, bus=FLOAT_BUS):
    lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    return TypeInfo(name, INTEGER, bus, lo, hi)


#: FMI 2 / FMI 3 type names (and the generic names Python blocks use) -> TypeInfo
TYPES: dict[str, TypeInfo] = {
    "Real": TypeInfo("Real", REAL, FLOAT_BUS),
    "Float64": TypeInfo("Float64", REAL, FLOAT_BUS),
    "Float32": TypeInfo("Float32", REAL, FLOAT_BUS),
    "Integer": _int("Integer", 32, True),  # FMI 2 Integer: C int
    "Enumeration": _int("Enumeration", 32, True),  # values are small in practice
    "Int8": _int("Int8", 8, True),
    "UInt8": _int("UInt8", 8, False),
    "Int16": _int("Int16", 16, True),
    "UInt16": _int("UInt16", 16, False),
    "Int32": _int("Int32", 32, True),
    "UInt32": _int("UInt32", 32, False),
    "Int64": _int("Int64", 64, True, WIDE_BUS),
    "UInt64": _int("UInt64", 64, False, WIDE_BUS),
    "Boolean": TypeInfo("Boolean", BOOLEAN, FLOAT_BUS),
    "String": TypeInfo("String", STRING, OBJECT_BUS),
    "Binary": TypeInfo("Binary", BINARY, OBJECT_BUS),
}
#: a Python block's Integer port: any integer a float64 holds exactly
PY_INTEGER = TypeInfo("Integer", INTEGER, FLOAT_BUS, -(1 << 53), 1 << 53)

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
    """Map a Python block's type name onto Real / Integer / Boolean."""
    try:
        return _TYPE_ALIASES[name.lower()]
    except KeyError:
        raise ValueError(f"unsupported type {name!r}; use one of {', '.join(DTYPES)}") from None


@dataclass
class Port:
    """One port of a component, as the system builder sees it."""

    name: str
    dtype: str  # Real / Integer / Boolean / String / Binary
    causality: str  # input / output / parameter
    size: int = 1
    unit: str = ""
    description: str = ""
    refs: list = field(default_factory=list)  # FMU value references (one per variable)
    start: list | None = None  # one start value per element (typed)
    fmi_type: str = ""  # the FMU's own type name (Float64, Int32, ...), if any
    is_array: bool = False
    ref_sizes: list | None = None  # elements per value reference (FMI 3 arrays); None: all 1
    shape: tuple = ()  # FMI 3 array dimensions, () for scalars / grouped scalars
    variability: str = ""

    @property
    def info(self) -> TypeInfo:
        if self.fmi_type:
            return TYPES[self.fmi_type]
        return PY_INTEGER if self.dtype == INTEGER else TYPES[{REAL: "Float64"}.get(self.dtype, self.dtype)]

    @property
    def bus(self) -> str:
        return self.info.bus

    @property
    def type_name(self) -> str:
        """The exact type for messages: the FMU's type name, else the canonical one."""
        return self.fmi_type or self.dtype

    def sizes(self) -> list[int]:
        """Elements of each value reference."""
        return list(self.ref_sizes) if self.ref_sizes is not None else [1] * len(self.refs)

    def element_names(self, component: str) -> list[str]:
        """Column names: ``comp.port`` for scalars, ``comp.port[i]`` (1-based) for arrays.

        Multi-dimensional FMI 3 arrays are flattened row-major (the FMI order) and named
        by flat index too: ``A[1]..A[m*n]``.
        """
        if self.size == 1 and not self.is_array:
            return [f"{component}.{self.name}"]
        return [f"{component}.{self.name}[{i}]" for i in range(1, self.size + 1)]


_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")


def split_element(name: str) -> tuple[str, int | None]:
    """``'q[3]'`` -> ``('q', 3)``; ``'x'`` -> ``('x', None)``."""
    m = _ELEMENT.match(name)
    if not m:
        return name, None
    return m.group("base"), int(m.group("index"))


def escape_brackets(pattern: str) -> str:
    """A glob whose ``[``/``]`` match themselves (``plant.q[*]`` is not a character class)."""
    return re.sub(r"([\[\]])", r"[\1]", pattern)


def match_signals(pattern: str, names: list[str]) -> list[str]:
    """Column names a signal pattern stands for, in column order.

    Tries, in turn: the exact name; fnmatch with ``[``/``]`` taken literally; and a port name
    standing for its elements (``plant.q`` -> ``plant.q[i]``, sorted by index).
    """
    if pattern in names:
        return [pattern]
    escaped = escape_brackets(pattern)
    found = [n for n in names if fnmatch.fnmatchcase(n, escaped)]
    if found:
        return found
    elements = [
        (index, n)
        for n in names
        for base, index in [split_element(n)]
        if index is not None and base == pattern
    ]
    return [n for _, n in sorted(elements)]


def group_ports(names: list[str]) -> dict[str, list[str]]:
    """``comp.port[i]`` columns grouped under ``comp.port``; scalar ports alone. Column order kept."""
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(split_element(name)[0], []).append(name)
    return groups


# -- values --------------------------------------------------------------------------------

_TRUE, _FALSE = {"true", "1"}, {"false", "0"}


def parse_start(fmi_type: str, text, size: int = 1) -> list:
    """Start values from a model description attribute (a string; arrays space-separated).

    Booleans ``true``/``false``/``1``/``0``, integers exact, Binary hex (``xs:hexBinary``),
    String as is. Returns ``size`` values (a single value is repeated), or ``[None] * size``.
    """
    if text is None:
        return [None] * size
    if fmi_type == "String":
        return [str(text)] * size
    if fmi_type == "Binary":
        value = text if isinstance(text, bytes) else bytes.fromhex(str(text).strip().removeprefix("0x"))
        return [value] * size
    if not isinstance(text, str):
        items = list(text) if isinstance(text, (list, tuple)) else [text]
    else:
        items = text.split()
    values = [coerce_value(fmi_type, v) for v in items]
    if len(values) == 1 and size > 1:
        values = values * size
    if len(values) != size:
        raise ValueError(f"{len(values)} start values for {size} elements")
    return values


def coerce_value(fmi_type: str, value):
    """A scenario or model-description value as the Python value of ``fmi_type``."""
    info = TYPES.get(fmi_type) or TYPES["Float64"]
    if info.dtype == REAL:
        return float(value)
    if info.dtype == BOOLEAN:
        if isinstance(value, str):
            v = value.strip().lower()
            if v in _TRUE | _FALSE:
                return v in _TRUE
            raise ValueError(f"{value!r} is not a Boolean (use true/false)")
        if isinstance(value, float) and value not in (0.0, 1.0):
            raise ValueError(f"{value!r} is not a Boolean (use true/false)")
        return bool(value)
    if info.dtype == INTEGER:
        if isinstance(value, str):
            n = (
                int(value.strip(), 0)
                if value.strip().lower().startswith(("0x", "-0x"))
                else int(value.strip())
            )
        elif isinstance(value, float):
            if not value.is_integer():
                raise ValueError(f"{value!r} is not an integer")
            n = int(value)
        else:
            n = int(value)
        if info.lo is not None:
            assert info.hi is not None  # integer types carry both bounds
            if not (info.lo <= n <= info.hi):
                raise ValueError(f"{n} is out of range for {fmi_type} [{info.lo}, {info.hi}]")
        return n
    if info.dtype == STRING:
        return "" if value is None else str(value)
    if info.dtype == BINARY:
        if isinstance(value, (bytes, bytearray)):
            return bytes(value)
        return bytes.fromhex(str(value).strip().removeprefix("0x"))
    raise ValueError(f"unsupported type {fmi_type!r}")


def connection_problem(src: Port, dst: Port) -> str | None:
    """Why ``src -> dst`` cannot be connected (a message naming both types), or None.

    Real types connect to each other (Float64 -> Float32 rounds); an integer output connects
    to an integer input whose range holds every value of the output's type (Int32 -> Int64
    yes, Int64 -> Int32 or UInt64 -> Int64 no; a Python block's Integer drives any integer
    input); Boolean, String and Binary only to themselves.
    """
    a, b = src.info, dst.info
    if a.dtype != b.dtype:
        return f"{src.type_name} cannot drive {dst.type_name}"
    if a.dtype == INTEGER and a is not PY_INTEGER:
        # every integer TypeInfo (TYPES, PY_INTEGER) carries both bounds
        assert a.lo is not None and a.hi is not None and b.lo is not None and b.hi is not None
        if not (b.lo <= a.lo and a.hi <= b.hi):
            return (
                f"{src.type_name} values [{a.lo}, {a.hi}] do not all fit {dst.type_name} "
                f"[{b.lo}, {b.hi}]; connect it to an input of a type at least as wide"
            )
    return None
