"""Read an FMU's model description once and turn its variables into ports."""

from __future__ import annotations

import difflib
import functools
import io
import math
import os
import re
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from stat import S_ISREG
from typing import Any

from fmpy import read_model_description

from cosim.builders import built_file_names
from cosim.checks import check_array_memory
from cosim.errors import ScenarioError
from cosim.fmi.inputs import check_members, kind_of, limit, open_zip, read_member
from cosim.ports import TYPES, Port, parse_start, split_element

#: every variable type cosim carries (see cosim.ports.TYPES for the bus each one travels on)
SUPPORTED_TYPES = set(TYPES)

INTERFACES = {
    "co-simulation": ("coSimulation", "Co-Simulation"),
    "model-exchange": ("modelExchange", "Model Exchange"),
    "scheduled-execution": ("scheduledExecution", "Scheduled Execution"),
}


def read_description(
    path: Path, where: str, interface: str | None = None, runnable: bool = True, binary: bool = True
) -> Any:
    """Model description of a co-simulation FMU; clear errors for everything else.

    ``interface`` is the scenario's ``interface:`` (None: co-simulation); ``runnable=False``
    skips the interface and binary checks (``inspect`` describes any FMU). Parsed once per
    file version: validating and then running a scenario, or running several variants,
    reuse the same parsed description.
    """
    try:
        stat = os.stat(path)
    except FileNotFoundError:
        hint = " (build it with 'cosim build-fmus')" if path.name in built_file_names() else ""
        raise ScenarioError(f"FMU file not found: {path}{hint}", where=where) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read the FMU {path}: {exc.strerror}", where=where) from None
    if not S_ISREG(stat.st_mode):
        raise ScenarioError(f"{path} is not an FMU file ({kind_of(stat.st_mode)})", where=where)
    md = _read_description(str(path.resolve()), stat.st_mtime_ns, stat.st_size, where)
    if not (runnable and binary):
        return md
    if interface not in (None, "co-simulation"):
        _refuse_interface(md, path, interface, where)
    _check_interface(md, path, where)
    _check_binary(md, path, where)
    return md


def fmu_metadata(name: str, path: Path, md) -> dict:
    """What run.json records of an FMU component (both interfaces add their own keys)."""
    return {
        "name": name,
        "kind": "fmu",
        "source": str(path),
        "model_name": md.modelName,
        "guid": md.guid,
        "fmi_version": md.fmiVersion,
        "generation_tool": md.generationTool,
    }


def _refuse_interface(md, path: Path, interface: str, where: str) -> None:
    """The scenario asks for an interface cosim does not drive (or the FMU does not have)."""
    attr, label = INTERFACES[interface]
    has = [lab for a, lab in INTERFACES.values() if getattr(md, a, None) is not None]
    if getattr(md, attr, None) is None:
        raise ScenarioError(
            f"interface: {interface}: {path.name} has no {label} interface; it has "
            f"{', '.join(has) or 'none'}",
            where=where,
        )
    hint = " (it also has Co-Simulation: drop 'interface:')" if md.coSimulation is not None else ""
    raise ScenarioError(
        f"interface: {interface}: cosim drives Co-Simulation FMUs only; {label} is not supported{hint}",
        where=where,
    )


def _read_description(filename: str, mtime_ns: int, size: int, where: str):
    md, problem = _parse(filename, mtime_ns, size)
    if problem is not None:
        raise ScenarioError(problem, where=where)
    return md


