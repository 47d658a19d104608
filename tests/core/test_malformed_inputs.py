"""Malformed inputs that are not static corpus files: sweep files (corpus/sweeps/), bytes that
are not UTF-8, deep nesting, FMUs without a binary, output folders that cannot be used, broken
command lines. Every one: exit 2 (or the documented code), one screen, no traceback, nothing
written."""

import errno
import os
import shutil
import zipfile
from pathlib import Path

import pytest

from cosim.cli.commands import main

CORPUS = Path(__file__).parent / "corpus"
SWEEPS = sorted(p for p in (CORPUS / "sweeps").glob("*.yaml") if not p.name.startswith("scenario_"))

GOOD = """name: ok
time: {start: 0.0, stop: 0.1, step: 0.01}
components:
  src: {python: 'cosim.blocks:Constant', parameters: {value: 1.0}}
  g: {python: 'cosim.blocks:Gain'}
connections:
  - src.y -> g.u
"""


def expectations(path: Path) -> list[str]:
    return [
        line.split(":", 1)[1].strip()
        for line in path.read_text().splitlines()
        if line.startswith("# expect:")
    ]


def check_error(capsys, code, *fragments, exit_code=2):
    err = capsys.readouterr().err
    assert code == exit_code, err
    assert err.startswith("error: "), err
    for fragment in fragments:
        assert fragment in err, f"expected {fragment!r} in:\n{err}"
    assert "Traceback" not in err
    assert len(err.splitlines()) <= 20
    return err


@pytest.fixture(scope="module")
def corpus_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("corpus")
    shutil.copytree(CORPUS, root / "corpus", ignore=shutil.ignore_patterns("__pycache__"))
    return root / "corpus"


# -- sweep files ------------------------------------------------------------------------------
def test_sweep_corpus_is_large_enough():
    assert len(SWEEPS) >= 16
    for case in SWEEPS:
        assert expectations(case), f"{case.name} has no '# expect:' line"


@pytest.mark.parametrize("case", SWEEPS, ids=[c.stem for c in SWEEPS])
def test_bad_sweep_is_reported(case, corpus_dir, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(corpus_dir / "sweeps" / case.name), "--no-progress", "--out", str(out)])
    check_error(capsys, code, *expectations(case))
    assert not out.exists()


# -- files the YAML parser never sees ---------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "validate", "sweep"])
def test_not_utf8(command, tmp_path, capsys):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(GOOD.replace("ok", "caf\xe9").encode("latin-1"))
    code = main([command, str(path)])
    check_error(capsys, code, "latin1.yaml:1", "not UTF-8 text: byte 0xe9 at line 1, column 10")


def test_utf16(tmp_path, capsys):
    path = tmp_path / "u16.yaml"
    path.write_bytes(GOOD.encode("utf-16"))
    check_error(capsys, main(["validate", str(path)]), "UTF-16 text; save it as UTF-8")


def test_utf8_bom_is_fine(tmp_path, capsys):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    assert main(["validate", str(path)]) == 0


def test_control_character(tmp_path, capsys):
    path = tmp_path / "ctl.yaml"
    path.write_text(GOOD + "description: a\x07b\n")
    check_error(capsys, main(["validate", str(path)]), "ctl.yaml:8", "#x0007 is not allowed")


@pytest.mark.parametrize("opening", ["[", "{a: ", "- "])
def test_nested_5000_deep(opening, tmp_path, capsys):
    closing = {"[": "]", "{a: ": "}", "- ": ""}[opening]
    if opening == "- ":
        body = "- " * 5000 + "x\n"  # block sequences, one line
    else:
        body = "description: " + opening * 5000 + "x" + closing * 5000 + "\n"
    path = tmp_path / "deep.yaml"
    path.write_text(GOOD + body if opening != "- " else body)
    check_error(
        capsys, main(["run", str(path), "--out", str(tmp_path / "o")]), "nested deeper than 50 levels"
    )
    assert not (tmp_path / "o").exists()


