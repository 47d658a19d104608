"""Issue #12: a faulty FMU never loses the run. Each row of the issue, with and without isolation.

The FMU is ``cosim.testing.faults`` (C, FMI 2.0): fault at t=0.5 in doStep unless said otherwise.
"""

from __future__ import annotations

import json
import os
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from fault_helpers import alive, descendants, scenario, spawn
from fault_helpers import cosim as run_cli

import cosim
from cosim.api import run_scenario


def meta(folder: Path) -> dict:
    return json.loads((folder / "run.json").read_text())


def whole_rows(csv: Path) -> int:
    """Number of data rows; asserts every line is whole (same number of fields)."""
    lines = csv.read_text().splitlines()
    n = lines[0].count(",")
    assert all(line.count(",") == n for line in lines), "a torn row"
    return len(lines) - 1


def no_tmp_left(pid: int) -> None:
    tmp = Path(tempfile.gettempdir())
    assert not list(tmp.glob(f"cosim-run-{pid}-*")), "the supervisor's temp folder was left"


# -- crashes in native code -------------------------------------------------------------------

CRASHES = {"segfault": "SIGSEGV", "abort": "SIGABRT", "exit": "exit code 3"}


@pytest.mark.parametrize("how", ["in-process", "isolation: process", "--isolate"])
@pytest.mark.parametrize("fault", list(CRASHES))
def test_native_crash_is_reported_not_suffered(tmp_path, faulty_fmu, fault, how):
    full = how == "in-process" and fault == "segfault"  # the slower checks (next variant, report) once
    path = scenario(
        tmp_path,
        faulty_fmu,
        fault,
        fault_at=0.5,
        stop=0.6,
        sleep=0.012 if how == "in-process" else 0.0,  # a flush before the crash
        isolation="process" if how == "isolation: process" else None,
        variants={"bad": {}, "good": {"components": {"bad": {"parameters": {"fault": 0}}}}}
        if full
        else {"bad": {}},
    )
    out = tmp_path / "out"
    args = (
        ["run", path, "--out", out, "--no-progress"]
        + (["--isolate"] if how == "--isolate" else [])
        + ([] if full else ["--no-report"])
    )
    r = run_cli(*args, timeout=90)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    for text in ("component 'bad' (Faulty.fmu)", "crashed in fmi2DoStep", "t=0.49", CRASHES[fault]):
        assert text in r.stderr, r.stderr
    m = meta(out / "bad")
    assert m["status"] == "failed" and "crashed in fmi2DoStep" in m["stop_reason"]
    rows = whole_rows(out / "bad" / "signals.csv")
    if how == "in-process":
        assert rows >= 1  # up to the last flush (every 0.5 s of wall time)
    else:
        assert rows == 50  # t = 0 .. 0.49: the crash was contained
    res = cosim.load_run(out / "bad")
    np.testing.assert_allclose(res["bad.y"], res.time, atol=1e-9)
    if full:
        assert meta(out / "good")["status"] == "completed"  # the next variant still ran
        assert "crashed in fmi2DoStep" in (out / "report.html").read_text()


@pytest.mark.parametrize("isolation", ["none", "process"])
@pytest.mark.parametrize("call", ["setReal", "terminate", "freeInstance"])
def test_crash_in_other_calls_keeps_every_sample(tmp_path, faulty_fmu, call, isolation):
    """A crash while setting an input is a failure at that step; one while cleaning up comes
    after every step was flushed: in process the run fails (the process died), isolated it
    completes (the host died after its work was done) with a warning."""
    from cosim.testing.faults import CALLS

    path = scenario(
        tmp_path,
        faulty_fmu,
        "segfault",
        stop=0.6,
        isolation=isolation,
        fault_in=CALLS[call],
        extra={"connections": ["bad.y -> gain.u", "gain.y -> bad.u"]},  # u is set every step
    )
    out = tmp_path / "out"
    r = run_cli("run", path, "--out", out, "--no-progress", "--no-report", timeout=90)
    assert "Traceback" not in r.stderr
    m = meta(out / "base")
    rows = whole_rows(out / "base" / "signals.csv")
    if call == "setReal":
        assert r.returncode == 1 and m["status"] == "failed", r.stderr
        assert "crashed in fmi2SetXXX (inputs) at t=0.5" in m["stop_reason"]
        if isolation == "process":
            assert rows == 51  # t = 0 .. 0.5: contained
        else:
            assert rows <= 51  # up to the last flush (every 0.5 s of wall time)
    elif isolation == "none":
        assert r.returncode == 1 and m["status"] == "failed", r.stderr
        assert "crashed in fmi2Terminate / fmi2FreeInstance" in m["stop_reason"]
        assert rows == 61  # flushed before the components terminate
    else:
        assert r.returncode == 0 and m["status"] == "completed", r.stderr
        assert "crashed in fmi2Terminate / fmi2FreeInstance" in r.stderr
        assert any("bad: terminate:" in w and "crashed" in w for w in m["warnings"]), m["warnings"]
        assert rows == 61


