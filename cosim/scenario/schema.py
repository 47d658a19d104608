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
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictInt,
    ValidationError,
    field_validator,
    model_validator,
)

from cosim.checks import MAX_STEPS, real, safe_name_problem
from cosim.errors import ScenarioError
from cosim.scenario.hooks import hook_spec_problem
from cosim.scenario.yamlsource import YamlSource, load_yaml

_STRICT = ConfigDict(extra="forbid")
NAME = r"^[A-Za-z_][A-Za-z0-9_]*$"
#: a finite number of seconds: not a boolean, a string, .inf or .nan
Seconds = Annotated[float, BeforeValidator(lambda v: real(v, "the value"))]
MAX_ERROR_LINES = 12


class TimeSpec(BaseModel):
    """Start, stop and communication step, in seconds."""

    model_config = _STRICT
    start: Seconds = 0.0
    stop: Seconds
    step: Seconds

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
        if not math.isfinite(n) or n > MAX_STEPS:
            raise ValueError(
                f"the run would have {n:.3g} communication steps ((stop - start) / step); "
                f"the limit is {MAX_STEPS:,}: use a larger step or a shorter run"
            )
        if self.step <= 1e-12 * max(abs(self.start), abs(self.stop)):
            raise ValueError(
                f"step {self.step} is too small for times around {max(abs(self.start), abs(self.stop)):g} "
                "(beyond floating-point resolution)"
            )
        if round(n) < 1:
            raise ValueError(
                f"stop - start ({self.stop - self.start}) is shorter than one step of {self.step}"
            )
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
    every: StrictInt = Field(1, ge=1, description="step once every N communication steps")
    description: str = ""
    isolation: Literal["none", "process", "auto"] | None = Field(
        None,
        description="'process': run this FMU in its own process (a crash or hang is "
        "contained); 'auto' (default): only FMUs that embed Python (pythonfmu)",
    )
    timeout: float | None = Field(None, gt=0, description="seconds any one FMI call may take")
    # FMUs: which interface, and for Model Exchange the solver (cosim/components/fmu_me.py)
    interface: Literal["co-simulation", "model-exchange", "scheduled-execution"] | None = None
    solver: Literal["cvode", "rk4", "euler"] | None = None
    tolerance: float | None = Field(None, gt=0, lt=1, description="CVode relative tolerance")
    solver_step: float | None = Field(None, gt=0, description="fixed step of rk4/euler (default: the step)")
    # port aliases: scenario name -> the component's own name (cosim/aliases.py)
    ports: dict[str, str] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.fmu is None) == (self.python is None):
            raise ValueError("give exactly one of 'fmu: path/to/file.fmu' or 'python: module:Class'")
        if self.interface is not None and self.fmu is None:
            raise ValueError("'interface:' applies to FMUs only")
        if self.python is not None and ":" not in self.python:
            raise ValueError(f"python: {self.python!r} must look like 'package.module:ClassName'")
        if self.python is not None and self.isolation == "process":
            raise ValueError(
                "isolation: process applies to FMUs only (a Python block's failures "
                "are exceptions, reported with file and line)"
            )
        if self.fmu is None and (self.interface or self.solver or self.tolerance or self.solver_step):
            raise ValueError("interface, solver, tolerance and solver_step apply to FMUs only")
        if (self.solver or self.tolerance or self.solver_step) and self.interface == "co-simulation":
            raise ValueError(
                "solver, tolerance and solver_step need interface: model-exchange "
                "(a co-simulation FMU integrates itself)"
            )
        return self


class ConnectionSpec(BaseModel):
    """The mapping form of a connection: ``{from: a.x, to: b.u, factor: 2.0, offset: 1.0}``.

    ``b.u = factor * a.x + offset`` (SSP's LinearTransformation), after converting ``a.x`` to
    ``b.u``'s unit when both declare convertible units (``unit_conversion: false`` turns that off).
    """

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    src: str = Field(alias="from")
    dst: str = Field(alias="to")
    factor: float = 1.0
    offset: float = 0.0
    unit_conversion: bool = True

    def text(self) -> str:
        return f"{self.src} -> {self.dst}"


class EventSpec(BaseModel):
    """At time ``at``, set tunable parameters or unconnected inputs (``component.name: value``)."""

    model_config = _STRICT
    at: Seconds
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
    start: Seconds
    stop: Seconds

    @model_validator(mode="after")
    def _ordered(self):
        if not self.stop > self.start:
            raise ValueError(f"phase {self.name!r}: stop ({self.stop}) must be after start ({self.start})")
        return self


class PlotSpec(BaseModel):
    """One plot of the report: signals (globs) against optional references."""

    model_config = _STRICT
    title: str
    signals: list[str]
    reference: list[str] = Field(default_factory=list)
    kind: Literal["time", "xy"] = "time"
    unit: str | None = None
    error: StrictBool = True


class ReportSpec(BaseModel):
    model_config = _STRICT
    plots: list[PlotSpec] = Field(default_factory=list)
    figures: str | None = Field(
        None, description="'module:function' or 'file.py:function' adding figures to the report"
    )

    @field_validator("figures")
    @classmethod
    def _hook(cls, v):
        problem = v is not None and hook_spec_problem(v, "figures")
        if problem:
            raise ValueError(problem)
        return v


