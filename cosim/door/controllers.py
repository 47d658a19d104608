"""Hybrid position/force controllers of the door-opening study: model-based (paper eqs 9, 10) and
robust adaptive (eqs 15-19, with the corrections of NOTES.md).

Both are ``cosim`` blocks sharing one base class (``HybridController``): measured joint and base
states and the contact force in, arm joint torques and wheel torques out. Both use the nominal
model of ``nominal.NominalModel`` (same URDF, masses and inertias off by ``model_error``, default
10 %). Set ``direct_feedthrough`` so that in a Gauss-Seidel master the plant steps first and the
torques of t + dt are computed from the measurements of t + dt (a sampled-data controller
without an extra step of delay).

Coordinates and errors (zeta = [forward, heading, q1..q5], see nominal.py)
--------------------------------------------------------------------------
e = zeta - zeta_d (forward: the base position error projected on the heading), zeta_r' =
zeta_d' - Lambda e, zeta_r'' = zeta_d'' - Lambda e', s = e' + Lambda e (the standard definitions
replacing the paper's garbled ones).

Constraints while grasped
-------------------------
m = 2 normals [lever, door] while the handle is turned and held (the latch, then the door stop,
holds the door), m = 1 [lever] during the pull (the door swings freely), m = 0 when free.
J1 = N_c Jp (m x 7: normals times the gripper's position Jacobian), Z = (J1 M^-1 J1^T)^-1 J1 M^-1.
The free part of s is s_f = s - Z^T J1 s (the M-orthogonal projection on null(J1), i.e. s_xi = L^T s
in the paper's reduced coordinates xi, written back in zeta).

Control law (u = w + J1^T u_f, lambda_a = force of the gripper on the handle along the normals)
------------------------------------------------------------------------------------------------
position:  w  = M^ zeta_r'' + C^ zeta_r' + G^ - K_p s_f  [+ u_m Theta - s_f rho^2 / (|s_f| rho + delta)]
force:     u_f = lambda_d - Z^ (w - C^ zeta' - G^) - K_lambda e_lambda - K_I int e_lambda

Premultiplied by L^T (L^T J1^T = 0) the position law is the paper's eq. 9 / 15 in reduced
coordinates: L^T u = -K_p s_xi + M_L xi_r'' + C_L xi_r' + G_L (+ robust and adaptive terms).
The force law gives, with the nominal model exact, lambda_a - lambda_d = -K_lambda e_lambda -
K_I int e_lambda + Z d: the paper's closed loop (13) / (22), (I + K_lambda) e_lambda + K_I int
e_lambda = bounded. The term -Z^ (w - h^) is the constraint reaction that the position torque w
would produce; it contains the paper's inertial feed-forward Z L^+T M_L xi_d'' (the reaction of
M^ zeta_d'') and also the reaction of the feedback terms, so the position loop does not load the
constraint (a deviation: the paper's u_f leaves that to the PI terms).

K_p = k_s M^(zeta) + k_floor I: the inertia scaling gives every coordinate the same bandwidth k_s
(a constant K_p stiff enough for the shoulder would make the 2.6e-3 kg m^2 wrist roll unstable at
a 1 ms sampling period); the floor keeps the light wrist roll stiff enough against the 1 N m
disturbance. K_lambda < 1 is required: the force responds within one sample to the torque, so
the discrete force loop lambda_{k+1} = -K_lambda lambda_k + ... is stable only for K_lambda < 1.

Robust adaptive additions (RobustAdaptive)
------------------------------------------
Theta = [zeta_d'', zeta_d', 1] (15; ``regressor = "reference"`` gives the paper's [zeta_r'', zeta_r', 1],
which diverges within 0.4 s here: through zeta_r'' = zeta_d'' - Lambda e' the learned u_m becomes a
velocity feedback gain that destabilises the light wrist roll; the desired-motion regressor of
Sadegh and Horowitz has no such loop), u_m' = -K_m s_f Theta^T / |Theta|^2 - sigma u_m (eq. 17 as a
normalised gradient, K_m = k_adapt diag(M^(zeta_0)) + k_adapt_floor: per-coordinate gains, the
paper's scalar k scaled by inertia),
Y_r = [|zeta'|, |sgn(zeta')|, 1], rho = Y_r a^_r, a^_r' = Gamma Y_r^T |s_f| (NOTES' fix of eq. 18),
projected onto [0, a_max]. The robust term uses the paper's -s rho^2 / (|s| rho + delta); delta is
chosen so that its largest gain rho^2/delta stays below what the light wrist tolerates at 1 ms.
The force law is the model-based one with the nominal model (NOTES' fix of eq. 16: the scalar
chi^2/(chi+delta) feed-forward becomes the constraint-space reaction Z^ (...)).
"""

