"""The FMI call sequence of initialization, as fmpy's ``simulate_fmu`` makes it (and libcosim:
parameters after ``fmi2SetupExperiment``): cosim's own call log (:mod:`cosim.fmi.calllog`)
compared with fmpy's ``fmi_call_logger`` on the same FMU, for co-simulation in process and
isolated, Model Exchange, FMI 2 and 3; and ``SetupReset``, an FMU that resets its parameters in
``fmi2SetupExperiment`` as 20-sim exports do: its parameters must survive."""

import re

import numpy as np
import pytest
import yaml
from fmpy import simulate_fmu

from cosim.api import run_scenario
from cosim.fmi import calllog
from cosim.testing.conf import build_feedthrough_fmu, build_setup_reset_fmu
from cosim.testing.mefmu import build_me_fmu

#: the calls of the life cycle and of setting variables (getting is not compared: cosim reads
#: the initial outputs in initialization mode, fmpy after it; both are allowed)
_COMPARED = re.compile(
    r"^fmi[23](Instantiate\w*|SetupExperiment|EnterInitializationMode|ExitInitializationMode"
    r"|Set(Real|Integer|Boolean|String|Float64|Int32|Int64|Binary)|Terminate|FreeInstance)$"
)


def _fmpy_calls(fmu, start_values, stop=0.3, step=0.1, **kw) -> list[tuple[str, tuple[int, ...]]]:
    lines: list[str] = []
    simulate_fmu(
        str(fmu),
        stop_time=stop,
        output_interval=step,
        start_values=start_values,
        fmi_call_logger=lines.append,
        **kw,
    )
    out = []
    for line in lines:
        fn = line.split("(", 1)[0]
        if not _COMPARED.match(fn):
            continue
        m = re.search(r"(?:vr|valueReferences)=\[([^\]]*)\]", line)
        vrs = tuple(int(v) for v in m.group(1).split(",") if v.strip()) if m else ()
        out.append((fn, vrs))
    return out


def _cosim_calls(log: calllog.CallLog, instance: str) -> list[tuple[str, tuple[int, ...]]]:
    return [(c.function, c.vrs) for c in log.calls(instance) if _COMPARED.match(c.function)]


def _init_part(calls):
    """Up to and including exitInitializationMode."""
    names = [fn for fn, _ in calls]
    end = next(i for i, fn in enumerate(names) if fn.endswith("ExitInitializationMode"))
    return calls[: end + 1]


def _run(tmp_path, components, stop=0.3, step=0.1, connections=()):
    path = tmp_path / "s.yaml"
    data = {
        "name": "order",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "components": components,
        "connections": list(connections),
    }
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with calllog.recording() as log:
        [run] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert run.ok, run.outcome
    return run, log


@pytest.fixture(scope="module")
def setup_reset(tmp_path_factory):
    return build_setup_reset_fmu(tmp_path_factory.mktemp("sr"))


@pytest.mark.parametrize("isolation", [None, "process"])
def test_parameters_survive_an_fmu_that_resets_them_in_setup_experiment(setup_reset, tmp_path, isolation):
    comp = {"fmu": str(setup_reset), "parameters": {"k": 5.0, "b": 69.0}}
    if isolation:
        comp["isolation"] = isolation
    run, log = _run(tmp_path, {"sr": comp})
    y = np.asarray(run.results["sr.y"])
    ref = simulate_fmu(
        str(setup_reset), stop_time=0.3, output_interval=0.1, start_values={"k": 5.0, "b": 69.0}
    )
    assert np.allclose(ref["y"], 69.0)  # fmpy: k u + b with u = 0
    assert np.array_equal(y, ref["y"]), y  # before the fix: 0 (b reset by fmi2SetupExperiment)
    # and the calls of initialization are fmpy's, in fmpy's order (the log reaches into the host)
    assert _init_part(_cosim_calls(log, "sr")) == _init_part(_fmpy_calls(setup_reset, {"k": 5.0, "b": 69.0}))


@pytest.mark.parametrize("version", [2, 3])
def test_initialization_calls_as_fmpy(tmp_path, version):
    ft = build_feedthrough_fmu(version, tmp_path / "ft")
    params = {"k": 3.0, "b": 0.5, "stop_at": 10.0}
    _, log = _run(tmp_path, {"ft": {"fmu": str(ft), "parameters": params}})
    ours, theirs = _cosim_calls(log, "ft"), _fmpy_calls(ft, params)
    assert _init_part(ours) == _init_part(theirs)
    # the whole life cycle: after initialization nothing is set (no connected input), then
    # terminate and free, as fmpy
    assert [fn for fn, _ in ours[len(_init_part(ours)) :]] == [
        fn for fn, _ in theirs[len(_init_part(theirs)) :]
    ]
    setup = "fmi2SetupExperiment" if version == 2 else None
    names = [fn for fn, _ in ours]
    if setup:
        assert names.index(setup) < names.index("fmi2SetReal") < names.index("fmi2EnterInitializationMode")


def test_connected_input_is_set_inside_initialization_mode(tmp_path):
    ft = build_feedthrough_fmu(2, tmp_path / "ft")
    _, log = _run(
        tmp_path,
        {
            "src": {"python": "cosim.blocks:Constant", "parameters": {"value": 1.5}},
            "ft": {"fmu": str(ft), "parameters": {"k": 3.0}},
        },
        connections=["src.y -> ft.u"],
    )
    init = _init_part(_cosim_calls(log, "ft"))
    names = [fn for fn, _ in init]
    # fmpy: start values before initialization mode, input.apply inside it
    assert names == [
        "fmi2Instantiate",
        "fmi2SetupExperiment",
        "fmi2SetReal",  # k
        "fmi2EnterInitializationMode",
        "fmi2SetReal",  # u, from the connection
        "fmi2ExitInitializationMode",
    ]
    assert init[2][1] == (4,) and init[4][1] == (1,)


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_initialization_calls_as_fmpy(tmp_path, version):
    fmu = build_me_fmu("vdp", version, tmp_path / "me")
    params = {"mu": 2.0}
    _, log = _run(
        tmp_path,
        {"vdp": {"fmu": str(fmu), "parameters": params, "solver": "rk4", "interface": "model-exchange"}},
    )
    ours = _cosim_calls(log, "vdp")
    theirs = _fmpy_calls(fmu, params, fmi_type="ModelExchange", solver="Euler", step_size=0.1)
    assert _init_part(ours) == _init_part(theirs)
