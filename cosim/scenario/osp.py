"""OSP system structure import (``OspSystemStructure.xml``, libcosim's format) -> the scenario dict.

Read as libcosim's ``osp_config_parser`` reads it:

* ``StartTime``, ``BaseStepSize`` (default 0.1 s, as libcosim) -> ``time``; ``EndTime`` -> the
  stop (else the FMUs' largest default stop time, else start + 1 s), rounded up to a whole
  number of base steps. ``Algorithm`` ``ecco`` (adaptive) is not available: cosim runs fixed
  steps at ``BaseStepSize`` and says so in the log;
* ``Simulators/Simulator`` (name, source FMU relative to the file, stepSize) -> a component;
  ``stepSize`` -> ``every:`` base steps, floored with a warning when it is not a whole multiple
  of ``BaseStepSize`` (as libcosim); ``InitialValues`` (Real, Integer, Enumeration, Boolean,
  String) -> ``parameters:``;
* ``Connections/VariableConnection`` -> a connection, its direction from the FMUs' model
  descriptions as libcosim (the file's ``causality`` attributes only when no description is
  readable: in power bonds they describe the bond's ports). Values pass as they are
  (``unit_conversion: false``), as libcosim passes them;
* ``VariableGroupConnection`` -> one connection per pair of variables of the two groups (nested
  groups pairwise), the groups read from ``<modelName>_OspModelDescription.xml`` beside the FMU
  or beside the system structure (as libcosim);
* ``Functions/LinearTransformation`` fed and read by ``SignalConnection`` s -> a connection with
  ``factor``/``offset`` (``Sum`` and ``VectorSum`` functions are refused).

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
from cosim.scenario.xml import SspError, _parse, _where, osp_decimation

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


_BOOLEANS = {"true": True, "false": False, "1": True, "0": False}


def _value(iv, file):
    """An InitialValue's typed value: Real, Integer, Enumeration (an integer, as libcosim),
    Boolean (true / false / 1 / 0) or String."""
    e = next((c for c in iv if isinstance(c.tag, str)), None)
    tag = e.tag.split("}")[-1] if e is not None else None
    if e is None or tag not in ("Real", "Integer", "Enumeration", "Boolean", "String"):
        raise SspError(
            "an initial value needs a Real, Integer, Enumeration, Boolean or String child",
            where=_where(file, iv),
        )
    raw = e.get("value")
    if raw is None:
        raise SspError("value missing", where=_where(file, e))
    if tag == "String":
        return raw
    if tag == "Boolean":
        if raw.strip() not in _BOOLEANS:
            raise SspError(f"Boolean value {raw!r} must be true, false, 1 or 0", where=_where(file, e))
        return _BOOLEANS[raw.strip()]
    try:
        return float(raw) if tag == "Real" else int(raw)
    except ValueError:
        raise SspError(f"{tag} value {raw!r} is not valid", where=_where(file, e)) from None


def read_osp(path) -> dict:
    path = Path(path).resolve()
    file = str(path)
    root = _parse(read_bounded(path, "OSP system structure file"), file)
    start, base = _header(root, file)
    components, mds, steps = _simulators(root, path, file)
    base = _base_step(base, steps, mds)
    _apply_steps(components, steps, base, file)
    groups = _group_files(components, mds, path)
    connections = _connections(root, file, components, mds, groups)
    end = _text_float(_child(root, "EndTime"), file)
    if end is not None and not end > start:
        raise SspError(
            f"EndTime {end} is not after StartTime {start}", where=_where(file, _child(root, "EndTime"))
        )
    stop = end if end is not None else _stop_time(mds, start)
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
    """BaseStepSize, else 0.1 s (libcosim's default); it must be > 0."""
    if base is None:
        return 0.1
    if not base > 0:
        raise SspError(f"BaseStepSize {base} must be > 0", where="BaseStepSize")
    return base


def _apply_steps(components: dict, steps: dict, base: float, file: str) -> None:
    """Each simulator's stepSize as ``every`` base steps: floored to a whole multiple of the
    base step (at least 1) with a warning when it is not one, as libcosim."""
    for name, step in steps.items():
        every = osp_decimation(f"{file}: simulator {name}", base, step)
        if every > 1:
            components[name]["every"] = every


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


def _connections(root, file, components, mds, groups=None) -> list:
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
        elif tag == "VariableGroupConnection":
            out.extend(_group_connection(c, w, file, components, mds, groups or {}))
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
    """A VariableConnection as a connection, from the output end to the input end: the
    direction from the model descriptions, as libcosim (the first variable feeds the second
    when it is an output or calculated parameter, else the second feeds the first); the
    ``causality`` attributes of the file only when an FMU's description is not readable (in
    power bonds they describe the bond's ports, not the FMU variables)."""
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
        ends.append((sim, var, v.get("causality")))
    return _directed(ends[0], ends[1], mds, w)


def _directed(a: tuple, b: tuple, mds: dict, where: str) -> dict:
    """The connection between (simulator, variable, file causality) ends ``a`` and ``b``."""
    ca, cb = _causality(mds, a[0], a[1]), _causality(mds, b[0], b[1])
    if ca is None and cb is None:  # no model description to ask: the file's attributes
        ca, cb = a[2], b[2]
    if ca in ("output", "calculatedParameter"):
        src, dst = a, b
    elif ca is not None or cb in ("output", "calculatedParameter"):
        src, dst = b, a
    else:
        src, dst = a, b
    return {"from": f"{src[0]}.{src[1]}", "to": f"{dst[0]}.{dst[1]}", "unit_conversion": False}


def _group_files(components: dict, mds: dict, path: Path) -> dict[str, dict]:
    """Each simulator's variable groups from ``<modelName>_OspModelDescription.xml`` beside its
    FMU, else beside the system structure (as libcosim); simulators without one are absent."""
    out: dict[str, dict] = {}
    for name, spec in components.items():
        md = mds.get(name)
        if md is None:
            continue
        fname = f"{md.modelName}_OspModelDescription.xml"
        for folder in (Path(spec["fmu"]).parent, path.parent):
            f = folder / fname
            if f.exists():
                label = str(f)
                root = _parse(f.read_bytes(), label)
                vg = _child(root, "VariableGroups")
                out[name] = {g.get("name"): _group(g) for g in (_elements(vg) if vg is not None else [])}
                break
    return out


def _elements(el) -> list:
    return [c for c in el if isinstance(c.tag, str)]


def _group(el) -> tuple[list[str], list[tuple]]:
    """A variable group: (its variables' names in order, its nested groups as (name, group))."""
    variables, nested = [], []
    for c in _elements(el):
        if c.tag.split("}")[-1] == "Variable":
            variables.append(c.get("ref"))
        else:
            nested.append((c.get("name"), _group(c)))
    return variables, nested


def _find_group(groups: dict, name: str):
    """A group by name, at the top or nested at any depth (libcosim searches the nested ones)."""
    if name in groups:
        return groups[name]
    for _, nested in groups.values():
        found = _find_group(dict(nested), name)
        if found is not None:
            return found
    return None


def _group_connection(c, w, file, components, mds, groups) -> list[dict]:
    """A VariableGroupConnection: the groups' variables connected pairwise in order, nested groups
    pairwise in order (same sizes), each direction from the model descriptions."""
    vgs = _children(c, "VariableGroup")
    if len(vgs) != 2:
        raise SspError("a VariableGroupConnection needs two VariableGroup elements", where=w)
    found = []
    for v in vgs:
        sim, name = v.get("simulator"), v.get("name")
        if sim not in components:
            raise SspError(
                f"unknown simulator {sim!r}; simulators: {', '.join(components)}", where=_where(file, v)
            )
        if sim not in groups:
            raise SspError(
                f"simulator {sim!r} has no <modelName>_OspModelDescription.xml beside its FMU or this "
                "file: its variable groups are unknown",
                where=_where(file, v),
            )
        g = _find_group(groups[sim], name)
        if g is None:
            raise SspError(
                f"simulator {sim!r} has no variable group {name!r}; its groups: {', '.join(groups[sim])}",
                where=_where(file, v),
            )
        found.append((sim, name, g))
    return _pair_groups(found[0], found[1], mds, w)


def _pair_groups(a: tuple, b: tuple, mds: dict, where: str) -> list[dict]:
    (sa, na, (va, ga)), (sb, nb, (vb, gb)) = a, b
    if len(ga) != len(gb) or len(va) != len(vb):
        raise SspError(
            f"variable groups {sa}:{na} ({len(va)} variables, {len(ga)} groups) and {sb}:{nb} "
            f"({len(vb)} variables, {len(gb)} groups) differ in size",
            where=where,
        )
    out = []
    for (xa, ya), (xb, yb) in zip(ga, gb):
        out.extend(_pair_groups((sa, xa, ya), (sb, xb, yb), mds, where))
    for x, y in zip(va, vb):
        out.append(_directed((sa, x, None), (sb, y, None), mds, where))
    return out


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
