"""FMI conformance, types and transfers: every variable type carried exactly, arrays, start
values per type, typed recording, nothing dropped silently, only driven inputs set.

Uses the C "all types" FMUs (``cosim.testing.types_fmu``: FMI 2.0 ``AllTypes`` and FMI 3.0
``AllTypes3``), compiled once per session, and compares with ``fmpy.simulate_fmu`` where
fmpy can run them.
"""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from cosim.api import run_scenario
from cosim.cli.commands import main
from cosim.errors import ScenarioError
from cosim.ports import coerce_value, parse_start
from cosim.results.store import load_run
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system
from cosim.testing.types_fmu import (
    FMI2_VARS,
    FMI3_VARS,
    I64_START,
    U64_START,
    build_types_fmu,
    expected_output,
)

STEP, STOP = 0.1, 0.5
N = 5


@pytest.fixture(scope="session")
def types2_fmu(fmu_dir):
    return build_types_fmu(2, fmu_dir)


@pytest.fixture(scope="session")
def types3_fmu(fmu_dir):
    return build_types_fmu(3, fmu_dir)


def scenario(folder: Path, data: dict, fmus: list[Path]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for f in fmus:
        shutil.copy(f, folder / f.name)
    data = {"name": "types", "time": {"start": 0.0, "stop": STOP, "step": STEP}, **data}
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(path: Path, **kw):
    [r] = run_scenario(path, out=path.parent / "out", progress=False, report=kw.pop("report", False), **kw)
    return r


def starts(table) -> dict:
    return {v.name: v.start for v in table if v.start is not None}


def echo_pairs(table):
    """(output, source, type, source start) for the outputs that echo an input or parameter."""
    by = {v.name: v for v in table}
    return [(v.name, v.src, v.type, by[v.src].start) for v in table if v.src]


def columns_of(res, name: str, size: int):
    return [res[name]] if size == 1 else [res[f"{name}[{i}]"] for i in range(1, size + 1)]


# -- values -----------------------------------------------------------------------------------


def test_start_values_are_parsed_per_type():
    assert parse_start("Boolean", "false") == [False] and parse_start("Boolean", "true") == [True]
    assert parse_start("Int64", "9007199254740993") == [9007199254740993]
    assert parse_start("UInt64", "18446744073709551615") == [2**64 - 1]
    assert parse_start("Binary", "666f6f") == [b"foo"]
    assert parse_start("String", "a b") == ["a b"]
    assert parse_start("Float64", "1 2 3", 3) == [1.0, 2.0, 3.0]
    assert parse_start("Int32", "7", 3) == [7, 7, 7]
    assert coerce_value("Boolean", "false") is False
    with pytest.raises(ValueError, match="out of range"):
        coerce_value("UInt8", 256)
    with pytest.raises(ValueError, match="not an integer"):
        coerce_value("Int64", 1.5)


# -- inspect ------------------------------------------------------------------------------------


def test_inspect_lists_every_type_size_and_what_is_not_carried(types3_fmu, capsys):
    assert main(["inspect", str(types3_fmu)]) == 0
    out = capsys.readouterr().out
    for t in (
        "Float32",
        "Int8",
        "UInt8",
        "Int16",
        "UInt16",
        "Int32",
        "UInt32",
        "Int64",
        "UInt64",
        "Boolean",
        "Enumeration",
        "String",
        "Binary",
    ):
        assert f"{t}_in: {t}" in out and f"{t}_out: {t}" in out
    assert "Int64_in: Int64 = 9007199254740993" in out
    assert "Boolean_in: Boolean = false" in out and "Binary_in: Binary = 0x666f6f" in out
    assert "vec_in[3]: Float64 = [1.0, 2.0, 3.0]" in out
    assert "mat_in[2,3] (elements mat_in[1]..[6], row-major): Int32" in out
    assert "var_in[3]: Float64" in out  # sized by the structural parameter n
    assert "label: String = 'Set me!'  (tunable)" in out
    assert "not carried (1):" in out and "n: UInt64 structuralParameter" in out


def _xml_only_fmu(path: Path, variables: str) -> Path:
    xml = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Clocked" instantiationToken="{{x}}">
  <CoSimulation modelIdentifier="Clocked"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    {variables}
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"""
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml)
        # validate checks that a binary for this platform is present (it never loads it here)
        zf.writestr("binaries/x86_64-linux/Clocked.so", b"")
    return path


def test_clocks_are_listed_as_not_carried_by_inspect_and_validate(tmp_path, capsys):
    fmu = _xml_only_fmu(
        tmp_path / "Clocked.fmu",
        """
    <Clock name="tick" valueReference="1" causality="input" variability="discrete" intervalVariability="triggered"/>
    <Float64 name="y" valueReference="2" causality="output" variability="discrete" clocks="1"/>
    <Float64 name="z" valueReference="3" causality="output" variability="continuous"/>""",
    )
    assert main(["inspect", str(fmu)]) == 0
    out = capsys.readouterr().out
    assert "not carried (2):" in out
    assert "tick: Clock input -- clocks need event mode" in out
    assert "y: Float64 output -- clocked by clock(s)" in out
    path = scenario(tmp_path, {"components": {"c": {"fmu": "Clocked.fmu"}}}, [])
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "warning: c: not carried: tick (Clock, input): clocks need event mode" in out
    path = scenario(
        tmp_path, {"components": {"c": {"fmu": "Clocked.fmu"}}, "connections": ["c.y -> c.tick"]}, []
    )
    assert main(["validate", str(path)]) == 2
    assert "c.y is not carried by cosim: y (Float64, output): clocked by clock(s)" in capsys.readouterr().err


# -- one FMU, nothing connected --------------------------------------------------------------


@pytest.mark.parametrize("version", [2, 3])
def test_unconnected_inputs_keep_their_start_values_and_are_never_set(
    tmp_path, version, types2_fmu, types3_fmu, capsys
):
    """Boolean inputs start false (the float('false') crash); guarded_in returns Fatal when set, so
    completing proves cosim sets no unconnected input; every output exact for every type."""
    fmu, table = (types2_fmu, FMI2_VARS) if version == 2 else (types3_fmu, FMI3_VARS)
    path = scenario(tmp_path, {"components": {"a": {"fmu": fmu.name}}}, [fmu])
    assert main(["validate", str(path)]) == 0
    r = run(path)
    assert r.ok, r.outcome.stop_reason
    res = r.results
    sizes = {v.name: (3 if v.dims == ("n",) else int(np.prod(v.dims)) if v.dims else 1) for v in table}
    for out, _src, t, start in echo_pairs(table):
        starts_ = start if isinstance(start, list) else [start]
        for col, s in zip(columns_of(res, f"a.{out}", sizes[out]), starts_):
            want = [expected_output(t, s, k) for k in range(N + 1)]
            assert col.tolist() == (want if t not in ("Boolean",) else [float(w) for w in want]), out
    assert res["a.steps"].tolist() == list(range(N + 1))
    if version == 3:
        assert res["a.Int64_out"].dtype == np.int64 and res["a.UInt64_out"].dtype == np.uint64
        assert int(res["a.Int64_out"][0]) == I64_START and int(res["a.UInt64_out"][0]) == U64_START
        assert res["a.Binary_out"][2] == b"foo\x02"
    assert res["a.String_out"][3] == "hello/3" and res["a.label_out"][0] == "Set me!/0"
    # loading the run back gives the same columns, exactly, with the same dtypes
    back = load_run(r.folder)
    assert back.names == res.names
    for name in res.names:
        assert back[name].dtype == res[name].dtype, name
        assert back[name].tolist() == res[name].tolist(), name
    text = (r.folder / "signals.csv").read_text()
    assert "e+" not in text and '"hello/0"' in text


@pytest.mark.parametrize("version", [2, 3])
def test_numeric_outputs_match_fmpy(tmp_path, version, types2_fmu, types3_fmu):
    import fmpy

    fmu = types2_fmu if version == 2 else types3_fmu
    path = scenario(tmp_path, {"components": {"a": {"fmu": fmu.name}}}, [fmu])
    res = run(path).results
    ref = fmpy.simulate_fmu(str(fmu), stop_time=STOP, step_size=STEP, output_interval=STEP)
    for name in ref.dtype.names[1:]:
        values = ref[name]
        if values.ndim >= 2:  # an FMI 3 array; cosim flattens it row-major like FMI
            values = values.reshape(len(values), -1)
            got = np.column_stack(columns_of(res, f"a.{name}", values.shape[1]))
        else:
            got = res[f"a.{name}"]
        np.testing.assert_array_equal(got, values.astype(got.dtype), err_msg=name)


# -- two FMUs, every type connected --------------------------------------------------------------


def _chain(version, table):
    conns = [
        f"a.{v.name} -> b.{v.src}"
        for v in table
        if v.src and next(x for x in table if x.name == v.src).causality == "input"
    ]
    if version == 2:
        conns = [c for c in conns if "[" not in c] + ["a.y -> b.x"]
    return conns


@pytest.mark.parametrize("isolation", ["none", "process"])
@pytest.mark.parametrize("version", [2, 3])
def test_every_type_travels_exactly_between_fmus(tmp_path, version, isolation, types2_fmu, types3_fmu):
    """Also with each FMU in its own process: Int64 through shared memory, String/Binary pickled."""
    fmu, table = (types2_fmu, FMI2_VARS) if version == 2 else (types3_fmu, FMI3_VARS)
    conns = _chain(version, table)
    params = {"label": "from a"} if version == 2 else {"label": "from a", "big": I64_START + 10}
    path = scenario(
        tmp_path,
        {
            "components": {
                "a": {"fmu": fmu.name, "parameters": params, "isolation": isolation},
                "b": {"fmu": fmu.name, "isolation": isolation},
            },
            "connections": conns,
        },
        [fmu],
    )
    r = run(path)
    assert r.ok, r.outcome.stop_reason
    res = r.results
    by = {v.name: v for v in table}
    for out, src, t, start in echo_pairs(table):
        if by[src].causality != "input" or "[" in out:
            continue
        n = 3 if by[out].dims == ("n",) else int(np.prod(by[out].dims)) if by[out].dims else 1
        starts_ = start if isinstance(start, list) else [start]
        for col_a, col_b, s in zip(columns_of(res, f"a.{out}", n), columns_of(res, f"b.{out}", n), starts_):
            # b's input at tick j is a's output at tick j (Jacobi; at t0 too: initialization
            # exchanges values in dependency order); b adds its own k
            want_b = [expected_output(t, expected_output(t, s, 0), 0)] + [
                expected_output(t, expected_output(t, s, k - 1), k) for k in range(1, N + 1)
            ]
            assert col_b.tolist() == (want_b if t != "Boolean" else [float(w) for w in want_b]), out
            assert col_a.tolist()[1] == (
                expected_output(t, s, 1) if t != "Boolean" else float(expected_output(t, s, 1))
            )
    assert res["a.label_out"][1] == "from a/1"
    if version == 3:
        assert res["a.big_out"][2] == I64_START + 12
        assert res["b.Int64_out"][3] == I64_START + 2 + 3 and res["b.Int64_out"].dtype == np.int64


def test_integer_widening_connects_narrowing_is_refused(tmp_path, types3_fmu):
    base = {"components": {"a": {"fmu": types3_fmu.name}, "b": {"fmu": types3_fmu.name}}}
    ok = scenario(
        tmp_path / "ok",
        {
            **base,
            "connections": [
                "a.Int32_out -> b.Int64_in",
                "a.UInt8_out -> b.UInt64_in",
                "a.Int8_out -> b.Int16_in",
            ],
            "record": ["b.Int64_out", "b.UInt64_out", "b.Int16_out"],
        },
        [types3_fmu],
    )
    res = run(ok).results
    assert res["b.Int64_out"].tolist()[1:3] == [-2000000000 + 1, -2000000000 + 1 + 2]
    assert res["b.UInt64_out"].tolist()[1] == 200 + 1 and res["b.Int16_out"].tolist()[1] == -100 + 1
    for conn, words in (
        ("a.Int64_out -> b.Int32_in", ["Int64", "Int32", "do not all fit"]),
        ("a.UInt64_out -> b.Int64_in", ["UInt64", "Int64"]),
        ("a.Float64_out -> b.Int32_in", ["Float64 cannot drive Int32"]),
        ("a.String_out -> b.Binary_in", ["String cannot drive Binary"]),
        ("a.vec_out -> b.mat_in", ["Float64"]),
        ("a.vec_out -> b.var_in[1]", ["size mismatch"]),
    ):
        bad = scenario(tmp_path / "bad", {**base, "connections": [conn]}, [types3_fmu])
        with pytest.raises(ScenarioError) as exc:
            build_system(load_scenario(bad))
        for w in words:
            assert w in str(exc.value), (conn, str(exc.value))


def test_array_elements_connect_one_by_one(tmp_path, types3_fmu):
    path = scenario(
        tmp_path,
        {
            "components": {"a": {"fmu": types3_fmu.name}, "b": {"fmu": types3_fmu.name}},
            "connections": ["a.mat_out[6] -> b.mat_in[1]", "a.vec_out[2] -> b.var_in[3]"],
            "record": ["b.mat_out", "b.var_out", "b.mat_in"],
        },
        [types3_fmu],
    )
    res = run(path).results
    # b.mat_in[1] follows a.mat_out[6] (6 + k); the others keep their start values
    assert res["b.mat_in[1]"].tolist() == [6, 7, 8, 9, 10, 11]
    assert res["b.mat_out[2]"].tolist() == [2 + k for k in range(N + 1)]
    assert res.port("b.mat_out").shape == (N + 1, 6)
    assert res["b.var_out[3]"].tolist()[2] == (2.0 + 1) + 2


# -- parameters, events, what is set ----------------------------------------------------------------


@pytest.mark.parametrize("isolation", ["none", "process"])
def test_typed_parameters_and_events(tmp_path, isolation, types3_fmu):
    path = scenario(
        tmp_path,
        {
            "components": {
                "a": {
                    "fmu": types3_fmu.name,
                    "isolation": isolation,
                    "parameters": {
                        "big": 2**62 + 1,
                        "label": "p",
                        "Boolean_in": True,
                        "mat_in": [[9, 8, 7], [6, 5, 4]],
                        "Binary_in": "0a0b",
                        "UInt64_in": 2**64 - 100,
                        "vec_in[2]": -1.0,
                    },
                }
            },
            "events": [{"at": 0.2, "set": {"a.label": "q", "a.String_in": "bye", "a.Int64_in": -(2**60)}}],
            "record": [
                "a.big_out",
                "a.label_out",
                "a.Boolean_out",
                "a.mat_out",
                "a.Binary_out",
                "a.UInt64_out",
                "a.vec_out",
                "a.String_out",
                "a.Int64_out",
                "a.String_in",
            ],
        },
        [types3_fmu],
    )
    r = run(path)
    assert r.ok, r.outcome.stop_reason
    res = r.results
    assert res["a.big_out"].tolist() == [2**62 + 1 + k for k in range(N + 1)]
    # the event applies at tick 2, after that tick's values were recorded
    assert res["a.label_out"].tolist() == ["p/0", "p/1", "p/2", "q/3", "q/4", "q/5"]
    assert res["a.String_out"].tolist()[1:4] == ["hello/1", "hello/2", "bye/3"]
    assert res["a.String_in"].tolist() == ["hello", "hello", "hello", "bye", "bye", "bye"]
    assert res["a.Int64_out"].tolist()[3] == -(2**60) + 3
    assert res["a.Boolean_out"].tolist() == [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]
    assert res["a.mat_out[1]"][0] == 9 and res["a.mat_out[6]"][1] == 5
    assert res["a.Binary_out"][0] == b"\x0a\x0b\x00"
    assert res["a.UInt64_out"].tolist()[0] == 2**64 - 100
    assert res["a.vec_out[2]"].tolist()[0] == -1.0 and res["a.vec_out[1]"].tolist()[0] == 1.0


def test_bad_typed_values_are_refused_before_running(tmp_path, types3_fmu):
    for params, words in (
        ({"UInt8_in": 300}, ["UInt8_in", "out of the range of UInt8"]),
        ({"Int32_in": 1.5}, ["expected an integer (Int32), got 1.5"]),
        ({"Boolean_in": "maybe"}, ["expected a Boolean (true/false), got 'maybe'"]),
        ({"vec_in": [1, 2]}, ["expected 3 elements, got 2"]),
        ({"n": 4}, ["structural parameter"]),
    ):
        path = scenario(
            tmp_path, {"components": {"a": {"fmu": types3_fmu.name, "parameters": params}}}, [types3_fmu]
        )
        with pytest.raises(ScenarioError) as exc:
            build_system(load_scenario(path))
        for w in words:
            assert w in str(exc.value), (params, str(exc.value))


@pytest.mark.parametrize("version", [2, 3])
def test_guarded_input_fails_when_the_scenario_drives_it(tmp_path, version, types2_fmu, types3_fmu):
    """The guard is real: connecting guarded_in makes the run fail with Fatal."""
    fmu = types2_fmu if version == 2 else types3_fmu
    out = "Real_out" if version == 2 else "Float64_out"
    path = scenario(
        tmp_path,
        {
            "components": {"a": {"fmu": fmu.name}, "b": {"fmu": fmu.name}},
            "connections": [f"a.{out} -> b.guarded_in"],
        },
        [fmu],
    )
    r = run(path)
    assert not r.ok and "Fatal" in r.outcome.stop_reason and "must never be set" in r.outcome.stop_reason


def test_only_connected_inputs_are_set_and_only_used_outputs_read(tmp_path, types3_fmu):
    path = scenario(
        tmp_path,
        {
            "components": {"a": {"fmu": types3_fmu.name}, "b": {"fmu": types3_fmu.name}},
            "connections": ["a.Float64_out -> b.Float64_in", "a.String_out -> b.String_in"],
            "record": ["b.Int64_out"],
        },
        [types3_fmu],
    )
    r = run(path)
    assert r.ok
    system = build_system(load_scenario(path))
    a, b = system.component("a"), system.component("b")
    assert a.read_outputs == {"Float64_out", "String_out"} and b.read_outputs == {"Int64_out"}
    assert b.driven_inputs == {"Float64_in": {0}, "String_in": {0}}
    from cosim.execution.master import Master

    m = Master(system, progress=False)
    assert m.run().status == "completed"
    pulled = sorted(v for c in (a, b) for tr in c._pulls + c._obj_pulls for v in tr.vr)
    pushed = sorted(v for c in (a, b) for tr in c._pushes + c._obj_pushes for v in tr.vr)
    assert pulled == [3, 19, 27] and pushed == [2, 26]


# -- recording, warnings, report -------------------------------------------------------------------


def test_a_run_that_records_nothing_is_flagged(tmp_path, capsys):
    path = scenario(tmp_path, {"components": {"k": {"python": "cosim.blocks:Constant"}}, "record": []}, [])
    assert main(["validate", str(path)]) == 0
    assert "warning: nothing is recorded" in capsys.readouterr().out
    r = run(path)
    meta = json.loads((r.folder / "run.json").read_text())
    assert any("nothing is recorded" in w for w in meta["warnings"])


def test_a_failing_metrics_hook_is_a_warning_in_run_json(tmp_path):
    (tmp_path / "badmetrics.py").write_text("def compute(res, sc):\n    raise RuntimeError('boom')\n")
    import sys

    sys.path.insert(0, str(tmp_path))
    try:
        path = scenario(
            tmp_path,
            {"components": {"k": {"python": "cosim.blocks:Constant"}}, "metrics": "badmetrics:compute"},
            [],
        )
        r = run(path)
    finally:
        sys.path.remove(str(tmp_path))
    meta = json.loads((r.folder / "run.json").read_text())
    assert any("boom" in w for w in meta["warnings"])


def test_report_is_written_for_string_and_int64_signals(tmp_path, types3_fmu):
    path = scenario(
        tmp_path,
        {
            "components": {"a": {"fmu": types3_fmu.name}},
            "record": ["a.String_out", "a.Int64_out", "a.Float64_out", "a.Binary_out"],
        },
        [types3_fmu],
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    html = (tmp_path / "out" / "report.html").read_text()
    assert "could not be read" not in html
    from cosim.report.payload import embedded_figures

    plotted = json.dumps(embedded_figures(html))  # the figure data is compressed in the page
    assert "a.Int64_out" in plotted and "a.String_out" not in plotted
    assert "<code>a.String_out</code>" in html  # text signals are listed, not plotted


def test_typed_rows_can_be_written_in_chunks(tmp_path):
    """The streaming writer's path: Recorder.columns(a, b) + write_signals(..., append=True)."""
    from cosim.execution.recorder import Recorder
    from cosim.results.store import read_columns, write_signals

    wide = np.array([2**62 + 3, -1], dtype=np.int64)
    obj = np.array(["x", b"\x00\xff"], dtype=object)
    rec = Recorder(
        ["f", "i", "u", "s", "b"],
        [0, 0, 1, 0, 1],
        4,
        buses=["float", "wide", "wide", "object", "object"],
        types=["Float64", "Int64", "UInt64", "String", "Binary"],
        wide_bus=wide,
        object_bus=obj,
    )
    bus = np.array([0.5])
    for k in range(4):
        bus[0] = k + 0.5
        wide[0] += 1
        obj[0] = f"s{k}"
        rec.step_complete(k, k * 0.1, bus)
    path = tmp_path / "signals.csv"
    times = np.arange(4) * 0.1
    write_signals(path, times[:2], rec.names, rec.columns(0, 2))
    write_signals(path, times[2:], rec.names, rec.columns(2, 4), append=True)
    _, names, cols = read_columns(path, dict(zip(rec.names, rec.types)))
    ticks, data = rec.filled()
    assert data.shape == (4, 5) and data[1:3][1].tolist() == [2**62 + 5, 2**62 + 6]
    for got, want in zip(cols, data):
        assert got.tolist() == want.tolist()
    assert cols[2].tolist() == [2**64 - 1] * 4 and cols[4].tolist() == [b"\x00\xff"] * 4
