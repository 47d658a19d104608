"""Helpers of the fault tests (a module of its own: ``conftest`` is ambiguous across test folders)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import yaml

from cosim.testing.faults import FAULTS

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).parent


def scenario(
    folder: Path,
    fmu: Path,
    fault: str = "none",
    fault_at: float = 0.5,
    stop: float = 1.0,
    step: float = 0.01,
    isolation: str | None = None,
    timeout: float | None = None,
    sleep: float = 0.0,
    variants: dict | None = None,
    extra: dict | None = None,
    **params,
) -> Path:
    """bad (Faulty.fmu) -> gain (a Python block); ``sleep`` s of wall time per step (a slow block)."""
    folder.mkdir(parents=True, exist_ok=True)
    bad = {"fmu": str(fmu), "parameters": {"fault": FAULTS[fault], "fault_at": fault_at, **params}}
    if isolation:
        bad["isolation"] = isolation
    if timeout:
        bad["timeout"] = timeout
    data = {
        "name": "faults",
        "time": {"start": 0.0, "stop": stop, "step": step},
        "components": {
            "bad": bad,
            "gain": {
                "python": f"{HERE / 'fault_blocks.py'}:SlowGain",
                "parameters": {"k": 2.0, "sleep": sleep},
            },
        },
        "connections": ["bad.y -> gain.u"],
    }
    if variants:
        data["variants"] = variants
    if extra:
        data.update(extra)
    path = folder / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def env(**extra) -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.pop("COSIM_NO_SUPERVISE", None)
    e.pop("COSIM_SUPERVISED", None)
    e.pop("COSIM_CRUMB", None)
    e.update({k: str(v) for k, v in extra.items()})
    return e


def cosim(*args, timeout: float = 60, **env_extra) -> subprocess.CompletedProcess:
    """``cosim ARGS`` as a user runs it (the console entry point), bounded in time."""
    cmd = [sys.executable, "-m", "cosim.cli", *map(str, args)]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(**env_extra),
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def spawn(*args, **env_extra) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "cosim.cli", *map(str, args)]
    return subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(**env_extra),
        start_new_session=True,
    )


def descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            ppid = int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(p.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is not alive
        return (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]) != "Z"
    except OSError:
        return False
    return True
