"""A pythonfmu FMU run in process leaves nothing of its own in the interpreter (its resources
folder on sys.path, its copy of pythonfmu in sys.modules) once it is freed."""

import subprocess
import sys
import textwrap


def test_in_process_pythonfmu_run_leaves_the_real_pythonfmu_importable(vdp_fmu, tmp_path):
    code = textwrap.dedent(
        f"""
        import sys
        from cosim.api import run_fmu
        r = run_fmu({str(vdp_fmu)!r}, out={str(tmp_path / "out")!r}, progress=False, report=False,
                    overrides={{"time": {{"stop": 0.05}}}}, isolation="none")
        assert r[0].outcome.status == "completed", r[0].outcome
        left = [p for p in sys.path if "cosim-fmus" in p]
        assert not left, left
        import pythonfmu
        from pythonfmu.builder import FmuBuilder
        assert "cosim-fmus" not in pythonfmu.__file__, pythonfmu.__file__
        print("ok")
        """
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr[-2000:]
