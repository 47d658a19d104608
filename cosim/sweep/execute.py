"""Where runs execute: a local process pool, or an existing Dask cluster.

Both take a list of tasks and call ``on_row(row)`` in the calling thread for each finished
run, in completion order; both survive a worker that dies mid-sweep:

* local: ``concurrent.futures.ProcessPoolExecutor`` (forkserver, or spawn). A dead worker
  breaks the whole pool, so the runs that were in flight become *suspects*: a fresh pool
  runs them one at a time, which pins the blame on the run that really kills its process.
  That run is retried ``retries`` times and then recorded with status "error"; the others
  just complete. Then the sweep goes on in parallel.
* Dask: ``distributed.Client(address)``; the scheduler reschedules the tasks of a dead
  worker elsewhere and gives up on a task that killed ``allowed-failures`` workers
  (``KilledWorker``), which is recorded as an "error" row. Workers must see the scenario
  and the output folder at the same paths (one machine, or a shared file system), and
  should run one thread each (``dask worker ... --nthreads 1``; a process runs one
  cosim run at a time anyway).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import uuid
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from cosim.errors import CosimError
from cosim.runtime import signals
from cosim.sweep.worker import run_one

OnRow = Callable[[dict], None]


def error_row(task: dict, reason: str) -> dict:
    """The row of a run that could not be executed (its worker kept dying, say)."""
    return {
        "key": task["key"],
        "variant": task["variant"],
        "point": task["point"],
        "sample": task["sample"],
        "status": "error",
        "stop_reason": reason,
        "steps": 0,
        "stopped_at": None,
        "wall_time_s": None,
        "run_time_s": None,
        "metrics": {},
        "folder": f"runs/{task['key']}/{task['variant']}",
        "worker": None,
    }


def _quiet_worker():
    """Pool workers leave Ctrl-C to the parent (which stops them), keep run.log at INFO, end
    their run as interrupted on SIGTERM (how the parent stops them), and get SIGTERM should
    the sweep's processes above them die (PR_SET_PDEATHSIG: no orphans after a SIGKILL)."""
    import logging

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    signals.install()
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGTERM, 0, 0, 0)
    except Exception:
        pass
    logging.getLogger("cosim").setLevel(logging.INFO)


#: seconds the workers get to end their runs (as interrupted) before they are killed
STOP_GRACE_S = 3.0


