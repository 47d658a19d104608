"""Expanding a sweep: grid x samples x variants, seeded and paired samples, stable keys."""

import copy

from cosim.sweep.plan import make_plan
from cosim.sweep.spec import load_sweep
from sweep_helpers import small_sweep, tracking_scenario, write


def plan_of(folder, sweep, scenario=None):
    return make_plan(load_sweep(write(folder, scenario or tracking_scenario(), sweep)))


def test_grid_times_samples_times_variants(tmp_path):
    plan = plan_of(
        tmp_path,
        small_sweep(
            samples=4, grid={"components.ctrl.parameters.kd": [6.0, 10.0], "time.step": [0.001, 0.002]}
        ),
    )
    assert plan.variants == ["model_based", "robust_adaptive"]
    assert len(plan.runs) == 2 * 2 * 4 * 2 and len(set(plan.keys)) == len(plan.runs)
    assert {r.point for r in plan.runs} == {0, 1, 2, 3} and {r.sample for r in plan.runs} == {0, 1, 2, 3}
    first = plan.runs[0]
    assert first.params["components.ctrl.parameters.kd"] == 6.0 and first.params["time.step"] == 0.001
    assert first.overrides["components"]["ctrl"]["parameters"]["kd"] == 6.0
    assert plan.scenario.with_overrides(first.overrides).get(first.variant).time.step == 0.001


def test_samples_are_seeded_reproducible_and_paired_across_variants(tmp_path):
    a = plan_of(tmp_path / "a", small_sweep(samples=5))
    b = plan_of(tmp_path / "b", small_sweep(samples=5))
    assert [r.params for r in a.runs] == [r.params for r in b.runs]
    assert a.keys == b.keys  # same scenario, same parameters
    by = {(r.point, r.sample, r.variant): r for r in a.runs}
    for (point, sample, v), r in by.items():
        other = by[(point, sample, "robust_adaptive" if v == "model_based" else "model_based")]
        assert r.params["components.plant.parameters.m"] == other.params["components.plant.parameters.m"]
        assert r.scales == other.scales  # the same model error ...
        base = 2.0 if v == "model_based" else 2.2  # ... of each variant's own model
        assert (
            abs(
                r.params["components.ctrl.parameters.m_hat"]
                - base * r.scales["components.ctrl.parameters.m_hat"]
            )
            < 1e-12
        )
    masses = [
        r.params["components.plant.parameters.m"]
        for r in a.runs
        if r.variant == "model_based" and r.point == 0
    ]
    assert len(set(masses)) == len(masses) and all(1.5 <= m <= 2.5 for m in masses)
    for r in a.runs:
        assert 0.9 <= r.scales["components.ctrl.parameters.m_hat"] <= 1.1
    other_seed = small_sweep(samples=5)
    other_seed["monte_carlo"]["seed"] = 4
    c = plan_of(tmp_path / "c", other_seed)
    assert [r.params for r in c.runs] != [r.params for r in a.runs]


def test_adding_a_parameter_keeps_the_other_draws(tmp_path):
    sweep = small_sweep(samples=3)
    a = plan_of(tmp_path / "a", sweep)
    more = copy.deepcopy(sweep)
    more["monte_carlo"]["parameters"]["components.plant.parameters.disturbance"] = {"uniform": [0, 1]}
    b = plan_of(tmp_path / "b", more)
    for ra, rb in zip(a.runs, b.runs):
        assert rb.params["components.plant.parameters.m"] == ra.params["components.plant.parameters.m"]


def test_keys_change_with_the_scenario_and_parameter_names_may_be_new(tmp_path):
    a = plan_of(tmp_path / "a", small_sweep())
    changed = tracking_scenario()
    changed["components"]["plant"]["parameters"]["k"] = 6.0
    b = plan_of(tmp_path / "b", small_sweep(), changed)
    assert not set(a.keys) & set(b.keys)
    # 'ki' is not set in the base scenario but is a parameter of the block: allowed
    c = plan_of(tmp_path / "c", small_sweep(grid={"components.ctrl.parameters.ki": [0.0, 5.0]}))
    assert len(c.runs) == 2 * 3 * 2


def test_no_grid_no_samples_runs_each_variant_once(tmp_path):
    plan = plan_of(tmp_path, {"name": "plain", "scenario": "scenario.yaml", "variants": ["robust_adaptive"]})
    assert [(r.variant, r.point, r.sample, r.params) for r in plan.runs] == [("robust_adaptive", 0, None, {})]
