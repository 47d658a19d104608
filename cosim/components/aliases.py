"""Port aliases: the names a scenario uses mapped onto a component's own names.

``ports: {q: joint_position, "base_pose[1]": base_x, "base_pose[2]": base_y}`` on a
component makes ``plant.q`` the FMU's ``joint_position`` port and assembles the FMU scalars
``base_x``, ``base_y`` into the array port ``plant.base_pose``. Connections, records,
events, parameters, metrics and report figures then use the scenario's names; a port
without an alias keeps its own name. Resolved once at build time; nothing changes on the
hot path (a renamed port keeps its value references).
"""

from __future__ import annotations

import copy

from cosim.errors import ScenarioError
from cosim.fmi.description import closest
from cosim.ports import split_element


def _split_map(ports: dict[str, str]):
    whole: dict[str, str] = {}
    elements: dict[str, dict[int, str]] = {}
    for alias, own in ports.items():
        base, index = split_element(alias)
        if index is None:
            whole[alias] = own
        else:
            elements.setdefault(base, {})[index] = own
    return whole, elements


def alias_parameters(ports: dict[str, str], parameters: dict) -> dict:
    """Parameter keys written with aliases -> the component's own names."""
    whole, elements = _split_map(ports)
    out = {}
    for key, value in parameters.items():
        if key in whole:
            out[whole[key]] = value
        elif key in elements:
            els = elements[key]
            values = list(value) if isinstance(value, (list, tuple)) else [value] * len(els)
            for i, v in zip(sorted(els), values):
                out[els[i]] = v
        elif split_element(key)[0] in elements and split_element(key)[1] in elements[split_element(key)[0]]:
            base, i = split_element(key)
            out[elements[base][i]] = value
        else:
            out[key] = value
    return out


def apply_aliases(comp, ports: dict[str, str], where: str) -> None:
    """Rename ``comp``'s ports in place (co-simulation FMU components, in process or isolated)."""
    where = f"{where}.ports"
    if comp.kind != "fmu":
        raise ScenarioError(
            "ports: aliases apply to FMU components (a Python block names its own ports)", where=where
        )
    aliases = _Aliases(comp, where)
    aliases.check_each_port_once(ports)
    whole, elements = _split_map(ports)
    renames = [aliases.whole(alias, own) for alias, own in whole.items()]
    for base, els in elements.items():
        if base in whole:
            raise ScenarioError(f"{base!r} is aliased both as a whole port and element-wise", where=where)
        renames.append(aliases.elements(base, els))
    aliases.install(renames)


class _Aliases:
    """The renames of one component's ports: each a (group, own names, new Port)."""

    def __init__(self, comp, where: str):
        self.comp, self.where = comp, where
        self.groups = {"input": comp.inputs, "output": comp.outputs, "parameter": comp.parameters}
        self.settable = comp._settable  # the FMU adapter's name -> settable variable table

    def find(self, own: str):
        for kind, group in self.groups.items():
            if own in group:
                return kind, group[own]
        comp = self.comp
        valid = sorted(set(comp.inputs) | set(comp.outputs) | set(comp.parameters))
        raise ScenarioError(
            f"alias target {own!r} is not a port of {comp.name}{closest(own, valid)}; "
            f"ports: {', '.join(valid)}",
            where=self.where,
        )

    def check_each_port_once(self, ports: dict[str, str]) -> None:
        seen: dict[str, str] = {}
        for alias, own in ports.items():
            if own in seen:
                raise ScenarioError(
                    f"{own!r} is aliased twice ({seen[own]!r} and {alias!r}); one name per port",
                    where=self.where,
                )
            seen[own] = alias

    def whole(self, alias: str, own: str):
        """``alias`` renames the whole port ``own`` (an array keeps its elements)."""
        kind, port = self.find(own)
        new = copy.copy(port)
        new.name = alias
        settable = self.settable
        if port.is_array:
            for i in range(1, port.size + 1):
                if f"{own}[{i}]" in settable:
                    settable[f"{alias}[{i}]"] = settable[f"{own}[{i}]"]
        elif own in settable:
            settable[alias] = settable[own]
        return kind, [own], new

    def elements(self, base: str, els: dict[int, str]):
        """Scalars ``els`` (index -> own name) assembled into the array port ``base``."""
        where = self.where
        indices = sorted(els)
        if indices != list(range(1, len(indices) + 1)):
            raise ScenarioError(
                f"element aliases of {base!r} must cover {base}[1]..{base}[{len(indices)}] "
                f"without gaps, got {indices}",
                where=where,
            )
        found = [self.find(els[i]) for i in indices]
        kinds = {k for k, _ in found}
        types = {p.fmi_type or p.dtype for _, p in found}
        if len(kinds) > 1 or len(types) > 1:
            raise ScenarioError(
                f"the elements of {base!r} must all be {found[0][0]}s of one type; got "
                + ", ".join(f"{els[i]} ({k}, {p.fmi_type or p.dtype})" for i, (k, p) in zip(indices, found)),
                where=where,
            )
        for i, (_, p) in zip(indices, found):
            if p.size != 1:
                raise ScenarioError(
                    f"{base}[{i}] -> {els[i]}: {els[i]} has {p.size} elements; an element "
                    "alias names one scalar",
                    where=where,
                )
        new = copy.copy(found[0][1])
        new.name, new.size, new.is_array = base, len(indices), True
        new.refs = [r for _, p in found for r in p.refs]
        new.start = [(p.start or [None])[0] for _, p in found]
        for i in indices:
            if els[i] in self.settable:
                self.settable[f"{base}[{i}]"] = self.settable[els[i]]
        return found[0][0], [els[i] for i in indices], new

    def install(self, renames) -> None:
        """Every own name out first, then every alias in (a clash with any port is refused)."""
        groups = self.groups
        taken = set()
        for kind, owns, _new in renames:
            for own in owns:
                groups[kind].pop(own, None)
        for kind, _owns, new in renames:
            if new.name in taken or any(new.name in g for g in groups.values()):
                raise ScenarioError(
                    f"alias {new.name!r} clashes with another port of {self.comp.name}", where=self.where
                )
            taken.add(new.name)
            groups[kind][new.name] = new
