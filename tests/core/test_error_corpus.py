"""Every malformed scenario in corpus/ gets a one-screen message naming where and what.

Each corpus file states the expected message fragments in ``# expect:`` header lines.
The scenarios go through the real CLI entry point (``validate`` and ``run``): exit code 2,
message on stderr, no traceback, at most a screen, nothing written to ``--out``. Sweep files
(``corpus/sweeps/``) and generated cases are in ``test_malformed_inputs.py``.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cosim.cli.commands import main

CORPUS = Path(__file__).parent / "corpus"
CASES = sorted(CORPUS.glob("*.yaml"))


def expectations(path: Path) -> list[str]:
    return [
        line.split(":", 1)[1].strip()
        for line in path.read_text().splitlines()
        if line.startswith("# expect:")
    ]


@pytest.fixture(scope="module")
def corpus_dir(tmp_path_factory, msd2_fmu):
    """The corpus copied next to an ``fmus/`` folder holding the test FMU."""
    root = tmp_path_factory.mktemp("corpus")
    for f in CORPUS.iterdir():
        if f.is_dir():
            if f.name != "__pycache__":
                shutil.copytree(f, root / f.name)
        else:
            shutil.copy(f, root / f.name)
    (root / "fmus").mkdir()
    shutil.copy(msd2_fmu, root / "fmus" / "MassSpringDamper.fmu")
    return root


def test_corpus_is_large_enough():
    assert len(CASES) >= 80
    for case in CASES:
        assert expectations(case), f"{case.name} has no '# expect:' line"


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_bad_scenario_is_reported(case, command, corpus_dir, tmp_path, capsys):
    path = corpus_dir / case.name
    out = tmp_path / "out"
    code = main(
        [command, str(path), "--no-progress", "--out", str(out)] if command == "run" else [command, str(path)]
    )
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("error: ")
    for fragment in expectations(case):
        assert fragment in err, f"expected {fragment!r} in:\n{err}"
    assert "Traceback" not in err
    assert len(err.splitlines()) <= 20  # one screen
    assert not out.exists()  # nothing half-written


def test_cli_process_exit_code_and_no_traceback(corpus_dir):
    """Through a real process: the exit status and stderr a user sees."""
    path = corpus_dir / "unknown_port_source.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "cosim.cli", "run", str(path)], capture_output=True, text=True, cwd=corpus_dir
    )
    assert proc.returncode == 2
    assert "did you mean 'x'?" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (corpus_dir / "results").exists()  # nothing ran, nothing half-written


def test_missing_scenario_file(tmp_path, capsys):
    code = main(["run", str(tmp_path / "nope.yaml")])
    err = capsys.readouterr().err
    assert code == 2 and "file not found" in err and "nope.yaml" in err
