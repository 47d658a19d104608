"""The scenario file: schema (pydantic), loading, variants.

A scenario names components, wires their ports and fixes the communication step; variants
are named partial scenarios deep-merged onto the base. Everything a user can get wrong
is reported with the file, the line and what would be valid.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import ScenarioError
from .yamlsource import YamlSource

_STRICT = ConfigDict(extra="forbid")
NAME = r"^[A-Za-z_][A-Za-z0-9_]*$"


class TimeSpec(BaseModel):
    """Start, stop and communication step, in seconds."""

    model_config = _STRICT
    start: float = 0.0
    stop: float
    step: float

    @field_validator("step")
    @classmethod
    def _positive_step(cls, v):
        if not v > 0 or not math.isfinite(v):
            raise ValueError(f"step must be a positive number of seconds, got {v}")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if not self.stop > self.start:
            raise ValueError(f"stop ({self.stop}) must be after start ({self.start})")
        n = (self.stop - self.start) / self.step
        if abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ValueError(
                f"stop - start ({self.stop - self.start}) is not a whole number of steps of {self.step}"
            )
        return self

    @property
    def n_steps(self) -> int:
        """Number of communication steps: time is an integer tick count, never a float sum."""
        return int(round((self.stop - self.start) / self.step))


class ComponentSpec(BaseModel):
    """One component: an FMU file or a Python class ``module:Class`` (or ``file.py:Class``)."""

    model_config = _STRICT
    fmu: str | None = None
    python: str | None = None
    parameters: dict[str, Any] = Field(default_factory=dict)
    every: int = Field(1, ge=1, description="step once every N communication steps")
    description: str = ""

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.fmu is None) == (self.python is None):
            raise ValueError("give exactly one of 'fmu: path/to/file.fmu' or 'python: module:Class'")
        if self.python is not None and ":" not in self.python:
            raise ValueError(f"python: {self.python!r} must look like 'package.module:ClassName'")
        return self


class EventSpec(BaseModel):
    """At time ``at``, set tunable parameters or unconnected inputs (``component.name: value``)."""

    model_config = _STRICT
    at: float
    set: dict[str, Any]

    @field_validator("set")
    @classmethod
    def _targets(cls, v):
        for key in v:
            if "." not in key:
                raise ValueError(f"event target {key!r} must be 'component.variable'")
        if not v:
            raise ValueError("an event must set at least one value")
        return v


class PhaseSpec(BaseModel):
    """A named time span (approach, rotate, pull...), shaded in reports."""

    model_config = _STRICT
    name: str
    start: float
    stop: float


class PlotSpec(BaseModel):
    """One plot of the report: signals (globs) against optional references."""

    model_config = _STRICT
    title: str
    signals: list[str]
    reference: list[str] = Field(default_factory=list)
    kind: Literal["time", "xy"] = "time"
    unit: str | None = None
    error: bool = True


class ReportSpec(BaseModel):
    model_config = _STRICT
    plots: list[PlotSpec] = Field(default_factory=list)


class Scenario(BaseModel):
    """A fully merged scenario (the base, or the base with one variant applied)."""

    model_config = _STRICT
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    time: TimeSpec
    algorithm: Literal["jacobi", "gauss-seidel"] = "jacobi"
    components: dict[str, ComponentSpec]
    connections: list[str] = Field(default_factory=list)
    record: list[str] | None = None
    events: list[EventSpec] = Field(default_factory=list)
    phases: list[PhaseSpec] = Field(default_factory=list)
    metrics: str | None = Field(None, description="'module:function' computing metrics from the results")
    report: ReportSpec = Field(default_factory=ReportSpec)
    variants: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @field_validator("components")
    @classmethod
    def _names(cls, v):
        if not v:
            raise ValueError("at least one component is required")
        for name in v:
            if not re.match(NAME, name):
                raise ValueError(f"component name {name!r} must be an identifier (letters, digits, _)")
        return v

    @field_validator("variants")
    @classmethod
    def _variant_names(cls, v):
        for name, override in v.items():
            if not re.match(r"^[A-Za-z0-9_.-]+$", name):
                raise ValueError(f"variant name {name!r} may only use letters, digits, '_', '-', '.'")
            if not isinstance(override, dict):
                raise ValueError(f"variant {name!r} must be a mapping of overrides")
            for key in ("name", "variants"):
                if key in override:
                    raise ValueError(f"variant {name!r} cannot override {key!r}")
        return v


CONNECTION = re.compile(r"^\s*(?P<src>[^\s>-][^\s]*)\s*->\s*(?P<dst>[^\s]+)\s*$")


def deep_merge(base: dict, override: dict) -> dict:
    """Mappings merge key by key; anything else in ``override`` replaces the base value."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


