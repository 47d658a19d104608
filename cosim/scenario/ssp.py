"""SSP 1.0 import: an ``.ssp`` archive (or a bare ``.ssd``) -> the scenario's neutral dict form.

What is read (with lxml; every error names the file, the line and the element):

* ``ssd:System`` and its ``ssd:Elements/ssd:Component`` (FMUs; ``implementation=
  "ModelExchange"`` -> ``interface: model-exchange``), nested ``ssd:System`` elements
  (flattened: ``sub.comp`` becomes the component ``sub_comp``; connections through a
  sub-system's connectors are followed to the components on both sides);
* ``ssd:Connections/ssd:Connection`` with an optional ``ssc:LinearTransformation``
  (factor, offset) and ``suppressUnitConversion``; connector units (``ssc:Real unit=``) with
  the SSD's ``ssd:Units`` definitions (else cosim's unit table) give the unit conversion,
  which the linear transformation follows ("in addition to any unit conversions", SSP 1.0);
* ``ssd:ParameterBindings``: inline ``ssv:ParameterSet`` or ``source="....ssv"``, with
  ``prefix``, an optional ``ssd:ParameterMapping`` (``.ssm``: renames, linear transformations),
  parameter units converted to the FMU variable's unit; bindings on a system name
  ``component.parameter``;
* ``ssd:DefaultExperiment`` (start, stop) -> ``time``; the step is ``--step``, else the
  smallest default step of the FMUs, else (stop - start) / 1000.

The result is a partial scenario: ``{"name", "description", "time", "components",
"connections"}``. A scenario YAML with ``ssp: system.ssp`` is merged on top of it
(components deep-merged, connections appended), so Python blocks, records, events and
variants can be added, naming ports ``component.connector`` as usual.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

from cosim.errors import ScenarioError
from cosim.fmi import cache as fmu_cache
from cosim.fmi.description import peek_description
from cosim.fmi.inputs import check_regular, read_bounded, safe_extract
from cosim.scenario.xml import NS, SspError, _float, _parse, _where, osp_decimation
from cosim.units import DIMS, Unit, parse_unit, unit_of

if TYPE_CHECKING:
    pass

_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
#: the ssc:Annotation type of the OSP annotations (libcosim's ssp_parser)
OSP_ANNOTATION = "com.opensimulationplatform"
log = logging.getLogger("cosim.scenario.ssp")


def _local(el, tag: str) -> list:
    """Children of ``el`` named ``tag`` in any namespace (the OSP annotations' namespace varies)."""
    return [c for c in el if isinstance(c.tag, str) and c.tag.split("}")[-1] == tag]


#: set by ``--allow-external``: SSP references may leave the archive (or the .ssd's folder)
ALLOW_EXTERNAL = False


class _Archive:
    """The files of an SSP: a zip (extracted once per process, checked member by member, into
    cosim's private temporary folder) or a folder with an .ssd.

    References (component sources, .ssv, .ssm) resolve inside the archive, or for a bare
    ``.ssd`` inside its folder; anything else (``../x.fmu``, an absolute path, ``file:///...``,
    a symlink leading out) is refused unless ``allow_external`` (``--allow-external``, or the
    scenario key ``allow_external: true``)."""

    def __init__(self, path: Path, allow_external: bool = False):
        st = check_regular(path, "SSP file")
        self.path = path.resolve()
        self.allow_external = allow_external or ALLOW_EXTERNAL
        if self.path.suffix.lower() == ".ssd":
            self.root, self.ssd = self.path.parent, self.path
            return
        key = hashlib.sha256(f"{self.path}:{st.st_mtime_ns}:{st.st_size}".encode()).hexdigest()[:16]
        base = fmu_cache.root()
        self.root = (base / f"ssp-{key}").resolve()
        if not self.root.is_dir():
            part = Path(tempfile.mkdtemp(prefix=".ssp-part-", dir=base))
            try:
                safe_extract(self.path, part, "SSP archive")
            except BaseException as exc:
                shutil.rmtree(part, ignore_errors=True)
                if isinstance(exc, ScenarioError) and "not a zip archive" in str(exc):
                    raise SspError("not an SSP archive (not a zip file)", where=str(self.path)) from None
                raise
            try:
                part.rename(self.root)
            except OSError:  # extracted concurrently (another thread)
                shutil.rmtree(part, ignore_errors=True)
        self.ssd = self.root / "SystemStructure.ssd"
        if not self.ssd.is_file():
            raise SspError("the archive has no SystemStructure.ssd", where=str(self.path))

    def label(self, file: Path) -> str:
        """How to name a file of the SSP in messages: archive!member or the file itself."""
        if self.path.suffix.lower() == ".ssd":
            return str(file)
        return f"{self.path}!{file.relative_to(self.root).as_posix()}"

    def read(self, file: Path) -> bytes:
        """The bytes of an XML file of the SSP (a regular file, at most COSIM_XML_MAX_BYTES)."""
        return read_bounded(file, "SSP XML file", where=self.label(file))

    def resolve(self, uri: str, where: str, base: Path | None = None) -> Path:
        if re.match(r"^[a-z][a-z0-9+.-]*:", uri) and not uri.startswith("file:"):
            raise SspError(f"only relative references are supported, not {uri!r}", where=where)
        rel = uri.removeprefix("file:")
        if rel.startswith("//"):  # file://host/path or file:///path: absolute
            rel = "/" + rel[2:].partition("/")[2]
        allow = " (--allow-external permits it)"
        if Path(rel).is_absolute() and not self.allow_external:
            raise SspError(f"reference {uri!r} is an absolute path, outside the SSP{allow}", where=where)
        p = ((base or self.root) / rel.removeprefix("./")).resolve()
        if not p.is_relative_to(self.root):
            where_to = "archive" if self.path.suffix.lower() != ".ssd" else "folder of the .ssd"
            if not self.allow_external:
                raise SspError(f"reference {uri!r} leads outside the SSP's {where_to}{allow}", where=where)
            if where_to == "archive" and not Path(rel).is_absolute():  # relative to the .ssp's place
                p = Path(os.path.normpath(self.path / os.path.relpath(p, self.root))).resolve()
        if not p.exists():
            raise SspError(f"referenced file {uri!r} is not in the SSP", where=where)
        check_regular(p, "file referenced by the SSP", where)
        return p


def _units(root, file) -> dict:

    units = {}
    for u in root.findall("ssd:Units/ssc:Unit", NS):
        b = u.find("ssc:BaseUnit", NS)
        if b is None:
            raise SspError("a unit needs a ssc:BaseUnit", where=_where(file, u))
        dims = tuple(int(b.get(d, 0)) for d in DIMS)
        units[u.get("name")] = Unit(dims, _float(b, "factor", file, 1.0), _float(b, "offset", file, 0.0))
    return units


def _typed_value(p, file, ns: str):
    for t in _TYPES:
        e = p.find(f"{ns}:{t}", NS)
        if e is not None:
            if t in ("String", "Binary"):
                return t, e.get("value"), None, e
            raw = e.get("value")
            if raw is None:
                raise SspError(f"{t} value missing", where=_where(file, e))
            if t == "Real":
                return t, _float(e, "value", file), e.get("unit"), e
            if t == "Boolean":
                if raw not in ("true", "false", "1", "0"):
                    raise SspError(f"Boolean value {raw!r} must be true or false", where=_where(file, e))
                return t, raw in ("true", "1"), None, e
            try:
                return t, int(raw), None, e
            except ValueError:
                raise SspError(f"{t} value {raw!r} is not an integer", where=_where(file, e)) from None
    raise SspError(
        "a parameter needs a typed value (ssv:Real, ssv:Integer, ssv:Boolean, ...)", where=_where(file, p)
    )


class SspReader:
    """One .ssd of an SSP (``ssd``: its name in the archive, default SystemStructure.ssd), with
    only the parameter sets named ``parameter_set`` applied when it is given; references stay
    inside the archive (or a bare .ssd's folder) unless ``allow_external``."""

    def __init__(
        self,
        path: Path,
        ssd: str | None = None,
        parameter_set: str | None = None,
        allow_external: bool = False,
    ):
        self.archive = _Archive(Path(path), allow_external)
        self.ssd = self._choose_ssd(ssd) if ssd else self.archive.ssd
        self.parameter_set = parameter_set
        self.set_names: set[str] = set()  # the names of the parameter sets met
        self.file = self.archive.label(self.ssd)
        self.root = _parse(self.archive.read(self.ssd), self.file)
        tag = self.root.tag
        if tag != f"{{{NS['ssd']}}}SystemStructureDescription":
            raise SspError(
                f"the root element must be ssd:SystemStructureDescription (namespace {NS['ssd']}), got {tag}",
                where=_where(self.file, self.root),
            )
        self.units = _units(self.root, self.file)
        self.components: dict[str, dict] = {}
        self.meta: dict[str, tuple] = {}  # component -> (model description, where)
        self.connections: list = []
        self._path_to_name: dict[str, str] = {}  # element path (sub.comp) -> component name
        self._connectors: dict[str, dict] = {}  # element path -> {connector: (kind, unit)}
        self.step_hints: dict[str, float] = {}  # component -> osp:StepSizeHint value

    def _choose_ssd(self, name: str) -> Path:
        """The .ssd named ``name`` (with or without the suffix), as libcosim's ``ssd_file_name``."""
        folder = self.archive.ssd.parent
        file = name if name.lower().endswith(".ssd") else f"{name}.ssd"
        found = sorted(p.name for p in folder.glob("*.ssd"))
        if "/" in file or "\\" in file or file not in found:
            raise SspError(
                f"no {file} in the SSP; its system structures: {', '.join(found) or '(none)'}",
                where=str(self.archive.path),
            )
        return self.archive.resolve(file, str(self.archive.path), folder)

    # -- the whole file ----------------------------------------------------------------------
    def read(self) -> dict:
        system = self.root.find("ssd:System", NS)
        if system is None:
            raise SspError("no ssd:System element", where=_where(self.file, self.root))
        edges: list[tuple] = []
        self._system(system, "", edges, [])
        self._resolve_connections(edges)
        if self.parameter_set is not None and self.parameter_set not in self.set_names:
            raise SspError(
                f"no parameter set named {self.parameter_set!r}; the parameter sets: "
                f"{', '.join(repr(n) for n in sorted(self.set_names)) or '(none)'}",
                where=self.file,
            )
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", self.root.get("name") or system.get("name") or "ssp")
        out = {
            "name": name,
            "description": system.get("description") or self.root.get("description") or "",
            "components": self.components,
            "connections": self.connections,
        }
        out["time"] = self._time()
        return out

    def _time(self) -> dict:
        """``ssd:DefaultExperiment`` start and stop; the step: the OSP annotation's
        ``osp:FixedStepAlgorithm baseStepSize`` (as libcosim; the stop then rounded up to a whole
        number of base steps, as libcosim's fixed steps overshoot it), else the FMUs' smallest
        default step when at least 10 fit into the experiment, else (stop - start) / 1000;
        each component's ``osp:StepSizeHint`` becomes ``every:`` (floored, as libcosim)."""
        de = self.root.find("ssd:DefaultExperiment", NS)
        start = _float(de, "startTime", self.file, 0.0) if de is not None else 0.0
        stop = _float(de, "stopTime", self.file) if de is not None else None
        if stop is None:
            stops = [
                m.defaultExperiment.stopTime
                for m, _ in self.meta.values()
                if m is not None and m.defaultExperiment is not None and m.defaultExperiment.stopTime
            ]
            stop = max(float(x) for x in stops) if stops else start + 1.0
            if stop <= start:
                stop = start + 1.0
        if stop <= start:
            raise SspError(f"stopTime {stop} is not after startTime {start}", where=_where(self.file, de))
        span = stop - start
        base = self._base_step(de)
        if base is not None:
            n = max(1, math.ceil(span / base - 1e-9))
            for name, hint in self.step_hints.items():
                every = osp_decimation(name, base, hint)
                if every > 1:
                    self.components[name]["every"] = every
            return {"start": start, "stop": start + n * base, "step": base}
        steps = [
            float(m.defaultExperiment.stepSize)
            for m, _ in self.meta.values()
            if m is not None and m.defaultExperiment is not None and m.defaultExperiment.stepSize
        ]
        step = min(steps) if steps and min(steps) <= span / 10 else span / 1000
        if self.step_hints:
            log.warning(
                "%s: osp:StepSizeHint without osp:FixedStepAlgorithm: every component steps at %g s",
                self.file,
                step,
            )
        step = span / math.ceil(span / step - 1e-9)  # a whole number of steps
        return {"start": start, "stop": stop, "step": step}

    def _base_step(self, de) -> float | None:
        """``osp:FixedStepAlgorithm baseStepSize`` of the DefaultExperiment's OSP annotation."""
        if de is None:
            return None
        for ann in de.findall("ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") != OSP_ANNOTATION:
                continue
            for algo in _local(ann, "Algorithm"):
                for a in algo:
                    if not isinstance(a.tag, str):
                        continue
                    kind = a.tag.split("}")[-1]
                    if kind != "FixedStepAlgorithm":
                        raise SspError(
                            f"OSP algorithm {kind} is not supported (osp:FixedStepAlgorithm is)",
                            where=_where(self.file, a),
                        )
                    base = _float(a, "baseStepSize", self.file)
                    if base is None or not base > 0:
                        raise SspError(
                            "osp:FixedStepAlgorithm needs baseStepSize > 0", where=_where(self.file, a)
                        )
                    return base
        return None

    def _system(self, system, prefix: str, edges: list, inherited: list) -> None:
        """Components of ``system`` (flattened under ``prefix``) and its connections as edges.

        ``inherited``: parameters bound by enclosing systems, named relative to this one.
        """
        where_sys = _where(self.file, system)
        bindings = self._bindings(system)
        for pname, value, unit, pw in inherited:
            owner, dot, rest = pname.partition(".")
            if dot:
                bindings.setdefault(owner, []).insert(0, (rest, value, unit, pw))
        local = self._elements(system, prefix, edges, bindings)
        for p in bindings:
            if p != "" and p not in local:
                raise SspError(
                    f"parameter binding for {p!r}, which is no element of this system", where=where_sys
                )
        for c in system.findall("ssd:Connections/ssd:Connection", NS):
            edges.append(self._edge(c, prefix, local))

    def _elements(self, system, prefix: str, edges: list, bindings: dict) -> set[str]:
        """Read the components and subsystems of ``system``; returns their names."""
        local: set[str] = set()
        for el in system.findall("ssd:Elements/*", NS):
            tag = el.tag.split("}")[-1]
            name = el.get("name")
            if not name:
                raise SspError("an element needs a name", where=_where(self.file, el))
            local.add(name)
            path = f"{prefix}{name}"
            if tag == "Component":
                self._component(el, path, bindings.get(name, []))
            elif tag == "System":
                self._system(el, f"{path}.", edges, bindings.get(name, []))
            elif tag == "SignalDictionaryReference":
                raise SspError("signal dictionaries are not supported", where=_where(self.file, el))
            else:
                raise SspError(f"unknown element {tag}", where=_where(self.file, el))
        return local

    def _edge(self, c, prefix: str, local: set[str]) -> tuple:
        """One ssd:Connection of the system under ``prefix`` (elements ``local``) as an edge:
        (source, destination, factor, offset, suppress unit conversion, where)."""
        w = _where(self.file, c)
        for attr in ("startConnector", "endConnector"):
            if not c.get(attr):
                raise SspError(f"a connection needs {attr}", where=w)
        s_el, e_el = c.get("startElement"), c.get("endElement")
        for el in (s_el, e_el):
            if el is not None and el not in local:
                raise SspError(
                    f"connection names element {el!r}, which is not in this system "
                    f"(elements: {', '.join(sorted(local)) or '(none)'})",
                    where=w,
                )
        # a connector of this system itself is addressed by the system's own path
        src = (f"{prefix}{s_el}" if s_el else prefix.rstrip("."), c.get("startConnector"))
        dst = (f"{prefix}{e_el}" if e_el else prefix.rstrip("."), c.get("endConnector"))
        factor, offset = 1.0, 0.0
        lt = c.find("ssc:LinearTransformation", NS)
        if lt is None:
            lt = c.find("ssd:LinearTransformation", NS)
        if lt is not None:
            factor, offset = _float(lt, "factor", self.file, 1.0), _float(lt, "offset", self.file, 0.0)
        for other in (
            "BooleanMappingTransformation",
            "IntegerMappingTransformation",
            "EnumerationMappingTransformation",
        ):
            if c.find(f"ssc:{other}", NS) is not None:
                raise SspError(f"ssc:{other} is not supported", where=w)
        suppress = c.get("suppressUnitConversion", "false") in ("true", "1")
        return (src, dst, factor, offset, suppress, w)

    # -- components and parameters -------------------------------------------------------------
    def _component(self, el, path: str, system_params: list) -> None:
        w = _where(self.file, el)
        kind = el.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            raise SspError(f"component type {kind!r} is not supported (only FMUs)", where=w)
        if not el.get("source"):
            raise SspError("a component needs a source (the FMU)", where=w)
        fmu = self.archive.resolve(el.get("source"), w, self.archive.ssd.parent)
        name = re.sub(r"\W", "_", path.replace(".", "_"))
        if not re.match(r"^[A-Za-z_]", name):
            name = f"c_{name}"
        if name in self.components:
            raise SspError(f"two components map to the name {name!r}", where=w)
        spec: dict = {"fmu": str(fmu), "description": f"SSP component {path}"}
        impl = el.get("implementation", "any")
        if impl == "ModelExchange":
            spec["interface"] = "model-exchange"
        elif impl == "CoSimulation":
            spec["interface"] = "co-simulation"

        md = peek_description(fmu)
        self.meta[name] = (md, w)
        hint = self._step_hint(el)
        if hint is not None:
            self.step_hints[name] = hint
        params = {}
        for pname, value, unit, pw in [*system_params, *self._bindings(el).get("", [])]:
            params[pname] = self._param_value(md, pname, value, unit, pw)
        if params:
            spec["parameters"] = params
        self.components[name] = spec
        self._path_to_name[path] = name
        self._connectors[path] = {
            c.get("name"): (c.get("kind"), self._connector_unit(c))
            for c in el.findall("ssd:Connectors/ssd:Connector", NS)
        }

    def _step_hint(self, el) -> float | None:
        """A component's OSP annotation ``osp:StepSizeHint value=`` (its own step, in seconds)."""
        for ann in el.findall("ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") == OSP_ANNOTATION:
                for hint in _local(ann, "StepSizeHint"):
                    value = _float(hint, "value", self.file)
                    if value is None or not value > 0:
                        raise SspError("osp:StepSizeHint needs value > 0", where=_where(self.file, hint))
                    return value
        return None

    def _connector_unit(self, c):
        real = c.find("ssc:Real", NS)
        return real.get("unit") if real is not None else None

    def _param_value(self, md, pname, value, unit, where):
        if unit is None or md is None:
            return value
        var = next((v for v in md.modelVariables if v.name == pname), None)
        target = getattr(var, "unit", None) if var is not None else None
        if not target or target == unit:
            return value
        f, o = self._conversion(unit, target, md, where)
        return f * value + o

    def _conversion(self, src_unit, dst_unit, md_dst, where, md_src=None):
        def unit(name, md):  # unit lookup: SSD definitions first, then the FMU's, then the table
            if name in self.units:
                return self.units[name]
            # unit_of reads the FMU's definitions from a component's ``md``
            return unit_of(SimpleNamespace(md=md), name) if md is not None else parse_unit(name)

        a, b = unit(src_unit, md_src), unit(dst_unit, md_dst)
        if a is None or b is None:
            return 1.0, 0.0
        if a.dims != b.dims:
            raise SspError(
                f"incompatible units: {src_unit!r} cannot be converted to {dst_unit!r}", where=where
            )
        return a.factor / b.factor, (a.offset - b.offset) / b.factor

    def _bindings(self, el) -> dict[str, list]:
        """{element name ('' = this element): [(parameter, value, unit, where)]} of ``el``'s bindings."""
        out: dict[str, list] = {}
        for b in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            w = _where(self.file, b)
            btype = b.get("type", "application/x-ssp-parameter-set")
            if btype != "application/x-ssp-parameter-set":
                raise SspError(f"parameter binding type {btype!r} is not supported", where=w)
            if b.get("sourceBase", "SSD") != "SSD":
                raise SspError("sourceBase='component' is not supported", where=w)
            prefix = b.get("prefix", "")
            sets = []
            if b.get("source"):
                f = self.archive.resolve(b.get("source"), w, self.archive.ssd.parent)
                label = self.archive.label(f)
                root = _parse(self.archive.read(f), label)
                if root.tag != f"{{{NS['ssv']}}}ParameterSet":
                    raise SspError("an .ssv file's root must be ssv:ParameterSet", where=_where(label, root))
                sets.append((root, label))
            for s in b.findall("ssd:ParameterValues/ssv:ParameterSet", NS):
                sets.append((s, self.file))
            self.set_names.update(s.get("name") for s, _ in sets if s.get("name"))
            if self.parameter_set is not None:  # a named set chosen: the others do not apply
                sets = [(s, label) for s, label in sets if s.get("name") == self.parameter_set]
            mapping = self._mapping(b)
            for s, label in sets:
                for p in s.findall("ssv:Parameters/ssv:Parameter", NS):
                    pw = _where(label, p)
                    name = p.get("name")
                    if not name:
                        raise SspError("a parameter needs a name", where=pw)
                    _, value, unit, _ = _typed_value(p, label, "ssv")
                    if name in mapping:
                        name, (f, o) = mapping[name]
                        if isinstance(value, float):
                            value = f * value + o
                    if prefix and name.startswith(prefix):
                        name = name[len(prefix) :]
                    owner, dot, rest = name.partition(".")
                    if el.tag.endswith("}System") and dot:
                        out.setdefault(owner, []).append((rest, value, unit, pw))
                    else:
                        out.setdefault("", []).append((name, value, unit, pw))
        return out

    def _mapping(self, binding) -> dict:
        """ssm: source name -> (target name, (factor, offset))."""
        result = {}
        for m in binding.findall("ssd:ParameterMapping", NS):
            w = _where(self.file, m)
            if m.get("source"):
                f = self.archive.resolve(m.get("source"), w, self.archive.ssd.parent)
                label = self.archive.label(f)
                root = _parse(self.archive.read(f), label)
            else:
                root, label = m.find("ssm:ParameterMapping", NS), self.file
                if root is None:
                    continue
            for e in root.findall("ssm:MappingEntry", NS):
                lt = e.find("ssc:LinearTransformation", NS)
                tr = (
                    (1.0, 0.0)
                    if lt is None
                    else (_float(lt, "factor", label, 1.0), _float(lt, "offset", label, 0.0))
                )
                if not e.get("source") or not e.get("target"):
                    raise SspError("a mapping entry needs source and target", where=_where(label, e))
                result[e.get("source")] = (e.get("target"), tr)
        return result

    # -- connections ----------------------------------------------------------------------------
    def _resolve_connections(self, edges) -> None:
        """Follow connections through system connectors: component output -> component input."""
        names = self._path_to_name
        for src, dst, factor, offset, suppress, w in edges:
            if src[0] not in names:
                continue  # starts at a system connector: reached via others
            chain = [(dst, factor, offset, suppress, w)]
            while chain:
                end, f, o, sup, ww = chain.pop()
                if end[0] in names:
                    self._emit(src, end, f, o, sup, ww)
                    continue
                nexts = [e for e in edges if e[0] == end]  # none: an output of the system
                for _, d2, f2, o2, s2, w2 in nexts:
                    chain.append((d2, f2 * f, f2 * o + o2, sup or s2, w2))

    def _emit(self, src, dst, factor, offset, suppress, where) -> None:
        names = self._path_to_name
        a, b = names[src[0]], names[dst[0]]
        conn: dict = {"from": f"{a}.{src[1]}", "to": f"{b}.{dst[1]}"}
        su = self._connectors.get(src[0], {}).get(src[1], (None, None))[1]
        du = self._connectors.get(dst[0], {}).get(dst[1], (None, None))[1]
        if suppress:
            conn["unit_conversion"] = False
        elif su and du:  # the SSD's connector units decide, not the FMUs'
            if su != du:
                f, o = self._conversion(su, du, self.meta[b][0], where, self.meta[a][0])
                factor, offset = factor * f, factor * o + offset
            conn["unit_conversion"] = False
        if factor != 1.0:
            conn["factor"] = factor
        if offset != 0.0:
            conn["offset"] = offset
        self.connections.append(conn if len(conn) > 2 else f"{conn['from']} -> {conn['to']}")