class LocalBackend:
    name = "local"

    def __init__(self, workers: int | None = None, retries: int = 2):
        self.workers = max(1, int(workers or os.cpu_count() or 1))
        self.retries = retries

    def describe(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers != 1 else ''}"

    def _pool(self) -> ProcessPoolExecutor:
        method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        ctx = multiprocessing.get_context(method)
        if method == "forkserver":
            ctx.set_forkserver_preload(["cosim.sweep.worker", "cosim.api"])
        return ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_quiet_worker)

    @staticmethod
    def _stop(pool: ProcessPoolExecutor | None, kill: bool = False) -> None:
        """Shut the pool down; with ``kill``, SIGTERM every worker (its run ends as
        interrupted), then SIGKILL the ones still there after STOP_GRACE_S, and reap them all."""
        if pool is None:
            return
        if kill:
            import time

            procs = list((getattr(pool, "_processes", None) or {}).values())
            for p in procs:
                try:
                    p.terminate()
                except Exception:
                    pass
            deadline = time.monotonic() + STOP_GRACE_S
            for p in procs:
                p.join(max(0.0, deadline - time.monotonic()))
            for p in procs:
                if p.is_alive():
                    try:
                        p.kill()
                    except Exception:
                        pass
                p.join(1.0)
        pool.shutdown(wait=not kill, cancel_futures=True)

    def run(self, tasks: list[dict], on_row: OnRow) -> None:
        queue, suspects = deque(tasks), deque[dict]()
        lost: dict[str, int] = {}  # task key -> how many times its worker died under it
        pool = None
        empty_breaks = 0
        try:
            while queue or suspects:
                pool = pool or self._pool()
                isolated = bool(suspects)
                broken = self._round(pool, suspects if isolated else queue, isolated, lost, on_row)
                if broken:
                    self._stop(pool)
                    pool = None
                    empty_breaks = empty_breaks + 1 if broken == [None] else 0
                    if empty_breaks >= 3:
                        raise RuntimeError("the local process pool keeps breaking before any run")
                    self._requeue(broken, isolated, lost, suspects, on_row)
        except BaseException as exc:
            self._stop(pool, kill=True)
            pool = None
            if isinstance(exc, KeyboardInterrupt):  # journal the runs in flight: rerun on resume
                self._journal_interrupted(on_row)
            raise
        finally:
            self._stop(pool)

    def _round(
        self, pool: ProcessPoolExecutor, source: deque, isolated: bool, lost: dict[str, int], on_row: OnRow
    ) -> list[dict | None]:
        """Run the tasks of ``source`` on the pool (one at a time when ``isolated``, else a
        window of twice the workers) until it is empty or the pool breaks. Returns the tasks the
        broken pool lost (``[None]`` when it broke before anything ran); empty when all ran."""
        window = 1 if isolated else 2 * self.workers
        inflight: dict = {}
        self._inflight = inflight
        broken: list[dict | None] = []
        while (source or inflight) and not broken:
            while source and len(inflight) < window:
                task = source.popleft()
                try:
                    inflight[pool.submit(run_one, task)] = task
                except BrokenProcessPool:
                    source.appendleft(task)
                    break
            if not inflight:
                broken.append(None)  # the pool broke before anything ran
                break
            done, _ = wait(inflight, return_when=FIRST_COMPLETED)
            if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                done, _ = wait(inflight)  # the rest fails at once, or has finished
            for fut in done:
                task = inflight.pop(fut)
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    broken.append(task)
                elif exc is not None:  # e.g. a task that cannot be pickled
                    on_row(error_row(task, f"{type(exc).__name__}: {exc}"))
                else:
                    row = fut.result()
                    row["attempts"] = lost.get(task["key"], 0) + 1
                    on_row(row)
        return broken

    def _requeue(
        self, broken: list[dict | None], isolated: bool, lost: dict[str, int], suspects: deque, on_row: OnRow
    ) -> None:
        """The tasks a broken pool lost become suspects, run alone next; a suspect that has
        killed its worker more than ``retries`` times is recorded as an error."""
        for task in filter(None, broken):
            key = task["key"]
            lost[key] = lost.get(key, 0) + 1
            if isolated and lost[key] > self.retries:
                row = error_row(
                    task,
                    f"its worker process died {lost[key]} times (killed, or crashed in native code)",
                )
                row["attempts"] = lost[key]
                on_row(row)
            else:
                suspects.append(task)

    def _journal_interrupted(self, on_row: OnRow) -> None:
        """An "interrupted" row for each run in flight when Ctrl-C came (rerun on resume)."""
        for task in list(getattr(self, "_inflight", {}).values()):
            row = error_row(task, "interrupted: the sweep was stopped (rerun on resume)")
            row["status"] = "interrupted"
            try:
                on_row(row)
            except Exception:
                pass


class DaskBackend:
    name = "dask"

    def __init__(self, address: str, retries: int = 2, timeout: float = 30.0):
        self.address = address
        self.retries = retries
        self.timeout = timeout
        self.n_workers: int | None = None

    def describe(self) -> str:
        n = f", {self.n_workers} workers" if self.n_workers is not None else ""
        return f"Dask cluster {self.address}{n}"

    def run(self, tasks: list[dict], on_row: OnRow) -> None:

        try:
            from distributed import Client, as_completed
        except ImportError:
            raise CosimError("--scheduler needs Dask: pip install 'cosim[sweep]'") from None
        try:
            client = Client(self.address, timeout=self.timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise CosimError(f"cannot connect to the Dask scheduler {self.address}: {exc}") from None
        futures: dict = {}
        try:
            try:
                client.wait_for_workers(1, timeout=self.timeout)
            except TimeoutError:
                raise CosimError(
                    f"the Dask scheduler {self.address} has no workers (waited {self.timeout:g} s)"
                ) from None
            self.n_workers = len(client.scheduler_info().get("workers", {}))
            tag = uuid.uuid4().hex[:8]
            for task in tasks:
                fut = client.submit(
                    run_one, task, key=f"cosim-run-{task['key']}-{tag}", pure=False, retries=self.retries
                )
                futures[fut] = task
            for fut in as_completed(list(futures), loop=client.loop):
                task = futures.pop(fut)
                try:
                    row = fut.result()
                except Exception as exc:  # KilledWorker: it took down too many workers
                    row = error_row(task, f"{type(exc).__name__}: {exc}")
                on_row(row)
                fut.release()
        except BaseException:
            if futures:
                try:
                    client.cancel(list(futures))
                except Exception:
                    pass
            raise
        finally:
            client.close(timeout=10)
