"""Reference planner of the door-opening study: task-space path, joint-space references, grasp and force.

The gripper path (in the arm base frame {M}) has the paper's three segments (section 4.1):

a) approach, a line  ``p0 -> p1`` (paper: x = 0.5 -> 0.66, y = -0.09, z = 0.76);
b) rotate the handle, an arc about the handle spindle (an axis along the door normal through
   (y, z) = (-0.19, 0.76)) with the 0.1 m lever, theta_h from 0 to ``handle_angle_target``
   (paper: -60 deg, ending at (0.66, -0.14, 0.6734));
c) pull the door, an arc about the vertical hinge axis at (0.66, +0.55) of radius 0.69 m at
   z = 0.6734 (paper's angle -90 -> -135 deg: the door opens ``door_angle_target`` = 45 deg
   towards the robot). The paper prints the hinge at y = -0.55; that is a misprint (NOTES.md).

Time laws and blends
--------------------
Each segment is travelled with a Hermite cubic time law ``s = 3 tau^2 - 2 tau^3`` (rest to rest),
so successive segments (and the holds between them) join with continuous position and velocity:
the Hermite cubic with zero end tangents *is* the blend. The approach therefore does not run at
the paper's constant 0.04 m/s (which would start with a velocity step at t = 0 and hit the handle
at 0.04 m/s, where the grasp must close at rest); its mean speed is the paper's. Durations of b)
and c) are not given by the paper; they are parameters (see ``schedule`` in the scenario files).

Orientation law
---------------
beta = pi/2 (tool horizontal, pointing into the door). ``gamma_law = "handle"`` (default): the tool
axis is parallel to the handle spindle, so a wrist roll equal to the handle angle keeps the
gripper aligned with the lever: gamma = pi/2 + theta_h(t) (90 -> 30 deg, in step with the handle,
held during the pull). ``gamma_law = "paper"`` gives the printed gamma = pi/2 - pi satlin(0.5 t - 4.5)/2
(a 90 deg roll between 9 and 11 s whatever the handle does). alpha = q1 follows from the position.

Joint-space references
----------------------
q_d from the closed-form inverse kinematics of ``robot.inverse_kinematics`` (exact; the elbow
branch is chosen so that every joint stays inside its limits along the whole path, checked at
set-up); if the closed form fails (target out of reach) a damped-least-squares iteration with the
joints clamped to their limits takes over. qd_d and qdd_d solve the 5x5 task Jacobian
(position rows, beta = q2 + q3 + q4, gamma = q5) by damped least squares:
qd = J^T (J J^T + mu^2 I)^-1 v,  qdd = J^T (J J^T + mu^2 I)^-1 (a - Jdot qd).

Grasp and force references
--------------------------
``grasp`` turns true at ``grasp_time`` (the end of the approach) and stays true. The force
reference ``lambda_d`` (N, along the controller's constraint normals [lever, door normal]) ramps
from 0 to ``lambda_ad`` over ``force_ramp`` seconds after the grasp. During the pull only the
lever normal is a constraint (the door swings freely), so ``lambda_d[2]`` is 0 there.
``force_d`` is the expected magnitude of the whole contact force: the handle spring's reaction at
the planned handle angle (k |theta_h| / lever, along the handle's arc, carried by position control
as a payload) combined with the normal references.

Base: still (``base_excursion = 0``), or one backward-and-forward excursion of the vehicle along
its heading between ``base_excursion_time[0]`` and ``[1]`` (two Hermite cubics), ending before the
grasp so that the handle is where the arm's references expect it.
"""

from __future__ import annotations

import math

import numpy as np

from ..block import Block, Output, Parameter
from . import robot as R

PHASE_APPROACH, PHASE_ROTATE, PHASE_CLENCH, PHASE_PULL = 0, 1, 2, 3
PHASE_NAMES = ("approach", "rotate", "clench", "pull")

HANDLE_SPRING_DEFAULT = 16.5 * R.HANDLE_LEVER / math.radians(60.0)  # the plant's default


def hermite(t: float, t0: float, t1: float) -> tuple[float, float, float]:
    """Rest-to-rest Hermite cubic s(t) from 0 at t0 to 1 at t1: (s, s', s'')."""
    if t <= t0:
        return 0.0, 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0, 0.0
    T = t1 - t0
    u = (t - t0) / T
    return 3 * u * u - 2 * u**3, (6 * u - 6 * u * u) / T, (6 - 12 * u) / (T * T)


def satlin(u: float) -> float:
    return min(max(u, 0.0), 1.0)


