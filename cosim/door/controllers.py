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
from scipy.linalg import lapack as _lapack

from ..block import Block, Input, Output, Parameter
from . import robot as R
from .nominal import NZ, DoorGeometry, NominalModel
from .planner import PHASE_APPROACH, PHASE_PULL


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
    # uncertainty beyond the uniform model_error (all 0: the paper's 0.9 x [M, C, G])
    link_mass_spread = Parameter(0.0, "1", "per-body mass errors drawn from U(-s, s) (vehicle and 5 links)")
    link_com_spread = Parameter(0.0, "m", "per-body centre-of-mass errors drawn from U(-s, s) on each axis")
    link_inertia_spread = Parameter(0.0, "1", "per-body rotational inertia errors drawn from U(-s, s)")
    model_seed = Parameter(0, "", "seed of the per-body model errors (a float is truncated)")
    hinge_error_x = Parameter(0.0, "m", "error of the believed hinge position, x (world)")
    hinge_error_y = Parameter(0.0, "m", "error of the believed hinge position, y (world)")
    handle_error_z = Parameter(0.0, "m", "error of the believed handle height")
    measurement_delay = Parameter(0, "", "measurement delay in control steps (0 or more)")
    contact_threshold = Parameter(
        0.0,
        "N",
        "force control only while the measured contact force exceeds this "
        "(released below half of it); 0: whenever grasped (the rigid-grasp baseline)",
    )

    # ------------------------------------------------------------------ set-up
    def setup(self, t0):
        self.nom = NominalModel(
            float(self.model_error),
            mass_spread=float(self.link_mass_spread),
            com_spread=float(self.link_com_spread),
            inertia_spread=float(self.link_inertia_spread),
            seed=int(self.model_seed),
        )
        self.door = DoorGeometry(base_pose0=self.base_pose0)
        self.door.hinge = self.door.hinge + np.array([float(self.hinge_error_x), float(self.hinge_error_y)])
        self.door.z_spindle += float(self.handle_error_z)
        self._delay = max(0, int(self.measurement_delay))
        self._touch = False
        self._hist = []
        self._E = np.zeros((2, NZ))  # rows e, e'
        self._e, self._ed = self._E
        self._Z = np.zeros((3, NZ))  # rows zeta', zeta_d', zeta_d''
        self._zd, self._zd_d, self._zdd_d = self._Z
        # the three rows come from six inputs; read them with one take when they share a buffer
        # (and the measurements are not delayed copies)
        self._gather = None if self._delay else self._gather_index(self._Z_PORTS)
        self._N = np.zeros((2, 3))
        self._ilam = np.zeros(2)
        self._m_prev = 0
        self._eye = np.eye(NZ)
        self._lim = np.asarray(self.tau_limit, float)
        self._has_lim = bool(np.any(self._lim > 0))
        self._lim_inf = np.where(self._lim > 0, self._lim, np.inf)
        self._lam_out = np.zeros(2)
        self._lam_ref = np.zeros(2)
        self._zero5 = np.zeros(5)
        self.setup_law()
        self._compute(0.0)

    def setup_law(self):
        """Hook for the subclasses (adaptive states)."""

    def step(self, t, dt):
        self._compute(dt)

    # ----------------------------------------------------------------- the law
    _MEAS = ("q", "qd", "base_pose", "base_vel", "contact_force", "door_angle", "grasped")
    _Z_PORTS = ("base_vel", "qd", "base_vel_d", "qd_d", "base_acc_d", "qdd_d")  # rows of _Z

    def _measure(self):
        """The measured inputs, as a tuple of copies when delayed (``measurement_delay`` steps)."""
        if not self._delay:
            self._m = (
                self.q,
                self.qd,
                self.base_pose,
                self.base_vel,
                self.contact_force,
                self.door_angle,
                self.grasped,
            )
            return
        now = (
            self.q.copy(),
            self.qd.copy(),
            self.base_pose.copy(),
            self.base_vel.copy(),
            self.contact_force.copy(),
            self.door_angle,
            self.grasped,
        )
        self._hist.append(now)
        if len(self._hist) > self._delay + 1:
            self._hist.pop(0)
        self._m = self._hist[0]

    def _errors(self):
        q, qd, bp, bv = self._m[:4]
        x, y, th = bp.tolist()  # Python floats: the same arithmetic as numpy scalars, faster
        xd, yd, thd = self.base_d.tolist()
        c, s = math.cos(th), math.sin(th)
        e, ed = self._e, self._ed
        e[0] = c * (x - xd) + s * (y - yd)
        e[1] = _wrap(th - thd)
        np.subtract(q, self.q_d, out=e[2:])
        Z = self._Z
        if self._gather is not None:
            buf, idx = self._gather
            buf.take(idx, out=Z.reshape(-1), mode="clip")
        else:
            Z[0, :2], Z[0, 2:] = bv, qd
            Z[1, :2], Z[1, 2:] = self.base_vel_d, self.qd_d
            Z[2, :2], Z[2, 2:] = self.base_acc_d, self.qdd_d
        np.subtract(Z[0], Z[1], out=ed)
        LE = self.Lambda * self._E  # rows Lambda e, Lambda e'
        zr_d = Z[1] - LE[0]
        zr_dd = Z[2] - LE[1]
        s = ed + LE[0]
        return zr_d, zr_dd, s

    def position_law(self, M, C, G, zr_d, zr_dd, s_f, Kp_s, dt) -> np.ndarray:
        """Model-based eq. 9 (in zeta): w = M^ zeta_r'' + C^ zeta_r' + G^ - K_p s_f
        (``Kp_s`` = K_p s_f, computed by the caller)."""
        return M @ zr_dd + C @ zr_d + G - Kp_s

    def _compute(self, dt):
        self._measure()
        q, qd, bp, bv, cf, door_angle, grasped = self._m
        nom = self.nom.update(bp, q, bv, qd)
        M, C, G = nom.M, nom.C, nom.G
        zr_d, zr_dd, s = self._errors()
        m = 0
        if self.force_control:
            ph = self.phase
            if ph != PHASE_APPROACH and grasped:
                m = 1 if ph >= PHASE_PULL else 2
            thr = float(self.contact_threshold)
            if thr > 0.0:
                fn = math.sqrt(float(cf @ cf))
                self._touch = fn > (0.5 * thr if self._touch else thr)
                if not self._touch:
                    m = 0
        lam_out = self._lam_out
        lam_ref = self._lam_ref
        lam_out[:] = 0.0
        lam_ref[:] = 0.0
        if m:
            N = self.door.normals(nom.p, door_angle, self._N)[:m]
            J1 = N @ nom.Jp
            MiJT, info = _lapack.dposv(M, J1.T)[1:]  # M^-1 J1^T (7, m), Cholesky (M^ is SPD)
            if info:
                MiJT = np.linalg.solve(M, J1.T)
            S = J1 @ MiJT
            if m == 1:
                Z = MiJT.T / S[0, 0]
            else:  # 2 x 2 inverse in closed form
                a, b, c, d = S[0, 0], S[0, 1], S[1, 0], S[1, 1]
                det = a * d - b * c
                Z = np.array([[d, -b], [-c, a]]) @ MiJT.T / det
            s_f = s - Z.T @ (J1 @ s)
        else:
            s_f = s
        Kp_s = self.k_s * (M @ s_f) + self.k_floor * s_f  # K_p s_f, K_p = k_s M^ + k_floor I
        w = self.position_law(M, C, G, zr_d, zr_dd, s_f, Kp_s, dt)
        if m:
            F = self.door.force_world(cf, nom.p)
            lam = N @ F
            lam_d = self.lambda_d[:m]
            e_lam = lam - lam_d
            if m != self._m_prev:
                self._ilam[m:] = 0.0
            self._ilam[:m] += e_lam * dt
            h = C @ self._zd + G
            u_f = lam_d - Z @ (w - h) - self.K_lambda * e_lam - self.K_I * self._ilam[:m]
            jf = J1.T @ u_f
            tau_z = w + jf
            self.tau_force = jf[2:]
            lam_out[:m] = lam
            lam_ref[:m] = lam_d
        else:
            tau_z = w
            self._ilam[:] = 0.0
            self.tau_force = self._zero5
        self._m_prev = m
        tau = tau_z[2:]
        if self._has_lim:
            tau = np.clip(tau, -self._lim_inf, self._lim_inf)
        self.tau = tau
        F_fwd, T_yaw = float(tau_z[0]), float(tau_z[1])
        r, b = self.wheel_radius, self.track_width
        self.tau_wheel = (0.5 * (F_fwd * r - 2.0 * T_yaw * r / b), 0.5 * (F_fwd * r + 2.0 * T_yaw * r / b))
        self.lambda_a = lam_out
        self.lambda_ref = lam_ref
        self.n_constraints = m
        self.s_norm = math.sqrt(float(s_f @ s_f))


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

    def position_law(self, M, C, G, zr_d, zr_dd, s_f, Kp_s, dt):
        if self._Km is None:  # gains from the inertia at the first configuration
            self._Km = float(self.k_adapt) * np.diag(M).copy() + float(self.k_adapt_floor)
            self._Gamma = np.asarray(self.Gamma, float)
            self._amax = np.asarray(self.a_max, float)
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
        Y[0] = math.sqrt(float(zd @ zd))
        Y[1] = math.sqrt(float(np.count_nonzero(zd)))
        Y[2] = 1.0
        rho = float(Y @ self._a)
        ns = math.sqrt(float(s_f @ s_f))
        w = M @ zr_dd + C @ zr_d + G - Kp_s + um
        if rho > 0:
            w -= s_f * (rho * rho / (ns * rho + float(self.delta)))
        if self.adapt and dt > 0:
            g = dt / float(th @ th)  # normalised gradient (th[-1] = 1 >= 1)
            sig = float(self.sigma)
            if sig:
                self._U *= 1.0 - dt * sig
            self._U -= ((g * self._Km) * s_f)[:, None] * th  # np.outer, without its overhead
            a = self._a + dt * self._Gamma * Y * ns
            self._a = np.minimum(np.maximum(a, 0.0), self._amax)
        self.rho_hat = self._a
        self.um_norm = float(math.sqrt(um @ um))
        return w
