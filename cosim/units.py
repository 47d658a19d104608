"""Units: SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) with a factor and offset.

A unit is an FMU's ``<UnitDefinitions>`` entry when it defines it, else the table below (SI
prefixes, common derived and non-SI units). Units of different dimensions are refused with a
message naming both; a unit that cannot be interpreted, and a dimensionless end (``"1"``,
which many exporters write for "no unit"), are left alone.

Base layer: imports only ``cosim.errors``; the SSP reader and the connection transforms use it.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass

import numpy as np

from cosim.errors import ScenarioError

log = logging.getLogger("cosim.units")

DIMS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class Unit:
    """``value_SI = factor * value + offset``, with SI exponents ``dims``."""

    dims: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0

    def __mul__(self, other: "Unit") -> "Unit":
        return Unit(tuple(a + b for a, b in zip(self.dims, other.dims)), self.factor * other.factor)

    def __pow__(self, n: int) -> "Unit":
        return Unit(tuple(a * n for a in self.dims), self.factor**n)


def _u(factor=1.0, offset=0.0, **exps) -> Unit:
    return Unit(tuple(exps.get(d, 0) for d in DIMS), factor, offset)


ONE = _u()
_BASE: dict[str, Unit] = {
    "1": ONE,
    "": ONE,
    "-": ONE,
    "dimensionless": ONE,
    "%": _u(0.01),
    "kg": _u(kg=1),
    "g": _u(1e-3, kg=1),
    "t": _u(1e3, kg=1),
    "m": _u(m=1),
    "s": _u(s=1),
    "A": _u(A=1),
    "K": _u(K=1),
    "mol": _u(mol=1),
    "cd": _u(cd=1),
    "rad": _u(rad=1),
    "deg": _u(np.pi / 180, rad=1),
    "rev": _u(2 * np.pi, rad=1),
    "min": _u(60.0, s=1),
    "h": _u(3600.0, s=1),
    "d": _u(86400.0, s=1),
    "Hz": _u(s=-1),
    "rpm": _u(2 * np.pi / 60, rad=1, s=-1),
    "N": _u(kg=1, m=1, s=-2),
    "Pa": _u(kg=1, m=-1, s=-2),
    "bar": _u(1e5, kg=1, m=-1, s=-2),
    "J": _u(kg=1, m=2, s=-2),
    "W": _u(kg=1, m=2, s=-3),
    "C": _u(A=1, s=1),
    "V": _u(kg=1, m=2, s=-3, A=-1),
    "Ohm": _u(kg=1, m=2, s=-3, A=-2),
    "F": _u(kg=-1, m=-2, s=4, A=2),
    "l": _u(1e-3, m=3),
    "L": _u(1e-3, m=3),
    "degC": _u(1.0, 273.15, K=1),
    "degF": _u(5 / 9, 273.15 - 32 * 5 / 9, K=1),
    "in": _u(0.0254, m=1),
    "ft": _u(0.3048, m=1),
    "lbf": _u(4.4482216152605, kg=1, m=1, s=-2),
}
_PREFIX = {
    "Y": 1e24,
    "Z": 1e21,
    "E": 1e18,
    "P": 1e15,
    "T": 1e12,
    "G": 1e9,
    "M": 1e6,
    "k": 1e3,
    "h": 1e2,
    "da": 1e1,
    "d": 1e-1,
    "c": 1e-2,
    "m": 1e-3,
    "u": 1e-6,
    "µ": 1e-6,
    "n": 1e-9,
    "p": 1e-12,
    "f": 1e-15,
}
_PREFIXABLE = {
    "g",
    "m",
    "s",
    "A",
    "K",
    "mol",
    "cd",
    "rad",
    "Hz",
    "N",
    "Pa",
    "J",
    "W",
    "C",
    "V",
    "Ohm",
    "F",
    "l",
    "L",
    "bar",
    "t",
}
_TOKEN = re.compile(r"^(?P<sym>[A-Za-zµ%]+)\^?(?P<exp>-?\d+)?$")


def _symbol(sym: str) -> Unit | None:
    if sym in _BASE:
        return _BASE[sym]
    for p in sorted(_PREFIX, key=len, reverse=True):
        if sym.startswith(p) and sym[len(p) :] in _PREFIXABLE:
            b = _BASE[sym[len(p) :]]
            return Unit(b.dims, b.factor * _PREFIX[p])
    return None


def parse_unit(text: str) -> Unit | None:
    """``'km/h'``, ``'N.m'``, ``'m/s2'``, ``'kg.m2'``, ``'rad/s'``, ``'degC'`` -> Unit; None if unknown."""
    text = (text or "").strip()
    if text in _BASE:
        return _BASE[text]
    parts = text.split("/")
    result = ONE
    for k, part in enumerate(parts):
        tokens = [t for t in re.split(r"[.*· ]+", part.strip()) if t]
        if not tokens:
            if k == 0 and part.strip() == "1":
                continue
            return None
        for tok in tokens:
            if tok == "1":
                continue
            m = _TOKEN.match(tok)
            if not m:
                return None
            unit = _symbol(m["sym"])
            if unit is None:
                return None
            if unit.offset:
                if len(parts) > 1 or len(tokens) > 1:
                    return None  # an offset unit only stands alone
                return unit
            exp = int(m["exp"] or 1)
            result = result * unit ** (-exp if k else exp)
    return result


def unit_of(component, name: str) -> Unit | None:
    """A component's unit ``name``: its FMU's unit definition if it has one, else the table."""
    md = getattr(component, "md", None)
    for u in getattr(md, "unitDefinitions", None) or []:
        if u.name == name and u.baseUnit is not None:
            b = u.baseUnit
            return Unit(
                tuple(int(getattr(b, d) or 0) for d in DIMS), float(b.factor or 1.0), float(b.offset or 0.0)
            )
    return parse_unit(name)


def unit_conversion(src_comp, src_unit: str, dst_comp, dst_unit: str, where: str) -> tuple[float, float]:
    """(factor, offset) taking a value in ``src_unit`` to ``dst_unit``; identity when unknown or equal."""
    if not src_unit or not dst_unit or src_unit == dst_unit:
        return 1.0, 0.0
    a, b = unit_of(src_comp, src_unit), unit_of(dst_comp, dst_unit)
    if a is None or b is None:
        log.debug("no conversion %s -> %s (unit not known)", src_unit, dst_unit)
        return 1.0, 0.0
    if a == ONE or b == ONE:  # a dimensionless end ("1") declares no quantity: as is
        return 1.0, 0.0
    if a.dims != b.dims:
        raise ScenarioError(
            f"incompatible units: {src_unit!r} cannot be converted to {dst_unit!r} "
            f"({_dims_text(a)} vs {_dims_text(b)}); connect ports of the same quantity, "
            "or turn the conversion off with unit_conversion: false",
            where=where,
        )
    return a.factor / b.factor, (a.offset - b.offset) / b.factor


def _dims_text(u: Unit) -> str:
    return ".".join(f"{d}{e if e != 1 else ''}" for d, e in zip(DIMS, u.dims) if e) or "1"