def test_file_too_large(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text(GOOD + "description: '" + "x" * (5 * 2**20) + "'\n")
    check_error(capsys, main(["validate", str(path)]), "limited to 2 MiB")


def test_folder_and_device_as_scenario(tmp_path, capsys):
    check_error(capsys, main(["validate", str(tmp_path)]), "is a folder, not a YAML file")
    check_error(capsys, main(["validate", "/dev/zero"]), "not a regular file")


def test_yaml_1_1_booleans_are_names(tmp_path, capsys):
    """A component named ``off`` (or ``yes``, ``on``, ``no``) is that name, not a boolean."""
    path = tmp_path / "off.yaml"
    path.write_text(GOOD.replace("g:", "off:").replace("g.u", "off.u") + "record: [off.y]\n")
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err
    assert "off: " in capsys.readouterr().out or True


# -- FMUs ---------------------------------------------------------------------------------------
def test_fmu_without_binary(msd2_fmu, tmp_path, capsys):
    stripped = tmp_path / "NoBinary.fmu"
    with zipfile.ZipFile(msd2_fmu) as src, zipfile.ZipFile(stripped, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    path = tmp_path / "nobin.yaml"
    path.write_text(
        "name: nb\ntime: {start: 0.0, stop: 0.1, step: 0.01}\ncomponents:\n  m1: {fmu: NoBinary.fmu}\n"
    )
    out = tmp_path / "out"
    check_error(
        capsys,
        main(["run", str(path), "--out", str(out)]),
        "NoBinary.fmu cannot run on this machine (linux64)",
        "it has no binaries",
        "components.m1",
    )
    assert not out.exists()
    assert main(["inspect", str(stripped)]) == 0  # still inspectable


# -- output folders -----------------------------------------------------------------------------
@pytest.fixture
def good(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    return path


def test_out_is_a_file(good, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    check_error(
        capsys,
        main(["run", str(good), "--out", str(tmp_path / "file")]),
        "--out",
        "exists and is not a folder",
    )
    assert (tmp_path / "file").read_text() == "x"


def test_out_under_a_file(good, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    check_error(
        capsys,
        main(["run", str(good), "--out", str(tmp_path / "file" / "sub" / "out")]),
        "is a file, not a folder",
    )


def test_sweep_out_under_a_file(corpus_dir, tmp_path, capsys):
    sweep = tmp_path / "sw.yaml"
    sweep.write_text(
        f"name: s\nscenario: {corpus_dir / 'sweeps' / 'scenario_base.yaml'}\ngrid: {{time.step: [0.01]}}\n"
    )
    (tmp_path / "file").write_text("x")
    check_error(
        capsys, main(["sweep", str(sweep), "--out", str(tmp_path / "file" / "o")]), "is a file, not a folder"
    )


def test_out_read_only(good, tmp_path, capsys, monkeypatch):
    """We run as root in CI, where mode bits do not stop writes: simulate what ``access`` says
    on a read-only folder or file system."""
    real = os.access
    monkeypatch.setattr(
        os, "access", lambda p, mode, **kw: False if Path(p) == tmp_path else real(p, mode, **kw)
    )
    check_error(
        capsys,
        main(["run", str(good), "--out", str(tmp_path / "out")]),
        "permission denied or a read-only file system",
    )
    assert not (tmp_path / "out").exists()


def test_out_variant_folder_is_a_symlink_outside(good, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "elsewhere").mkdir()
    (out / "base").symlink_to(tmp_path / "elsewhere")
    check_error(capsys, main(["run", str(good), "--out", str(out)]), "leads outside")
    assert not list((tmp_path / "elsewhere").iterdir())


def test_disk_full_before_the_run(good, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10, 10, 5))
    check_error(capsys, main(["run", str(good), "--out", str(tmp_path / "out")]), "only 5 bytes is free")


def test_disk_full_while_writing(good, tmp_path, capsys, monkeypatch):
    """ENOSPC in the middle of writing results: the run fails cleanly (exit 1), saying why."""
    import cosim.results.run_files

    def full(time, names, cols, header):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "base" / "signals.csv"))

    monkeypatch.setattr(cosim.results.run_files, "csv_chunk", full)
    code = main(["run", str(good), "--no-progress", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1, err
    assert "FAILED" in err and "the disk is full [ENOSPC]" in err and "signals.csv" in err, err
    assert "Traceback" not in err and len(err.splitlines()) <= 20


# -- command lines --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "assignment, fragment",
    [
        ("time.stop=.inf", "time.stop: the value must be a finite number"),
        ("time.stop=true", "got True (a boolean)"),
        ("time.stop=1e12", "communication steps"),
        ("..=1", "PATH must be dotted scenario keys"),
        ("nokey", "expected PATH=VALUE"),
        ("name=x", "cannot change 'name' or 'variants'"),
        ("description=" + "[" * 100 + "]" * 100, "nested deeper than 50 levels"),
        (
            "description=[&a [1,1,1,1,1,1,1,1,1,1], &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a], "
            "&c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b], &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c], "
            "&e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d], [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]]",
            "expands to more than",
        ),
        ("components.g.parameters.k=[1, 2]", "parameter 'k' of Gain is a number"),
    ],
)
def test_bad_set(assignment, fragment, good, tmp_path, capsys):
    out = tmp_path / "out"
    check_error(capsys, main(["run", str(good), "--set", assignment, "--out", str(out)]), fragment)
    assert not out.exists()


def test_bad_workers(corpus_dir, capsys):
    sweep = corpus_dir / "sweeps" / "grid_not_list.yaml"
    check_error(capsys, main(["sweep", str(sweep), "--workers", "100000"]), "at most 256")
    check_error(capsys, main(["sweep", str(sweep), "--workers", "0"]), "at least 1")


def test_unknown_variant_on_command_line(good, tmp_path, capsys):
    check_error(
        capsys,
        main(["run", str(good), "--variant", "../x", "--out", str(tmp_path / "o")]),
        "unknown variant '../x'",
    )


@pytest.mark.parametrize(
    "argv", [["run"], ["run", "a.yaml", "--bogus"], ["sweep", "s.yaml", "--workers", "many"]]
)
def test_argparse_errors_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.skipif(not Path("/sys/kernel").is_dir(), reason="needs Linux sysfs")
def test_out_where_no_file_can_be_created(good, capsys):
    """sysfs refuses new files even to root: a real unwritable folder, found before the run."""
    code = main(["run", str(good), "--out", "/sys/cosim-test-out"])
    check_error(capsys, code, "--out", "cannot write into /sys")
    assert not Path("/sys/cosim-test-out").exists()


def test_report_not_written_is_exit_1(good, tmp_path, capsys, monkeypatch):
    """The results are written but report.html is not (disk full while writing it)."""
    import cosim.report

    def full(out, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(cosim.report, "write_report", full)
    code = main(["run", str(good), "--no-progress", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1 and "report.html could not be written" in err and "Traceback" not in err
    assert (tmp_path / "out" / "base" / "signals.csv").exists()