from __future__ import annotations

import math

import numpy as np

from ..block import Block, Input, Output, Parameter
from .nominal import NZ, DoorGeometry, NominalModel
from .planner import PHASE_PULL, PHASE_APPROACH
from . import robot as R


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class HybridController(Block):
    """Shared machinery: measurements, errors, nominal dynamics, constraints, force law, outputs."""

    direct_feedthrough = True

    # measurements (plant outputs)
    q = Input(size=5, unit="rad")
    qd = Input(size=5, unit="rad/s")
    base_pose = Input(size=3, unit="m")
    base_vel = Input(size=2, unit="m/s")
    contact_force = Input(
        size=3, unit="N", description="gripper force on the handle (radial, tangential, vertical)"
    )
    door_angle = Input(unit="rad")
    grasped = Input(type="Boolean", start=False)
    # references (planner outputs)
    q_d = Input(size=5, unit="rad")
    qd_d = Input(size=5, unit="rad/s")
    qdd_d = Input(size=5, unit="rad/s2")
    base_d = Input(size=3, unit="m")
    base_vel_d = Input(size=2, unit="m/s")
    base_acc_d = Input(size=2, unit="m/s2")
    lambda_d = Input(size=2, unit="N", description="force references along [lever, door]")
    phase = Input(type="Integer", start=0)

    tau = Output(size=5, unit="N.m", description="arm joint torques")
    tau_wheel = Output(size=2, unit="N.m", description="wheel torques (left, right)")
    lambda_a = Output(size=2, unit="N", description="measured constraint force along [lever, door]")
    lambda_ref = Output(size=2, unit="N", description="force reference on the active normals")
    n_constraints = Output(type="Integer", start=0, description="active holonomic constraints m")
    s_norm = Output(unit="1", description="|s_f|, the free-direction sliding variable")
    tau_force = Output(size=5, unit="N.m", description="arm torques of the force loop J1^T u_f")

    model_error = Parameter(0.1, "1", "nominal masses and inertias = (1 - model_error) x URDF")
    k_s = Parameter(100.0, "1/s", "bandwidth of the s loop: K_p = k_s M^ + k_floor I")
    k_floor = Parameter(2.0, "N.m.s/rad", "floor added to K_p on every coordinate")
    Lambda = Parameter(25.0, "1/s", "s = e' + Lambda e")
    K_lambda = Parameter(0.5, "1", "proportional force gain (must be < 1, see docstring)")
    K_I = Parameter(100.0, "1/s", "integral force gain")
    force_control = Parameter(True, "", "hybrid force/position while grasped (False: position only)")
    wheel_radius = Parameter(R.WHEEL_RADIUS, "m", "wheel radius (tau_wheel from the base forces)")
    track_width = Parameter(R.TRACK_WIDTH, "m", "wheel track")
    tau_limit = Parameter([0.0, 0.0, 0.0, 0.0, 0.0], "N.m", "arm torque saturation (0: none)")
    base_pose0 = Parameter([0.0, 0.0, 0.0], "m", "base pose the door geometry is given around")

    # ------------------------------------------------------------------ set-up
    def setup(self, t0):
        self.nom = NominalModel(float(self.model_error))
        self.door = DoorGeometry(base_pose0=self.base_pose0)
        self._e = np.zeros(NZ)
        self._ed = np.zeros(NZ)
        self._zd = np.zeros(NZ)
        self._zd_d = np.zeros(NZ)
        self._zdd_d = np.zeros(NZ)
        self._N = np.zeros((2, 3))
        self._ilam = np.zeros(2)
        self._m_prev = 0
        self._eye = np.eye(NZ)
        self._lim = np.asarray(self.tau_limit, float)
        self.setup_law()
        self._compute(0.0)

    def setup_law(self):
        """Hook for the subclasses (adaptive states)."""

    def step(self, t, dt):
        self._compute(dt)

    # ----------------------------------------------------------------- the law
    def _errors(self):
        bp, bd = self.base_pose, self.base_d
        th = bp[2]
        c, s = math.cos(th), math.sin(th)
        e, ed = self._e, self._ed
        e[0] = c * (bp[0] - bd[0]) + s * (bp[1] - bd[1])
        e[1] = _wrap(th - bd[2])
        e[2:] = self.q - self.q_d
        zd, zd_d, zdd_d = self._zd, self._zd_d, self._zdd_d
        zd[:2] = self.base_vel
        zd[2:] = self.qd
        zd_d[:2] = self.base_vel_d
        zd_d[2:] = self.qd_d
        zdd_d[:2] = self.base_acc_d
        zdd_d[2:] = self.qdd_d
        np.subtract(zd, zd_d, out=ed)
        lam = self.Lambda
        zr_d = zd_d - lam * e
        zr_dd = zdd_d - lam * ed
        s = ed + lam * e
        return zr_d, zr_dd, s

    def position_law(self, M, C, G, zr_d, zr_dd, s_f, Kp, dt) -> np.ndarray:
        """Model-based eq. 9 (in zeta): w = M^ zeta_r'' + C^ zeta_r' + G^ - K_p s_f."""
        return M @ zr_dd + C @ zr_d + G - Kp @ s_f

    def _compute(self, dt):
        nom = self.nom.update(self.base_pose, self.q, self.base_vel, self.qd)
        M, C, G = nom.M, nom.C, nom.G
        zr_d, zr_dd, s = self._errors()
        Kp = self.k_s * M + self.k_floor * self._eye
        m = 0
        if self.force_control and self.grasped and self.phase != PHASE_APPROACH:
            m = 1 if self.phase >= PHASE_PULL else 2
        lam_out = np.zeros(2)
        lam_ref = np.zeros(2)
        if m:
            N = self.door.normals(nom.p, self.door_angle, self._N)[:m]
            J1 = N @ nom.Jp
            MiJT = np.linalg.solve(M, J1.T)
            S = J1 @ MiJT
            Z = np.linalg.solve(S, MiJT.T)  # (m, 7)
            s_f = s - Z.T @ (J1 @ s)
        else:
            s_f = s
        w = self.position_law(M, C, G, zr_d, zr_dd, s_f, Kp, dt)
        tau_z = w
        tau_f = np.zeros(5)
        if m:
            F = self.door.force_world(self.contact_force, nom.p)
            lam = N @ F
            lam_d = np.asarray(self.lambda_d[:m], float)
            e_lam = lam - lam_d
            if m != self._m_prev:
                self._ilam[m:] = 0.0
            self._ilam[:m] += e_lam * dt
            h = C @ self._zd + G
            u_f = lam_d - Z @ (w - h) - self.K_lambda * e_lam - self.K_I * self._ilam[:m]
            jf = J1.T @ u_f
            tau_z = w + jf
            tau_f = jf[2:]
            lam_out[:m] = lam
            lam_ref[:m] = lam_d
        else:
            self._ilam[:] = 0.0
        self._m_prev = m
        tau = tau_z[2:].copy()
        if np.any(self._lim > 0):
            lim = np.where(self._lim > 0, self._lim, np.inf)
            np.clip(tau, -lim, lim, out=tau)
        self.tau = tau
        F_fwd, T_yaw = tau_z[0], tau_z[1]
        r, b = self.wheel_radius, self.track_width
        self.tau_wheel = [0.5 * (F_fwd * r - 2.0 * T_yaw * r / b), 0.5 * (F_fwd * r + 2.0 * T_yaw * r / b)]
        self.lambda_a = lam_out
        self.lambda_ref = lam_ref
        self.n_constraints = m
        self.s_norm = float(math.sqrt(s_f @ s_f))
        self.tau_force = tau_f