def hermite_v(t: np.ndarray, t0: float, t1: float):
    """``hermite`` on an array of times: (s, s', s'') arrays."""
    T = t1 - t0
    inside = (t > t0) & (t < t1)
    u = np.clip((t - t0) / T, 0.0, 1.0) if T > 0 else (t >= t1).astype(float)
    s = np.where(t >= t1, 1.0, np.where(t <= t0, 0.0, 3 * u * u - 2 * u**3))
    Ts = T if T > 0 else 1.0
    sd = np.where(inside, (6 * u - 6 * u * u) / Ts, 0.0)
    sdd = np.where(inside, (6 - 12 * u) / (Ts * Ts), 0.0)
    return s, sd, sdd


class DoorPath:
    """The task-space reference as a pure function of time (no state), in {M}.

    ``at(t)`` returns position, velocity, acceleration (3,), beta, gamma and their rates,
    the planned handle and door angles, and the phase index.
    """

    def __init__(
        self,
        approach_start=(0.5, -0.09, 0.76),
        approach_end=tuple(R.HANDLE_TIP_REST_IN_M),
        t_approach=(0.0, 4.0),
        grasp_time=None,
        t_rotate=(5.0, 11.0),
        t_clench=None,
        t_pull=(12.0, 22.0),
        handle_angle_target=math.radians(-60.0),
        door_angle_target=math.radians(45.0),
        beta=math.pi / 2,
        gamma0=math.pi / 2,
        gamma_law="handle",
        hinge=tuple(R.HINGE_IN_M),
        spindle=tuple(R.HANDLE_PIVOT_IN_M),
        lever=R.HANDLE_LEVER,
    ):
        self.p0 = np.asarray(approach_start, float)
        self.p1 = np.asarray(approach_end, float)
        self.ta = tuple(float(v) for v in t_approach)
        self.tg = float(self.ta[1] if grasp_time is None else grasp_time)
        self.tr = tuple(float(v) for v in t_rotate)
        self.tp = tuple(float(v) for v in t_pull)
        self.tc = float(self.tr[1] if t_clench is None else t_clench)
        if not (
            self.ta[0]
            <= self.ta[1]
            <= self.tg
            <= self.tr[0]
            <= self.tr[1]
            <= self.tc
            <= self.tp[0]
            <= self.tp[1]
        ):
            raise ValueError(
                "schedule must satisfy approach <= grasp <= rotate <= clench <= pull "
                f"(got approach {self.ta}, grasp {self.tg}, rotate {self.tr}, "
                f"clench {self.tc}, pull {self.tp})"
            )
        self.th_end = float(handle_angle_target)
        self.phi_end = float(door_angle_target)
        self.beta = float(beta)
        self.gamma0 = float(gamma0)
        if gamma_law not in ("handle", "paper"):
            raise ValueError(f"gamma_law must be 'handle' or 'paper', not {gamma_law!r}")
        self.gamma_law = gamma_law
        self.hinge = np.asarray(hinge, float)
        self.spindle = np.asarray(spindle, float)
        self.lever = float(lever)
        # the handle tip in the door-fixed frame, expressed by its horizontal polar angle about the
        # hinge and its radius when the handle is held at the target angle (paper: R = 0.69)
        tip = self._handle_tip(self.th_end)
        d = tip[:2] - self.hinge
        self.pull_radius = float(np.hypot(*d))
        self.pull_angle0 = float(math.atan2(d[1], d[0]))  # -90 deg for the paper's door
        self.pull_z = float(tip[2])

    # geometry --------------------------------------------------------------------------
    def _handle_tip(self, th):
        """Handle tip in {M} with the door closed (lever points from the spindle towards +y)."""
        return self.spindle + self.lever * np.array([0.0, math.cos(th), math.sin(th)])

    def phase(self, t: float) -> int:
        if t < self.tg:
            return PHASE_APPROACH
        if t < self.tc:
            return PHASE_ROTATE
        if t < self.tp[0]:
            return PHASE_CLENCH
        return PHASE_PULL

    def handle_angle(self, t: float):
        s, sd, sdd = hermite(t, *self.tr)
        return self.th_end * s, self.th_end * sd, self.th_end * sdd

    def door_angle(self, t: float):
        s, sd, sdd = hermite(t, *self.tp)
        return self.phi_end * s, self.phi_end * sd, self.phi_end * sdd

    def at(self, t: float) -> dict:
        th, thd, thdd = self.handle_angle(t)
        phi, phid, phidd = self.door_angle(t)
        if t < self.tr[0]:  # a) approach line (and hold)
            s, sd, sdd = hermite(t, *self.ta)
            dp = self.p1 - self.p0
            p, v, a = self.p0 + s * dp, sd * dp, sdd * dp
        elif t < self.tp[0]:  # b) handle arc (and hold)
            c, sn = math.cos(th), math.sin(th)
            L = self.lever
            p = self.spindle + L * np.array([0.0, c, sn])
            v = L * thd * np.array([0.0, -sn, c])
            a = L * thdd * np.array([0.0, -sn, c]) - L * thd * thd * np.array([0.0, c, sn])
        else:  # c) door arc (and hold)
            ang = self.pull_angle0 - phi  # opening turns the grasp point clockwise (seen from +z)
            angd, angdd = -phid, -phidd
            Rr = self.pull_radius
            c, sn = math.cos(ang), math.sin(ang)
            p = np.array([self.hinge[0] + Rr * c, self.hinge[1] + Rr * sn, self.pull_z])
            v = Rr * angd * np.array([-sn, c, 0.0])
            a = Rr * angdd * np.array([-sn, c, 0.0]) - Rr * angd * angd * np.array([c, sn, 0.0])
        if self.gamma_law == "handle":
            gamma, gammad, gammadd = self.gamma0 + th, thd, thdd
        else:
            u = 0.5 * t - 4.5
            gamma = math.pi / 2 - math.pi * satlin(u) / 2
            gammad = -math.pi / 4 if 0.0 < u < 1.0 else 0.0
            gammadd = 0.0
        return {
            "p": p,
            "v": v,
            "a": a,
            "beta": self.beta,
            "gamma": gamma,
            "gammad": gammad,
            "gammadd": gammadd,
            "handle": th,
            "door": phi,
            "phase": self.phase(t),
        }

    def at_batch(self, t: np.ndarray) -> dict:
        """``at`` for an array of times (the same formulas, vectorised): arrays (n,) or (n, 3)."""
        t = np.asarray(t, float)
        n = t.size
        s, sd, sdd = hermite_v(t, *self.tr)
        th, thd, thdd = self.th_end * s, self.th_end * sd, self.th_end * sdd
        s, sd, sdd = hermite_v(t, *self.tp)
        phi, phid, phidd = self.phi_end * s, self.phi_end * sd, self.phi_end * sdd
        p = np.empty((n, 3))
        v = np.empty((n, 3))
        a = np.empty((n, 3))
        seg_a = t < self.tr[0]
        seg_c = t >= self.tp[0]
        seg_b = ~seg_a & ~seg_c
        if seg_a.any():
            s, sd, sdd = hermite_v(t[seg_a], *self.ta)
            dp = self.p1 - self.p0
            p[seg_a] = self.p0 + s[:, None] * dp
            v[seg_a] = sd[:, None] * dp
            a[seg_a] = sdd[:, None] * dp
        if seg_b.any():
            tb, tbd, tbdd = th[seg_b], thd[seg_b], thdd[seg_b]
            c, sn = np.cos(tb), np.sin(tb)
            L = self.lever
            z = np.zeros_like(tb)
            p[seg_b] = self.spindle + L * np.stack([z, c, sn], 1)
            v[seg_b] = (L * tbd)[:, None] * np.stack([z, -sn, c], 1)
            a[seg_b] = (L * tbdd)[:, None] * np.stack([z, -sn, c], 1) - (L * tbd * tbd)[:, None] * np.stack(
                [z, c, sn], 1
            )
        if seg_c.any():
            ang = self.pull_angle0 - phi[seg_c]
            angd, angdd = -phid[seg_c], -phidd[seg_c]
            Rr = self.pull_radius
            c, sn = np.cos(ang), np.sin(ang)
            z = np.zeros_like(ang)
            p[seg_c] = np.stack(
                [self.hinge[0] + Rr * c, self.hinge[1] + Rr * sn, np.full_like(ang, self.pull_z)], 1
            )
            v[seg_c] = (Rr * angd)[:, None] * np.stack([-sn, c, z], 1)
            a[seg_c] = (Rr * angdd)[:, None] * np.stack([-sn, c, z], 1) - (Rr * angd * angd)[
                :, None
            ] * np.stack([c, sn, z], 1)
        if self.gamma_law == "handle":
            gamma, gammad, gammadd = self.gamma0 + th, thd, thdd
        else:
            u = 0.5 * t - 4.5
            gamma = math.pi / 2 - math.pi * np.clip(u, 0.0, 1.0) / 2
            gammad = np.where((u > 0.0) & (u < 1.0), -math.pi / 4, 0.0)
            gammadd = np.zeros(n)
        phase = np.where(
            t < self.tg,
            PHASE_APPROACH,
            np.where(t < self.tc, PHASE_ROTATE, np.where(t < self.tp[0], PHASE_CLENCH, PHASE_PULL)),
        )
        return {
            "p": p,
            "v": v,
            "a": a,
            "beta": np.full(n, self.beta),
            "gamma": gamma,
            "gammad": gammad,
            "gammadd": gammadd,
            "handle": th,
            "door": phi,
            "phase": phase,
        }


