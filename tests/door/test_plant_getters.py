"""The FMUs' fast getters and setters (outputs served from the plant's per-step lists, array inputs
written straight into the plant) return exactly the model's own outputs: the FMU, driven through
fmpy, is compared bit for bit with a plain-Python plant run with the same parameters and inputs,
for every output, in declaration order, in other orders and in mixed requests."""

import math
import pathlib

import numpy as np
import pytest

from cosim.door import robot
from cosim.door.plant import BOOL_OUTPUTS, OUTPUT_PORTS, REAL_OUTPUTS, DoorRobotPlant
from cosim.door.plant_core_build import compile_core

ARM = robot.ArmModel()


def _model_outputs(plant):
    """The plant's outputs read from its attributes, one scalar at a time (the slow way)."""
    plant.refresh()
    reals, bools = [], []
    for name, n, typ, _, _ in OUTPUT_PORTS:
        v = getattr(plant, name)
        if typ == "bool":
            bools.append(bool(v))
        elif n == 0:
            reals.append(float(v))
        else:
            reals.extend(float(v[i]) for i in range(n))
    return reals, bools


@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
def test_output_lists_match_attributes(kit, native):
    core = compile_core() if native else False
    params, q = kit.grasp_params(-math.radians(60.0))
    for grasp in (False, True):
        p = DoorRobotPlant(core=core)
        p.params.update(params)
        p.params["grasp0"] = grasp
        p.initialize()
        p.grasp = grasp
        p.tau[:] = ARM.gravity(q)
        for k in range(20):
            p.do_step(k * 1e-3, 1e-3)
            reals, bools = p.output_values()
            assert len(reals) == len(REAL_OUTPUTS) and len(bools) == len(BOOL_OUTPUTS)
            assert (reals, bools) == _model_outputs(p)
        assert p.grasped == grasp
        assert p.core_status == "native" if native else p.core_status.startswith("python")


def _inputs(k, qn):
    tau = ARM.gravity(qn) + np.array([0.3 * math.sin(0.05 * k), -2.0, 1.0, 0.2, 0.1])
    tw = [0.4 + 0.1 * math.cos(0.02 * k), 0.6]
    return tau, tw, k < 150  # grasp, then release


@pytest.mark.parametrize("kind", ["fmi2", "fmi3"])
def test_fmu_getters_match_model(door_fmus, kit, tmp_path, kind):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    params, q = kit.grasp_params(-math.radians(60.0))
    d = extract(str(door_fmus[kind]), str(tmp_path / kind))
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    cls = FMU2Slave if kind == "fmi2" else FMU3Slave
    fmu = cls(
        guid=md.guid,
        unzipDirectory=d,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=f"getters_{kind}",
    )
    get_real = fmu.getReal if kind == "fmi2" else fmu.getFloat64
    set_real = fmu.setReal if kind == "fmi2" else fmu.setFloat64
    fmu.instantiate()
    if kind == "fmi2":
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, value in params.items():
        if isinstance(value, bool):
            fmu.setBoolean([vr[name]], [value])
        else:
            set_real([vr[name]], [float(value)])
    fmu.exitInitializationMode()

    # the library the FMU carries: the same arithmetic, so bit for bit
    plant = DoorRobotPlant(core=pathlib.Path(d) / "resources" / "doorrobot_model" / "libplant_core.so")
    plant.params.update(params)
    plant.initialize()

    vr_real = [vr[n] for n in REAL_OUTPUTS]
    vr_bool = [vr[n] for n in BOOL_OUTPUTS]
    vr_tau = [vr[f"tau[{i + 1}]"] for i in range(5)]
    vr_tw = [vr[f"tau_wheel[{i + 1}]"] for i in range(2)]
    perm = np.random.default_rng(1).permutation(len(REAL_OUTPUTS))
    try:
        for k in range(200):
            reals, bools = _model_outputs(plant)
            assert get_real(vr_real) == reals  # all, in order
            assert fmu.getBoolean(vr_bool) == bools
            if k == 100:
                assert bools[1] and reals[REAL_OUTPUTS.index("contact_force_norm")] > 1.0
            assert get_real([vr_real[i] for i in perm]) == [reals[i] for i in perm]
            assert get_real(vr_real[5:9][::-1]) == reals[5:9][::-1]
            assert [get_real([v])[0] for v in vr_real[::7]] == reals[::7]  # one at a time
            tau, tw, grasp = _inputs(k, plant.y[3:8])
            set_real(vr_tau + vr_tw, [float(x) for x in tau] + tw)
            fmu.setBoolean([vr["grasp"]], [grasp])
            # mixed request: inputs and a parameter (slow path) among outputs (fast path)
            mixed = get_real([vr_tau[0], vr_real[3], vr["door_damping"], vr_tw[1]])
            assert mixed == [float(tau[0]), reals[3], plant.params["door_damping"], tw[1]]
            plant.tau[:] = tau
            plant.tau_wheel[:] = tw
            plant.grasp = grasp
            fmu.doStep(k * 1e-3, 1e-3)
            plant.do_step(k * 1e-3, 1e-3)
        assert get_real(vr_real) == _model_outputs(plant)[0]
        assert not plant.grasped and plant.time > 0.19
        assert plant.core_status == "native"
    finally:
        fmu.terminate()
        fmu.freeInstance()
