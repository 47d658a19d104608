"""The controllers' nominal model: the mobile manipulator from the same URDF, with a model error.

``NominalModel(model_error=0.1)`` loads ``robot.load_mobile_model(mass_scale = 1 - model_error)``:
every link's mass and rotational inertia (vehicle included) is off by ``model_error`` (default:
the controller believes the robot 10 % lighter than it is; a negative value overestimates).

Coordinates (the paper's zeta after the non-holonomic reduction q_b' = N(q_b) eta'):
``zeta' = [v, omega, qd1..qd5]`` -- forward speed and yaw rate of the vehicle, then the arm joint
rates. Pinocchio's planar root joint has local-frame velocities ``(v_x, v_y, omega)``; no lateral
slip means ``v_y = 0``, so N is the constant selection of velocity columns ``ZETA_V`` and the
reduced matrices are plain sub-blocks: M1 = N^T M N, C1 = N^T C N, G1 = N^T G (N' = 0 in these
coordinates).

``update(...)`` makes one Pinocchio call per quantity (crba, Coriolis matrix, gravity, gripper
placement and Jacobian) into preallocated arrays; nothing is rebuilt per step. ``compute()`` does
the same from ``qp`` / ``vp`` filled by the caller (the controllers gather them with their other
inputs), and skips the gripper terms when no constraint needs them. The Coriolis matrix is kept
transposed (``Ct``; ``C`` is its transposed view): the controllers multiply stacked row vectors by it.

Door geometry for the holonomic constraints (``DoorGeometry``): the gripper point welded to the
handle can move only as the handle (rotation about its spindle, along the door normal) and the
door (rotation about the vertical hinge) let it. The constraint normals are

* ``lever``: in the door plane, perpendicular to the handle's arc, pointing from the gripper
  towards the spindle (a rigid direction whenever the gripper holds the handle);
* ``door``: the door normal, pointing away from the robot (the closing direction) -- a
  constraint while the latch holds, or while the controller pushes the door onto its stop.

Reduced dynamics helpers (the paper's eq. 5): ``null_space_basis(J)`` gives an orthonormal L with
J L = 0, ``reduced_dynamics(M, C, G, L)`` returns M_L = L^T M L, C_L = L^T C L, G_L = L^T G, and
``weighted_inverse(M, J)`` returns Z = (J M^-1 J^T)^-1 J M^-1.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from . import robot as R

ZETA_V = np.array([0, 2, 3, 4, 5, 6, 7])  # Pinocchio velocity indices of zeta' (drop v_lateral)
NZ = 7


def _flat_indices(rows, cols, shape) -> np.ndarray:
    """Positions of the elements (rows[i, j], cols[i, j]) in the C-order flattening of an array of
    ``shape``: ``a.take(flat, out=...)`` picks a sub-block in one call (a view, no copy, for the
    C-contiguous arrays Pinocchio returns; right for any layout)."""
    return np.ravel_multi_index((rows, cols), shape)


class NominalModel:
    """Nominal mobile-manipulator dynamics in the reduced coordinates zeta (see module docstring)."""

    def __init__(
        self,
        model_error: float = 0.1,
        urdf=R.ROBOT_URDF,
        mass_spread: float = 0.0,
        com_spread: float = 0.0,
        inertia_spread: float = 0.0,
        seed: int = 0,
    ):
        self.model_error = float(model_error)
        self.mass_scale = 1.0 - self.model_error
        if not self.mass_scale > 0:
            raise ValueError(f"model_error must be < 1, got {model_error}")
        self.model = R.load_mobile_model(self.mass_scale, urdf)
        self.body_errors = None
        if mass_spread or com_spread or inertia_spread:
            # per-body errors on top of the uniform scale: mass x (1 + u_m), centre of mass + u_c
            # (m, each axis), rotational inertia about the centre of mass x (1 + u_I)
            rng = np.random.default_rng(int(seed))
            errs = []
            for i in range(1, self.model.njoints):
                I = self.model.inertias[i]
                um = rng.uniform(-mass_spread, mass_spread)
                uc = rng.uniform(-com_spread, com_spread, 3)
                ui = rng.uniform(-inertia_spread, inertia_spread)
                if not (1 + um > 0 and 1 + ui > 0):
                    raise ValueError("mass and inertia spreads must stay below 1")
                Ic = I.inertia * (1 + ui) * (1 + um)  # rotational inertia scales with the mass too
                self.model.inertias[i] = pin.Inertia(I.mass * (1 + um), I.lever + uc, Ic)
                errs.append((um, *uc, ui))
            self.body_errors = np.array(errs)
        self.data = self.model.createData()
        self.f_grip = self.model.getFrameId(R.GRIPPER_FRAME)
        self.f_M = self.model.getFrameId(R.ARM_BASE_FRAME)
        self.qp = np.zeros(self.model.nq)
        self.vp = np.zeros(self.model.nv)
        # flat positions of the zeta sub-blocks in Pinocchio's (nv x nv) and (6 x nv) arrays: M from
        # crba's upper triangle (mirrored), C transposed, and the position rows of J
        nv = self.model.nv
        rows, cols = np.meshgrid(ZETA_V, ZETA_V, indexing="ij")
        self._iM = _flat_indices(np.minimum(rows, cols), np.maximum(rows, cols), (nv, nv))
        self._iCt = _flat_indices(cols, rows, (nv, nv))
        jr, jc = np.meshgrid(np.arange(3), ZETA_V, indexing="ij")
        self._iJ = _flat_indices(jr, jc, (6, nv))
        self.M = np.zeros((NZ, NZ))
        self.Ct = np.zeros((NZ, NZ))
        self.G = np.zeros(NZ)
        self.Jp = np.zeros((3, NZ))
        self.p = np.zeros(3)

    @property
    def C(self) -> np.ndarray:
        """The reduced Coriolis matrix (a view of ``Ct``)."""
        return self.Ct.T

    def load(self, base_pose, q, base_vel, qd):
        qp, vp = self.qp, self.vp
        qp[0], qp[1] = base_pose[0], base_pose[1]
        qp[2], qp[3] = math.cos(base_pose[2]), math.sin(base_pose[2])
        qp[4:9] = q
        vp[0], vp[1], vp[2] = base_vel[0], 0.0, base_vel[1]
        vp[3:8] = qd

    def update(self, base_pose, q, base_vel, qd):
        """M, C, G (reduced, 7 coordinates), gripper position and position Jacobian (world axes)."""
        self.load(base_pose, q, base_vel, qd)
        return self.compute()

    def compute(self, gripper: bool = True):
        """``update`` from ``qp`` and ``vp`` as they are; the gripper position and Jacobian only
        when ``gripper`` (the constraints need them)."""
        model, data, qp = self.model, self.data, self.qp
        pin.crba(model, data, qp).take(self._iM, out=self.M, mode="clip")  # upper triangle, mirrored
        pin.computeCoriolisMatrix(model, data, qp, self.vp).take(self._iCt, out=self.Ct, mode="clip")
        pin.computeGeneralizedGravity(model, data, qp).take(ZETA_V, out=self.G, mode="clip")
        if gripper:
            # computeCoriolisMatrix has filled the joint placements and Jacobians (data.oMi, data.J)
            # copied: ``translation`` views the memory of the temporary SE3 (no base to keep it alive)
            self.p[:] = pin.updateFramePlacement(model, data, self.f_grip).translation
            J = pin.getFrameJacobian(model, data, self.f_grip, pin.LOCAL_WORLD_ALIGNED)
            J.take(self._iJ, out=self.Jp, mode="clip")
        return self

    def gripper_in_M(self) -> np.ndarray:
        """Gripper position in {M} (after ``update``)."""
        oMM = pin.updateFramePlacement(self.model, self.data, self.f_M)
        return oMM.actInv(self.p)


class DoorGeometry:
    """Where the door and its handle are (world frame of the plant: base origin at the start)."""

    def __init__(self, hinge_xy=None, spindle_height=None, handle_distance=None, base_pose0=(0.0, 0.0, 0.0)):
        # {M} at the initial base pose; the door constants of robot.py are given in that frame
        x0, y0, h0 = (float(v) for v in base_pose0)
        c, s = math.cos(h0), math.sin(h0)
        off = R.ARM_BASE_IN_BASE
        Mo = np.array([x0 + c * off[0] - s * off[1], y0 + s * off[0] + c * off[1], off[2]])
        hx, hy = R.HINGE_IN_M
        self.hinge = (
            np.array(hinge_xy, float)
            if hinge_xy is not None
            else Mo[:2] + np.array([c * hx - s * hy, s * hx + c * hy])
        )
        self.z_spindle = float(
            spindle_height if spindle_height is not None else Mo[2] + R.HANDLE_PIVOT_IN_M[2]
        )
        self.handle_distance = float(
            handle_distance if handle_distance is not None else R.HINGE_IN_M[1] - R.HANDLE_PIVOT_IN_M[1]
        )
        self.yaw0 = h0  # door normal along the initial heading

    def door_normal(self, phi: float) -> np.ndarray:
        """Door normal (closing direction, away from the robot) at door angle phi."""
        a = self.yaw0 - phi
        return np.array([math.cos(a), math.sin(a), 0.0])

    def spindle(self, phi: float) -> np.ndarray:
        """Handle spindle point at door angle phi (hinge -> handle is the normal turned by -90 deg)."""
        n = self.door_normal(phi)
        u = np.array([n[1], -n[0], 0.0])
        return np.array(
            [
                self.hinge[0] + self.handle_distance * u[0],
                self.hinge[1] + self.handle_distance * u[1],
                self.z_spindle,
            ]
        )

    def normal_rows(self, p0: float, p1: float, p2: float, phi: float) -> tuple[float, ...]:
        """The rows [lever, door] of ``normals`` as six floats (scalar arithmetic: the same as
        ``door_normal`` / ``spindle``, without small arrays)."""
        a = self.yaw0 - phi
        n0, n1 = math.cos(a), math.sin(a)  # door normal (n0, n1, 0)
        hd = self.handle_distance
        h0, h1 = self.hinge.tolist()
        r0 = h0 + hd * n1 - p0  # spindle - p, spindle = hinge + hd (n1, -n0)
        r1 = h1 - hd * n0 - p1
        r2 = self.z_spindle - p2
        rn = r0 * n0 + r1 * n1
        r0 -= rn * n0
        r1 -= rn * n1
        nr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if nr > 1e-9:
            return (r0 / nr, r1 / nr, r2 / nr, n0, n1, 0.0)
        return (0.0, 0.0, 1.0, n0, n1, 0.0)

    def normals(self, p: np.ndarray, phi: float, out: np.ndarray) -> np.ndarray:
        """Rows [lever, door] of the constraint normals for a gripper at p (world), door angle phi."""
        p0, p1, p2 = np.asarray(p, float).tolist()
        rows = self.normal_rows(p0, p1, p2, phi)
        out[0], out[1] = rows[:3], rows[3:]
        return out

    def force_world_xyz(self, c0: float, c1: float, c2: float, p0: float, p1: float) -> tuple[float, ...]:
        """``force_world`` for floats: the force (c0, c1, c2) of a gripper at (p0, p1, -)."""
        h0, h1 = self.hinge.tolist()
        d0, d1 = p0 - h0, p1 - h1
        nd = math.hypot(d0, d1)
        e0, e1 = d0 / nd, d1 / nd  # radial er; tangential et = (e1, -e0)
        return (c0 * e0 + c1 * e1, c0 * e1 - c1 * e0, c2)

    def force_world(self, cf, p: np.ndarray) -> np.ndarray:
        """The plant's contact force (radial, tangential, vertical in the door frame) in world axes."""
        p0, p1 = np.asarray(p, float).tolist()[:2]
        c0, c1, c2 = np.asarray(cf, float).tolist()
        return np.array(self.force_world_xyz(c0, c1, c2, p0, p1))


# --- reduced dynamics (paper eqs 5-8), used by tests and documentation -------------------------
def null_space_basis(J: np.ndarray) -> np.ndarray:
    """Orthonormal L (n x (n - rank J)) with J L = 0 (identity when J has no rows)."""
    n = J.shape[1]
    if J.shape[0] == 0:
        return np.eye(n)
    _, sv, Vt = np.linalg.svd(J)
    rank = int(np.sum(sv > 1e-10 * max(1.0, sv[0])))
    return Vt[rank:].T.copy()


def weighted_inverse(M: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Z = (J M^-1 J^T)^-1 J M^-1 (the paper's weighted inverse of J)."""
    MiJT = np.linalg.solve(M, J.T)
    return np.linalg.solve(J @ MiJT, MiJT.T)


def reduced_dynamics(M, C, G, L):
    """M_L = L^T M L, C_L = L^T C L, G_L = L^T G for a constant (frozen) L."""
    return L.T @ M @ L, L.T @ C @ L, L.T @ G
