"""Read an FMU's model description once and turn its variables into ports."""

from __future__ import annotations

import difflib
import functools
import zipfile
from pathlib import Path

from fmpy import read_model_description

from ..errors import ScenarioError
from ..ports import Port, canonical_type, split_element

#: FMUs that ``cosim build-fmus`` writes into fmus/
BUILT_BY_COSIM = {"DoorRobot.fmu", "DoorRobot3.fmu", "MassSpringDamper.fmu", "MassSpringDamper3.fmu"}

SUPPORTED_TYPES = {
    "Real",
    "Integer",
    "Enumeration",
    "Boolean",
    "Float64",
    "Float32",
    "Int8",
    "UInt8",
    "Int16",
    "UInt16",
    "Int32",
    "UInt32",
    "Int64",
    "UInt64",
}


def read_description(path: Path, where: str):
    """Model description of a co-simulation FMU; clear errors for everything else.

    Parsed once per file version: validating and then running a scenario, or running
    several variants, reuse the same parsed description.
    """
    if not path.exists():
        hint = " (build it with 'cosim build-fmus')" if path.name in BUILT_BY_COSIM else ""
        raise ScenarioError(f"FMU file not found: {path}{hint}", where=where)
    stat = path.stat()
    return _read_description(str(path.resolve()), stat.st_mtime_ns, stat.st_size, where)


@functools.lru_cache(maxsize=64)
def _read_description(filename: str, mtime_ns: int, size: int, where: str):
    path = Path(filename)
    if not path.exists():
        raise ScenarioError(f"FMU file not found: {path}", where=where)
    if not zipfile.is_zipfile(path):
        raise ScenarioError(f"{path} is not an FMU (not a zip archive)", where=where)
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises plain Exceptions for malformed XML
        raise ScenarioError(f"cannot read the model description of {path}: {exc}", where=where) from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise ScenarioError(
            f"{path} is an FMI {md.fmiVersion} FMU; cosim supports FMI 2.0 and 3.0", where=where
        )
    if md.coSimulation is None:
        raise ScenarioError(
            f"{path} has no Co-Simulation interface (Model Exchange only); export it as a Co-Simulation FMU",
            where=where,
        )
    return md


def _port_of(var, name: str, size: int, refs: list, starts: list, is_array: bool) -> Port:
    causality = var.causality
    if causality == "parameter" or (causality == "local" and var.variability in ("tunable", "fixed")):
        causality = "parameter"
    unit = var.unit or (
        var.declaredType.unit
        if getattr(var, "declaredType", None) is not None and getattr(var.declaredType, "unit", None)
        else ""
    )
    return Port(
        name=name,
        dtype=canonical_type(var.type),
        causality=causality,
        size=size,
        unit=unit or "",
        description=var.description or "",
        refs=refs,
        start=starts,
        fmi_type=var.type,
        is_array=is_array,
    )


def fmu_ports(md) -> tuple[dict[str, Port], dict[str, Port], dict[str, Port], dict]:
    """Inputs, outputs and parameters as ports; ``x[1]..x[n]`` scalars become array port ``x``.

    Also returns a map from every settable scalar name to (variable) for parameters/events.
    """
    groups: dict[str, dict[int, object]] = {}
    scalars: dict[str, object] = {}
    settable: dict[str, object] = {}
    for var in md.modelVariables:
        if var.type not in SUPPORTED_TYPES or getattr(var, "dimensions", None):
            continue
        if var.causality not in ("input", "output", "parameter"):
            continue
        if var.causality in ("input", "parameter") and var.variability != "constant":
            settable[var.name] = var
        base, index = split_element(var.name)
        if index is None:
            scalars[var.name] = var
        else:
            groups.setdefault(base, {})[index] = var
    ports: dict[str, Port] = {}
    for name, var in scalars.items():
        ports[name] = _port_of(var, name, 1, [var.valueReference], [var.start], False)
    for base, elements in groups.items():
        indices = sorted(elements)
        first = elements[indices[0]]
        uniform = (
            indices == list(range(1, len(indices) + 1))
            and base not in ports
            and all(v.type == first.type and v.causality == first.causality for v in elements.values())
        )
        if uniform:
            vs = [elements[i] for i in indices]
            ports[base] = _port_of(
                first, base, len(vs), [v.valueReference for v in vs], [v.start for v in vs], True
            )
        else:  # irregular: keep each element as a scalar port under its own name
            for i in indices:
                v = elements[i]
                ports[v.name] = _port_of(v, v.name, 1, [v.valueReference], [v.start], False)
    inputs = {n: p for n, p in ports.items() if p.causality == "input"}
    outputs = {n: p for n, p in ports.items() if p.causality == "output"}
    params = {n: p for n, p in ports.items() if p.causality == "parameter"}
    return inputs, outputs, params, settable


def closest(name: str, candidates) -> str:
    """'; did you mean X?' for the nearest candidate, or ''."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.5)
    return f"; did you mean {match[0]!r}?" if match else ""


def describe_fmu(path: Path) -> str:
    """A human-readable summary of an FMU for ``cosim inspect``."""
    md = read_description(path, where=str(path))
    inputs, outputs, params, _ = fmu_ports(md)
    lines = [
        f"{path}",
        f"  model:        {md.modelName}",
        f"  FMI version:  {md.fmiVersion}",
        f"  GUID/token:   {md.guid}",
        f"  generator:    {md.generationTool or '-'}",
        f"  description:  {md.description or '-'}",
        f"  co-simulation: canHandleVariableCommunicationStepSize="
        f"{md.coSimulation.canHandleVariableCommunicationStepSize}",
    ]
    if md.defaultExperiment is not None:
        de = md.defaultExperiment
        lines.append(f"  default experiment: start={de.startTime} stop={de.stopTime} step={de.stepSize}")
    for title, group in (("inputs", inputs), ("outputs", outputs), ("parameters", params)):
        lines.append(f"  {title} ({len(group)}):")
        for p in group.values():
            size = f"[{p.size}]" if p.is_array else ""
            unit = f" [{p.unit}]" if p.unit else ""
            start = ""
            if p.start and p.start[0] is not None:
                start = f" = {p.start[0]}" if p.size == 1 else f" = {p.start}"
            desc = f"  -- {p.description}" if p.description else ""
            lines.append(f"    {p.name}{size}: {p.fmi_type}{unit}{start}{desc}")
    return "\n".join(lines)
