"""Pinocchio models of the door-opening study's mobile manipulator and door, built from URDF.

The URDF files live beside this module in ``urdf/`` (``mobile_manipulator.urdf``,
``door.urdf``); swap either file (or pass another path) to study another robot or door.
This module has no dependency on the rest of ``cosim`` so that it can travel inside the
plant FMU's resources.

Conventions (fixed for the whole project)
-----------------------------------------
* {M} (frame ``arm_base``) is the paper's arm base frame. It sits on the vehicle 0.10 m ahead of
  the wheel axle and 0.25 m above the floor, axes parallel to the vehicle's (x forward, z up).
* Zero configuration = arm straight up. q1 is the waist about z of {M}; link 1 (L1 = 0.245 m)
  rises to the shoulder, which is offset laterally by d = 0.092 m towards -y, so with q1 = 0 the
  arm's plane is y = -d. q2, q3, q4 pitch about parallel horizontal axes (local y), links
  L2 = 0.5, L3 = 0.4, L4 = 0.317 m (wrist pitch to tool tip); q5 rolls about the tool axis.
* The gripper frame (``gripper``) at the tool tip has ZYZ Euler angles relative to {M}
  (alpha, beta, gamma) = (q1, q2 + q3 + q4, q5); beta = pi/2 points the tool along +x of {M}
  (rotated by q1).
* Door (world = {M} at the initial base pose): vertical hinge axis at (0.66, 0.55); handle
  spindle along x through (y, z) = (-0.19, 0.76); lever 0.1 m, tip at (0.66, -0.09, 0.76) at
  rest; the tip moves along y = -0.19 + 0.1 cos(theta), z = 0.76 + 0.1 sin(theta) (theta < 0
  is pressed down); grasp radius about the hinge 0.69 m; a positive door angle opens the door
  towards the robot.

Public API (stable)
-------------------
Paths and names
    URDF_DIR, ROBOT_URDF, DOOR_URDF
    BASE_FRAME ("base_link"), ARM_BASE_FRAME ("arm_base"), GRIPPER_FRAME ("gripper"),
    ARM_JOINTS ("joint1".."joint5"), DOOR_FRAME, DOOR_HINGE_JOINT, HANDLE_JOINT, HANDLE_TIP_FRAME
Geometry constants (m, rad)
    L1, L2, L3, L4, D_OFFSET, ARM_BASE_IN_BASE (xyz of {M} in base_link), WHEEL_RADIUS,
    TRACK_WIDTH, JOINT_LOWER, JOINT_UPPER (arrays, rad), HINGE_IN_M (x, y), HANDLE_PIVOT_IN_M
    (x, y, z), HANDLE_LEVER, HANDLE_TIP_REST_IN_M, GRASP_RADIUS, HANDLE_HEIGHT_ABOVE_FLOOR
Model builders (each returns a fresh ``pinocchio.Model``)
    load_arm_model(mass_scale=1.0, urdf=ROBOT_URDF)     fixed-base arm, nq = nv = 5; the model's
        world is ``base_link`` (translation of {M} only, so world-aligned Jacobians are {M}-aligned)
    load_mobile_model(mass_scale=1.0, urdf=ROBOT_URDF)  planar root joint + arm
        (nq = 9: x, y, cos, sin, q1..q5; nv = 8: v_forward, v_lateral (local), yaw rate, qd1..qd5)
    load_door_model(urdf=DOOR_URDF)                       hinge + handle, nq = nv = 2
    ``mass_scale`` multiplies every link's mass and rotational inertia (a perturbed or nominal
    copy for controllers; the plant uses 1.0). The vehicle is scaled too in load_mobile_model.
Kinematics helpers (arm model from load_arm_model; ``data = model.createData()``)
    gripper_position(model, data, q) -> (3,) position of the gripper in {M}
    gripper_rotation(model, data, q) -> (3, 3) orientation of the gripper in {M}
    gripper_euler(model, data, q) -> (3,) ZYZ Euler angles (alpha, beta, gamma)
    gripper_jacobian(model, data, q) -> (6, 5) [linear; angular] in {M} axes (LOCAL_WORLD_ALIGNED)
    zyz_euler(R) -> (3,) ZYZ Euler angles of a rotation matrix, beta in [0, pi]
    inverse_kinematics(p, beta, gamma=0.0, elbow=1) -> (5,) analytic IK for a tip position p in {M}
        and tool pitch beta (= q2 + q3 + q4); elbow=+1 / -1 picks the elbow branch.
ArmModel(mass_scale=1.0): convenience wrapper owning a model and data with methods
    mass_matrix(q), nonlinear_effects(q, qd) (= C qd + G), gravity(q), coriolis_matrix(q, qd),
    position(q), positions(qs) (n x 3), euler(q), rotation(q), jacobian(q) (6x5), position_jacobian(q) (3x5),
    jacobian_dot_times_v(q, qd) (6,) (classical acceleration of the tip at qdd = 0).
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pinocchio as pin

URDF_DIR = pathlib.Path(__file__).resolve().parent / "urdf"
ROBOT_URDF = URDF_DIR / "mobile_manipulator.urdf"
DOOR_URDF = URDF_DIR / "door.urdf"

BASE_FRAME = "base_link"
ARM_BASE_FRAME = "arm_base"
GRIPPER_FRAME = "gripper"
ARM_JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5")
DOOR_FRAME = "door_frame"
DOOR_HINGE_JOINT = "door_hinge"
HANDLE_JOINT = "handle_joint"
HANDLE_TIP_FRAME = "handle_tip"

L1, L2, L3, L4 = 0.245, 0.500, 0.400, 0.317
D_OFFSET = 0.092
ARM_BASE_IN_BASE = np.array([0.10, 0.0, 0.25])
WHEEL_RADIUS = 0.10
TRACK_WIDTH = 0.50
JOINT_LOWER = np.deg2rad([-150.0, -110.0, -150.0, -150.0, -180.0])
JOINT_UPPER = -JOINT_LOWER

HINGE_IN_M = np.array([0.66, 0.55])
HANDLE_PIVOT_IN_M = np.array([0.66, -0.19, 0.76])
HANDLE_LEVER = 0.10
HANDLE_TIP_REST_IN_M = np.array([0.66, -0.09, 0.76])
GRASP_RADIUS = 0.69
HANDLE_HEIGHT_ABOVE_FLOOR = 0.76 + 0.25


def _scale_inertias(model: pin.Model, mass_scale: float) -> pin.Model:
    if mass_scale != 1.0:
        for i in range(1, model.njoints):
            I = model.inertias[i]
            model.inertias[i] = pin.Inertia(I.mass * mass_scale, I.lever.copy(), I.inertia * mass_scale)
    return model


def load_arm_model(mass_scale: float = 1.0, urdf=ROBOT_URDF) -> pin.Model:
    """Fixed-base 5-DOF arm (joints ARM_JOINTS, frames ARM_BASE_FRAME and GRIPPER_FRAME)."""
    model = pin.buildModelFromUrdf(str(urdf))
    return _scale_inertias(model, mass_scale)


def load_mobile_model(mass_scale: float = 1.0, urdf=ROBOT_URDF) -> pin.Model:
    """Vehicle on a planar root joint (local-frame velocity) carrying the arm."""
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelPlanar())
    return _scale_inertias(model, mass_scale)


def load_door_model(urdf=DOOR_URDF) -> pin.Model:
    """Door leaf on its hinge plus the lever handle (joints DOOR_HINGE_JOINT, HANDLE_JOINT)."""
    return pin.buildModelFromUrdf(str(urdf))


def zyz_euler(R: np.ndarray) -> np.ndarray:
    """ZYZ Euler angles (alpha, beta, gamma) with R = Rz(alpha) Ry(beta) Rz(gamma), beta in [0, pi].

    At the singularity beta = 0 (or pi) alpha is set to 0 and gamma takes the whole rotation.
    """
    c = min(1.0, max(-1.0, R[2, 2]))
    s = math.hypot(R[0, 2], R[1, 2])
    beta = math.atan2(s, c)
    if s > 1e-12:
        alpha = math.atan2(R[1, 2], R[0, 2])
        gamma = math.atan2(R[2, 1], -R[2, 0])
    else:
        alpha = 0.0
        gamma = math.atan2(R[1, 0], R[0, 0]) if c > 0 else math.atan2(-R[1, 0], -R[0, 0])
    return np.array([alpha, beta, gamma])


def _frame_ids(model):
    return model.getFrameId(ARM_BASE_FRAME), model.getFrameId(GRIPPER_FRAME)


def gripper_position(model, data, q) -> np.ndarray:
    """Gripper (tool tip) position in {M} for the fixed-base arm model."""
    im, ig = _frame_ids(model)
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf[ig].translation - data.oMf[im].translation


def gripper_rotation(model, data, q) -> np.ndarray:
    im, ig = _frame_ids(model)
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf[im].rotation.T @ data.oMf[ig].rotation


def gripper_euler(model, data, q) -> np.ndarray:
    return zyz_euler(gripper_rotation(model, data, q))


def gripper_jacobian(model, data, q) -> np.ndarray:
    """(6, nv) Jacobian of the gripper, [linear; angular], axes of {M} (LOCAL_WORLD_ALIGNED)."""
    ig = model.getFrameId(GRIPPER_FRAME)
    return pin.computeFrameJacobian(model, data, np.asarray(q, dtype=float), ig, pin.LOCAL_WORLD_ALIGNED)


def inverse_kinematics(p, beta: float, gamma: float = 0.0, elbow: int = 1) -> np.ndarray:
    """Analytic IK: joint angles putting the tool tip at p (in {M}) with tool pitch beta.

    q1 turns the arm plane (offset d) through p, q2, q3 solve the planar two-link problem for the
    wrist point, q4 = beta - q2 - q3, q5 = gamma. Raises ValueError when p is out of reach.
    """
    px, py, pz = (float(v) for v in p)
    r2 = px * px + py * py - D_OFFSET * D_OFFSET
    if r2 < 0:
        raise ValueError("target inside the offset cylinder")
    r = math.sqrt(r2)
    q1 = math.atan2(py, px) + math.atan2(D_OFFSET, r)
    # wrist point in the arm plane, relative to the shoulder; link direction (sin s, cos s)
    wr = r - L4 * math.sin(beta)
    wz = pz - L1 - L4 * math.cos(beta)
    c3 = (wr * wr + wz * wz - L2 * L2 - L3 * L3) / (2 * L2 * L3)
    if abs(c3) > 1:
        raise ValueError("target out of reach")
    q3 = elbow * math.acos(c3)
    # angle of the wrist point measured from vertical (towards +r)
    phi = math.atan2(wr, wz)
    psi = math.atan2(L3 * math.sin(q3), L2 + L3 * math.cos(q3))
    q2 = phi - psi
    q4 = beta - q2 - q3
    return np.array([q1, q2, q3, q4, gamma])


class ArmModel:
    """A model/data pair of the fixed-base arm with the common dynamic quantities."""

    def __init__(self, mass_scale: float = 1.0, urdf=ROBOT_URDF):
        self.model = load_arm_model(mass_scale, urdf)
        self.data = self.model.createData()
        self.gripper_id = self.model.getFrameId(GRIPPER_FRAME)
        self.arm_base_id = self.model.getFrameId(ARM_BASE_FRAME)
        self._zero = np.zeros(self.model.nv)

    def mass_matrix(self, q) -> np.ndarray:
        M = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q, qd) -> np.ndarray:
        return pin.nonLinearEffects(self.model, self.data, np.asarray(q, float), np.asarray(qd, float)).copy()

    def gravity(self, q) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, float)).copy()

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        return pin.computeCoriolisMatrix(
            self.model, self.data, np.asarray(q, float), np.asarray(qd, float)
        ).copy()

    def position(self, q) -> np.ndarray:
        return gripper_position(self.model, self.data, q).copy()

    def positions(self, qs) -> np.ndarray:
        """``position`` of each row of qs, (n, 3) (one Pinocchio call per row, no other overhead)."""
        model, data, ig, im = self.model, self.data, self.gripper_id, self.arm_base_id
        qs = np.asarray(qs, dtype=float)
        out = np.empty((qs.shape[0], 3))
        fk, oMf = pin.framesForwardKinematics, data.oMf
        for i, q in enumerate(qs):
            fk(model, data, q)
            out[i] = oMf[ig].translation - oMf[im].translation
        return out

    def rotation(self, q) -> np.ndarray:
        return gripper_rotation(self.model, self.data, q).copy()

    def euler(self, q) -> np.ndarray:
        return gripper_euler(self.model, self.data, q)

    def jacobian(self, q) -> np.ndarray:
        return gripper_jacobian(self.model, self.data, q).copy()

    def position_jacobian(self, q) -> np.ndarray:
        return self.jacobian(q)[:3]

    def jacobian_dot_times_v(self, q, qd) -> np.ndarray:
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        pin.forwardKinematics(self.model, self.data, q, qd, self._zero)
        pin.updateFramePlacements(self.model, self.data)
        a = pin.getFrameClassicalAcceleration(self.model, self.data, self.gripper_id, pin.LOCAL_WORLD_ALIGNED)
        return np.concatenate([a.linear, a.angular])