@functools.lru_cache(maxsize=64)
def _parse(filename: str, mtime_ns: int, size: int) -> tuple[Any, str | None]:
    """The one cached reader: (model description, None), or (None, why it cannot be read).
    Keyed by file version only, so that every caller (checks, ports, SSP / OSP readers,
    ``inspect``, the three adapters) shares one parse of each file.

    Before fmpy parses anything: the file is a regular file, its archive passes
    :func:`cosim.fmi.inputs.check_members` (no duplicate modelDescription.xml, no hostile
    names, sizes within the limits), modelDescription.xml is at most ``COSIM_XML_MAX_BYTES``
    and declares at most ``COSIM_MAX_VARIABLES`` variables (counted in one linear scan)."""
    path = Path(filename)
    try:
        with open_zip(path, "FMU") as zf:
            check_members(zf, str(path))
            data = read_member(zf, "modelDescription.xml", str(path))
    except ScenarioError as exc:
        text = str(exc)
        if "not a zip archive" in text:
            return None, f"{path} is not an FMU (not a zip archive)"
        return None, text
    if data is None:
        return None, f"cannot read the model description of {path}: the archive has no modelDescription.xml"
    version = _declared_version(data)
    if version is not None and version not in ("2.0", "3.0"):
        return None, f"{path} is an FMI {version} FMU; cosim supports FMI 2.0 and 3.0"
    declared, cap = data.count(b"valueReference="), limit("COSIM_MAX_VARIABLES")
    if declared > cap:
        return None, (
            f"{path} declares about {declared:,} model variables, more than {cap:,} "
            "(COSIM_MAX_VARIABLES; reading takes about 100 us and 4 kB per variable)"
        )
    try:
        md = read_model_description(_xml_zip(data), validate=False)
    except Exception as exc:  # fmpy raises plain Exceptions for malformed XML
        return None, f"cannot read the model description of {path}: {exc}"
    if md.fmiVersion not in ("2.0", "3.0"):
        return None, f"{path} is an FMI {md.fmiVersion} FMU; cosim supports FMI 2.0 and 3.0"
    return md, None


