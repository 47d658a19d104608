"""Expand a sweep into runs: variants x grid points x Monte Carlo samples.

Each run is a variant plus overrides (a partial scenario merged on top of it); its key is a
hash of its canonical JSON (variant, grid point, sample, overrides and the fingerprint of
the merged scenario), so the same run always gets the same key and folder, and a changed
scenario gives new keys. Sample ``i`` draws its values from a generator seeded by
``(seed, i, path)`` -- the same for every variant and grid point, so runs compare in pairs,
and adding a parameter does not change the values of the others.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim.checks import MAX_SWEEP_RUNS, check_recording_memory
from cosim.errors import ScenarioError
from cosim.scenario.hooks import check_hooks
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import LoadedScenario, scenario_fingerprint
from cosim.sweep.spec import SCALED, Distribution, LoadedSweep, split_path
from cosim.system.build import build_system


@dataclass
class Run:
    key: str
    variant: str
    point: int  # grid point index (0 without a grid)
    sample: int | None  # Monte Carlo sample index, or None
    params: dict  # dotted path -> applied value
    scales: dict  # dotted path -> 1 + u, for scale_* distributions
    overrides: dict = field(repr=False, default_factory=dict)


@dataclass
class Plan:
    sweep: LoadedSweep
    scenario: LoadedScenario
    variants: list[str]
    runs: list[Run]
    grid_paths: list[str]
    sampled_paths: list[str]
    longest: dict = field(default_factory=dict)  # variant -> most steps of any of its runs

    @property
    def keys(self) -> list[str]:
        return [r.key for r in self.runs]


def nest(path: str, value) -> dict:
    out = value
    for k in reversed(split_path(path)):
        out = {k: out}
    return out


def _merge_into(target: dict, path: str, value) -> None:
    keys = split_path(path)
    d = target
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = copy.deepcopy(value)


def _lookup(data: dict, path: str):
    """(found, value) for a dotted path in a scenario dump; a new parameter name is allowed."""
    keys = split_path(path)
    d = data
    for i, k in enumerate(keys):
        if not isinstance(d, dict):
            return False, f"{'.'.join(keys[:i])} is not a mapping"
        if k not in d:
            free = (
                i == len(keys) - 1 and len(keys) == 4 and keys[0] == "components" and keys[2] == "parameters"
            )
            if free:
                return True, None
            there = ", ".join(map(str, d)) or "(nothing)"
            at = ".".join(keys[:i]) or "the top level"
            return False, f"no key {k!r} under {at} (there: {there})"
        d = d[k]
    return True, d


def _draw(dist: Distribution, seed: int, sample: int, path: str):
    rng = np.random.default_rng([seed, sample, zlib.crc32(path.encode())])
    kind, a = dist.kind, dist.args
    if kind == "choice":
        return copy.deepcopy(a[int(rng.integers(len(a)))])
    if kind in ("uniform", "scale_uniform"):
        return float(rng.uniform(a[0], a[1]))
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
    return float(rng.normal(a[0], a[1]))  # normal, scale_normal


def run_key(variant: str, point: int, sample: int | None, overrides: dict, fingerprint: str) -> str:
    blob = json.dumps(
        {
            "variant": variant,
            "point": point,
            "sample": sample,
            "overrides": overrides,
            "scenario": fingerprint,
        },
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def make_plan(sweep: LoadedSweep, check: bool = True) -> Plan:
    """Every run of the sweep, in a stable order; bad paths or values raise ScenarioError."""
    spec = sweep.spec
    scenario = load_scenario(sweep.scenario_path)
    variants = _variants(sweep, scenario)
    dumps = {v: scenario.get(v).model_dump(mode="json") for v in variants}
    mc = spec.monte_carlo
    sampled = dict(mc.parameters) if mc else {}
    _check_paths(sweep, dumps, sampled)

    grid_paths = list(spec.grid)
    _check_size(sweep, variants, grid_paths)
    points = list(itertools.product(*(spec.grid[p] for p in grid_paths))) if grid_paths else [()]
    samples: list[int | None] = list(range(mc.samples)) if mc else [None]
    draws: dict[int | None, dict[str, Any]] = {
        s: {p: _draw(d, mc.seed, s, p) for p, d in sampled.items()}  # type: ignore[union-attr]  # ints only with mc
        for s in samples
        if s is not None
    }
    runs: list[Run] = []
    keys: set[str] = set()
    longest: dict[str, int] = {}  # variant -> most communication steps of any of its runs
    for point, values in enumerate(points):
        for sample in samples:
            for v in variants:
                params, scales = _run_values(
                    dict(zip(grid_paths, values)), draws.get(sample), sampled, dumps[v]
                )
                overrides: dict = {}
                for path, value in params.items():
                    _merge_into(overrides, path, value)
                merged = scenario.with_overrides(overrides).get(v)
                longest[v] = max(longest.get(v, 0), merged.time.n_steps)
                key = run_key(v, point, sample, overrides, scenario_fingerprint(merged))
                if key in keys:  # pragma: no cover - point and sample are part of the key
                    raise ScenarioError(f"two runs share the key {key}", where=str(sweep.path))
                keys.add(key)
                runs.append(Run(key, v, point, sample, params, scales, overrides))
    plan = Plan(sweep, scenario, variants, runs, grid_paths, list(sampled), longest)
    if check:
        check_plan(plan)
    return plan


def _variants(sweep: LoadedSweep, scenario) -> list[str]:
    """The variants the sweep runs (all of the scenario's by default), each checked to exist."""
    available = list(scenario.variants) or ["base"]
    variants = sweep.spec.variants if sweep.spec.variants is not None else available
    for i, v in enumerate(variants):
        if v not in available and v != "base":
            raise ScenarioError(
                f"variant {v!r} is not in {scenario.path.name}; it has: {', '.join(available)}",
                where=sweep.where("variants", i),
            )
    return variants


def _check_paths(sweep: LoadedSweep, dumps: dict[str, dict], sampled: dict) -> None:
    """Every grid and Monte Carlo path names a value in each variant (``dumps``); a scaled
    Monte Carlo parameter names a number."""
    for section, paths in (("grid", sweep.spec.grid), ("monte_carlo", sampled)):
        for path in paths:
            where = (
                sweep.where(section, path)
                if section == "grid"
                else sweep.where("monte_carlo", "parameters", path)
            )
            for v, dump in dumps.items():
                found, value = _lookup(dump, path)
                if not found:
                    raise ScenarioError(f"{path!r} is not in the scenario ({v}): {value}", where=where)
                if (
                    section == "monte_carlo"
                    and sampled[path].kind in SCALED
                    and (isinstance(value, bool) or not isinstance(value, (int, float)))
                ):
                    raise ScenarioError(
                        f"{path!r}: {sampled[path].kind} scales the scenario's value, "
                        f"but in {v} it is {value!r}, not a number",
                        where=where,
                    )


def _check_size(sweep: LoadedSweep, variants: list[str], grid_paths: list[str]) -> None:
    """At most MAX_SWEEP_RUNS runs (variants x grid points x samples)."""
    spec = sweep.spec
    mc = spec.monte_carlo
    sizes = [len(spec.grid[p]) for p in grid_paths]
    n_runs = math.prod(sizes) * (mc.samples if mc else 1) * len(variants)
    if n_runs > MAX_SWEEP_RUNS:
        parts = [f"{len(variants)} variant(s)"] + [f"{n} values of {p}" for p, n in zip(grid_paths, sizes)]
        if mc:
            parts.append(f"{mc.samples} samples")
        shown = " x ".join(parts[:6]) + (" x ..." if len(parts) > 6 else "")
        raise ScenarioError(
            f"the sweep has {n_runs:,} runs ({shown}); the limit is "
            f"{MAX_SWEEP_RUNS:,}: split it into several sweeps or use fewer "
            "values or samples",
            where=str(sweep.path),
        )


def _run_values(params: dict, drawn: dict[str, Any] | None, sampled: dict, dump: dict) -> tuple[dict, dict]:
    """One run's parameter values (its grid point's ``params``, then its Monte Carlo draws) and
    the scale factors of the scaled draws: (params, scales)."""
    scales = {}
    for path, d in (drawn or {}).items():
        if sampled[path].kind in SCALED:
            scales[path] = 1.0 + d
            params[path] = _lookup(dump, path)[1] * (1.0 + d)
        else:
            params[path] = d
    return params, scales


def check_plan(plan: Plan) -> None:
    """Build (without running) each variant with the first grid point's and first sample's
    overrides: unknown parameter names, wiring, FMU files -- before anything runs."""

    seen = set()
    for run in plan.runs:
        if run.variant in seen:
            continue
        seen.add(run.variant)
        try:
            loaded = plan.scenario.with_overrides(run.overrides)
            check_hooks(loaded.get(run.variant), loaded.folder, str(loaded.path))  # before any run
            system = build_system(loaded, run.variant)
            # the recording of the variant's longest run must fit in memory
            steps = max(system.n_steps, plan.longest.get(run.variant, 0))
            check_recording_memory(steps, len(system.record_names), len(system.bus))
        except ScenarioError as exc:
            raise ScenarioError(
                f"sweep {plan.sweep.path.name}, run {run.variant} "
                f"{json.dumps(run.params, default=repr)[:200]}: {exc}"
            ) from None
