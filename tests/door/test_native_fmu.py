"""The native (MuJoCo, C) plant FMUs as foreign binaries: nothing of Python at run time, a plain C
host that only dlopens the FMI functions runs them, fmpy.validation is clean, libcosim gives fmpy's
outputs, FMI 3.0 gives FMI 2.0's, and the ports are the Pinocchio plant's (names, units, value
references) so that a scenario swaps the plants with no connection edits."""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest
from importer_runs import TAU, TW, N, fmi3_outputs, fmpy_outputs, libcosim_outputs
from native_kit import live_fmpy_logger, native_fmus, native_unzipped  # noqa: F401  (fixtures)

from cosim.door.native import build as nbuild

OUTS = (
    [f"q[{i}]" for i in range(1, 6)]
    + [f"qd[{i}]" for i in range(1, 6)]
    + [f"base_pose[{i}]" for i in range(1, 4)]
    + [f"ee_pos[{i}]" for i in range(1, 4)]
    + ["energy", "handle_angle", "door_angle", "base_lateral_velocity"]
)


def _fmpy_run(unzipdir, kit, params=None, n=N):
    return fmpy_outputs(unzipdir, kit, OUTS, params, n)


def test_no_python_in_the_binary(native_unzipped):
    so = native_unzipped / "binaries" / "linux64" / "DoorRobotNative.so"
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    ldd = subprocess.run(["ldd", str(so)], capture_output=True, text=True, env=env, check=True).stdout
    assert "python" not in ldd.lower()
    assert "not found" not in ldd
    # libmujoco resolves to the copy bundled beside the binary (rpath $ORIGIN)
    line = next(ln for ln in ldd.splitlines() if "libmujoco" in ln)
    assert str(so.parent) in line
    if shutil.which("nm"):
        undef = subprocess.run(
            ["nm", "-D", "--undefined-only", str(so)], capture_output=True, text=True
        ).stdout
        assert "Py" not in undef


def _host(tmp_path):
    from cosim.testing.cfmu import fmi_headers_dir

    exe = tmp_path / "fmi2_host"
    src = nbuild.HERE / "host" / "fmi2_host.c"
    subprocess.run(
        ["gcc", "-O1", "-Wall", f"-I{fmi_headers_dir()}", str(src), "-o", str(exe), "-ldl"],
        check=True,
        capture_output=True,
        text=True,
    )
    return exe


@pytest.mark.parametrize("model", [0, 1])  # contact, ideal
def test_plain_c_host_runs_it(native_unzipped, kit, tmp_path, model):
    """A C program with libc + libdl only (no Python, no FMI library) instantiates and steps the FMU
    and reads the same outputs as fmpy."""
    from fmpy import read_model_description

    exe = _host(tmp_path)
    ldd = subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout
    assert "python" not in ldd.lower()
    md = read_model_description(str(native_unzipped))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [str(exe), str(native_unzipped), "DoorRobotNative", md.guid, str(N), f"i{vr['model']}={model}"]
    args += [f"r{vr[f'tau[{i + 1}]']}={v!r}" for i, v in enumerate(TAU)]
    args += [f"r{vr[f'tau_wheel[{i + 1}]']}={v!r}" for i, v in enumerate(TW)]
    args += [f"o{vr[n]}" for n in OUTS]
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}  # no PYTHONPATH, no venv
    proc = subprocess.run(args, capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == f"fmi 2.0 steps {N}"
    got = {int(a): float(b) for a, b in (ln.split() for ln in lines[1:])}
    host = np.array([got[vr[n]] for n in OUTS])
    ref = _fmpy_run(native_unzipped, kit, {"model": model})
    assert np.all(np.isfinite(host))
    assert np.abs(host - ref).max() < 1e-12
    # the arm moved: the torques are not ignored
    q0 = float(next(v.start for v in md.modelVariables if v.name == "q0[1]"))
    assert abs(host[0] - q0) > 1e-3


@pytest.mark.parametrize("which", ["fmi2", "fmi3"])
def test_fmpy_validation(native_fmus, which):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(native_fmus[which])) == []


def test_same_ports_as_the_pinocchio_plant(native_fmus, door_fmus):
    """Inputs and outputs: same names, causality, type, unit and value reference as DoorRobot.fmu."""
    from fmpy import read_model_description

    pin = read_model_description(str(door_fmus["fmi2"]))
    nat = read_model_description(str(native_fmus["fmi2"]))

    def ports(md):
        return {
            v.name: (v.causality, v.type, v.unit, v.valueReference)
            for v in md.modelVariables
            if v.causality in ("input", "output")
        }

    assert ports(nat) == ports(pin)
    # every parameter the study's scenarios set on the plant exists on the native plant too
    names = {v.name for v in nat.modelVariables}
    for p in (
        "friction_viscous",
        "friction_coulomb",
        "disturbance_amplitude",
        "disturbance_frequency",
        "door_damping",
        "door_spring",
        "handle_spring",
        "latch_threshold",
        "substep",
    ):
        assert p in names


def test_libcosim_matches_fmpy(native_fmus, native_unzipped, kit):
    ref = _fmpy_run(native_unzipped, kit)
    got = libcosim_outputs(native_fmus["fmi2"], OUTS)
    err = np.abs(got - ref).max()
    print(f"libcosim vs fmpy after {N} steps: max |difference| = {err:.3e}")
    assert err < 1e-12


def test_fmi3_matches_fmi2(native_fmus, native_unzipped, kit, tmp_path):
    ref = _fmpy_run(native_unzipped, kit)
    got = fmi3_outputs(native_fmus["fmi3"], tmp_path / "fmu3", OUTS)
    assert np.abs(got - ref).max() < 1e-12


def test_errors_are_reported_not_crashes(native_unzipped, kit):
    """A bad parameter value fails initialisation with a logged error (no abort of the host); a
    fixed parameter cannot change after initialisation."""
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        kit.Plant(native_unzipped, {"model": 7})
    p = kit.Plant(native_unzipped)
    with pytest.raises(FMICallException):
        p.set("door_angle0", 0.3)
    p.set("door_damping", 2.0)  # tunable: fine
    p.step()
    p.free()


def test_many_instances(native_unzipped, kit):
    """Repeated instantiate/step/free and two live instances with different parameters."""
    for _ in range(30):
        p = kit.Plant(native_unzipped)
        p.step()
        p.free()
    a = kit.Plant(native_unzipped, {"friction_viscous": 0.0}, instance="a")
    b = kit.Plant(native_unzipped, {"friction_viscous": 5.0}, instance="b")
    for _ in range(100):
        a.step()
        b.step()
    qa, qb = a.get_array("qd", 5), b.get_array("qd", 5)
    assert np.abs(qa - qb).max() > 1e-3
    a.free()
    b.free()