def _xml_zip(data: bytes) -> io.BytesIO:
    """An in-memory archive holding only ``data`` as modelDescription.xml (stored, not
    compressed): fmpy parses exactly the bytes that were checked, without reading the FMU again."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        zf.writestr("modelDescription.xml", data)
    buf.seek(0)
    return buf


_TAG = re.compile(rb"<([^\s/>!?]+)")
_ATTR = re.compile(rb"""\s*([^\s=/>]+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")


def _declared_version(data: bytes) -> str | None:
    """``fmiVersion`` of the root element, read before fmpy parses the rest (an FMI 1.0
    description can fail fmpy's parser with an unrelated message).

    A scan of the root's start tag with ``find`` and anchored regular expressions: linear in
    the size whatever the input. (Feeding the text to expat, in chunks or at once, took over a
    minute on a root with a 100 MiB attribute.) None when it cannot tell: fmpy then says why."""
    pos = 0
    while True:  # skip the XML declaration, processing instructions, comments, DOCTYPE
        lt = data.find(b"<", pos)
        if lt < 0:
            return None
        if data.startswith(b"<?", lt):
            end = data.find(b"?>", lt)
        elif data.startswith(b"<!--", lt):
            end = data.find(b"-->", lt)
        elif data.startswith(b"<!", lt):
            end = data.find(b">", lt)
        else:
            break
        if end < 0:
            return None
        pos = end + 1
    tag = _TAG.match(data, lt)
    if tag is None:
        return None
    pos = tag.end()
    while (attr := _ATTR.match(data, pos)) is not None:
        if attr[1] == b"fmiVersion":
            value = attr[2] if attr[2] is not None else attr[3]
            return value.decode("utf-8", "replace")
        pos = attr.end()
    return None


def _check_interface(md, path: Path, where: str) -> None:
    """Co-Simulation is the one interface cosim drives; say what the FMU has instead."""
    if md.coSimulation is not None:
        return
    se = getattr(md, "scheduledExecution", None) is not None
    me = md.modelExchange is not None
    if se and not me:
        raise ScenarioError(
            f"{path} implements only Scheduled Execution (FMI 3.0 clocks); cosim "
            "drives Co-Simulation FMUs only: export it with a Co-Simulation interface",
            where=where,
        )
    if me:
        also = " and Scheduled Execution" if se else ""
        raise ScenarioError(
            f"{path} has no Co-Simulation interface (Model Exchange{also} only); "
            "cosim does not integrate Model Exchange FMUs yet: export it as a "
            "Co-Simulation FMU",
            where=where,
        )
    raise ScenarioError(
        f"{path} declares no interface at all (no <CoSimulation>, <ModelExchange> "
        "or <ScheduledExecution> element): it cannot be simulated",
        where=where,
    )


def binary_platform(fmi_version: str) -> str:
    """The binaries/ folder this machine needs: FMI 2 ``linux64``, FMI 3 ``x86_64-linux``."""
    import fmpy

    return fmpy.platform_tuple if fmi_version.startswith("3") else fmpy.platform


def _check_binary(md, path: Path, where: str) -> None:
    """The shared library for this platform must be in the archive; otherwise name the
    platforms (and sources) the FMU does have."""
    import fmpy

    ident = md.coSimulation.modelIdentifier
    platform = binary_platform(md.fmiVersion)
    wanted = f"binaries/{platform}/{ident}{fmpy.sharedLibraryExtension}"
    with open_zip(path, "FMU", where) as zf:
        names = zf.namelist()
    if wanted in names:
        return
    platforms = sorted(
        {
            n.split("/")[1]
            for n in names
            if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[2]
        }
    )
    here = [n for n in names if n.startswith(f"binaries/{platform}/") and not n.endswith("/")]
    has_sources = any(n.startswith("sources/") and not n.endswith("/") for n in names)
    if here:
        detail = (
            f"binaries/{platform}/ holds {', '.join(Path(n).name for n in here)} but not "
            f"{ident}{fmpy.sharedLibraryExtension} (the modelIdentifier)"
        )
    elif platforms:
        detail = f"it has binaries for {', '.join(platforms)} only"
    else:
        detail = "it has no binaries at all"
    if has_sources:
        detail += (
            "; it ships C sources (sources/), but cosim does not compile FMUs: build a "
            f"binary for {platform} first (e.g. with fmpy's 'compile platform binary')"
        )
    raise ScenarioError(f"{path} cannot run on this machine ({platform}): {detail}", where=where)


@dataclass
class NotCarried:
    """An interface variable cosim does not carry, and why."""

    name: str
    type: str
    causality: str
    reason: str


@dataclass
class FmuInterface:
    """Everything cosim takes from a model description: ports, settable names, what is left out."""

    inputs: dict[str, Port]
    outputs: dict[str, Port]
    parameters: dict[str, Port]
    settable: dict[str, Port]  # parameters and inputs (port names)
    not_carried: list[NotCarried] = field(default_factory=list)
    structural: dict[str, object] = field(default_factory=dict)  # name -> value used


def _unit(var) -> str:
    unit = var.unit or (
        var.declaredType.unit
        if getattr(var, "declaredType", None) is not None and getattr(var.declaredType, "unit", None)
        else ""
    )
    return unit or ""


def _port_of(
    var, name: str, size: int, refs: list, starts: list, is_array: bool, ref_sizes=None, shape=()
) -> Port:
    info = TYPES[var.type]
    return Port(
        name=name,
        dtype=info.dtype,
        causality=var.causality,
        size=size,
        unit=_unit(var),
        description=var.description or "",
        refs=refs,
        start=starts,
        fmi_type=var.type,
        is_array=is_array,
        ref_sizes=ref_sizes,
        shape=tuple(shape),
        variability=var.variability or "",
    )


def _not_carried_reason(var) -> str | None:
    if var.type == "Clock":
        return "clocks need event mode, which cosim does not use"
    if var.type not in TYPES:
        return f"type {var.type} is not supported"
    if var.clocks:
        return (
            f"clocked by clock(s) {var.clocks}: clocked variables are only accessible in event "
            "mode, which cosim does not use"
        )
    return None


def _left_out(var) -> str | None:
    """Why an interface variable is not a port (None: it is one, or not interface at all)."""
    if var.causality == "structuralParameter":
        return (
            f"structural parameter: cosim uses its start value "
            f"{var.start} (it sizes arrays) and cannot change it"
        )
    if var.causality == "calculatedParameter":
        return "calculated parameters are not ports (cosim carries inputs, outputs and parameters)"
    if var.causality not in ("input", "output", "parameter"):
        return None
    reason = _not_carried_reason(var)
    if reason is None and var.dimensions:
        shape = tuple(getattr(var, "shape", None) or ())
        if len(shape) != len(var.dimensions) or any(d is None for d in shape):
            reason = "array dimensions could not be resolved"
        elif any(d < 0 for d in shape):
            reason = f"negative array dimension (dimensions {shape})"
        elif math.prod(shape) == 0:
            reason = f"array of size 0 (dimensions {shape})"
    return reason


@dataclass
class _Sorted:
    """The carried variables of a description, by how they become ports."""

    scalars: dict[str, Any] = field(default_factory=dict)  # fmpy ScalarVariable objects
    arrays: dict[str, Any] = field(default_factory=dict)  # FMI 3 arrays (<Dimension>)
    groups: dict[str, dict[int, Any]] = field(default_factory=dict)  # x[1]..x[n] scalars
    not_carried: list[NotCarried] = field(default_factory=list)
    structural: dict[str, object] = field(default_factory=dict)


def _sort_variables(md) -> _Sorted:
    """Step 1: interface variables -> scalars, arrays, element groups, or not carried."""
    out = _Sorted()
    for var in md.modelVariables:
        if var.causality == "structuralParameter":
            out.structural[var.name] = var.start
        reason = _left_out(var)
        if reason is not None:
            out.not_carried.append(NotCarried(var.name, var.type, var.causality, reason))
        elif var.causality not in ("input", "output", "parameter"):
            continue
        elif var.dimensions:
            out.arrays[var.name] = var
        else:
            base, index = split_element(var.name)
            if index is None:
                out.scalars[var.name] = var
            else:
                out.groups.setdefault(base, {})[index] = var
    return out


def _with_start(port: Port, var, where: str) -> Port:
    """The port with its typed start values (one per element) from ``var``'s start."""
    try:
        port.start = (
            parse_start(var.type, var.start, port.size) if var.start is not None else [None] * port.size
        )
    except ValueError as exc:
        raise ScenarioError(
            f"start value of {var.name} ({var.type}) {var.start!r} cannot be read: {exc}", where=where
        ) from None
    return port


def _group_ports(base: str, elements: dict[int, Any], ports: dict[str, Port], where: str) -> list[Port]:
    """Step 3: scalars ``x[1]..x[n]`` -> one array port ``x`` when they are regular (1..n, one
    type and causality, no port ``x`` already), else one scalar port each."""
    indices = sorted(elements)
    first = elements[indices[0]]
    uniform = (
        indices == list(range(1, len(indices) + 1))
        and base not in ports
        and all(v.type == first.type and v.causality == first.causality for v in elements.values())
    )
    if not uniform:  # irregular: keep each element as a scalar port under its own name
        return [
            _with_start(_port_of(v, v.name, 1, [v.valueReference], [], False), v, where)
            for v in (elements[i] for i in indices)
        ]
    vs = [elements[i] for i in indices]
    port = _port_of(first, base, len(vs), [v.valueReference for v in vs], [], True)
    starts = []
    for v in vs:
        starts.extend(parse_start(v.type, v.start, 1))
    port.start = starts
    return [port]


def fmu_interface(md) -> FmuInterface:
    """Inputs, outputs and parameters as ports; ``x[1]..x[n]`` scalars become array port ``x``,
    an FMI 3 array variable (``<Dimension>``) one port of size prod(dims) with one value
    reference (dimensions from structural parameters use their start values)."""
    where = str(md.modelName)
    found = _sort_variables(md)
    ports: dict[str, Port] = {}
    # step 2: scalars and FMI 3 arrays, one port each
    for name, var in found.scalars.items():
        ports[name] = _with_start(_port_of(var, name, 1, [var.valueReference], [], False), var, where)
    for name, var in found.arrays.items():
        shape = tuple(int(d) for d in var.shape)
        size = check_array_memory(name, shape, where)
        ports[name] = _with_start(
            _port_of(var, name, size, [var.valueReference], [], True, [size], shape), var, where
        )
    for base, elements in found.groups.items():
        for port in _group_ports(base, elements, ports, where):
            ports[port.name] = port
    # step 4: by causality
    inputs = {n: p for n, p in ports.items() if p.causality == "input"}
    outputs = {n: p for n, p in ports.items() if p.causality == "output"}
    params = {n: p for n, p in ports.items() if p.causality == "parameter"}
    settable = {
        n: p
        for n, p in ports.items()
        if p.causality in ("input", "parameter") and p.variability != "constant"
    }
    return FmuInterface(inputs, outputs, params, settable, found.not_carried, found.structural)


def fmu_ports(md) -> tuple[dict[str, Port], dict[str, Port], dict[str, Port], dict]:
    """(inputs, outputs, parameters, settable ports) -- see :func:`fmu_interface`."""
    i = fmu_interface(md)
    return i.inputs, i.outputs, i.parameters, i.settable


def not_carried_lines(md) -> list[str]:
    """'name (Type, causality): reason' for every interface variable cosim does not carry."""
    return [f"{n.name} ({n.type}, {n.causality}): {n.reason}" for n in fmu_interface(md).not_carried]


def output_dependencies(md, inputs: dict[str, Port], outputs: dict[str, Port]) -> dict:
    """Direct feedthrough from ModelStructure: output port -> (input ports it depends on,
    declared). FMI 2 ``<Outputs><Unknown dependencies=...>``, FMI 3 ``<Output dependencies=...>``:
    an empty list means none; no ``dependencies`` attribute means "may depend on every input"
    (``declared`` False: pythonfmu writes no dependencies at all)."""

    def port_of(var, ports):
        if var.name in ports:
            return var.name
        base, index = split_element(var.name)
        return base if index is not None and base in ports else None

    result: dict[str, tuple[set[str], bool]] = {}
    for unknown in md.outputs:
        out = port_of(unknown.variable, outputs)
        if out is None:
            continue
        if unknown.dependencies is None:
            deps, declared = set(inputs), False
        else:
            deps = {n for n in (port_of(v, inputs) for v in unknown.dependencies) if n}
            declared = True
        old_deps, old_declared = result.get(out, (set(), True))
        result[out] = (old_deps | deps, old_declared and declared)
    return result


def closest(name: str, candidates: Iterable[str]) -> str:
    """'; did you mean X?' for the nearest candidate, or ''."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f"; did you mean {match[0]!r}?" if match else ""


def _fmt_value(v) -> str:
    if isinstance(v, bytes):
        return "0x" + v.hex() if len(v) <= 16 else f"0x{v[:16].hex()}... ({len(v)} bytes)"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return repr(v)
    return str(v)


def _fmt_start(p: Port) -> str:
    if not p.start or all(v is None for v in p.start):
        return ""
    if p.size == 1:
        return f" = {_fmt_value(p.start[0])}"
    vals = [_fmt_value(v) for v in p.start[:8]]
    return f" = [{', '.join(vals)}{', ...' if p.size > 8 else ''}]"


def _feedthrough_text(md, inputs, outputs) -> str:
    """'y <- u; z <- u, w' from ModelStructure, or what is assumed without it."""
    deps = output_dependencies(md, inputs, outputs)
    if not inputs:
        return "none (no inputs)"
    if deps and not any(declared for _, declared in deps.values()):
        return "not declared (ModelStructure lists no dependencies): every output may depend on every input"
    pairs = [
        f"{o} <- {', '.join(sorted(d))}" + ("" if declared else " (assumed)")
        for o, (d, declared) in deps.items()
        if d
    ]
    return "; ".join(pairs) or "none (no output depends on an input within a step)"


def describe_fmu(path: Path) -> str:
    """A human-readable summary of an FMU for ``cosim inspect``."""
    md = read_description(path, where=str(path), runnable=False)
    try:
        read_description(path, where=str(path))
        runs = "yes"
    except ScenarioError as exc:  # describe it anyway, and say why it cannot run
        runs = f"no: {str(exc).removeprefix(f'{path}: ').removeprefix(f'{path} ')}"
    if md.coSimulation is None:
        return "\n".join(
            [
                f"{path}",
                f"  model:        {md.modelName}",
                f"  FMI version:  {md.fmiVersion}",
                f"  runs here:    {runs}",
            ]
        )
    iface = fmu_interface(md)
    lines = [
        f"{path}",
        f"  model:        {md.modelName}",
        f"  FMI version:  {md.fmiVersion}",
        f"  GUID/token:   {md.guid}",
        f"  generator:    {md.generationTool or '-'}",
        f"  runs here:    {runs}",
        f"  description:  {md.description or '-'}",
        f"  co-simulation: canHandleVariableCommunicationStepSize="
        f"{md.coSimulation.canHandleVariableCommunicationStepSize}",
    ]
    lines.append(f"  direct feedthrough: {_feedthrough_text(md, iface.inputs, iface.outputs)}")
    if md.defaultExperiment is not None:
        de = md.defaultExperiment
        lines.append(f"  default experiment: start={de.startTime} stop={de.stopTime} step={de.stepSize}")
    for title, group in (
        ("inputs", iface.inputs),
        ("outputs", iface.outputs),
        ("parameters", iface.parameters),
    ):
        lines.append(f"  {title} ({len(group)}):")
        for p in group.values():
            if p.shape and len(p.shape) > 1:
                size = (
                    "["
                    + ",".join(str(d) for d in p.shape)
                    + f"] (elements {p.name}[1]..[{p.size}], row-major)"
                )
            else:
                size = f"[{p.size}]" if p.is_array else ""
            unit = f" [{p.unit}]" if p.unit else ""
            var = f"  ({p.variability})" if p.variability else ""
            desc = f"  -- {p.description}" if p.description else ""
            lines.append(f"    {p.name}{size}: {p.fmi_type}{unit}{_fmt_start(p)}{var}{desc}")
    if iface.not_carried:
        lines.append(f"  not carried ({len(iface.not_carried)}):")
        for n in iface.not_carried:
            lines.append(f"    {n.name}: {n.type} {n.causality} -- {n.reason}")
    return "\n".join(lines)


def peek_description(path: Path):
    """The model description of ``path`` (from the one cached reader), or None if it cannot
    be read (the co-simulation adapter's :func:`read_description` then says why)."""
    try:
        st = os.stat(path)
        if not S_ISREG(st.st_mode):  # a FIFO or device is never opened
            return None
        return _parse(str(path.resolve()), st.st_mtime_ns, st.st_size)[0]
    except OSError:  # unreadable: reported by read_description
        return None


def describe_me_fmu(path: Path) -> str:
    """``cosim inspect`` for an FMU without a Co-Simulation interface."""
    md = peek_description(Path(path))
    if md is None:
        raise ScenarioError(f"cannot read the model description of {path}", where=str(path))
    inputs, outputs, params, _ = fmu_ports(md)
    me = md.modelExchange
    lines = [
        f"{path}",
        f"  model:        {md.modelName}",
        f"  FMI version:  {md.fmiVersion}",
        f"  GUID/token:   {md.guid}",
        f"  generator:    {md.generationTool or '-'}",
        f"  model exchange: {md.numberOfContinuousStates} states, {md.numberOfEventIndicators} event "
        f"indicators, needsCompletedIntegratorStep={me.needsCompletedIntegratorStep} "
        "(cosim integrates it: solver cvode | rk4 | euler)",
    ]
    for title, group in (("inputs", inputs), ("outputs", outputs), ("parameters", params)):
        lines.append(f"  {title} ({len(group)}):")
        for p in group.values():
            size = f"[{p.size}]" if p.is_array else ""
            unit = f" [{p.unit}]" if p.unit else ""
            lines.append(f"    {p.name}{size}: {p.fmi_type}{unit}")
    return "\n".join(lines)
