"""Full disks, unwritable folders, torn journal lines; SIGTERM on a sweep."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import time

import pytest
import yaml
from fault_helpers import alive, descendants, scenario, spawn
from fault_helpers import cosim as run_cli


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 kB tmpfs (needs root and mount); skipped where it cannot be mounted."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True, timeout=10
    )
    if r.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=10)


def test_full_disk_is_a_message_not_a_traceback(tmp_path, faulty_fmu, tiny_disk):
    """A disk too small for the results is refused before the run (exit 2, nothing written);
    a disk that fills up mid-run is tests/core/test_malformed_inputs.py::test_disk_full_while_writing."""
    path = scenario(tmp_path, faulty_fmu, "none", stop=3.0, step=0.001)  # ~150 kB of samples
    r = run_cli("run", path, "--out", tiny_disk / "out", "--no-progress", timeout=60)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert "is free on the disk" in r.stderr and "record fewer signals" in r.stderr, r.stderr
    assert not (tiny_disk / "out" / "base" / "signals.csv").exists()


def test_unwritable_output_folder(tmp_path, faulty_fmu, tiny_disk):
    subprocess.run(["mount", "-o", "remount,ro", str(tiny_disk)], check=True, timeout=10)
    path = scenario(tmp_path, faulty_fmu, "none", stop=0.1)
    r = run_cli("run", path, "--out", tiny_disk / "out", "--no-progress", timeout=60)
    assert r.returncode == 2  # detected before the run: bad input, nothing written
    assert "Traceback" not in r.stderr and "read-only" in r.stderr, r.stderr


def test_journal_line_is_whole_or_absent(tmp_path, monkeypatch):
    from cosim.errors import CosimError
    from cosim.sweep import journal as jmod

    j = jmod.Journal(tmp_path)
    j.append({"key": "a", "status": "completed"})
    real_write = os.write

    def half_then_full(fd, data):  # the disk fills in the middle of the line
        real_write(fd, data[: len(data) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(jmod.os, "write", half_then_full)
    with pytest.raises(CosimError, match="the disk is full"):
        j.append({"key": "b", "status": "completed", "stop_reason": "x" * 1000})
    monkeypatch.setattr(jmod.os, "write", real_write)
    j.close()
    text = (tmp_path / "journal.jsonl").read_text()
    assert text.endswith("\n") and len(text.splitlines()) == 1
    assert set(jmod.Journal(tmp_path).read()) == {"a"}


def test_resource_failure_of_a_run_is_retried_on_resume(tmp_path, faulty_fmu, monkeypatch):
    from cosim.results import run_files
    from cosim.sweep.journal import FINAL
    from cosim.sweep.worker import run_one

    path = scenario(tmp_path, faulty_fmu, "none", stop=0.1)

    real = run_files.csv_chunk

    def full(time, names, cols, header):  # the header fits, the samples do not
        if not header:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "signals.csv")
        return real(time, names, cols, header)

    monkeypatch.setattr(run_files, "csv_chunk", full)
    from cosim.scenario.loader import load_scenario

    loaded = load_scenario(path)
    task = {
        "key": "k1",
        "variant": None,
        "point": 0,
        "sample": 0,
        "params": {},
        "overrides": {},
        "scenario": str(path),
        "scenario_hash": loaded.hash,
        "out": str(tmp_path / "sw"),
    }
    row = run_one(task)
    assert row["status"] == "error" and row["status"] not in FINAL
    assert row["stop_reason"].startswith("resource:") and "disk is full" in row["stop_reason"]


def test_sigterm_on_a_sweep_stops_its_workers(tmp_path, faulty_fmu):
    scen = scenario(tmp_path, faulty_fmu, "none", sleep=0.01, stop=20.0)
    sweep = {
        "name": "term",
        "scenario": scen.name,
        "grid": {"components.gain.parameters.k": [1.0, 2.0, 3.0, 4.0]},
    }
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(sweep))
    out = tmp_path / "sw"
    proc = spawn(
        "sweep", tmp_path / "sweep.yaml", "--workers", "2", "--out", out, "--no-progress", "--no-report"
    )
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:  # both workers are running a run
            running = (
                [p for p in (out / "runs").glob("*/base/signals.csv") if len(p.read_text().splitlines()) > 1]
                if (out / "runs").exists()
                else []
            )
            if len(running) >= 2:
                break
            time.sleep(0.1)
        assert len(running) >= 2, "the workers did not start"
        below = descendants(proc.pid)
        assert len(below) >= 2
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, err
    time.sleep(0.2)
    assert not [p for p in below if alive(p)], "orphan worker processes"
    rows = [json.loads(line) for line in (out / "journal.jsonl").read_text().splitlines()]
    interrupted = [r for r in rows if r["status"] == "interrupted"]
    assert len(interrupted) >= 2, rows
    from cosim.sweep.journal import FINAL

    assert all(r["status"] not in FINAL for r in interrupted)  # rerun on resume


def test_disk_full_in_a_background_flush(tmp_path, faulty_fmu, monkeypatch, capsys):
    """The periodic flush writes on a background thread: its ENOSPC still fails the run cleanly
    (exit 1, the reason said once) and the chunks written before stay whole rows."""
    from cosim.cli import commands as cli
    from cosim.results import run_files

    monkeypatch.setattr(run_files, "FLUSH_S", 0.05)
    real, parts = run_files.csv_chunk, []

    def full_at_second_chunk(time, names, cols, header):
        if not header:
            parts.append(len(time))
            if len(parts) == 2:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "signals.csv")
        return real(time, names, cols, header)

    monkeypatch.setattr(run_files, "csv_chunk", full_at_second_chunk)
    path = scenario(tmp_path, faulty_fmu, "none", sleep=0.002, stop=1.0)
    code = cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress", "--no-report"])
    err = capsys.readouterr().err
    assert code == 1 and "the disk is full" in err and "Traceback" not in err, err
    lines = (tmp_path / "out" / "base" / "signals.csv").read_text().splitlines()
    assert 1 < len(lines) < 101, len(lines)  # the first chunk only
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines)
    import cosim

    stored = cosim.load_run(tmp_path / "out" / "base")  # the store kept every step until the stop
    assert len(stored.time) >= len(lines) - 1 and stored.meta["status"] == "failed"
