"""OSP system structure import (``OspSystemStructure.xml``, libcosim's format) -> the scenario dict.

The mapping onto a scenario is direct:

* ``Simulators/Simulator`` (name, source FMU relative to the file, stepSize) -> a component;
  ``stepSize`` a multiple of ``BaseStepSize`` -> ``every:``; ``InitialValues`` -> ``parameters:``;
* ``Connections/VariableConnection`` -> a connection; the direction follows the variables'
  ``causality`` attributes, else the FMUs' model descriptions. Values pass as they are
  (``unit_conversion: false``), as libcosim passes them;
* ``Functions/LinearTransformation`` fed and read by ``SignalConnection`` s -> a connection with
  ``factor``/``offset`` (``Sum`` and ``VectorSum`` functions, and group connections, are refused);
* ``StartTime``, ``BaseStepSize`` -> ``time`` (the stop: the FMUs' largest default stop time,
  else start + 1 s). ``Algorithm`` ``ecco`` (adaptive) is not available: cosim runs fixed steps at
  ``BaseStepSize`` and says so in the log.

Errors name the file, the line and the element.
"""

from __future__ import annotations

import logging
import math
import re
from pathlib import Path
from typing import Any

from cosim.errors import ScenarioError
from cosim.fmi.description import peek_description
from cosim.fmi.inputs import check_regular, open_regular, read_bounded
from cosim.scenario.xml import SspError, _parse, _where

OSP_NS = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
log = logging.getLogger("cosim.scenario.osp")


def is_osp(path: Path) -> bool:
    """An .xml file naming OspSystemStructure in its first 2000 bytes (a FIFO or device is not
    opened: it is no OSP file, and the YAML reader refuses it)."""
    if Path(path).suffix.lower() != ".xml":
        return False
    try:
        with open_regular(path, "OSP file") as fh:
            head = fh.read(2000)
    except ScenarioError:
        return False
    return b"OspSystemStructure" in head


def _children(el, tag):
    return [c for c in el if isinstance(c.tag, str) and c.tag.split("}")[-1] == tag]


def _child(el, tag):
    found = _children(el, tag)
    return found[0] if found else None


def _text_float(el, file, default=None):
    if el is None or el.text is None:
        return default
    try:
        return float(el.text.strip())
    except ValueError:
        raise SspError(f"{el.text.strip()!r} is not a number", where=_where(file, el)) from None


def _value(iv, file):
    for tag, conv in (("Real", float), ("Integer", int), ("Boolean", None), ("String", str)):
        e = _child(iv, tag)
        if e is not None:
            raw = e.get("value")
            if raw is None:
                raise SspError("value missing", where=_where(file, e))
            if conv is None:
                if raw not in ("true", "false", "1", "0"):
                    raise SspError(f"Boolean value {raw!r} must be true or false", where=_where(file, e))
                return raw in ("true", "1")
            try:
                return conv(raw)
            except ValueError:
                raise SspError(f"{tag} value {raw!r} is not valid", where=_where(file, e)) from None
    raise SspError("an initial value needs a Real, Integer, Boolean or String child", where=_where(file, iv))


def read_osp(path) -> dict:
    path = Path(path).resolve()
    file = str(path)
    root = _parse(read_bounded(path, "OSP system structure file"), file)
    start, base = _header(root, file)
    components, mds, steps = _simulators(root, path, file)
    base = _base_step(base, steps, mds)
    _apply_steps(components, steps, base, file)
    connections = _connections(root, file, components, mds)
    stop = _stop_time(mds, start)
    n = max(1, math.ceil((stop - start) / base - 1e-9))
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem)
    return {
        "name": name,
        "description": f"OSP system structure {path.name}",
        "components": components,
        "connections": connections,
        "time": {"start": start, "stop": start + n * base, "step": base},
    }


def _header(root, file) -> tuple[float, float | None]:
    """StartTime and BaseStepSize (None when not given) of an OspSystemStructure root."""
    if root.tag.split("}")[-1] != "OspSystemStructure":
        raise SspError("the root element must be OspSystemStructure", where=_where(file, root))
    start = _text_float(_child(root, "StartTime"), file, 0.0)
    base = _text_float(_child(root, "BaseStepSize"), file)
    algo = _child(root, "Algorithm")
    if algo is not None and (algo.text or "").strip() not in ("", "fixedStep"):
        log.warning(
            "%s: algorithm %r is not available; running fixed steps of BaseStepSize",
            file,
            (algo.text or "").strip(),
        )
    return start, base


def _simulators(root, path: Path, file: str) -> tuple[dict, dict, dict]:
    """(component specs, model descriptions, stepSizes given) by simulator name."""
    components, mds, steps = {}, {}, {}
    sims = _child(root, "Simulators")
    if sims is None or not _children(sims, "Simulator"):
        raise SspError("no Simulators/Simulator", where=_where(file, root))
    for s in _children(sims, "Simulator"):
        name, spec, md, step = _simulator(s, path, file)
        mds[name] = md
        if step is not None:
            steps[name] = step
        components[name] = spec
    return components, mds, steps


