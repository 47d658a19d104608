"""Issue #25: the results store keeps every row up to the last finished step, whatever kills the
process, without isolation, with and without the CLI's supervisor; a full disk fails cleanly
with whole rows kept.

The Faulty C FMU segfaults, aborts, exits or hangs in fmi2DoStep at ``fault_at`` (simulated
time); the SlowGain block sleeps one step of wall time per step, so the fault comes at about
that much wall time: 50 ms (shorter than the old 0.5 s flush period: only the header used to be
kept), 0.5 s and 5 s.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from fault_helpers import HERE, scenario, spawn
from fault_helpers import cosim as run_cli

import cosim
from cosim.results.rows import StoreReader

STEP = 0.01
WALL = {"50ms": 0.05, "0.5s": 0.5, "5s": 5.0}


def store_rows(folder: Path) -> int:
    try:
        with StoreReader(folder) as r:
            return r.rows
    except (OSError, ValueError):
        return 0


def check_every_row(folder: Path, rows: int) -> cosim.Results:
    """``rows`` rows, t = 0, STEP, ..., y = t (the FMU integrates 1), in the store and in the API."""
    res = cosim.load_run(folder)
    assert len(res.time) == rows, (len(res.time), rows, res.meta.get("stop_reason"))
    np.testing.assert_array_equal(res.time, np.arange(rows) * STEP)
    np.testing.assert_allclose(res["bad.y"], res.time, atol=1e-9)
    np.testing.assert_array_equal(res["gain.y"][1:], 2 * res["bad.y"][:-1])  # Jacobi: one step behind
    assert not res.problems, res.problems
    return res


def csv_rows(folder: Path) -> int:
    lines = (folder / "signals.csv").read_text().splitlines()
    width = lines[0].count(",")
    assert all(line.count(",") == width for line in lines), "a torn row"
    return len(lines) - 1


@pytest.mark.parametrize("supervised", [True, False], ids=["supervisor", "no-supervisor"])
@pytest.mark.parametrize("wall", list(WALL))
@pytest.mark.parametrize("fault", ["segfault", "abort", "exit"])
def test_crash_in_an_fmu_keeps_every_row(tmp_path, faulty_fmu, fault, wall, supervised):
    at = WALL[wall]
    path = scenario(tmp_path, faulty_fmu, fault, fault_at=at, stop=at + 0.5, sleep=STEP, isolation="none")
    out = tmp_path / "out"
    env = {} if supervised else {"COSIM_NO_SUPERVISE": 1}
    r = run_cli("run", path, "--out", out, "--no-progress", "--no-report", timeout=120, **env)
    assert r.returncode != 0
    rows = round(at / STEP)  # t = 0 .. at - STEP: every step before the one that crashed
    res = check_every_row(out / "base", rows)
    if supervised:
        assert r.returncode == 1 and "crashed in fmi2DoStep" in r.stderr, r.stderr
        assert res.meta["status"] == "failed" and "every row up to the crash kept" in res.meta["stop_reason"]
        assert csv_rows(out / "base") == rows  # completed from the store by the supervisor
    else:
        assert res.meta["status"] == "incomplete" and "stopped unexpectedly" in res.meta["stop_reason"]
        assert res.meta["stopped_at"] == pytest.approx(at - STEP)


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


@pytest.mark.parametrize("supervised", [True, False], ids=["supervisor", "no-supervisor"])
@pytest.mark.parametrize("wall", list(WALL))
def test_sigkill_inside_an_fmu_keeps_every_row(tmp_path, faulty_fmu, wall, supervised):
    """The FMU hangs in fmi2DoStep at ``at``; the run's process is SIGKILLed there (the OOM
    killer's way): nothing of cosim runs after it, every row before it is in the store."""
    at = WALL[wall]
    path = scenario(tmp_path, faulty_fmu, "hang", fault_at=at, stop=at + 0.5, sleep=STEP, isolation="none")
    out = tmp_path / "out"
    env = {} if supervised else {"COSIM_NO_SUPERVISE": 1}
    proc = spawn("run", path, "--out", out, "--no-progress", "--no-report", **env)
    rows = round(at / STEP)
    try:
        t0 = time.monotonic()
        while store_rows(out / "base") < rows and time.monotonic() - t0 < 60:
            time.sleep(0.01)
        time.sleep(0.1)  # inside the hung fmi2DoStep
        victim = proc.pid
        if supervised:
            kids = _children(proc.pid)
            assert kids, "the supervisor's child is not running"
            victim = kids[0]
        os.kill(victim, signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    res = check_every_row(out / "base", rows)
    if supervised:
        assert proc.returncode == 1 and "SIGKILL" in err, err
        assert res.meta["status"] == "failed" and "fmi2DoStep" in res.meta["stop_reason"]
        assert csv_rows(out / "base") == rows
    else:
        assert proc.returncode == -signal.SIGKILL
        assert res.meta["status"] == "incomplete"
    r = run_cli("report", out)  # the report reads the store
    assert r.returncode == 0, r.stderr


@pytest.fixture
def small_disk(tmp_path):
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=512k", "tmpfs", str(mnt)], capture_output=True, timeout=10
    )
    if r.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=10)


def test_disk_full_while_reserving_keeps_whole_rows(tmp_path, faulty_fmu, small_disk, monkeypatch, capsys):
    """The disk fills (another process's file) at t=1 s: the store's next segment cannot be
    reserved, the run fails cleanly (exit 1, the disk named full) with every row before it --
    never a SIGBUS on a page without a block behind it."""
    from cosim.cli import commands as cli
    from cosim.results import rows

    monkeypatch.setattr(rows, "SEGMENT_BYTES", 512 * 32)  # 512 rows of 4 cells a segment
    path = scenario(
        tmp_path,
        faulty_fmu,
        "none",
        stop=3.0,
        step=0.001,
        isolation="none",
        extra={
            "components": {
                "bad": {"fmu": str(faulty_fmu), "isolation": "none"},
                "gain": {
                    "python": f"{HERE / 'fault_blocks.py'}:DiskFiller",
                    "parameters": {"at": 1.0, "path": str(small_disk / "filler")},
                },
            },
        },
    )
    out = small_disk / "out"
    code = cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-report", "--format", "none"])
    err = capsys.readouterr().err
    assert code == 1 and "the disk is full" in err and "Traceback" not in err, err
    with StoreReader(out / "base") as r:
        n = r.rows
    assert n == 1024, err  # two segments of 512 rows: the third could not be reserved
    res = cosim.load_run(out / "base", strict=False)
    assert len(res.time) == n
    np.testing.assert_array_equal(res.time, np.arange(n) * 0.001)
    meta = json.loads((out / "base" / "run.json").read_text())
    assert meta["status"] in ("running", "failed")  # run.json itself may not fit any more