class ModelBased(HybridController):
    """Model-based hybrid position/force control (paper eqs 9, 10) on the nominal model."""


class RobustAdaptive(HybridController):
    """Robust adaptive hybrid control (paper eqs 15-19 with the NOTES corrections)."""

    rho_hat = Output(size=3, unit="1", description="estimated bounds a^_r = [rho1, rho2, rho3]")
    um_norm = Output(unit="N.m", description="|u_m Theta|, the learned model-error correction")

    k_adapt = Parameter(
        200.0, "1/s2", "adaptation gain of u_m per unit inertia (K_m = k diag M^(zeta_0) + floor)"
    )
    k_adapt_floor = Parameter(5.0, "N.m/rad", "floor of the u_m adaptation gains")
    sigma = Parameter(0.0, "1/s", "leakage of u_m (0: the paper's pure integral)")
    Gamma = Parameter([5.0, 5.0, 5.0], "1", "adaptation gains of a^_r")
    a0 = Parameter([0.0, 0.0, 0.0], "", "initial a^_r")
    a_max = Parameter([2.0, 1.0, 2.0], "", "upper bounds of a^_r (projection)")
    delta = Parameter(10.0, "", "boundary-layer constant delta of the robust term")
    adapt = Parameter(True, "", "switch the u_m adaptation and a^_r update on")
    regressor = Parameter(
        "desired", "", "Theta from the desired ('desired') or the reference ('reference', paper) motion"
    )

    def setup_law(self):
        self._U = np.zeros((NZ, 2 * NZ + 1))
        self._theta = np.zeros(2 * NZ + 1)
        self._theta[-1] = 1.0
        self._a = np.asarray(self.a0, float).copy()
        self._Km = None
        self._Y = np.zeros(3)

    def position_law(self, M, C, G, zr_d, zr_dd, s_f, Kp, dt):
        if self._Km is None:  # gains from the inertia at the first configuration
            self._Km = float(self.k_adapt) * np.diag(M).copy() + float(self.k_adapt_floor)
        th = self._theta
        if self.regressor == "reference":
            th[:NZ] = zr_dd
            th[NZ : 2 * NZ] = zr_d
        else:  # desired-compensation regressor (see the docstring)
            th[:NZ] = self._zdd_d
            th[NZ : 2 * NZ] = self._zd_d
        um = self._U @ th
        zd = self._zd
        Y = self._Y
        Y[0] = math.sqrt(zd @ zd)
        Y[1] = math.sqrt(float(np.count_nonzero(zd)))
        Y[2] = 1.0
        rho = float(Y @ self._a)
        ns = math.sqrt(s_f @ s_f)
        robust = -s_f * (rho * rho / (ns * rho + float(self.delta))) if rho > 0 else 0.0 * s_f
        w = M @ zr_dd + C @ zr_d + G - Kp @ s_f + um + robust
        if self.adapt and dt > 0:
            g = dt / float(th @ th)  # normalised gradient (th[-1] = 1 >= 1)
            self._U -= g * np.outer(self._Km * s_f, th) + dt * float(self.sigma) * self._U
            a = self._a + dt * np.asarray(self.Gamma, float) * Y * ns
            self._a = np.clip(a, 0.0, np.asarray(self.a_max, float))
        self.rho_hat = self._a
        self.um_norm = float(math.sqrt(um @ um))
        return w
