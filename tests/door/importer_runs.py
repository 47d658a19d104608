"""The same open-loop run of a door plant FMU through three importers, for the tests that
compare them (tests/door/test_plant_importers.py, test_native_fmu.py): fmpy through the tests'
``kit.Plant``, libcosim (libcosimpy) and fmpy's FMI 3.0 slave. Torques ``tau``/``tau_wheel``
held for ``n`` steps of 1 ms; returns the named outputs at the end."""

from __future__ import annotations

import numpy as np

TAU = [1.5, -20.0, -4.0, 0.3, 0.05]
TW = [0.8, 1.2]
N = 300


def fmpy_outputs(unzipdir, kit, outs, params=None, n=N) -> np.ndarray:
    p = kit.Plant(unzipdir, params)
    p.set_array("tau", TAU)
    p.set_array("tau_wheel", TW)
    for _ in range(n):
        p.step(1e-3)
    vals = np.array(p.fmu.getReal(p.vr(outs)))
    p.free()
    return vals


def libcosim_outputs(fmu_path, outs, n=N) -> np.ndarray:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_step_size(step_size=1_000_000)  # 1 ms in ns
    slave = CosimLocalSlave(fmu_path=str(fmu_path), instance_name="plant")
    idx = ex.add_local_slave(local_slave=slave)
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    vr = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    for i, v in enumerate(TAU):
        assert ex.real_initial_value(idx, vr[f"tau[{i + 1}]"], v)
    for i, v in enumerate(TW):
        assert ex.real_initial_value(idx, vr[f"tau_wheel[{i + 1}]"], v)
    assert ex.step(n)
    got = np.array(obs.last_real_values(idx, [vr[name] for name in outs]))
    del ex, slave, obs
    return got


def fmi3_outputs(fmu_path, folder, outs, n=N) -> np.ndarray:
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    d = extract(str(fmu_path), str(folder))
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
    for k in range(n):
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    got = np.array(fmu.getFloat64([vr[name] for name in outs]))
    fmu.terminate()
    fmu.freeInstance()
    return got
