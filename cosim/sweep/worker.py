"""What a worker process does for one run: merge the overrides, run the variant, return a row.

Imported by local pool processes and Dask workers alike (it must stay light and picklable by
reference). Every problem of the run itself -- an FMU error, a NaN, an exception, even a bad
override -- comes back as a row with ``status`` "failed" and the reason; only a dying process
is left to the executor.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import socket
import threading
import time
from pathlib import Path

from cosim.api import run_variant
from cosim.components import isolated
from cosim.results.run_files import describe_os_error, is_resource_error
from cosim.runtime import signals
from cosim.scenario.loader import load_scenario

_CACHE: dict = {}
_LOCK = threading.Lock()  # one run at a time per process (Dask workers may have threads)


def _scenario(path: str, file_hash: str):

    hit = _CACHE.get(path)
    if hit is None or hit.hash != file_hash:
        hit = load_scenario(path)
        if hit.hash != file_hash:
            raise RuntimeError(
                f"{path} on this worker differs from the file the sweep was planned "
                "with (is it on a shared file system, unchanged?)"
            )
        _CACHE.clear()
        _CACHE[path] = hit
    return hit


def run_one(task: dict) -> dict:
    """Run ``task`` (see ``execute.make_task``) into ``<out>/runs/<key>/``; return its row."""
    with _LOCK:
        return _run(task)


def _run(task: dict) -> dict:
    t0 = time.perf_counter()

    signals.reset()
    isolated.no_spare_cpu()
    folder = Path(task["out"]) / "runs" / task["key"]
    row = {
        "key": task["key"],
        "variant": task["variant"],
        "point": task["point"],
        "sample": task["sample"],
        "status": "failed",
        "stop_reason": "",
        "steps": 0,
        "stopped_at": None,
        "wall_time_s": None,
        "metrics": {},
        "metrics_meta": {},
        "folder": f"runs/{task['key']}/{task['variant']}",
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }
    try:
        if folder.exists():  # a half-written run from an interrupted sweep
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        (folder / "sweep_run.json").write_text(
            json.dumps(
                {k: task[k] for k in ("key", "variant", "point", "sample", "params", "overrides")},
                indent=2,
                default=str,
            )
            + "\n"
        )

        loaded = _scenario(task["scenario"], task["scenario_hash"]).with_overrides(task["overrides"])
        result = run_variant(loaded, task["variant"], folder, progress=False)
        o = result.outcome
        if getattr(o, "resource_error", None):  # not the model's fault: retried on resume
            raise OSError(errno.ENOSPC, o.resource_error)  # type: ignore[attr-defined]  # set by RunFiles
        metrics = dict(result.metrics)
        metrics.pop("completed", None)
        metrics.pop("wall_time_s", None)
        meta_path = folder / "metrics_meta.json"
        row.update(
            status=o.status,
            stop_reason=o.stop_reason,
            steps=o.steps,
            stopped_at=o.stopped_at,
            wall_time_s=o.wall_time_s,
            metrics=metrics,
            metrics_meta=json.loads(meta_path.read_text()) if meta_path.exists() else {},
        )
    except KeyboardInterrupt:
        row.update(status="interrupted", stop_reason="interrupted")
    except OSError as exc:
        if is_resource_error(exc):
            msg = (
                exc.strerror
                if exc.filename is None and exc.strerror and "cannot" in exc.strerror
                else describe_os_error(exc, "write the run's results")
            )
            row.update(status="error", stop_reason=f"resource: {msg} (retried on resume)")
        else:
            row.update(status="failed", stop_reason=f"{type(exc).__name__}: {exc}")
    except Exception as exc:  # any failure of this run is recorded, the sweep goes on
        row.update(status="failed", stop_reason=f"{type(exc).__name__}: {exc}")
    row["run_time_s"] = time.perf_counter() - t0
    return row