def test_error_in_terminate_is_a_warning(tmp_path, faulty_fmu):
    """Every step succeeded, then fmi2Terminate returned Error: completed, with a warning."""
    from cosim.testing.faults import CALLS

    path = scenario(tmp_path, faulty_fmu, "error", stop=0.6, isolation="none", fault_in=CALLS["terminate"])
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert r.outcome.status == "completed"
    warnings = meta(tmp_path / "out" / "base")["warnings"]
    assert any(w.startswith("bad: fmi2Terminate failed") for w in warnings), warnings


@pytest.mark.parametrize("fault,status", [("fatal", "Fatal"), ("discard", "Discard")])
def test_fatal_and_discard_are_clean_failures(tmp_path, faulty_fmu, fault, status):
    path = scenario(tmp_path, faulty_fmu, fault)
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert r.outcome.status == "failed"
    assert f"fmi2DoStep returned {status} at t=0.49" in r.outcome.stop_reason
    assert len(r.results.time) == 50


def test_python_api_contains_a_crash_with_isolation_argument(tmp_path, faulty_fmu):
    """No supervisor in this interpreter: run_scenario(isolation="process") keeps it alive."""
    path = scenario(tmp_path, faulty_fmu, "segfault", stop=0.6)
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False, isolation="process")
    assert r.outcome.status == "failed" and "crashed in fmi2DoStep at t=0.49" in r.outcome.stop_reason
    assert len(r.results.time) == 50
    with pytest.raises(ValueError, match="use one of none, auto, process"):
        run_scenario(path, out=tmp_path / "out2", progress=False, report=False, isolation="sandbox")


def test_crash_during_initialization_names_the_call(tmp_path, faulty_fmu):
    path = scenario(tmp_path, faulty_fmu, "segfault", fault_in=2)
    r = run_cli("run", path, "--out", tmp_path / "out", "--no-progress", "--no-report")
    assert r.returncode == 1
    assert "crashed in instantiate / initialization at t=0" in r.stderr, r.stderr


# -- status errors and NaN: unchanged, also isolated --------------------------------------------


