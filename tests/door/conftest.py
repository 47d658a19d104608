"""Fixtures for the door-and-robot plant FMU tests.

``door_fmus`` builds ``fmus/DoorRobot.fmu`` and ``fmus/DoorRobot3.fmu`` once per session, only when
missing or older than their sources (``cosim.door.build``). ``Plant`` drives one FMU instance
through fmpy by variable name.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from cosim.door import robot
from cosim.door.build import build_door_fmus

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def door_fmus():
    fmu2, fmu3 = build_door_fmus(REPO / "fmus")
    return {"fmi2": fmu2, "fmi3": fmu3}


@pytest.fixture(scope="session")
def fmu2_unzipped(door_fmus, tmp_path_factory):
    from fmpy import extract

    return extract(str(door_fmus["fmi2"]), str(tmp_path_factory.mktemp("doorrobot2")))


class Plant:
    """One FMI 2.0 DoorRobot instance driven through fmpy, by variable name."""

    def __init__(self, unzipdir, params=None, instance="plant"):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(unzipdir)
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance,
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for k, v in (params or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()
        self.t = 0.0
        self.k = 0

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        elif v.type == "String":
            self.fmu.setString([v.valueReference], [str(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def set_array(self, name, values):
        self.fmu.setReal(
            self.vr([f"{name}[{i + 1}]" for i in range(len(values))]), [float(x) for x in values]
        )

    def get(self, name):
        v = self.vars[name]
        if v.type == "Boolean":
            return self.fmu.getBoolean([v.valueReference])[0]
        return self.fmu.getReal([v.valueReference])[0]

    def get_array(self, name, n):
        return np.array(self.fmu.getReal(self.vr([f"{name}[{i + 1}]" for i in range(n)])))

    def step(self, h=1e-3):
        ok = self.fmu.doStep(currentCommunicationPoint=self.k * h, communicationStepSize=h)
        assert ok is None or ok == 0 or ok is True
        self.k += 1
        self.t = self.k * h

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture
def plant_factory(fmu2_unzipped):
    made = []

    def make(params=None, instance="plant"):
        p = Plant(fmu2_unzipped, params, instance)
        made.append(p)
        return p

    yield make
    for p in made:
        p.free()


NO_DISSIPATION = dict(
    friction_viscous=0.0,
    friction_coulomb=0.0,
    disturbance_amplitude=0.0,
    door_damping=0.0,
    handle_damping=0.0,
)


def handle_tip_in_M(theta, door_angle=0.0):
    """Handle tip in {M} (base at its initial pose) for handle angle theta, door angle phi."""
    hx, hy = robot.HINGE_IN_M
    # tip in the door frame (x normal, y along the leaf, z up), relative to the hinge axis
    py = robot.HANDLE_PIVOT_IN_M[1] - hy + robot.HANDLE_LEVER * math.cos(theta)
    pz = robot.HANDLE_PIVOT_IN_M[2] + robot.HANDLE_LEVER * math.sin(theta)
    c, s = math.cos(-door_angle), math.sin(-door_angle)
    return np.array([hx + c * 0.0 - s * py, hy + s * 0.0 + c * py, pz])


def grasp_params(theta, extra=None):
    """Parameters starting the arm grasped at the handle tip, handle turned to theta."""
    q = robot.inverse_kinematics(handle_tip_in_M(theta), math.pi / 2, 0.0, elbow=1)
    p = {f"q0[{i + 1}]": q[i] for i in range(5)}
    p.update(handle_angle0=theta, grasp0=True, disturbance_amplitude=0.0)
    p.update(extra or {})
    return p, q


def static_inputs(arm, q, f_world, heading=0.0, p_grip_world=None, p_base_world=None):
    """Arm and wheel torques holding the robot still while the gripper applies force f_world
    (the gripper's force on the handle, world axes) at rest: tau = G + J^T f, and wheel torques
    cancelling the force and moment the contact puts on the base."""
    c, s = math.cos(heading), math.sin(heading)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    f_M = R.T @ f_world
    tau = arm.gravity(q) + arm.position_jacobian(q).T @ f_M
    # base: the handle pushes the gripper with -f; the wheels must supply +f's projection
    fwd = np.array([c, s, 0.0])
    F = float(f_world @ fwd)
    r = p_grip_world - p_base_world
    T = float(r[0] * f_world[1] - r[1] * f_world[0])
    rw, b = robot.WHEEL_RADIUS, robot.TRACK_WIDTH
    tsum = F * rw
    tdiff = 2.0 * T * rw / b
    return tau, np.array([(tsum - tdiff) / 2, (tsum + tdiff) / 2])


@pytest.fixture(scope="session")
def kit():
    """The helpers above, for the test modules (tests/ is not a package, so no relative imports)."""
    import types

    return types.SimpleNamespace(
        NO_DISSIPATION=NO_DISSIPATION,
        handle_tip_in_M=handle_tip_in_M,
        grasp_params=grasp_params,
        static_inputs=static_inputs,
        Plant=Plant,
    )
