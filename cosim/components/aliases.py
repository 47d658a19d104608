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
    """Rename ``comp``'s ports in place (FMU components: CS and ME)."""
    where = f"{where}.ports"
    if comp.kind != "fmu":
        raise ScenarioError(
            "ports: aliases apply to FMU components (a Python block names its own ports)", where=where
        )
    groups = {"input": comp.inputs, "output": comp.outputs, "parameter": comp.parameters}
    settable = getattr(comp, "_settable", {})

    def find(own: str):
        for kind, group in groups.items():
            if own in group:
                return kind, group[own]
        valid = sorted(set(comp.inputs) | set(comp.outputs) | set(comp.parameters))

        raise ScenarioError(
            f"alias target {own!r} is not a port of {comp.name}{closest(own, valid)}; "
            f"ports: {', '.join(valid)}",
            where=where,
        )

    seen: dict[str, str] = {}
    for alias, own in ports.items():
        if own in seen:
            raise ScenarioError(
                f"{own!r} is aliased twice ({seen[own]!r} and {alias!r}); one name per port", where=where
            )
        seen[own] = alias
    whole, elements = _split_map(ports)
    renames = []  # (kind, own name(s), new Port)
    for alias, own in whole.items():
        kind, port = find(own)
        new = copy.copy(port)
        new.name = alias
        renames.append((kind, [own], new))
        if port.is_array:
            for i in range(1, port.size + 1):
                if f"{own}[{i}]" in settable:
                    settable[f"{alias}[{i}]"] = settable[f"{own}[{i}]"]
        elif own in settable:
            settable[alias] = settable[own]
    for base, els in elements.items():
        if base in whole:
            raise ScenarioError(f"{base!r} is aliased both as a whole port and element-wise", where=where)
        indices = sorted(els)
        if indices != list(range(1, len(indices) + 1)):
            raise ScenarioError(
                f"element aliases of {base!r} must cover {base}[1]..{base}[{len(indices)}] "
                f"without gaps, got {indices}",
                where=where,
            )
        found = [find(els[i]) for i in indices]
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
        first = found[0][1]
        new = copy.copy(first)
        new.name, new.size, new.is_array = base, len(indices), True
        new.refs = [r for _, p in found for r in p.refs]
        new.start = [(p.start or [None])[0] for _, p in found]
        renames.append((found[0][0], [els[i] for i in indices], new))
        for i in indices:
            if els[i] in settable:
                settable[f"{base}[{i}]"] = settable[els[i]]
    taken = set()
    for kind, owns, _new in renames:
        for own in owns:
            groups[kind].pop(own, None)
    for kind, _owns, new in renames:
        if new.name in taken or any(new.name in g for g in groups.values()):
            raise ScenarioError(f"alias {new.name!r} clashes with another port of {comp.name}", where=where)
        taken.add(new.name)
        groups[kind][new.name] = new