class ArmIK:
    """Inverse kinematics of the 5-DOF arm for the task (p, beta, gamma) with joint limits.

    Positions: closed form (``robot.inverse_kinematics``) on the configured elbow branch, falling
    back to damped least squares with clamping when the closed form fails or leaves the limits.
    Rates: damped least squares on the 5x5 task Jacobian.
    """

    def __init__(self, elbow: int = 1, damping: float = 1e-4):
        import pinocchio as pin

        self._pin = pin
        self.arm = R.ArmModel()
        self.elbow = int(elbow)
        self.mu2 = float(damping) ** 2
        self.lower = R.JOINT_LOWER.copy()
        self.upper = R.JOINT_UPPER.copy()
        self._J = np.zeros((5, 5))
        self._J[3, 1:4] = 1.0  # beta = q2 + q3 + q4
        self._J[4, 4] = 1.0  # gamma = q5
        self._eye = np.eye(5)

    def within_limits(self, q, margin=0.0) -> bool:
        return bool(np.all(q >= self.lower + margin) and np.all(q <= self.upper - margin))

    def position(self, p, beta, gamma, q_guess=None) -> np.ndarray:
        for elbow in (self.elbow, -self.elbow):
            try:
                q = R.inverse_kinematics(p, beta, gamma, elbow)
            except ValueError:
                continue
            if self.within_limits(q):
                return q
        return self.dls_position(p, beta, gamma, q_guess)

    def task_jacobian(self, q) -> np.ndarray:
        self._J[:3] = self.arm.position_jacobian(q)
        return self._J

    def _dls(self, J, v):
        return J.T @ np.linalg.solve(J @ J.T + self.mu2 * self._eye, v)

    def dls_position(self, p, beta, gamma, q_guess=None, iters=200, tol=1e-9) -> np.ndarray:
        """Damped least-squares IK with the joints clamped to their limits (the fallback)."""
        q = np.zeros(5) if q_guess is None else np.array(q_guess, float)
        target = np.array([*p, beta, gamma], float)
        for _ in range(iters):
            x = np.array([*self.arm.position(q), q[1] + q[2] + q[3], q[4]])
            err = target - x
            if float(err @ err) < tol * tol:
                break
            J = self.task_jacobian(q)
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * self._eye, err)
            q = np.clip(q + dq, self.lower, self.upper)
        return q

    def rates(self, q, v_task, a_task) -> tuple[np.ndarray, np.ndarray]:
        """Joint velocity and acceleration for task velocity/acceleration [p', beta', gamma']."""
        J = self.task_jacobian(q)
        qd = self._dls(J, v_task)
        jdv = np.zeros(5)
        jdv[:3] = self.arm.jacobian_dot_times_v(q, qd)[:3]
        qdd = self._dls(J, a_task - jdv)
        return qd, qdd

    # ---- vectorised closed forms (the planner's table; same results to round-off) ----
    def position_batch(self, p, beta, gamma):
        """Closed-form IK for n targets on the configured elbow branch: (q (n, 5), ok (n,) bool);
        ``ok`` is False where the closed form fails or leaves the limits (use ``position``)."""
        p = np.asarray(p, float)
        px, py, pz = p[:, 0], p[:, 1], p[:, 2]
        d = R.D_OFFSET
        r2 = px * px + py * py - d * d
        ok = r2 >= 0
        r = np.sqrt(np.where(ok, r2, 0.0))
        q1 = np.arctan2(py, px) + np.arctan2(d, r)
        wr = r - R.L4 * np.sin(beta)
        wz = pz - R.L1 - R.L4 * np.cos(beta)
        c3 = (wr * wr + wz * wz - R.L2 * R.L2 - R.L3 * R.L3) / (2 * R.L2 * R.L3)
        ok &= np.abs(c3) <= 1
        q3 = self.elbow * np.arccos(np.clip(c3, -1.0, 1.0))
        phi = np.arctan2(wr, wz)
        psi = np.arctan2(R.L3 * np.sin(q3), R.L2 + R.L3 * np.cos(q3))
        q2 = phi - psi
        q = np.stack([q1, q2, q3, beta - q2 - q3, np.asarray(gamma, float) + 0 * q1], 1)
        ok &= np.all((q >= self.lower) & (q <= self.upper), axis=1)
        return q, ok

    @staticmethod
    def _planar(q, qd=None):
        a = np.cumsum(q[:, 1:4], axis=1)  # a2, a23, a234
        L = np.array([R.L2, R.L3, R.L4])
        ca, sa = np.cos(a) * L, np.sin(a) * L  # L_i cos a_i, L_i sin a_i
        return a, ca, sa

    def task_jacobian_batch(self, q):
        """(n, 5, 5) task Jacobians [position in {M}; beta; gamma] from the closed-form kinematics."""
        n = q.shape[0]
        _, ca, sa = self._planar(q)
        r = sa.sum(1)
        c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
        d = R.D_OFFSET
        J = np.zeros((n, 5, 5))
        J[:, 0, 0] = -(r * s1 - d * c1)
        J[:, 1, 0] = r * c1 + d * s1
        dr = np.cumsum(ca[:, ::-1], axis=1)[:, ::-1]  # d r / d q_j = sum_{i >= j} L_i cos a_i
        dz = -np.cumsum(sa[:, ::-1], axis=1)[:, ::-1]
        J[:, 0, 1:4] = c1[:, None] * dr
        J[:, 1, 1:4] = s1[:, None] * dr
        J[:, 2, 1:4] = dz
        J[:, 3, 1:4] = 1.0
        J[:, 4, 4] = 1.0
        return J

    def jdot_qd_batch(self, q, qd):
        """(n, 5) task Jdot qd (position rows: the tip's classical acceleration at qdd = 0)."""
        _, ca, sa = self._planar(q)
        ad = np.cumsum(qd[:, 1:4], axis=1)
        r = sa.sum(1)
        rd = (ca * ad).sum(1)
        zd_ = -(sa * ad).sum(1)
        rdd = -(sa * ad * ad).sum(1)
        zdd = -(ca * ad * ad).sum(1)
        c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
        w = qd[:, 0]
        d = R.D_OFFSET
        out = np.zeros((q.shape[0], 5))
        out[:, 0] = rdd * c1 - 2 * rd * s1 * w - r * c1 * w * w - d * s1 * w * w
        out[:, 1] = rdd * s1 + 2 * rd * c1 * w - r * s1 * w * w + d * c1 * w * w
        out[:, 2] = zdd
        del zd_
        return out

    def rates_batch(self, q, v_task, a_task):
        """``rates`` for n samples (damped least squares on the closed-form Jacobians)."""
        J = self.task_jacobian_batch(q)
        Jt = np.swapaxes(J, 1, 2)
        A = J @ Jt + self.mu2 * self._eye
        qd = (Jt @ np.linalg.solve(A, v_task[:, :, None]))[:, :, 0]
        rhs = a_task - self.jdot_qd_batch(q, qd)
        qdd = (Jt @ np.linalg.solve(A, rhs[:, :, None]))[:, :, 0]
        return qd, qdd


