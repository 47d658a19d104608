"""The same sweep on a real Dask cluster (``dask scheduler`` + ``dask worker`` processes on
127.0.0.1, started and stopped here) gives the local pool's rows; a killed worker loses nothing."""

import socket
import subprocess
import sys
import threading
import time

import pytest

from cosim.sweep import run_sweep
from sweep_helpers import journal_lines, small_sweep, stable, table, tracking_scenario, write

distributed = pytest.importorskip("distributed")
STARTUP = 60.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_worker(address, tmp, name):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "dask",
            "worker",
            address,
            "--nthreads",
            "1",
            "--no-nanny",
            "--no-dashboard",
            "--name",
            name,
            "--local-directory",
            str(tmp / name),
            "--death-timeout",
            "60",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def _wait_for_workers(address, n):
    with distributed.Client(address, timeout=STARTUP) as client:
        client.wait_for_workers(n, timeout=STARTUP)


def _stop(procs):
    """Workers first (they say goodbye to the scheduler), then the scheduler; bounded waits."""
    for group in (procs[1:], procs[:1]):
        for p in group:
            if p.poll() is None:
                p.terminate()
        for p in group:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dask")
    address = f"tcp://127.0.0.1:{_free_port()}"
    port = address.rpartition(":")[2]
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dask",
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                port,
                "--no-dashboard",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        procs += [_start_worker(address, tmp, f"w{i}") for i in range(2)]
        _wait_for_workers(address, 2)
        yield address, tmp, procs
    finally:
        _stop(procs)


def test_dask_cluster_gives_the_local_rows(cluster, tmp_path):
    address, _, _ = cluster
    path = write(tmp_path / "study", tracking_scenario(), small_sweep(samples=3))
    run_sweep(path, out=tmp_path / "local", workers=2, progress=False, report=False)
    dask = run_sweep(path, out=tmp_path / "dask", scheduler=address, progress=False)
    assert "Dask" in dask.backend and dask.executed == 12
    assert len(dask.rows) == 12 and {r["status"] for r in dask.rows} == {"completed"}
    assert stable(table(tmp_path / "dask")) == stable(table(tmp_path / "local"))
    assert len({r["worker"] for r in dask.rows}) == 2  # both workers took part
    assert (tmp_path / "dask" / "report.html").exists()
    # resume works the same way on the cluster
    assert (
        run_sweep(path, out=tmp_path / "dask", scheduler=address, progress=False, report=False).executed == 0
    )


def test_killing_a_dask_worker_mid_sweep_still_yields_every_row(cluster, tmp_path):
    address, tmp, procs = cluster
    extra = _start_worker(address, tmp, "victim")
    procs.append(extra)
    _wait_for_workers(address, 3)
    # longer runs (more substeps) so that the kill lands mid-sweep
    path = write(tmp_path / "study", tracking_scenario(stop=2.0, substeps=40), small_sweep(samples=4))
    out = tmp_path / "out"
    box = {}

    def sweep():
        try:
            box["result"] = run_sweep(path, out=out, scheduler=address, progress=False, report=False)
        except BaseException as exc:  # pragma: no cover - reported below
            box["error"] = exc

    thread = threading.Thread(target=sweep, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    while len(journal_lines(out)) < 2 and time.monotonic() < deadline and thread.is_alive():
        time.sleep(0.01)
    done_at_kill = len(journal_lines(out))
    extra.kill()
    extra.wait(timeout=10)
    thread.join(timeout=120)
    assert not thread.is_alive(), "the sweep did not finish"
    assert "error" not in box, box.get("error")
    assert done_at_kill < 16  # the kill was mid-sweep
    rows = table(out)
    assert len(rows) == 16 and {r["status"] for r in rows} == {"completed"}
    assert len({r["key"] for r in journal_lines(out)}) == 16