class LoadedScenario:
    """A validated scenario file: the base, each variant, and where the file lives."""

    def __init__(self, source: YamlSource, base: Scenario, variants: dict[str, Scenario]):
        self.source = source
        self.path = source.path.resolve()
        self.folder = self.path.parent
        self.base = base
        self.variants = variants
        self.hash = hashlib.sha256(source.text.encode()).hexdigest()
        self.extra_overrides: dict = {}  # applied on top of every variant (sweeps, --set)

    @property
    def name(self) -> str:
        return self.base.name

    def variant_names(self) -> list[str]:
        return list(self.variants) or ["base"]

    def get(self, variant: str | None) -> Scenario:
        """The merged scenario of ``variant`` (None or 'base' for the base)."""
        if variant in (None, "base"):
            return self.base
        if variant not in self.variants:
            valid = ", ".join(["base", *self.variants])
            raise ScenarioError(
                f"unknown variant {variant!r}; this scenario has: {valid}", where=str(self.path)
            )
        return self.variants[variant]

    def overrides(self, variant: str | None) -> dict:
        """What this variant changes relative to the file's base (plus any extra overrides)."""
        own = {} if variant in (None, "base") else self.base.variants[variant]
        return deep_merge(own, self.extra_overrides)

    def resolve(self, relative: str) -> Path:
        """Resolve a path written in the scenario against the scenario's folder."""
        p = Path(relative).expanduser()
        return p if p.is_absolute() else (self.folder / p)

    def with_overrides(self, overrides: dict) -> "LoadedScenario":
        """A copy with ``overrides`` (a partial scenario) merged onto the base and on top of
        every variant, validated like the file itself (used by parameter sweeps)."""
        if not overrides:
            return self
        if "name" in overrides or "variants" in overrides:
            raise ScenarioError("overrides cannot change 'name' or 'variants'", where=str(self.path))
        data = {k: v for k, v in self.source.data.items() if k != "variants"}
        merged = {"base": deep_merge(self.source.data, overrides)}
        merged |= {n: deep_merge(deep_merge(data, o), overrides) for n, o in self.base.variants.items()}
        models = {}
        for name, scenario in merged.items():
            try:
                models[name] = Scenario.model_validate(scenario)
            except ValidationError as exc:
                raise ScenarioError(
                    f"with overrides {json.dumps(overrides, sort_keys=True)} "
                    f"({name}):\n" + _format_errors(exc, self.source)
                ) from None
        new = copy.copy(self)
        new.base = models.pop("base")
        new.variants = models
        new.extra_overrides = deep_merge(self.extra_overrides, overrides)
        return new


def _format_errors(exc: ValidationError, source: YamlSource, prefix: tuple = ()) -> str:
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        # pydantic appends the validator's name for model-level checks; keep data keys only
        dotted = ".".join(str(p) for p in loc) or "(top level)"
        where = source.where(prefix + loc)
        if err["type"] == "extra_forbidden":
            parent = loc[:-1]
            msg = f"unknown key {loc[-1]!r}" + _valid_keys_hint(parent)
            dotted = ".".join(str(p) for p in parent) or "(top level)"
        elif err["type"] == "missing":
            msg = f"missing required key {loc[-1]!r}"
            dotted = ".".join(str(p) for p in loc[:-1]) or "(top level)"
        else:
            msg = err["msg"].removeprefix("Value error, ")
        lines.append(f"{where}: {dotted}: {msg}")
    return "\n".join(lines)


_KEYS = {
    (): Scenario,
    ("time",): TimeSpec,
    ("report",): ReportSpec,
}


def _valid_keys_hint(parent: tuple) -> str:
    model = _KEYS.get(tuple(parent))
    if model is None and len(parent) == 2 and parent[0] == "components":
        model = ComponentSpec
    if model is None and len(parent) == 2 and parent[0] == "events":
        model = EventSpec
    if model is None and len(parent) == 2 and parent[0] == "phases":
        model = PhaseSpec
    if model is None and len(parent) == 3 and parent[:2] == ("report", "plots"):
        model = PlotSpec
    if model is None:
        return ""
    return "; valid keys: " + ", ".join(model.model_fields)


def load_scenario(path: str | Path) -> LoadedScenario:
    """Read, validate and merge a scenario file; raise ScenarioError with file:line on problems."""
    source = YamlSource(Path(path))
    data = source.data
    if not isinstance(data, dict):
        raise ScenarioError(
            "a scenario must be a YAML mapping (name:, time:, components:, ...)", where=str(source.path)
        )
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


def parse_assignment(text: str) -> dict:
    """``'components.ctrl.parameters.kp=50'`` -> ``{'components': {'ctrl': {'parameters': {'kp': 50}}}}``.

    The value is read as YAML (numbers, booleans, lists); after ``components.<name>.parameters.``
    the rest is one parameter name, so FMU names with dots or brackets work.
    """
    import yaml

    path, eq, raw = text.partition("=")
    if not eq or not path.strip():
        raise ScenarioError(
            f"--set {text!r}: expected PATH=VALUE, e.g. components.controller.parameters.model_error=0.0"
        )
    keys = path.strip().split(".")
    if len(keys) > 4 and keys[0] == "components" and keys[2] == "parameters":
        keys = keys[:3] + [".".join(keys[3:])]
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        value = raw
    out: dict = value
    for key in reversed(keys):
        out = {key: out}
    return out


def scenario_fingerprint(scenario: Scenario) -> str:
    """A stable hash of a merged scenario (for run metadata and sweep keys)."""
    blob = json.dumps(scenario.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()