class Scenario(BaseModel):
    """A fully merged scenario (the base, or the base with one variant applied)."""

    model_config = _STRICT
    name: str
    description: str = ""
    time: TimeSpec
    algorithm: Literal["jacobi", "gauss-seidel"] = "jacobi"
    components: dict[str, ComponentSpec]
    connections: list[str | dict[str, Any]] = Field(default_factory=list)
    ssp: str | None = Field(None, description="an SSP file (.ssp or .ssd) whose system this scenario imports")
    ssd: str | None = Field(
        None, description="which .ssd of the SSP archive (default SystemStructure.ssd), by name"
    )
    parameter_set: str | None = Field(
        None, description="apply only the SSP parameter sets (ssv:ParameterSet) of this name"
    )
    allow_external: StrictBool = Field(
        False, description="the SSP's references may name files outside its archive (or .ssd folder)"
    )
    record: list[str] | None = None
    record_interval: Seconds | None = Field(
        None,
        description="seconds between recorded rows (a whole number of steps; default: every step); "
        "the components still step at time.step",
    )
    events: list[EventSpec] = Field(default_factory=list)
    phases: list[PhaseSpec] = Field(default_factory=list)
    metrics: str | None = Field(
        None, description="'module:function' or 'file.py:function' computing metrics from the results"
    )
    report: ReportSpec = Field(default_factory=ReportSpec)
    timeout: float | None = Field(None, gt=0, description="wall-clock limit of one run, in seconds")
    variants: dict[str, dict[str, Any]] = Field(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v):
        problem = safe_name_problem(v, "scenario name")
        if problem:
            raise ValueError(problem)
        return v

    @field_validator("record_interval")
    @classmethod
    def _positive_interval(cls, v):
        if v is not None and not v > 0:
            raise ValueError(f"record_interval must be a positive number of seconds, got {v}")
        return v

    @field_validator("metrics")
    @classmethod
    def _hook(cls, v):
        problem = v is not None and hook_spec_problem(v, "metrics")
        if problem:
            raise ValueError(problem)
        return v

    @field_validator("components")
    @classmethod
    def _names(cls, v):
        if not v:
            raise ValueError("at least one component is required")
        for name in v:
            if not re.match(NAME, name):
                raise ValueError(f"component name {name!r} must be an identifier (letters, digits, _)")
        return v

    @field_validator("connections")
    @classmethod
    def _mapping_connections(cls, v):
        # the mapping form is checked here and kept as a plain dict (JSON-friendly run files)
        return [
            c if isinstance(c, str) else ConnectionSpec.model_validate(c).model_dump(by_alias=True) for c in v
        ]

    @field_validator("variants")
    @classmethod
    def _variant_names(cls, v):
        for name, override in v.items():
            problem = safe_name_problem(name, "variant name")
            if problem:
                raise ValueError(problem)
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

    def __init__(self, source: YamlSource | DataSource, base: Scenario, variants: dict[str, Scenario]):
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


def bool_hint(err: Mapping[str, Any]) -> str:
    """A hint for a YAML 1.1 boolean (``off``, ``yes``...) where text or a list was expected."""
    if isinstance(err.get("input"), bool) and err["type"] in ("string_type", "list_type", "dict_type"):
        return " (YAML reads unquoted yes/no/on/off/true/false as booleans; quote it: 'off')"
    return ""


def cap_lines(lines: list[str], limit: int = MAX_ERROR_LINES) -> str:
    """At most ``limit`` lines (one screen), each at most 300 characters."""
    lines = [line if len(line) <= 300 else line[:297] + "..." for line in lines]
    if len(lines) > limit:
        lines = lines[: limit - 1] + [f"... and {len(lines) - limit + 1} more problems"]
    return "\n".join(lines)


def _format_errors(exc: ValidationError, source: YamlSource | DataSource, prefix: tuple = ()) -> str:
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
            msg = err["msg"].removeprefix("Value error, ") + bool_hint(err)
        lines.append(f"{where}: {dotted}: {msg}")
    return cap_lines(lines)


_KEYS: dict[tuple, type[BaseModel]] = {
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


class DataSource:
    """A scenario given as a dict (built in code, e.g. in a notebook): the same interface as
    :class:`YamlSource`; places in messages are dotted key paths instead of file lines."""

    def __init__(self, data: dict, folder: str | Path = "."):
        self.path = Path(folder).resolve() / "<scenario dict>"
        self.data = copy.deepcopy(data)
        self.text = json.dumps(data, sort_keys=True, default=str)

    def line(self, path) -> int | None:
        return None

    def where(self, path) -> str:
        keys = ".".join(str(k) for k in path)
        return f"scenario dict{' at ' + keys if keys else ''}"


def parse_assignment(text: str) -> dict:
    """``'components.ctrl.parameters.kp=50'`` -> ``{'components': {'ctrl': {'parameters': {'kp': 50}}}}``.

    The value is read as YAML (numbers, booleans, lists); after ``components.<name>.parameters.``
    the rest is one parameter name, so FMU names with dots or brackets work.
    """
    path, eq, raw = text.partition("=")
    if not eq or not path.strip():
        raise ScenarioError(
            f"--set {text[:80]!r}: expected PATH=VALUE, e.g. components.controller.parameters.model_error=0.0"
        )
    keys = path.strip().split(".")
    if len(keys) > 4 and keys[0] == "components" and keys[2] == "parameters":
        keys = keys[:3] + [".".join(keys[3:])]
    if not all(k.strip() for k in keys) or len(keys) > 20:
        raise ScenarioError(
            f"--set {path[:80]!r}: PATH must be dotted scenario keys, e.g. time.stop "
            "or components.ctrl.parameters.kp"
        )
    try:
        value, _ = load_yaml(raw, f"--set {path.strip()[:80]}")
    except ScenarioError as exc:
        if "YAML syntax error" not in str(exc):
            raise
        value = raw
    out: dict = value
    for key in reversed(keys):
        out = {key: out}
    return out


def scenario_fingerprint(scenario: Scenario) -> str:
    """A stable hash of a merged scenario (for run metadata and sweep keys)."""
    blob = json.dumps(scenario.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()