def _simulator(s, path: Path, file: str) -> tuple[str, dict, Any, float | None]:
    """One Simulator: its name, component spec, model description and stepSize (None: none)."""
    w = _where(file, s)
    name, source = s.get("name"), s.get("source")
    if not name or not source:
        raise SspError("a simulator needs name and source", where=w)
    if not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", name):
        raise SspError(f"simulator name {name!r} must be an identifier to be a cosim component", where=w)
    if re.match(r"^[a-z][a-z0-9+.-]*://", source) and not source.startswith("file:"):
        raise SspError(f"source {source!r}: only FMU files are supported", where=w)
    fmu = (path.parent / source.removeprefix("file:")).resolve()
    if not fmu.exists():
        raise SspError(f"FMU {source!r} not found next to the system structure", where=w)
    check_regular(fmu, "FMU", where=w)  # never open a FIFO or /dev/zero
    spec: dict = {"fmu": str(fmu), "description": f"OSP simulator {name}"}
    md = peek_description(fmu)
    step = s.get("stepSize")
    step_size: float | None = None
    if step is not None:
        try:
            step_size = float(step)
        except ValueError:
            raise SspError(f"stepSize {step!r} is not a number", where=w) from None
    ivs = _child(s, "InitialValues")
    if ivs is not None:
        spec["parameters"] = {iv.get("variable"): _value(iv, file) for iv in _children(ivs, "InitialValue")}
    return name, spec, md, step_size


def _base_step(base: float | None, steps: dict, mds: dict) -> float:
    """BaseStepSize, else the smallest simulator stepSize, else the smallest FMU default step,
    else 0.01."""
    if base is None:
        base = min(steps.values()) if steps else None
    if base is None:
        fmu_steps = [
            m.defaultExperiment.stepSize
            for m in mds.values()
            if m is not None and m.defaultExperiment is not None and m.defaultExperiment.stepSize
        ]
        base = min(float(x) for x in fmu_steps) if fmu_steps else 0.01
    return base


def _apply_steps(components: dict, steps: dict, base: float, file: str) -> None:
    """Each simulator's stepSize as ``every`` base steps (a whole multiple of the base step)."""
    for name, step in steps.items():
        every = step / base
        if abs(every - round(every)) > 1e-9 * max(1.0, every) or round(every) < 1:
            raise SspError(
                f"simulator {name}: stepSize {step} is not a whole multiple of BaseStepSize {base}",
                where=file,
            )
        if round(every) > 1:
            components[name]["every"] = int(round(every))


def _stop_time(mds: dict, start: float) -> float:
    """The latest FMU default stop time, else (or when not after start) start + 1 s."""
    stops = [
        m.defaultExperiment.stopTime
        for m in mds.values()
        if m is not None and m.defaultExperiment is not None and m.defaultExperiment.stopTime
    ]
    stop = max(float(x) for x in stops) if stops else start + 1.0
    if stop <= start:
        stop = start + 1.0
    return stop


def _causality(mds, sim, var):
    md = mds.get(sim)
    if md is None:
        return None
    v = next((x for x in md.modelVariables if x.name == var), None)
    return v.causality if v is not None else None


def _connections(root, file, components, mds) -> list:
    conns = _child(root, "Connections")
    if conns is None:
        return []
    functions = _functions(root, file)
    out = []
    fin: dict[str, list[str]] = {}  # function name -> its input / output ends
    fout: dict[str, list[str]] = {}
    for c in conns:
        if not isinstance(c.tag, str):
            continue
        tag = c.tag.split("}")[-1]
        w = _where(file, c)
        if tag == "VariableConnection":
            out.append(_variable_connection(c, w, file, components, mds))
        elif tag == "SignalConnection":
            fn, end, is_input = _signal_end(c, w, file, components, mds, functions)
            (fin if is_input else fout).setdefault(fn, []).append(end)
        else:
            raise SspError(
                f"{tag} is not supported (VariableConnection and SignalConnection through a "
                "LinearTransformation are)",
                where=w,
            )
    for fn, (factor, offset) in functions.items():
        for src in fin.get(fn, []):
            for dst in fout.get(fn, []):
                out.append(
                    {"from": src, "to": dst, "factor": factor, "offset": offset, "unit_conversion": False}
                )
    return out


def _functions(root, file) -> dict:
    """The LinearTransformation functions by name: (factor, offset)."""
    functions = {}
    fns = _child(root, "Functions")
    if fns is not None:
        for f in fns:
            if not isinstance(f.tag, str):
                continue
            tag = f.tag.split("}")[-1]
            if tag != "LinearTransformation":
                raise SspError(
                    f"function {tag} is not supported (only LinearTransformation)", where=_where(file, f)
                )
            functions[f.get("name")] = (float(f.get("factor", 1.0)), float(f.get("offset", 0.0)))
    return functions


def _variable_connection(c, w, file, components, mds) -> dict:
    """A VariableConnection as a connection, from the output end to the input end."""
    vs = _children(c, "Variable")
    if len(vs) != 2:
        raise SspError("a VariableConnection needs two Variable elements", where=w)
    ends = []
    for v in vs:
        sim, var = v.get("simulator"), v.get("name")
        if sim not in components:
            raise SspError(
                f"unknown simulator {sim!r}; simulators: {', '.join(components)}",
                where=_where(file, v),
            )
        ends.append((sim, var, v.get("causality") or _causality(mds, sim, var)))
    a, b = ends
    if a[2] == "input" or b[2] == "output":
        a, b = b, a
    return {"from": f"{a[0]}.{a[1]}", "to": f"{b[0]}.{b[1]}", "unit_conversion": False}


def _signal_end(c, w, file, components, mds, functions) -> tuple[str, str, bool]:
    """A SignalConnection: (function, the variable ``sim.var``, whether it feeds the function)."""
    sig, var = _child(c, "Signal"), _child(c, "Variable")
    if sig is None or var is None:
        raise SspError("a SignalConnection needs a Signal and a Variable", where=w)
    fn = sig.get("function")
    if fn not in functions:
        raise SspError(f"unknown function {fn!r}", where=_where(file, sig))
    if var.get("simulator") not in components:
        raise SspError(f"unknown simulator {var.get('simulator')!r}", where=_where(file, var))
    end = f"{var.get('simulator')}.{var.get('name')}"
    caus = _causality(mds, var.get("simulator"), var.get("name"))
    return fn, end, caus == "output" or sig.get("name") == "in"
