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
        leaves the workspace (the clamped IK misses the target). Returns the samples."""
        qs = []
        q = None
        for t in np.arange(t0, t1 + 1e-9, dt):
            ref = self.path.at(float(t))
            q = self.ik.position(ref["p"], ref["beta"], ref["gamma"], q)
            if not self.ik.within_limits(q, margin):
                raise ValueError(
                    f"planned joint angles leave the limits at t={t:.2f} s: "
                    f"{np.rad2deg(q).round(1).tolist()} deg"
                )
            miss = float(np.linalg.norm(self.ik.arm.position(q) - ref["p"]))
            if miss > 1e-6:
                raise ValueError(
                    f"planned gripper position {np.round(ref['p'], 4).tolist()} at t={t:.2f} s "
                    f"is out of reach within the joint limits (misses by {miss * 1e3:.1f} mm)"
                )
            qs.append(q)
        return np.array(qs)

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
        c, sn = math.cos(h0), math.sin(h0)
        return (np.array([x0 + s * c, y0 + s * sn, h0]), np.array([sd, 0.0]), np.array([sdd, 0.0]))

    def references(self, t: float) -> dict:
        """Every reference at time t (also used by the tests)."""
        ref = self.path.at(t)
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

    def _write(self, t):
        r = self.references(t)
        for name, value in r.items():
            setattr(self, name, value)

    def setup(self, t0):
        self._build()
        self.check_limits(t0, max(self.path.tp[1], t0) + 0.5)
        self._q_prev = None
        self._write(t0)

    def step(self, t, dt):
        self._write(t + dt)
