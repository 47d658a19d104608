"""The one scenario loader: decides once what kind of file it is given, then validates it.

A YAML scenario (optionally importing an SSP's system with ``ssp:``), an SSP archive or bare
``.ssd``, or an ``OspSystemStructure.xml``; each ends as a :class:`LoadedScenario`.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import cast

import yaml
from pydantic import ValidationError

from cosim.errors import ScenarioError
from cosim.fmi.inputs import open_regular
from cosim.scenario.osp import is_osp, read_osp
from cosim.scenario.schema import DataSource, LoadedScenario, Scenario, _format_errors, deep_merge
from cosim.scenario.ssp import SspReader
from cosim.scenario.yamlsource import YamlSource


def load_scenario(path: str | Path | dict, folder: str | Path = ".") -> LoadedScenario:
    """Read, validate and merge a scenario file (or a scenario dict, whose relative paths are
    resolved against ``folder``); raise ScenarioError with file:line on problems."""
    if isinstance(path, dict):
        source: YamlSource | DataSource = DataSource(path, folder)
    else:
        if Path(path).suffix.lower() in (".ssp", ".ssd") or is_osp(Path(path)):  # SSP / OSP alone
            return load_ssp_scenario(path)
        source = YamlSource(Path(path))
    data = source.data
    if not isinstance(data, dict):
        raise ScenarioError(
            "a scenario must be a YAML mapping (name:, time:, components:, ...)", where=str(source.path)
        )
    if data.get("ssp"):  # import an SSP's system, YAML on top
        source.data = data = merge_into_scenario(data, source.path.parent)
    try:
        base = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format_errors(exc, source)) from None
    variants = {}
    base_data = {k: v for k, v in data.items() if k != "variants"}
    for name, override in base.variants.items():
        merged = deep_merge(base_data, override)
        try:
            variants[name] = Scenario.model_validate(merged)
        except ValidationError as exc:
            raise ScenarioError(
                f"in variant {name!r}:\n" + _format_errors(exc, source, ("variants", name))
            ) from None
    return LoadedScenario(source, base, variants)


def read_ssp(
    path, ssd: str | None = None, parameter_set: str | None = None, allow_external: bool = False
) -> dict:
    """The SSP's system as a partial scenario dict (see cosim/scenario/ssp.py): the archive's
    ``ssd`` (by name; default SystemStructure.ssd), with only the parameter sets named
    ``parameter_set`` if given; its references stay inside the archive unless ``allow_external``.

    An OSP system structure file (``OspSystemStructure.xml``) is read by cosim/scenario/osp.py.
    ``allow_external``: an SSP's references may leave the archive (OSP sources always may).
    """
    if is_osp(Path(path)):
        if ssd or parameter_set:
            raise ScenarioError(
                "ssd: and parameter_set: choose within an SSP archive; an OSP system structure has neither",
                where=str(path),
            )
        return read_osp(path)
    return SspReader(Path(path), ssd=ssd, parameter_set=parameter_set, allow_external=allow_external).read()


def merge_into_scenario(data: dict, folder: Path) -> dict:
    """A scenario dict with ``ssp:`` -> the SSP's system with the YAML merged on top."""
    ref = Path(data["ssp"]).expanduser()
    ssp = read_ssp(
        ref if ref.is_absolute() else folder / ref,
        data.get("ssd"),
        data.get("parameter_set"),
        allow_external=data.get("allow_external") is True,
    )
    merged = dict(data)
    merged["components"] = deep_merge(ssp["components"], data.get("components") or {})
    merged["connections"] = list(ssp["connections"]) + list(data.get("connections") or [])
    merged["time"] = deep_merge(ssp["time"], data.get("time") or {})
    merged.setdefault("name", ssp["name"])
    if not merged.get("description"):
        merged["description"] = ssp["description"]
    return merged


def load_ssp_scenario(
    path, step: float | None = None, ssd: str | None = None, parameter_set: str | None = None
):
    """``cosim run system.ssp``: a LoadedScenario running the SSP alone on its default experiment."""
    path = Path(path)
    ssp = read_ssp(path, ssd, parameter_set)
    data = {
        "name": ssp["name"],
        "description": ssp["description"],
        "ssp": str(path.resolve()),
        **({"ssd": ssd} if ssd else {}),
        **({"parameter_set": parameter_set} if parameter_set else {}),
        "time": dict(ssp["time"]),
    }
    if step is not None:
        data["time"]["step"] = step
    ssp_source = _SspSource(path, data)
    ssp_source.data = merge_into_scenario(data, path.parent)
    # _SspSource duck-types YamlSource (path, data, where); it is not a subclass
    source = cast("YamlSource", ssp_source)
    try:
        base = Scenario.model_validate(ssp_source.data)
    except ValidationError as exc:
        raise ScenarioError(_format_errors(exc, source)) from None
    return LoadedScenario(source, base, {})


class _SspSource:
    """Stands in for a YamlSource when the scenario is an SSP file itself."""

    def __init__(self, path: Path, data: dict):
        self.path = Path(path)
        digest = hashlib.sha256()
        with open_regular(self.path, "SSP file") as fh:
            for block in iter(lambda: fh.read(2**20), b""):
                digest.update(block)
        self.text = yaml.safe_dump(data, sort_keys=False) + f"# {digest.hexdigest()}\n"
        self.data = data

    def line(self, path):
        return None

    def where(self, path) -> str:
        return str(self.path)
