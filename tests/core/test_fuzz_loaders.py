"""Property-based: random YAML and random mutations of valid files never crash the loaders.

Scenario files go through the CLI in-process (``cosim validate``): a valid scenario exits 0,
anything else exits 2 with a one-screen ``error:`` message and no traceback. Sweep files go
through ``load_sweep`` + ``make_plan`` (which is what ``cosim sweep`` does before running):
only ``CosimError`` may come out. Deterministic (derandomized), bounded to a few seconds.
"""

import copy
import tempfile
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from cosim.cli.commands import main  # noqa: E402
from cosim.errors import CosimError  # noqa: E402
from cosim.sweep.plan import make_plan  # noqa: E402
from cosim.sweep.spec import load_sweep  # noqa: E402

SETTINGS = settings(
    max_examples=70,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

SCENARIO = {
    "name": "fuzz",
    "time": {"start": 0.0, "stop": 0.1, "step": 0.01},
    "algorithm": "gauss-seidel",
    "components": {
        "src": {"python": "cosim.blocks:Sine", "parameters": {"amplitude": 2.0}},
        "g": {"python": "cosim.blocks:Gain", "parameters": {"k": 2.0}, "every": 2},
    },
    "connections": ["src.y -> g.u"],
    "record": ["g.y", "src.*"],
    "events": [{"at": 0.05, "set": {"g.k": 3.0}}],
    "phases": [{"name": "a", "start": 0.0, "stop": 0.05}],
    "report": {"plots": [{"title": "t", "signals": ["g.y"]}]},
    "variants": {"big": {"components": {"g": {"parameters": {"k": 5.0}}}}},
}

KEYWORDS = [
    "name",
    "time",
    "start",
    "stop",
    "step",
    "components",
    "python",
    "fmu",
    "parameters",
    "every",
    "connections",
    "record",
    "events",
    "at",
    "set",
    "phases",
    "variants",
    "report",
    "plots",
    "off",
    "yes",
    "<<",
    "g",
    "src",
    "k",
    "g.k",
    "src.y -> g.u",
    "grid",
    "monte_carlo",
    "samples",
    "uniform",
    "choice",
    "scenario",
    "time.step",
    "..",
]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(KEYWORDS),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.one_of(st.sampled_from(KEYWORDS), st.text(max_size=6)), children, max_size=4),
    ),
    max_leaves=20,
)

YAML_CHARS = list("ab:-[]{}&*!|>'\"#\n\t %@`,?~019.e<") + [
    "\n  ",
    ": ",
    "- ",
    "&a ",
    "*a",
    "!!int ",
    "!!python/name:os.system ",
]
yaml_text = st.lists(st.sampled_from(YAML_CHARS + KEYWORDS), max_size=60).map("".join)


def paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from paths(v, prefix + (i,))


@st.composite
def mutated(draw, base):
    """A valid document with a few values replaced, keys deleted or added."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        all_paths = [p for p in paths(data) if p]
        if not all_paths:
            break
        path = draw(st.sampled_from(all_paths))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = draw(values)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(KEYWORDS))] = draw(values)
        else:
            parent.append(draw(values))
    return data


def dump(data) -> str:
    try:
        return yaml.safe_dump(data, sort_keys=False)
    except (yaml.YAMLError, RecursionError, ValueError):  # unrepresentable: give it as text
        return repr(data)


@pytest.fixture(scope="module")
def folder():
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


def check_cli_validate(folder: Path, text: str, capsys) -> None:
    path = folder / "scenario.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    capsys.readouterr()
    code = main(["validate", str(path)])
    err = capsys.readouterr().err
    assert code in (0, 2), err
    if code == 2:
        assert err.startswith("error: "), err
        assert "Traceback" not in err and "internal error" not in err, err
        assert len(err.splitlines()) <= 20, err


@SETTINGS
@given(text=yaml_text)
def test_random_yaml_text_as_scenario(folder, capsys, text):
    check_cli_validate(folder, text, capsys)


@SETTINGS
@given(data=values)
def test_random_yaml_document_as_scenario(folder, capsys, data):
    check_cli_validate(folder, dump(data), capsys)


@SETTINGS
@given(data=mutated(SCENARIO))
def test_mutated_scenario(folder, capsys, data):
    check_cli_validate(folder, dump(data), capsys)


@SETTINGS
@given(text=st.text(max_size=40), cut=st.integers(0, 600))
def test_damaged_scenario_text(folder, capsys, text, cut):
    good = dump(SCENARIO)
    check_cli_validate(folder, good[:cut] + text + good[cut:], capsys)


def check_sweep(folder: Path, text: str) -> None:
    (folder / "base.yaml").write_text(dump(SCENARIO))
    path = folder / "sweep.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        make_plan(load_sweep(path))
    except CosimError as exc:
        message = str(exc)
        assert "Traceback" not in message
        assert len(message.splitlines()) <= 20, message


SWEEP = {
    "name": "fz",
    "scenario": "base.yaml",
    "variants": ["big"],
    "grid": {"components.g.parameters.k": [1.0, 2.0], "time.step": [0.01]},
    "monte_carlo": {
        "samples": 2,
        "seed": 3,
        "parameters": {
            "components.src.parameters.amplitude": {"scale_uniform": [-0.1, 0.1]},
            "components.src.parameters.offset": {"choice": [0.0, 1.0]},
        },
    },
}


@SETTINGS
@given(data=mutated(SWEEP))
def test_mutated_sweep(folder, data):
    check_sweep(folder, dump(data))


@SETTINGS
@given(data=st.one_of(values, st.dictionaries(st.sampled_from(KEYWORDS), values, max_size=5)))
def test_random_yaml_document_as_sweep(folder, data):
    check_sweep(folder, dump(data))


@SETTINGS
@given(
    path=st.lists(st.sampled_from(KEYWORDS + ["", "x", "[1]"]), min_size=0, max_size=5).map(".".join),
    value=st.one_of(yaml_text, values.map(dump)),
)
def test_random_set_override(folder, path, value):
    """``--set PATH=VALUE`` as ``cosim run`` applies it, up to building the systems."""
    from cosim.api import build_systems
    from cosim.scenario.loader import load_scenario
    from cosim.scenario.schema import parse_assignment

    (folder / "base.yaml").write_text(dump(SCENARIO))
    loaded = load_scenario(folder / "base.yaml")
    try:
        loaded = loaded.with_overrides(parse_assignment(f"{path}={value}"))
        build_systems(loaded, list(loaded.variants) or [None])
    except CosimError as exc:
        assert len(str(exc).splitlines()) <= 20
