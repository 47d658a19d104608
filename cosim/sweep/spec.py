"""The sweep file: schema (pydantic) and loading, with file:line error messages.

A sweep names a base scenario and what varies::

    name: door_robustness
    scenario: ../scenarios/paper_numerical.yaml     # relative to this file
    variants: [model_based, robust_adaptive]         # default: all of the scenario's variants
    grid:                                            # every combination (dotted scenario paths)
      components.ctrl.parameters.kp: [10, 20]
      time.step: [0.001, 0.002]
    monte_carlo:                                     # per grid point, seeded, paired across variants
      samples: 200
      seed: 1
      parameters:
        components.plant.parameters.door_mass: {uniform: [20, 30]}
        components.plant.parameters.mu: {normal: [0.1, 0.02]}
        components.ctrl.parameters.m_hat: {scale_uniform: [-0.1, 0.1]}   # base value x (1 + u)
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictInt,
    ValidationError,
    field_validator,
    model_validator,
)

from cosim.checks import describe, real, safe_name_problem
from cosim.errors import ScenarioError
from cosim.scenario.schema import bool_hint, cap_lines
from cosim.scenario.yamlsource import YamlSource

_STRICT = ConfigDict(extra="forbid")

#: distribution name -> (number of arguments, meaning), for messages and SWEEP.md
DISTRIBUTIONS = {
    "uniform": "[low, high]: uniform between low and high",
    "normal": "[mean, std]: normal distribution",
    "loguniform": "[low, high]: log-uniform between low > 0 and high",
    "scale_uniform": "[low, high]: the scenario's value x (1 + u), u uniform in [low, high]",
    "scale_normal": "[mean, std]: the scenario's value x (1 + u), u normal",
    "choice": "[a, b, ...]: one of the listed values, equally likely",
}
SCALED = ("scale_uniform", "scale_normal")
#: a finite number (not a boolean or a string)
Number = Annotated[float, BeforeValidator(lambda v: real(v, "the value"))]


class Distribution(BaseModel):
    """Exactly one of the DISTRIBUTIONS keys."""

    model_config = _STRICT
    uniform: list[Number] | None = None
    normal: list[Number] | None = None
    loguniform: list[Number] | None = None
    scale_uniform: list[Number] | None = None
    scale_normal: list[Number] | None = None
    choice: list[Any] | None = None

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in DISTRIBUTIONS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "give exactly one distribution: " + "; ".join(f"{k}: {v}" for k, v in DISTRIBUTIONS.items())
            )
        kind = given[0]
        args = getattr(self, kind)
        if kind == "choice":
            if not args:
                raise ValueError("choice needs at least one value")
            return self
        if len(args) != 2 or not all(math.isfinite(a) for a in args):
            raise ValueError(f"{kind} takes two finite numbers {DISTRIBUTIONS[kind]}, got {args}")
        a, b = args
        if kind in ("uniform", "scale_uniform", "loguniform") and not a <= b:
            raise ValueError(f"{kind}: low ({a}) must not be above high ({b})")
        if kind == "loguniform" and not a > 0:
            raise ValueError(f"loguniform: low must be > 0, got {a}")
        if kind in ("normal", "scale_normal") and not b >= 0:
            raise ValueError(f"{kind}: std must be >= 0, got {b}")
        return self

    @property
    def kind(self) -> str:
        return next(k for k in DISTRIBUTIONS if getattr(self, k) is not None)

    @property
    def args(self) -> list:
        return getattr(self, self.kind)


class MonteCarloSpec(BaseModel):
    model_config = _STRICT
    samples: StrictInt = Field(ge=1, le=1_000_000)
    seed: StrictInt = Field(0, ge=0, lt=2**63)
    parameters: dict[str, Distribution]

    @field_validator("parameters")
    @classmethod
    def _some(cls, v):
        if not v:
            raise ValueError("monte_carlo needs at least one parameter to sample")
        return v


class SweepReportSpec(BaseModel):
    model_config = _STRICT
    worst: StrictInt = Field(10, ge=0, le=10_000, description="how many worst runs to list")
    run_reports: StrictInt = Field(
        3, ge=0, le=1000, description="write report.html for this many of the worst runs"
    )
    rank_by: str | None = Field(
        None,
        description="metric ranking the worst runs (default: the first metric with a 'better' direction)",
    )
    metrics: list[str] | None = Field(None, description="metrics to plot (default: all numeric)")


class SweepSpec(BaseModel):
    model_config = _STRICT
    name: str
    description: str = ""
    scenario: str = Field(min_length=1)
    variants: list[str] | None = Field(None, min_length=1)
    grid: dict[str, list[Any]] = Field(default_factory=dict)
    monte_carlo: MonteCarloSpec | None = None
    retries: StrictInt = Field(2, ge=0, le=10, description="extra attempts for a run whose worker died")
    report: SweepReportSpec = Field(default_factory=SweepReportSpec)

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v):
        problem = safe_name_problem(v, "sweep name")
        if problem:
            raise ValueError(problem)
        return v

    @field_validator("grid")
    @classmethod
    def _grid(cls, v):
        for path, values in v.items():
            if not values:
                raise ValueError(f"grid {path!r}: give at least one value")
            seen = set()
            for value in values:
                key = json.dumps(value, sort_keys=True, default=repr)
                if key in seen:
                    raise ValueError(f"grid {path!r}: value {describe(value)} is listed twice")
                seen.add(key)
        return v

    @model_validator(mode="after")
    def _paths(self):
        sampled = set(self.monte_carlo.parameters) if self.monte_carlo else set()
        for path in list(self.grid) + list(sampled):
            check_path_syntax(path)
        both = sampled & set(self.grid)
        if both:
            raise ValueError(f"{sorted(both)[0]!r} is both in grid and monte_carlo; vary it in one")
        if self.variants is not None and len(set(self.variants)) != len(self.variants):
            raise ValueError("variants: a variant is listed twice")
        return self


_SEGMENT = re.compile(r"^[A-Za-z0-9_]+$")


def split_path(path: str) -> tuple[str, ...]:
    """``components.ctrl.parameters.kp`` -> its keys; under ``components.<c>.parameters.`` the rest
    is one parameter name (it may contain dots or brackets: ``body.q[1]``)."""
    parts = path.split(".")
    if len(parts) > 4 and parts[0] == "components" and parts[2] == "parameters":
        return (*parts[:3], ".".join(parts[3:]))
    return tuple(parts)


def check_path_syntax(path: str) -> None:
    keys = split_path(path)
    if path in ("variant", "variants"):
        raise ValueError("list the variants under 'variants: [...]', not in grid")
    if keys[0] in ("name", "variants"):
        raise ValueError(f"{path!r}: a sweep cannot change the scenario's {keys[0]!r}")
    plain = keys[:3] if keys[0] == "components" and len(keys) == 4 and keys[2] == "parameters" else keys
    if not all(_SEGMENT.match(k) for k in plain):
        raise ValueError(
            f"{path!r} must be a dotted path of scenario keys, e.g. "
            "'components.ctrl.parameters.kp' or 'time.step' (no list indices)"
        )


def _format(exc: ValidationError, source: YamlSource) -> str:
    lines = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        where = source.where(loc)
        if err["type"] == "extra_forbidden":
            parent = loc[:-1]
            models: dict[tuple, type[BaseModel]] = {
                (): SweepSpec,
                ("monte_carlo",): MonteCarloSpec,
                ("report",): SweepReportSpec,
            }
            model = models.get(parent, Distribution if parent[:2] == ("monte_carlo", "parameters") else None)
            hint = f"; valid keys: {', '.join(model.model_fields)}" if model else ""
            lines.append(
                f"{where}: {'.'.join(map(str, parent)) or '(top level)'}: unknown key {loc[-1]!r}{hint}"
            )
        elif err["type"] == "missing":
            lines.append(
                f"{where}: {'.'.join(map(str, loc[:-1])) or '(top level)'}: missing required key {loc[-1]!r}"
            )
        else:
            lines.append(
                f"{where}: {'.'.join(map(str, loc)) or '(top level)'}: "
                f"{err['msg'].removeprefix('Value error, ')}{bool_hint(err)}"
            )
    return cap_lines(lines)


class LoadedSweep:
    """A validated sweep file and the scenario it points at (not yet checked against it)."""

    def __init__(self, source: YamlSource, spec: SweepSpec):
        self.source = source
        self.path = source.path.resolve()
        self.spec = spec
        p = Path(spec.scenario).expanduser()
        self.scenario_path = p if p.is_absolute() else (self.path.parent / p)

    @property
    def name(self) -> str:
        return self.spec.name

    def where(self, *keys) -> str:
        return self.source.where(keys)


def load_sweep(path: str | Path) -> LoadedSweep:
    source = YamlSource(Path(path))
    if not isinstance(source.data, dict):
        raise ScenarioError(
            "a sweep file must be a YAML mapping (name:, scenario:, grid:, ...)", where=str(source.path)
        )
    if "components" in source.data and "scenario" not in source.data:
        raise ScenarioError(
            "this is a scenario file, not a sweep file; a sweep file names its "
            "scenario ('scenario: path/to/scenario.yaml') and what varies "
            "('grid:' and/or 'monte_carlo:'); see examples/sweeps/",
            where=str(source.path),
        )
    try:
        spec = SweepSpec.model_validate(source.data)
    except ValidationError as exc:
        raise ScenarioError(_format(exc, source)) from None
    return LoadedSweep(source, spec)
