"""Who builds which FMUs: the registry behind ``cosim build-fmus``.

A builder is a callable ``build(out_dir, force=False) -> list[Path]`` that writes its FMUs into
``out_dir`` (only those missing or stale unless ``force``) and returns their paths. Its
``produces`` attribute names the files it writes (set it with :func:`produces`), so that a
missing one can be explained ("build it with 'cosim build-fmus'") without naming any
application in the core.

Packages declare builders as entry points in the group ``cosim.fmu_builders``::

    [project.entry-points."cosim.fmu_builders"]
    door = "cosim.door.build:build_door_fmus"

They are found in the installed metadata and, for a source checkout whose installed metadata
is older than its ``pyproject.toml``, in that ``pyproject.toml`` too (which wins for the same
name). :func:`register` adds one in-process (scripts, tests).
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Protocol, TypeVar

from cosim.errors import CosimError

GROUP = "cosim.fmu_builders"
log = logging.getLogger("cosim")


class BuildFunction(Protocol):
    def __call__(self, out_dir: str | Path, force: bool = False) -> list[Path]: ...


F = TypeVar("F", bound=Callable)


def produces(*file_names: str) -> Callable[[F], F]:
    """Decorator: declare the FMU file names a builder writes."""

    def mark(build: F) -> F:
        build.produces = tuple(file_names)  # type: ignore[attr-defined]
        return build

    return mark


@dataclass(frozen=True)
class Builder:
    """One registered builder: a name and where its function lives (``module:function``)."""

    name: str
    target: str

    def load(self) -> BuildFunction:
        module_name, _, attr = self.target.partition(":")
        obj = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
        return obj  # type: ignore[return-value]

    @property
    def produces(self) -> tuple[str, ...]:
        """The file names this builder writes (empty when it cannot be loaded)."""
        try:
            return tuple(getattr(self.load(), "produces", ()))
        except Exception as exc:  # an application whose optional dependencies are missing
            log.debug("FMU builder %s (%s) cannot be loaded: %s", self.name, self.target, exc)
            return ()


_registered: dict[str, Builder] = {}


def register(name: str, target: str) -> None:
    """Add (or replace) a builder in this process: ``register('mine', 'pkg.fmus:build')``."""
    _registered[name] = Builder(name, target)


def _checkout_entry_points() -> dict[str, str]:
    """Entry points of the group declared in the ``pyproject.toml`` of the source checkout this
    package is imported from (none for an installed wheel, or on Python < 3.11)."""
    pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
    if not pyproject.is_file():
        return {}
    try:
        import tomllib
    except ImportError:  # Python 3.10: the installed metadata alone
        return {}
    try:
        project = tomllib.loads(pyproject.read_text(encoding="utf-8")).get("project") or {}
    except (OSError, ValueError):
        return {}
    if project.get("name") != "cosim":
        return {}
    return dict((project.get("entry-points") or {}).get(GROUP) or {})


def builders() -> dict[str, Builder]:
    """Every known builder by name: installed entry points, the checkout's, then registered."""
    found = {ep.name: Builder(ep.name, ep.value) for ep in metadata.entry_points(group=GROUP)}
    found.update({name: Builder(name, target) for name, target in _checkout_entry_points().items()})
    found.update(_registered)
    return found


def built_file_names() -> set[str]:
    """File names that some builder writes (for the hint when such an FMU is missing)."""
    return {name for b in builders().values() for name in b.produces}


def build_fmus(
    out_dir: str | Path = "fmus", names: Iterable[str] | None = None, force: bool = False
) -> dict[str, list[Path]]:
    """Run the builders (all, or those named) into ``out_dir``; their paths by builder name."""
    known = builders()
    chosen = list(known) if names is None else list(names)
    unknown = [n for n in chosen if n not in known]
    if unknown:
        raise CosimError(
            f"no FMU builder named {', '.join(map(repr, unknown))}; known: "
            f"{', '.join(sorted(known)) or 'none'}"
        )
    return {name: list(known[name].load()(out_dir, force=force)) for name in chosen}
