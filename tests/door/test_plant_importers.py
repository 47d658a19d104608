"""Validation 6: both FMUs pass fmpy.validation; the FMI 2.0 FMU runs in a second importer
(libcosim through libcosimpy) and gives the same outputs as through fmpy to 1e-9; the FMI 3.0
build gives the same outputs as the FMI 2.0 one."""

import numpy as np
import pytest

OUTS = (
    [f"q[{i}]" for i in range(1, 6)]
    + [f"qd[{i}]" for i in range(1, 6)]
    + [f"base_pose[{i}]" for i in range(1, 4)]
    + [f"ee_pos[{i}]" for i in range(1, 4)]
    + [f"ee_euler[{i}]" for i in range(1, 4)]
    + ["energy", "handle_angle", "door_angle"]
)
TAU = [1.5, -20.0, -4.0, 0.3, 0.05]
TW = [0.8, 1.2]
N = 300


def _fmpy_run(unzipdir, kit):
    p = kit.Plant(unzipdir)
    p.set_array("tau", TAU)
    p.set_array("tau_wheel", TW)
    for _ in range(N):
        p.step(1e-3)
    vals = np.array(p.fmu.getReal(p.vr(OUTS)))
    p.free()
    return vals


@pytest.mark.parametrize("kind", ["fmi2", "fmi3"])
def test_fmpy_validation(door_fmus, kind):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(door_fmus[kind]))
    assert problems == []


def test_libcosim_matches_fmpy(door_fmus, fmu2_unzipped, kit):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    ref = _fmpy_run(fmu2_unzipped, kit)

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=1_000_000)  # 1 ms in ns
    slave = CosimLocalSlave(fmu_path=str(door_fmus["fmi2"]), instance_name="plant")
    idx = ex.add_local_slave(local_slave=slave)
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    for i, v in enumerate(TAU):
        assert ex.real_initial_value(idx, vr[f"tau[{i + 1}]"], v)
    for i, v in enumerate(TW):
        assert ex.real_initial_value(idx, vr[f"tau_wheel[{i + 1}]"], v)
    assert ex.step(N)
    got = np.array(obs.last_real_values(idx, [vr[n] for n in OUTS]))
    err = np.abs(got - ref).max()
    print(f"libcosim vs fmpy after {N} steps: max |difference| = {err:.3e}")
    assert err < 1e-9
    del ex, slave, obs


def test_fmi3_matches_fmi2(door_fmus, fmu2_unzipped, kit, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    ref = _fmpy_run(fmu2_unzipped, kit)
    d = extract(str(door_fmus["fmi3"]), str(tmp_path / "fmu3"))
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU3Slave(
        guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant3"
    )
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.setFloat64([vr[f"tau[{i + 1}]"] for i in range(5)], TAU)
    fmu.setFloat64([vr[f"tau_wheel[{i + 1}]"] for i in range(2)], TW)
    for k in range(N):
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    got = np.array(fmu.getFloat64([vr[n] for n in OUTS]))
    fmu.terminate()
    fmu.freeInstance()
    assert np.abs(got - ref).max() < 1e-12
