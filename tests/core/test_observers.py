"""The master's seams: observers (start, step complete, failure, finish) and stepping rules."""

import json

import numpy as np
import pytest

from cosim.api import run_scenario
from cosim.execution.algorithms import ALGORITHMS, Algorithm, GaussSeidel, Jacobi
from cosim.execution.master import Master
from cosim.execution.observers import Observer
from cosim.scenario.loader import load_scenario
from cosim.system.build import build_system

from helpers import write_scenario


def msd(stop=0.1, step=0.01, **params):
    return {
        "name": "obs",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "components": {
            "m1": {
                "fmu": "fmus/MassSpringDamper.fmu",
                "parameters": {"k": 4.0, "c": 0.0, "x0": 1.0, **params},
            }
        },
    }


class Log(Observer):
    """Remembers every call, and the value of m1.x at each step."""

    def __init__(self):
        self.calls, self.x, self.times = [], [], []

    def start(self, system):
        self.calls.append("start")
        self.slot = system.signal_slot("m1.x")
        self.folder_status = None

    def step_complete(self, k, t, bus):
        self.calls.append(k)
        self.times.append(t)
        self.x.append(float(bus[self.slot]))

    def failure(self, error):
        self.calls.append("failure")
        self.error = error

    def finish(self, outcome):
        self.calls.append("finish")
        self.outcome = outcome


def run(tmp_path, data, msd2_fmu, **kw):
    path = write_scenario(tmp_path, data, {"MassSpringDamper.fmu": msd2_fmu})
    return run_scenario(path, out=tmp_path / "out", progress=False, report=False, **kw)


def test_observer_sees_every_step_in_order_and_the_recorded_values(tmp_path, msd2_fmu):
    log = Log()
    [r] = run(tmp_path, msd(), msd2_fmu, observers=[log])
    assert r.ok
    assert log.calls == ["start", *range(11), "finish"]
    assert log.times[-1] == 0.1 and log.times[0] == 0.0
    np.testing.assert_array_equal(log.x, r.results["m1.x"])
    assert log.outcome.status == "completed"


def test_failure_reaches_observers_before_finish(tmp_path, msd2_fmu):
    log = Log()
    [r] = run(tmp_path, msd(fail_at=0.05), msd2_fmu, observers=[log])
    assert not r.ok
    assert log.calls[-2:] == ["failure", "finish"]
    assert "fail_at reached" in str(log.error)
    assert log.calls.count("finish") == 1


def test_observer_that_raises_fails_the_run_by_name_and_keeps_the_data(tmp_path, msd2_fmu):
    class Broken(Observer):
        def step_complete(self, k, t, bus):
            if k == 4:
                raise ValueError("plot window closed")

    [r] = run(tmp_path, msd(), msd2_fmu, observers=[Broken()])
    assert r.outcome.status == "failed"
    assert "observer Broken" in r.outcome.stop_reason and "plot window closed" in r.outcome.stop_reason
    assert len(r.results.time) == 5  # ticks 0..4 were recorded before the observer raised
    meta = json.loads((r.folder / "run.json").read_text())
    assert meta["status"] == "failed"


def test_run_json_says_running_during_the_run(tmp_path, msd2_fmu):
    seen = {}

    class Peek(Observer):
        def step_complete(self, k, t, bus):
            if k == 3:
                seen.update(json.loads((tmp_path / "out" / "base" / "run.json").read_text()))

    [r] = run(tmp_path, msd(), msd2_fmu, observers=[Peek()])
    assert seen["status"] == "running" and seen["variant"] == "base"
    assert json.loads((r.folder / "run.json").read_text())["status"] == "completed"


def test_step_every_thins_the_calls_but_keeps_the_last(tmp_path, msd2_fmu):
    class Sparse(Log):
        step_every = 4

    log = Sparse()
    run(tmp_path, msd(), msd2_fmu, observers=[log])
    assert [c for c in log.calls if isinstance(c, int)] == [0, 4, 8, 10]


def test_algorithms_are_registered_objects_chosen_by_the_scenario(tmp_path, msd2_fmu):
    assert ALGORITHMS["jacobi"] is Jacobi and ALGORITHMS["gauss-seidel"] is GaussSeidel
    path = write_scenario(
        tmp_path, {**msd(), "algorithm": "gauss-seidel"}, {"MassSpringDamper.fmu": msd2_fmu}
    )
    system = build_system(load_scenario(path))
    assert isinstance(Master(system, progress=False).algorithm, GaussSeidel)


def test_a_custom_algorithm_object_drives_the_run(tmp_path, msd2_fmu):
    class CountingJacobi(Jacobi):
        steps = 0

        def step(self, k, t):
            CountingJacobi.steps += 1
            super().step(k, t)

    path = write_scenario(tmp_path, msd(), {"MassSpringDamper.fmu": msd2_fmu})
    system = build_system(load_scenario(path))
    master = Master(system, progress=False, algorithm=CountingJacobi(system))
    assert master.run().status == "completed"
    assert CountingJacobi.steps == 10


def test_algorithm_base_class_is_abstract(tmp_path, msd2_fmu):
    path = write_scenario(tmp_path, msd(), {"MassSpringDamper.fmu": msd2_fmu})
    system = build_system(load_scenario(path))
    with pytest.raises(NotImplementedError):
        Algorithm(system).step(0, 0.0)