class DoorPlanner(Block):
    """Planner block: task, joint, base, grasp and force references of the door-opening study.

    Outputs at the end of each step are the references at t + dt (and at t0 after ``setup``).
    """

    x_d = Output(size=3, unit="m", description="gripper position reference in {M}")
    xd_d = Output(size=3, unit="m/s", description="gripper velocity reference in {M}")
    xdd_d = Output(size=3, unit="m/s2", description="gripper acceleration reference in {M}")
    euler_d = Output(size=3, unit="rad", description="ZYZ Euler angle references (alpha, beta, gamma)")
    q_d = Output(size=5, unit="rad", description="joint position references")
    qd_d = Output(size=5, unit="rad/s", description="joint velocity references")
    qdd_d = Output(size=5, unit="rad/s2", description="joint acceleration references")
    base_d = Output(size=3, unit="m", description="base x, y, heading reference (world)")
    base_vel_d = Output(size=2, unit="m/s", description="base forward speed, yaw rate references")
    base_acc_d = Output(size=2, unit="m/s2", description="base forward, yaw accelerations (references)")
    grasp = Output(type="Boolean", start=False, description="close the gripper on the handle")
    force_d = Output(unit="N", description="expected contact force magnitude (spring reaction + normal refs)")
    lambda_d = Output(size=2, unit="N", description="force references along the normals [lever, door]")
    handle_angle_d = Output(unit="rad", description="planned handle angle")
    door_angle_d = Output(unit="rad", description="planned door angle")
    phase = Output(type="Integer", start=0, description="0 approach, 1 rotate, 2 clench, 3 pull")

    approach_start = Parameter([0.5, -0.09, 0.76], "m", "start of the approach line in {M}")
    approach_end = Parameter(list(R.HANDLE_TIP_REST_IN_M), "m", "end of the approach (the handle tip)")
    t_approach = Parameter([0.0, 4.0], "s", "approach motion start, end")
    grasp_time = Parameter(-1.0, "s", "grasp command time (< 0: end of the approach)")
    t_rotate = Parameter([5.0, 11.0], "s", "handle rotation start, end")
    t_clench = Parameter(-1.0, "s", "start of the clench phase (< 0: end of the rotation)")
    t_pull = Parameter([12.0, 22.0], "s", "door pull start, end")
    handle_angle_target = Parameter(math.radians(-60.0), "rad", "handle angle at the end of b)")
    door_angle_target = Parameter(math.radians(45.0), "rad", "door opening at the end of c)")
    beta = Parameter(math.pi / 2, "rad", "tool pitch (ZYZ beta)")
    gamma0 = Parameter(math.pi / 2, "rad", "wrist roll before the handle turns")
    gamma_law = Parameter("handle", "", "'handle' (gamma follows the handle) or 'paper' (satlin law)")
    elbow = Parameter(1, "", "elbow branch of the closed-form IK (+1 / -1)")
    lambda_ad = Parameter([0.5, 0.5], "N", "force references along [lever, door normal] (paper 0.5 N)")
    force_ramp = Parameter(0.5, "s", "ramp time of the force references after the grasp")
    handle_spring = Parameter(HANDLE_SPRING_DEFAULT, "N.m/rad", "handle spring (for force_d only)")
    base_excursion = Parameter(0.0, "m", "backward-and-forward base excursion (0: the base stays still)")
    base_excursion_time = Parameter([0.0, 4.0], "s", "start, end of the base excursion")
    base_pose0 = Parameter([0.0, 0.0, 0.0], "m", "base pose the references are built around (world)")
    base_backup = Parameter(0.0, "m", "distance the base backs up while the arm pulls the door (0: none)")
    base_backup_time = Parameter([-1.0, -1.0], "s", "start, end of the backing-up (< 0: the pull's t_pull)")
    precompute = Parameter(
        True,
        "",
        "serve the references from a vectorised table built ahead "
        "(False: compute each step; needed if an event changes a parameter)",
    )

    def _build(self):
        tg = None if float(self.grasp_time) < 0 else float(self.grasp_time)
        tc = None if float(self.t_clench) < 0 else float(self.t_clench)
        self.path = DoorPath(
            self.approach_start,
            self.approach_end,
            self.t_approach,
            tg,
            self.t_rotate,
            tc,
            self.t_pull,
            float(self.handle_angle_target),
            float(self.door_angle_target),
            float(self.beta),
            float(self.gamma0),
            str(self.gamma_law),
        )
        self.ik = ArmIK(int(self.elbow))
        self._q_prev = None
        self._lam = np.asarray(self.lambda_ad, float).reshape(2)
        self._v = np.zeros(5)
        self._a = np.zeros(5)

    def check_limits(self, t0: float, t1: float, dt: float = 0.01, margin: float = 0.0) -> np.ndarray:
        """Sample q_d over [t0, t1]; raise ValueError if a joint leaves its limits or the path
        leaves the workspace (the clamped IK misses the target). Returns the samples.

        The IK is vectorised (the scalar IK only where the closed form fails, in time order as it
        takes the previous sample as its guess); the miss is measured with Pinocchio's forward
        kinematics, independent of the closed form."""
        ts = np.arange(t0, t1 + 1e-9, dt)
        p, beta, gamma = self._task_batch(ts)
        qs, ok = self.ik.position_batch(p, beta, gamma)
        for i in np.flatnonzero(~ok):
            qs[i] = self.ik.position(p[i], beta[i], gamma[i], qs[i - 1] if i else None)
        lo, hi = self.ik.lower + margin, self.ik.upper - margin
        outside = np.flatnonzero(~np.all((qs >= lo) & (qs <= hi), axis=1))
        first = int(outside[0]) if outside.size else ts.size
        misses = np.linalg.norm(self.ik.arm.positions(qs[:first]) - p[:first], axis=1)
        far = np.flatnonzero(misses > 1e-6)
        if far.size:
            k = int(far[0])
            raise ValueError(
                f"planned gripper position {np.round(p[k], 4).tolist()} at t={ts[k]:.2f} s "
                f"is out of reach within the joint limits (misses by {misses[k] * 1e3:.1f} mm)"
            )
        if outside.size:
            raise ValueError(
                f"planned joint angles leave the limits at t={ts[first]:.2f} s: "
                f"{np.rad2deg(qs[first]).round(1).tolist()} deg"
            )
        return qs

    def _backup_window(self):
        tb = [float(v) for v in self.base_backup_time]
        return (tb[0], tb[1]) if tb[0] >= 0 and tb[1] >= 0 else self.path.tp

    def _backup(self, t):
        """Backing-up displacement of the base during the pull (s, s', s'' >= 0 backwards)."""
        B = float(self.base_backup)
        if B == 0.0:
            return 0.0, 0.0, 0.0
        s, sd, sdd = hermite(t, *self._backup_window())
        return B * s, B * sd, B * sdd

    def _shift_task(self, ref, t):
        """The gripper path is fixed in the world: while the base backs up by b, the references in
        {M} (which moves with the base) shift forwards by b."""
        b, bd, bdd = self._backup(t)
        if b or bd or bdd:
            ref["p"] = ref["p"] + np.array([b, 0.0, 0.0])
            ref["v"] = ref["v"] + np.array([bd, 0.0, 0.0])
            ref["a"] = ref["a"] + np.array([bdd, 0.0, 0.0])
        return ref

    def _shift_task_batch(self, ref, ts):
        """``_shift_task`` for the arrays of ``DoorPath.at_batch`` (in place)."""
        B = float(self.base_backup)
        if B != 0.0:
            b, bd, bdd = hermite_v(ts, *self._backup_window())
            ref["p"][:, 0] += B * b
            ref["v"][:, 0] += B * bd
            ref["a"][:, 0] += B * bdd
        return ref

    def _task_batch(self, ts):
        """Gripper position, beta and gamma references at the times ``ts`` (arrays)."""
        ref = self._shift_task_batch(self.path.at_batch(ts), ts)
        return ref["p"], ref["beta"], ref["gamma"]

    def base_reference(self, t: float):
        A = float(self.base_excursion)
        x0, y0, h0 = (float(v) for v in self.base_pose0)
        s = sd = sdd = 0.0
        if A != 0.0:
            tb0, tb1 = (float(v) for v in self.base_excursion_time)
            tm = 0.5 * (tb0 + tb1)
            if t < tm:
                s, sd, sdd = hermite(t, tb0, tm)
                s, sd, sdd = -A * s, -A * sd, -A * sdd  # backwards first
            else:
                s, sd, sdd = hermite(t, tm, tb1)
                s, sd, sdd = -A * (1 - s), A * sd, A * sdd
        b, bd, bdd = self._backup(t)
        s, sd, sdd = s - b, sd - bd, sdd - bdd
        c, sn = math.cos(h0), math.sin(h0)
        return (np.array([x0 + s * c, y0 + s * sn, h0]), np.array([sd, 0.0]), np.array([sdd, 0.0]))

    def references(self, t: float) -> dict:
        """Every reference at time t (also used by the tests)."""
        ref = self._shift_task(self.path.at(t), t)
        q = self.ik.position(ref["p"], ref["beta"], ref["gamma"], self._q_prev)
        v = self._v
        a = self._a
        v[:3], v[3], v[4] = ref["v"], 0.0, ref["gammad"]
        a[:3], a[3], a[4] = ref["a"], 0.0, ref["gammadd"]
        qd, qdd = self.ik.rates(q, v, a)
        self._q_prev = q
        ph = ref["phase"]
        lam = np.zeros(2)
        if ph >= PHASE_ROTATE:
            ramp = hermite(t, self.path.tg, self.path.tg + max(float(self.force_ramp), 1e-9))[0]
            lam[:] = ramp * self._lam
            if ph == PHASE_PULL:
                lam[1] = 0.0
        f_spring = float(self.handle_spring) * abs(ref["handle"]) / self.path.lever
        force = math.sqrt(f_spring**2 + float(lam @ lam)) if ph >= PHASE_ROTATE else 0.0
        bp, bv, ba = self.base_reference(t)
        return {
            "x_d": ref["p"],
            "xd_d": ref["v"],
            "xdd_d": ref["a"],
            "euler_d": np.array([q[0], ref["beta"], ref["gamma"]]),
            "q_d": q,
            "qd_d": qd,
            "qdd_d": qdd,
            "base_d": bp,
            "base_vel_d": bv,
            "base_acc_d": ba,
            "grasp": t >= self.path.tg - 1e-12,
            "force_d": force,
            "lambda_d": lam,
            "handle_angle_d": ref["handle"],
            "door_angle_d": ref["door"],
            "phase": ph,
        }

    def references_batch(self, ts) -> dict:
        """``references`` at an array of times, vectorised (closed-form IK and rates): arrays with
        the time along the first axis. Samples where the closed form fails or leaves the joint
        limits are computed by the scalar ``references`` (its damped-least-squares fallback)."""
        ts = np.asarray(ts, float)
        n = ts.size
        ref = self._shift_task_batch(self.path.at_batch(ts), ts)
        q, ok = self.ik.position_batch(ref["p"], ref["beta"], ref["gamma"])
        v = np.zeros((n, 5))
        a = np.zeros((n, 5))
        v[:, :3], v[:, 4] = ref["v"], ref["gammad"]
        a[:, :3], a[:, 4] = ref["a"], ref["gammadd"]
        qd, qdd = self.ik.rates_batch(q, v, a)
        ph = ref["phase"]
        lam = np.zeros((n, 2))
        act = ph >= PHASE_ROTATE
        ramp = hermite_v(ts, self.path.tg, self.path.tg + max(float(self.force_ramp), 1e-9))[0]
        lam[act] = ramp[act, None] * self._lam
        lam[ph == PHASE_PULL, 1] = 0.0
        f_spring = float(self.handle_spring) * np.abs(ref["handle"]) / self.path.lever
        force = np.where(act, np.sqrt(f_spring**2 + (lam * lam).sum(1)), 0.0)
        bp, bv, ba = self.base_reference_batch(ts)
        out = {
            "x_d": ref["p"],
            "xd_d": ref["v"],
            "xdd_d": ref["a"],
            "euler_d": np.stack([q[:, 0], ref["beta"], ref["gamma"]], 1),
            "q_d": q,
            "qd_d": qd,
            "qdd_d": qdd,
            "base_d": bp,
            "base_vel_d": bv,
            "base_acc_d": ba,
            "grasp": ts >= self.path.tg - 1e-12,
            "force_d": force,
            "lambda_d": lam,
            "handle_angle_d": ref["handle"],
            "door_angle_d": ref["door"],
            "phase": ph,
        }
        for i in np.flatnonzero(~ok):
            r = self.references(float(ts[i]))
            for k, val in r.items():
                out[k][i] = val
        return out

    def base_reference_batch(self, ts):
        A = float(self.base_excursion)
        x0, y0, h0 = (float(v) for v in self.base_pose0)
        n = ts.size
        s = np.zeros(n)
        sd = np.zeros(n)
        sdd = np.zeros(n)
        if A != 0.0:
            tb0, tb1 = (float(v) for v in self.base_excursion_time)
            tm = 0.5 * (tb0 + tb1)
            first = ts < tm
            s1, sd1, sdd1 = hermite_v(ts, tb0, tm)
            s2, sd2, sdd2 = hermite_v(ts, tm, tb1)
            s = np.where(first, -A * s1, -A * (1 - s2))
            sd = np.where(first, -A * sd1, A * sd2)
            sdd = np.where(first, -A * sdd1, A * sdd2)
        B = float(self.base_backup)
        if B != 0.0:
            b, bd, bdd = hermite_v(ts, *self._backup_window())
            s, sd, sdd = s - B * b, sd - B * bd, sdd - B * bdd
        c, sn = math.cos(h0), math.sin(h0)
        z = np.zeros(n)
        return (
            np.stack([x0 + s * c, y0 + s * sn, np.full(n, h0)], 1),
            np.stack([sd, z], 1),
            np.stack([sdd, z], 1),
        )

    TABLE_CHUNK = 2000
    # _lookup's table (None until the first lookup after setup): _table's (span, rows), the time
    # of its first row, the step it was built for and its number of rows
    _tab: tuple | None
    _tab_t0: float
    _tab_dt: float
    _tab_n: int

    def _lookup(self, t, dt):
        """Row of the reference table at time t (built ``TABLE_CHUNK`` steps ahead at a time)."""
        tab = self._tab
        if tab is not None:
            k = int(round((t - self._tab_t0) / dt)) if dt == self._tab_dt else -1
            if 0 <= k < self._tab_n and abs(self._tab_t0 + k * dt - t) <= 1e-9 * max(1.0, abs(t)):
                return tab, k
        ts = t + dt * np.arange(self.TABLE_CHUNK)
        self._tab = tab = self._table(self.references_batch(ts))
        self._tab_t0, self._tab_dt, self._tab_n = t, dt, self.TABLE_CHUNK
        return tab, 0

    def _table(self, r):
        """A chunk of references as (span, rows): when the outputs fill one contiguous slice
        ``buf[lo:hi]`` (``span``) the rows are laid out like it, so that a step writes one row in
        one assignment (16 port writes cost more than the rest of the step); else span is None
        and rows the per-port columns."""
        span = self._output_span(self._OUT_ORDER)
        if span is None:
            return None, [(name, r[name]) for name in self._OUT_ORDER]
        buf, lo, off = span
        cols = {name: np.asarray(r[name], float).reshape(self.TABLE_CHUNK, -1) for name in self._OUT_ORDER}
        rows = np.empty((self.TABLE_CHUNK, sum(c.shape[1] for c in cols.values())))
        for name, c in cols.items():
            rows[:, off[name] : off[name] + c.shape[1]] = c
        return (buf, lo, lo + rows.shape[1]), rows

    _OUT_ORDER = (
        "x_d",
        "xd_d",
        "xdd_d",
        "euler_d",
        "q_d",
        "qd_d",
        "qdd_d",
        "base_d",
        "base_vel_d",
        "base_acc_d",
        "grasp",
        "force_d",
        "lambda_d",
        "handle_angle_d",
        "door_angle_d",
        "phase",
    )

    def _write(self, t, dt=None):
        if dt is None or not self.precompute:
            r = self.references(t)
            for name, value in r.items():
                setattr(self, name, value)
            return
        (span, rows), k = self._lookup(t, dt)
        if span is not None:
            buf, lo, hi = span
            buf[lo:hi] = rows[k]
            return
        for name, col in rows:
            setattr(self, name, col[k])

    def setup(self, t0):
        self._build()
        self.check_limits(t0, max(self.path.tp[1], t0) + 0.5)
        self._q_prev = None
        self._tab = None
        self._write(t0)

    def step(self, t, dt):
        self._write(t + dt, dt)
