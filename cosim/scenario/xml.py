"""XML helpers shared by the SSP and OSP readers: parsing without entities, where-strings, numbers."""

from __future__ import annotations

import logging

from cosim.errors import ScenarioError

log = logging.getLogger("cosim.scenario")

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
}


class SspError(ScenarioError):
    """A problem in an SSP file, with the file, line and element."""


def _where(file: str, el) -> str:
    tag = el.tag.split("}")[-1] if isinstance(el.tag, str) else "?"
    name = el.get("name")
    label = f"<{tag}{f' name={name!r}' if name else ''}>"
    return f"{file}:{el.sourceline} {label}"


def _parse(data: bytes, file: str):
    from lxml import etree

    try:
        return etree.fromstring(data, parser=etree.XMLParser(remove_comments=True, resolve_entities=False))
    except etree.XMLSyntaxError as exc:
        raise SspError(f"not well-formed XML: {exc.msg}", where=f"{file}:{exc.lineno}") from None


def _float(el, attr, file, default=None):
    text = el.get(attr)
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise SspError(f"attribute {attr}={text!r} is not a number", where=_where(file, el)) from None


def osp_decimation(name: str, base: float, step: float) -> int:
    """A component's step as a whole number of base steps, as libcosim: floored (in its integer
    nanoseconds), at least 1, with a warning when that is not the step asked for."""
    ns_base, ns_step = round(base * 1e9), round(step * 1e9)
    factor = max(1, ns_step // ns_base) if ns_base > 0 else 1
    if ns_step % ns_base or ns_step < ns_base:
        log.warning(
            "%s: step size %g s is not a whole multiple of the base step %g s; it steps every %d "
            "base steps (%g s), as libcosim does",
            name,
            step,
            base,
            factor,
            factor * base,
        )
    return factor