@pytest.mark.parametrize("isolation", ["none", "process"])
@pytest.mark.parametrize(
    "fault,message,rows",
    [("error", "fmi2DoStep returned Error at t=0.49", 50), ("nan", "output bad.y is nan at t=0.5", 51)],
)
def test_error_and_nan_are_clean_failures(tmp_path, faulty_fmu, isolation, fault, message, rows):
    path = scenario(tmp_path, faulty_fmu, fault, isolation=isolation)
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert r.outcome.status == "failed" and message in r.outcome.stop_reason
    assert "component 'bad'" in r.outcome.stop_reason
    assert len(r.results.time) == rows == whole_rows(tmp_path / "out" / "base" / "signals.csv")
    if fault == "error":
        assert "failed on purpose" in r.outcome.stop_reason  # the FMU's own log message
        assert "failed on purpose" in (tmp_path / "out" / "base" / "run.log").read_text()


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("spin", ["default", "no spin"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_isolated_fmu_gives_the_same_results_and_events(
    tmp_path, msd2_fmu, msd3_fmu, fmi, spin, algorithm, monkeypatch
):
    """The same samples in process and isolated: with the waiting sides spinning or sleeping
    (sweep workers), stepped one after the other or started together (Jacobi)."""
    from cosim.components import isolated

    fmu = msd2_fmu if fmi == 2 else msd3_fmu
    if spin == "no spin":
        isolated.shutdown_hosts()  # a host takes the budget when it starts
        monkeypatch.setattr(isolated, "SPIN_S", 0.0)

    def run(iso):
        data = {
            "name": "iso",
            "algorithm": algorithm,
            "time": {"start": 0.0, "stop": 0.5, "step": 0.01},
            "components": {
                "m1": {"fmu": str(fmu), "isolation": iso, "parameters": {"k": 4.0}},
                "m2": {"fmu": str(fmu), "isolation": iso},
            },
            "connections": [{"from": "m1.x", "to": "m2.F", "unit_conversion": False}],  # m drives N
            "events": [{"at": 0.2, "set": {"m1.k": 9.0, "m2.c": 0.5}}],
        }
        import yaml

        p = tmp_path / f"{iso}.yaml"
        p.write_text(yaml.safe_dump(data))
        [r] = run_scenario(p, out=tmp_path / iso, progress=False, report=False)
        assert r.ok, r.outcome.stop_reason
        return r

    a, b = run("none"), run("process")
    isolated.shutdown_hosts()
    np.testing.assert_array_equal(a.results.data, b.results.data)
    assert a.results.names == b.results.names
    comps = meta(tmp_path / "process" / "base")["components"]
    assert comps[0]["isolation"] == "process" and comps[0]["guid"]


# -- hangs and timeouts --------------------------------------------------------------------------


def test_hang_with_timeout_isolated_is_a_clean_failure(tmp_path, faulty_fmu):
    path = scenario(tmp_path, faulty_fmu, "hang", isolation="process", timeout=0.5)
    t0 = time.monotonic()
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert time.monotonic() - t0 < 30
    assert r.outcome.status == "failed"
    assert "fmi2DoStep did not return within its timeout of 0.5 s at t=0.49" in r.outcome.stop_reason
    assert "was killed" in r.outcome.stop_reason
    assert len(r.results.time) == 50 == whole_rows(tmp_path / "out" / "base" / "signals.csv")


def test_hang_with_timeout_in_process_says_isolation_is_needed(tmp_path, faulty_fmu):
    path = scenario(tmp_path, faulty_fmu, "hang", isolation="none", timeout=0.5)
    r = run_cli("run", path, "--out", tmp_path / "out", "--no-progress", "--no-report", timeout=60)
    assert r.returncode == 1, r.stderr
    assert "did not return within its timeout of 0.5 s" in r.stderr
    assert "isolation: process" in r.stderr and "Traceback" not in r.stderr
    m = meta(tmp_path / "out" / "base")
    assert m["status"] == "failed" and "cannot be interrupted inside the process" in m["stop_reason"]
    assert whole_rows(tmp_path / "out" / "base" / "signals.csv") == 50


def test_run_wall_clock_limit(tmp_path, faulty_fmu):
    path = scenario(tmp_path, faulty_fmu, "none", sleep=0.01, stop=5.0, extra={"timeout": 0.5})
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert r.outcome.status == "failed"
    assert "wall-clock limit of 0.5 s reached" in r.outcome.stop_reason
    assert 0 < len(r.results.time) < 500
    assert whole_rows(tmp_path / "out" / "base" / "signals.csv") == len(r.results.time)
    r2 = run_cli(
        "run",
        scenario(tmp_path / "cli", faulty_fmu, "none", sleep=0.01, stop=5.0),
        "--timeout",
        "0.5",
        "--out",
        tmp_path / "o2",
        "--no-progress",
        "--no-report",
    )
    assert r2.returncode == 1 and "wall-clock limit of 0.5 s" in r2.stderr


# -- signals ---------------------------------------------------------------------------------------


def _wait_for_rows(csv: Path, n: int = 1, limit: float = 30.0) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit:
        if csv.exists() and len(csv.read_text().splitlines()) > n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{csv} got no rows")


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_signal_on_cosim_run_is_an_interrupt(tmp_path, faulty_fmu, sig, code):
    path = scenario(tmp_path, faulty_fmu, "none", sleep=0.01, stop=10.0)
    out = tmp_path / "out"
    proc = spawn("run", path, "--out", out, "--no-progress")
    try:
        _wait_for_rows(out / "base" / "signals.csv")
        below = descendants(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == code, err
    m = meta(out / "base")
    assert m["status"] == "interrupted"
    assert (signal.Signals(sig).name if sig != signal.SIGINT else "by the user") in m["stop_reason"]
    assert whole_rows(out / "base" / "signals.csv") == m["steps"] + 1
    assert (out / "report.html").exists()
    assert not [p for p in below if alive(p)], "orphan processes"
    no_tmp_left(proc.pid)


def test_sigterm_on_a_run_hung_in_native_code(tmp_path, faulty_fmu):
    path = scenario(tmp_path, faulty_fmu, "hang", fault_at=0.6, sleep=0.01)
    out = tmp_path / "out"
    proc = spawn("run", path, "--out", out, "--no-progress", COSIM_GRACE_S=1)
    try:
        _wait_for_rows(out / "base" / "signals.csv", 2)
        time.sleep(0.3)
        below = descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, err
    m = meta(out / "base")
    assert m["status"] == "interrupted" and "did not stop within 1 s" in m["stop_reason"]
    assert "fmi2DoStep" in m["stop_reason"]
    assert not [p for p in below if alive(p)]
    no_tmp_left(proc.pid)


def test_sigkill_leaves_readable_results(tmp_path, faulty_fmu):
    """Nothing can run after SIGKILL: what was flushed is readable, and reads as incomplete."""
    path = scenario(tmp_path, faulty_fmu, "none", sleep=0.01, stop=10.0)
    out = tmp_path / "out"
    proc = spawn("run", path, "--out", out, "--no-progress", COSIM_NO_SUPERVISE=1)
    try:
        _wait_for_rows(out / "base" / "signals.csv", 5)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    res = cosim.load_run(out / "base")
    assert res.meta["status"] == "incomplete" and "stopped unexpectedly" in res.meta["stop_reason"]
    assert len(res.time) >= 5
    r = run_cli("report", out)
    assert r.returncode == 0, r.stderr
    assert "incomplete" in (out / "report.html").read_text()


# -- memory ------------------------------------------------------------------------------------------


def test_leak_is_warned_and_results_are_on_disk(tmp_path, faulty_fmu, monkeypatch, caplog):
    from cosim.results import run_files

    monkeypatch.setattr(run_files, "MEMORY_WARN_MB", 40.0)
    # 40 MB blocks: above glibc's largest mmap threshold, so fresh pages even in a long session
    path = scenario(tmp_path, faulty_fmu, "leak", fault_at=0.0, leak_mb=40.0, stop=0.04, isolation="none")
    [r] = run_scenario(path, out=tmp_path / "out", progress=False, report=False)
    assert r.ok
    assert any("memory grew" in w for w in meta(tmp_path / "out" / "base")["warnings"])
    assert "memory grew by" in (tmp_path / "out" / "base" / "run.log").read_text()


def test_many_pythonfmu_runs_do_not_grow(tmp_path):
    """A short version of benchmarks/memory.py (10,000 runs: see docs/faults.md), in a fresh
    process as a sweep worker is (inside this test session's large process, allocator noise
    of a few kB per run would extrapolate past the bound)."""
    import subprocess
    import sys

    bench = Path(__file__).resolve().parents[2] / "benchmarks"
    code = (
        f"import json, sys; sys.path.insert(0, {str(bench)!r}); from memory import measure; "
        f"print(json.dumps(measure(runs=140, warmup=40, folder={str(tmp_path)!r})))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    m = json.loads(proc.stdout.strip().splitlines()[-1])
    assert m["mb_at_10000"] < 50, m
    assert m["maps_end"] - m["maps_warm"] < 10, m


def test_spin_is_decided_by_the_idle_cpus_of_the_machine(monkeypatch):
    """Spin only with an idle CPU for each waiting side (master + hosts, up to the CPUs): on a
    busy machine spinning steals others' time; COSIM_SPIN_US and sweep workers override."""
    from cosim.components import isolated

    monkeypatch.delenv("COSIM_SPIN_US", raising=False)
    monkeypatch.setattr(isolated, "SPIN_S", 1e-3)
    monkeypatch.setattr(isolated, "_cpus", lambda: 2)
    monkeypatch.setattr(isolated, "_LIVE", {1})  # one isolated FMU: master + host = 2 sides

    def decide(idle: float) -> float:
        monkeypatch.setattr(isolated, "_RUN_SPIN", None)
        monkeypatch.setattr(isolated, "_idle_cpus", lambda: idle)
        return isolated.run_spin_s()

    assert decide(2.0) == 1e-3
    assert decide(1.6) == 1e-3
    assert decide(1.0) == 0.0  # one core busy elsewhere: the pair would steal from it
    monkeypatch.setattr(isolated, "_LIVE", {1, 2, 3})  # 4 sides on 2 CPUs: spin on an idle machine
    assert decide(1.9) == 1e-3 and decide(0.4) == 0.0
    monkeypatch.setenv("COSIM_SPIN_US", "250")
    monkeypatch.setattr(isolated, "SPIN_S", 250e-6)
    assert decide(0.0) == 250e-6  # the user's budget, whatever the load
    monkeypatch.delenv("COSIM_SPIN_US")
    isolated.no_spare_cpu()  # a sweep worker
    assert decide(2.0) == 0.0


def test_idle_cpus_reads_proc_stat():
    from cosim.components import isolated

    idle = isolated._idle_cpus(0.01)
    assert 0.0 <= idle <= isolated._cpus() + 1e-9
