"""Issue #25 (the results store, its exports) and issue #24 item 1 (output-folder safety).

The crash and kill cases are in tests/faults/test_store_crashes.py; here: exact round trips of the
store and of each export, the layout's counter, bounded recording memory, ``--format`` and
``cosim export``, symbolic links planted in ``--out`` and kernel file systems.
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np
import pytest

import cosim
from cosim.cli import main
from cosim.execution.recorder import MEMORY_SEGMENT_BYTES, Recorder
from cosim.results import export, rows
from cosim.results.rows import RowFile, StoreReader

GOOD = """name: ok
time: {start: 0.0, stop: 0.1, step: 0.01}
components:
  src: {python: 'cosim.blocks:Constant', parameters: {value: 1.0}}
  g: {python: 'cosim.blocks:Gain'}
connections:
  - src.y -> g.u
"""

FLOATS = [0.1, 1 / 3, -0.0, 5e-324, 1.7976931348623157e308, np.nan, -np.inf, 2.0**-1074 * 3, 123456.789]
TYPES = ["Float64", "Int64", "UInt64", "String", "Binary", "Int32", "Boolean"]
NAMES = ["a.x", "a.big", "a.u", "a.s", "a.b", "a.q[1]", "a.on"]


def _recorder() -> tuple[Recorder, np.ndarray, np.ndarray]:
    wide = np.zeros(2, dtype=np.int64)
    obj = np.array(["", b""], dtype=object)
    rec = Recorder(
        NAMES,
        [0, 0, 1, 0, 1, 1, 2],
        len(FLOATS),
        buses=["float", "wide", "wide", "object", "object", "float", "float"],
        types=TYPES,
        wide_bus=wide,
        object_bus=obj,
    )
    return rec, wide, obj


def _fill(rec: Recorder, wide: np.ndarray, obj: np.ndarray, n: int) -> None:
    bus = np.zeros(3)
    for k in range(n):
        bus[0] = FLOATS[k % len(FLOATS)]
        bus[1] = k - 3  # an integer on the float bus
        bus[2] = k % 2
        wide[0] = 2**53 + 1 + k  # beyond a float64's integers
        wide[1] = -1 - k  # UInt64 2**64 - 1 - k
        obj[0] = "ünïcödé ✓" if k % 3 else f"s{k}"
        obj[1] = bytes([0, 255, k % 256])
        rec.step_complete(k, k * 0.1, bus)


def _store(folder: Path, n: int = 20) -> Recorder:
    folder.mkdir(parents=True, exist_ok=True)
    rec, wide, obj = _recorder()
    sink = RowFile(folder, rec.names, rec.cells, (rec.n_float, rec.n_wide, rec.n_object), {"a.x": "m"}, n)
    rec.attach(sink)
    _fill(rec, wide, obj, n)
    sink.close()
    (folder / "run.json").write_text(
        json.dumps(
            {
                "status": "completed",
                "time": {"start": 0.0, "stop": 0.1 * (n - 1), "step": 0.1},
                "signals": {
                    nm: {"unit": "m" if nm == "a.x" else "", "type": t} for nm, t in zip(NAMES, TYPES)
                },
            }
        )
    )
    return rec


def _same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype, (a.dtype, b.dtype)
    if a.dtype == object:
        assert a.tolist() == b.tolist()
        assert [type(v) for v in a] == [type(v) for v in b]
    else:  # bit for bit: NaN, -0.0 and denormals included
        assert (
            np.ascontiguousarray(a).view(np.uint8).tobytes()
            == np.ascontiguousarray(b).view(np.uint8).tobytes()
        )


def test_store_round_trips_every_type_exactly(tmp_path):
    rec = _store(tmp_path / "base")
    mem, wide, obj = _recorder()  # the same rows in the in-memory buffer
    _fill(mem, wide, obj, 20)
    res = cosim.load_run(tmp_path / "base")
    assert res.names == NAMES and not res.problems and not res.partial
    for got, want in zip([res[n] for n in NAMES], mem.columns()):
        _same(got, want)
    _same(res.time, mem.times())
    assert res["a.big"][-1] == 2**53 + 20 and res["a.u"][0] == 2**64 - 1
    assert res["a.q[1]"].dtype == np.int64 and res["a.on"].dtype == np.float64
    assert res["a.s"][1] == "ünïcödé ✓" and res["a.b"][2] == b"\x00\xff\x02"
    assert rec.rows == 20


def test_strings_share_heap_entries_while_unchanged(tmp_path):
    folder = tmp_path / "base"
    folder.mkdir()
    obj = np.array(["same"], dtype=object)
    rec = Recorder(["a.s"], [0], 1000, buses=["object"], types=["String"], object_bus=obj)
    sink = RowFile(folder, rec.names, rec.cells, (0, 0, 1), n_rows_hint=1000)
    rec.attach(sink)
    for k in range(1000):
        obj[0] = "same" if k < 500 else "other"
        rec.step_complete(k, float(k), np.zeros(0))
    sink.close()
    assert (folder / "signals.heap").stat().st_size == 2 * 16  # two entries of 8 + 8 bytes
    assert cosim.load_run(folder, strict=False)["a.s"].tolist() == ["same"] * 500 + ["other"] * 500


def test_the_counter_decides_what_is_a_row(tmp_path, monkeypatch):
    """A process that dies leaves reserved, uncounted space after the rows: never read as rows.
    The counter is at byte 32 of the header and counts whole rows only."""
    monkeypatch.setattr(rows, "SEGMENT_BYTES", 512 * 8 * 8)
    folder = tmp_path / "base"
    folder.mkdir()
    rec, wide, obj = _recorder()
    sink = RowFile(folder, rec.names, rec.cells, (3, 2, 2), n_rows_hint=5000)
    rec.attach(sink)
    _fill(rec, wide, obj, 700)  # into the second segment; not closed: as a killed process leaves it
    head = (folder / "signals.rows").read_bytes()[:64]
    magic, version, header_bytes, row_bytes = struct.unpack_from("<8sIII", head)
    assert (magic, version, row_bytes) == (b"COSIMRW1", 1, 8 * 8)
    assert struct.unpack_from("<Q", head, 32)[0] == 700
    assert (folder / "signals.rows").stat().st_size == header_bytes + 1024 * row_bytes  # reserved ahead
    with StoreReader(folder) as r:
        assert r.rows == 700 and r.last_time() == pytest.approx(69.9)
    assert len(sink._maps) == 1  # one segment mapped at a time
    sink.close()
    assert (folder / "signals.rows").stat().st_size == header_bytes + 700 * row_bytes


def test_recording_does_not_preallocate_the_run():
    """A 1e8-step run used to reserve (steps + 1) x (signals + 1) x 8 bytes before its first step."""
    rec = Recorder([f"s{i}" for i in range(10)], np.arange(10), 10**8 + 1)
    assert rec.sink is None  # nothing allocated yet
    rec.step_complete(0, 0.0, np.arange(10.0))
    assert sum(s.nbytes for s in rec.sink._segments) <= MEMORY_SEGMENT_BYTES
    from cosim.checks import check_recording_memory

    check_recording_memory(10**8, 10, 100)  # 8.8 GB of rows: on the disk, not in memory


def test_a_damaged_store_is_a_problem_and_csv_is_read_instead(tmp_path):
    _store(tmp_path / "base")
    main(["export", str(tmp_path / "base"), "--to", "csv"])
    (tmp_path / "base" / "signals.rows").write_bytes(b"garbage" * 100)
    res = cosim.load_run(tmp_path / "base", strict=False)
    assert "signals.rows could not be read: signals.rows is not a cosim results store" in res.problems
    assert len(res.time) == 20  # from signals.csv


@pytest.mark.parametrize("fmt", ["csv", "parquet", "mat"])
def test_exports_round_trip_exactly(tmp_path, fmt):
    _store(tmp_path / "base")
    want = cosim.load_run(tmp_path / "base")
    assert main(["export", str(tmp_path / "base"), "--to", fmt, "--out", str(tmp_path / "x")]) == 0
    got = cosim.load_run(tmp_path / "x" / f"signals.{fmt}")
    assert got.names == want.names and not got.problems
    _same(got.time, want.time)
    for n in NAMES:
        _same(got[n], want[n])
    assert got.to_pandas().shape == (20, len(NAMES))


def test_mat_is_what_loadmat_reads_with_names_mapped(tmp_path):
    from scipy.io import loadmat

    _store(tmp_path / "base")
    export.export_store(tmp_path / "base", ["mat"])
    mat = loadmat(str(tmp_path / "base" / "signals.mat"))
    assert mat["time"].shape == (20, 1) and mat["a_x"].dtype == np.float64
    assert mat["a_big"].dtype == np.int64 and int(mat["a_big"][-1, 0]) == 2**53 + 20
    assert mat["a_u"].dtype == np.uint64 and int(mat["a_u"][0, 0]) == 2**64 - 1
    assert str(mat["a_s"][1, 0].item()) == "ünïcödé ✓"
    assert mat["a_b"][0, 0].dtype == np.uint8
    table = [[str(c.item()) if c.size else "" for c in row] for row in mat["cosim_signals"]]
    assert table[0] == ["a_x", "a.x", "m"] and table[5][:2] == ["a_q_1", "a.q[1]"]
    assert export.mat_names(["a.b", "a_b", "time", "1x", "x" * 80, "x" * 80]) == [
        "a_b",
        "a_b_2",
        "time_2",
        "s_1x",
        "x" * 63,
        "x" * 61 + "_2",
    ]


def test_mat_refuses_a_variable_above_2_gb(tmp_path, monkeypatch, capsys):
    _store(tmp_path / "base")
    monkeypatch.setattr(export, "MAT_VARIABLE_LIMIT", 100)
    assert main(["export", str(tmp_path / "base"), "--to", "mat"]) == 2
    err = capsys.readouterr().err
    assert "at most 2 GB" in err and "--to parquet" in err
    assert not (tmp_path / "base" / "signals.mat").exists()


def test_parquet_types_and_units_for_pandas_polars_duckdb(tmp_path):
    import pyarrow.parquet as pq

    _store(tmp_path / "base")
    export.export_store(tmp_path / "base", ["parquet"])
    path = tmp_path / "base" / "signals.parquet"
    schema = pq.read_schema(str(path))
    assert schema.field("a.x").metadata[b"unit"] == b"m" and schema.field("a.big").type == "int64"
    assert str(schema.field("a.u").type) == "uint64" and str(schema.field("a.b").type) == "binary"
    assert json.loads(schema.metadata[b"cosim"])["status"] == "completed"
    import pandas as pd

    frame = pd.read_parquet(path)
    assert frame["a.big"].dtype == np.int64 and frame["a.big"].iloc[-1] == 2**53 + 20
    polars = pytest.importorskip("polars")  # an optional extra (cosim[polars])
    pl_frame = polars.read_parquet(path)
    assert pl_frame["a.u"].dtype == polars.UInt64 and pl_frame["a.u"][0] == 2**64 - 1
    assert cosim.load_run(tmp_path / "base").to_polars()["a.big"][-1] == 2**53 + 20
    duckdb = pytest.importorskip("duckdb")
    [(big,)] = duckdb.sql(f"select max(\"a.big\") from '{path}'").fetchall()
    assert big == 2**53 + 20


def test_export_selects_signals_and_copies_run_json(tmp_path):
    _store(tmp_path / "out" / "base")
    _store(tmp_path / "out" / "other")
    code = main(
        [
            "export",
            str(tmp_path / "out"),
            "--to",
            "csv",
            "--out",
            str(tmp_path / "x"),
            "--signals",
            "a.s,a.q*",
        ]
    )
    assert code == 0
    res = cosim.load_run(tmp_path / "x" / "other")
    assert res.names == ["a.s", "a.q[1]"] and res.meta["status"] == "completed"
    assert main(["export", str(tmp_path / "nothing"), "--to", "csv"]) == 2


def _run(tmp_path, *extra) -> tuple[int, Path]:
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    out = tmp_path / "out"
    return main(["run", str(path), "--no-progress", "--no-report", "--out", str(out), *extra]), out / "base"


def test_run_formats(tmp_path, monkeypatch):
    code, base = _run(tmp_path / "a")
    assert code == 0 and {"signals.rows", "signals.csv"} <= {p.name for p in base.iterdir()}
    assert json.loads((base / "run.json").read_text())["last_step_t"] == pytest.approx(0.1)
    csv = cosim.load_run(base / "signals.csv")
    store = cosim.load_run(base)
    for n in store.names:
        _same(csv[n], store[n])
    code, base = _run(tmp_path / "b", "--format", "parquet,mat")
    names = {p.name for p in base.iterdir()}
    assert code == 0 and {"signals.parquet", "signals.mat"} <= names and "signals.csv" not in names
    code, base = _run(tmp_path / "c", "--format", "none")
    assert code == 0 and not (base / "signals.csv").exists() and len(cosim.load_run(base).time) == 11
    from cosim.results import run_files

    monkeypatch.setattr(run_files, "CSV_AUTO_LIMIT", 10)  # "over 100 MB": the store only
    code, base = _run(tmp_path / "d")
    assert code == 0 and not (base / "signals.csv").exists()
    assert "cosim export" in (base / "run.log").read_text()


@pytest.mark.parametrize(
    "planted", ["base", "base/signals.csv", "base/run.json", "base/signals.rows", "metrics.json"]
)
def test_a_planted_symlink_is_refused_by_name(tmp_path, capsys, planted):
    out = tmp_path / "out"
    (out / "base").mkdir(parents=True)
    sentinel = tmp_path / "sentinel"
    sentinel.mkdir() if planted == "base" else sentinel.write_text("keep me")
    if planted == "base":
        (out / "base").rmdir()
        (out / "inside").mkdir()
        sentinel = out / "inside"
    (out / planted).symlink_to(sentinel)
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    code = main(["run", str(path), "--no-progress", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and f"{out / planted} is a symbolic link" in err, err
    if sentinel.is_file():
        assert sentinel.read_text() == "keep me"
    else:
        assert not list(sentinel.iterdir())


def test_a_link_planted_after_the_checks_is_not_followed(tmp_path):
    from cosim.results.outdir import OutputError, open_folder, open_in

    (tmp_path / "target").write_text("keep me")
    folder = tmp_path / "out" / "base"
    fd = open_folder(folder)
    try:
        os.symlink(tmp_path / "target", folder / "run.log")
        with pytest.raises(OutputError, match="run.log is a symbolic link"):
            open_in(fd, "run.log", "w", folder)
        os.symlink(tmp_path / "target", folder / "signals.csv")
        os.close(open_in(fd, "signals.csv", "x", folder))  # fresh files replace the link itself
        assert not (folder / "signals.csv").is_symlink()
    finally:
        os.close(fd)
    assert (tmp_path / "target").read_text() == "keep me"
    os.symlink(tmp_path, tmp_path / "out" / "linked")
    with pytest.raises(OutputError, match="linked is a symbolic link"):
        open_folder(tmp_path / "out" / "linked")


@pytest.mark.parametrize("out", ["/proc/self/cosim-out", "/sys/kernel/cosim-out", "/dev/shm/cosim-out"])
def test_kernel_file_systems_are_refused_before_the_run(tmp_path, capsys, out):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    code = main(["run", str(path), "--no-progress", "--out", out])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write into /" in err and "kernel file system" in err, err
    assert not os.path.exists(out)
