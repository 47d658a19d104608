"""Validation 6: both FMUs pass fmpy.validation; the FMI 2.0 FMU runs in a second importer
(libcosim through libcosimpy) and gives the same outputs as through fmpy to 1e-9; the FMI 3.0
build gives the same outputs as the FMI 2.0 one."""

import numpy as np
import pytest
from importer_runs import N, fmi3_outputs, fmpy_outputs, libcosim_outputs

OUTS = (
    [f"q[{i}]" for i in range(1, 6)]
    + [f"qd[{i}]" for i in range(1, 6)]
    + [f"base_pose[{i}]" for i in range(1, 4)]
    + [f"ee_pos[{i}]" for i in range(1, 4)]
    + [f"ee_euler[{i}]" for i in range(1, 4)]
    + ["energy", "handle_angle", "door_angle"]
)


def _fmpy_run(unzipdir, kit):
    return fmpy_outputs(unzipdir, kit, OUTS)


@pytest.mark.parametrize("kind", ["fmi2", "fmi3"])
def test_fmpy_validation(door_fmus, kind):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(door_fmus[kind]))
    assert problems == []


def test_libcosim_matches_fmpy(door_fmus, fmu2_unzipped, kit):
    ref = _fmpy_run(fmu2_unzipped, kit)
    got = libcosim_outputs(door_fmus["fmi2"], OUTS)
    err = np.abs(got - ref).max()
    print(f"libcosim vs fmpy after {N} steps: max |difference| = {err:.3e}")
    assert err < 1e-9


def test_fmi3_matches_fmi2(door_fmus, fmu2_unzipped, kit, tmp_path):
    ref = _fmpy_run(fmu2_unzipped, kit)
    got = fmi3_outputs(door_fmus["fmi3"], tmp_path / "fmu3", OUTS)
    assert np.abs(got - ref).max() < 1e-12
