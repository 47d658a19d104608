"""Model Exchange with every variable type (String, Binary, Int64/UInt64, arrays), as
co-simulation: the C "all types" FMUs through their Model Exchange interface, against fmpy.

Under Model Exchange the FMU never steps (k = 0): every output echoes its source as it reads
now (``cosim.testing.types_fmu.expected_output(type, value, 0)``).
"""

import shutil

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model
from me_helpers import write_scenario

import cosim
from cosim.testing.types_fmu import FMI2_VARS, FMI3_VARS, build_types_fmu, expected_output

STOP, STEP = 0.3, 0.1


@pytest.fixture(scope="module", params=[2, 3])
def types_fmu(request, fmu_dir):
    return request.param, build_types_fmu(request.param, fmu_dir)


def _run(tmp_path, data):
    path = write_scenario(tmp_path, {"name": "t", "time": {"start": 0, "stop": STOP, "step": STEP}, **data})
    [run] = cosim.run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome.stop_reason
    return run.results


def _fmpy_strings(fmu, version: int, starts: dict, names: list[str]) -> dict:
    """The String outputs fmpy reads from the Model Exchange instance after initialization
    (fmpy's simulate_fmu records numbers only)."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(fmu))
    cls = FMU3Model if version == 3 else FMU2Model
    m = cls(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="fmpy",
    )
    try:
        m.instantiate()
        if version == 2:
            m.setupExperiment(startTime=0.0)
        m.setString([vr[k] for k in starts], list(starts.values()))
        m.enterInitializationMode()
        m.exitInitializationMode()
        got = dict(zip(names, m.getString([vr[n] for n in names])))
        m.terminate()
        m.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    return {k: v.decode() if isinstance(v, bytes) else v for k, v in got.items()}


def test_every_output_type_matches_fmpy(tmp_path, types_fmu):
    """String (and FMI 3: Binary, Int64/UInt64 beyond 2^53, arrays) outputs of an ME run: the
    values the FMU computes, the numbers as fmpy's Model Exchange simulation records them, the
    strings as fmpy reads them (before: KeyError / empty strings / garbage on the float bus)."""
    version, fmu = types_fmu
    table = FMI3_VARS if version == 3 else FMI2_VARS
    real_in = "Float64_in" if version == 3 else "Real_in"
    res = _run(
        tmp_path,
        {
            "components": {
                "f": {
                    "fmu": str(fmu),
                    "interface": "model-exchange",
                    "parameters": {"String_in": "abc", real_in: 2.5, "label": "L"},
                }
            }
        },
    )
    starts = {v.name: v.start for v in table} | {"String_in": "abc", real_in: 2.5, "label": "L"}
    by_name = {v.name: v for v in table}
    checked = 0
    for v in table:
        if v.causality != "output" or v.dims:
            continue
        src = by_name[v.src]
        want = expected_output(v.type, starts[src.name], 0)
        got = res[f"f.{v.name}"]
        assert all(x == want for x in got), (v.name, got, want)
        checked += 1
    assert checked >= (13 if version == 3 else 6)
    if version == 3:
        np.testing.assert_array_equal(res["f.vec_out[2]"], 2.0)
        np.testing.assert_array_equal(res["f.mat_out[6]"], 6)
        assert res["f.UInt64_out"][-1] == expected_output("UInt64", starts["UInt64_in"], 0)
    numbers = [v.name for v in table if v.causality == "output" and v.type in ("Float64", "Int32", "Boolean")]
    numbers = [n for n in numbers if not by_name[n].dims and n != "guarded_in"]
    ref = fmpy.simulate_fmu(
        str(fmu),
        fmi_type="ModelExchange",
        stop_time=STOP,
        output_interval=STEP,
        start_values={real_in: 2.5},
        output=numbers,
    )
    for n in numbers:
        np.testing.assert_allclose(res[f"f.{n}"].astype(float), ref[n][: len(res[f"f.{n}"])].astype(float))
    strings = ["String_out", "label_out"]
    assert _fmpy_strings(fmu, version, {"String_in": "abc", "label": "L"}, strings) == {
        n: res[f"f.{n}"][-1] for n in strings
    }


def test_connected_strings_and_string_events(tmp_path, types_fmu):
    """A co-simulation String output drives an ME String input (set in event mode when it
    changes); an event sets an unconnected ME String input and is recorded."""
    version, fmu = types_fmu
    res = _run(
        tmp_path,
        {
            "components": {
                "cs": {"fmu": str(fmu)},
                "me": {"fmu": str(fmu), "interface": "model-exchange"},
                "me2": {"fmu": str(fmu), "interface": "model-exchange"},
            },
            "connections": ["cs.String_out -> me.String_in"],
            "events": [{"at": 0.2, "set": {"me2.String_in": "late", "me2.label": "L2"}}],
            "record": ["cs.String_out", "me.String_out", "me2.String_in", "me2.String_out", "me2.label_out"],
        },
    )
    # Jacobi: the ME instance integrates step k with the input of t_k and is read at t_k+1
    assert list(res["cs.String_out"]) == [f"hello/{k}" for k in range(4)]
    assert list(res["me.String_out"]) == ["hello/0", "hello/0/0", "hello/1/0", "hello/2/0"]
    # the event applies at tick 2, before the step that starts there: seen from the next row
    assert list(res["me2.String_in"]) == ["hello", "hello", "hello", "late"]
    assert list(res["me2.String_out"]) == ["hello/0", "hello/0", "hello/0", "late/0"]
    assert list(res["me2.label_out"]) == ["Set me!/0", "Set me!/0", "Set me!/0", "L2/0"]
