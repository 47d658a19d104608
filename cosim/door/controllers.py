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
from scipy.linalg import blas as _blas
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
        self._ilam = [0.0, 0.0]
        self._m_prev = 0
        self._lim = np.asarray(self.tau_limit, float)
        self._has_lim = bool(np.any(self._lim > 0))
        self._lim_inf = np.where(self._lim > 0, self._lim, np.inf)
        self._setup_inputs()
        self._setup_work()
        self._setup_constraints()
        self._setup_outputs()
        self.setup_law()
        self._compute(0.0)

    def setup_law(self):
        """Hook for the subclasses (adaptive states)."""

    def step(self, t, dt):
        self._compute(dt)

    # ------------------------------------------------------- buffers and layout
    # The law works on one flat work vector filled from the inputs by one ``take`` per step (the
    # Pinocchio configuration and velocity, the adaptive regressor, then the rows of K below), and
    # its vector algebra on rows of 7 (zeta coordinates) stacked so that each product is one call:
    # [zeta', zeta_r'] C^T, [zeta_r'', s_f] M, and the linear combinations [zeta_r', zeta_r'', s]
    # of [e, e', zeta_d', zeta_d''] and [w, w - h] of the rows SF .. UM.
    _MEAS = ("q", "qd", "base_pose", "base_vel", "contact_force", "door_angle", "grasped")
    _REFS = ("q_d", "qd_d", "qdd_d", "base_d", "base_vel_d", "base_acc_d", "lambda_d", "phase")
    _OUTS: tuple[str, ...] = (
        "tau",
        "tau_wheel",
        "lambda_a",
        "lambda_ref",
        "n_constraints",
        "s_norm",
        "tau_force",
    )
    # rows of K: gathered from the inputs (Q, QR: q and q_d in columns 2..6; ZD, ZD2: zeta'; ZD_D,
    # ZD_D2: zeta_d'; ZDD_D: zeta_d''), the rest computed (E, ED: e, e'; s in SF, then s_f)
    (Q, ZD, QR, ZD_D, E, ED, ZD_D2, ZDD_D, ZD2, ZR_D, ZR_DD, SF) = range(12)
    (CZD, CZR, MZR, MSF, G, UM, W, WH) = range(12, 20)

    def _setup_inputs(self):
        """The input copy ``_xin``: the ports of _MEAS + _REFS in that order (the measurements
        first: ``measurement_delay`` replaces them by older copies), then the constants 0 and 1."""
        decl = self.port_declarations()
        names = self._MEAS + self._REFS
        at, n = {}, 0
        for name in names:
            at[name] = n
            n += decl[name].size
        self._at, self._n_meas = at, at[self._REFS[0]]
        self._xin = np.zeros(n + 2)
        self._xin[n + 1] = 1.0
        self._xin_ports = self._xin[:n]
        self._zero, self._one = n, n + 1
        # one take when the ports share a buffer (always, when a system or _bind_private bound them)
        self._gather = self._gather_index(names)
        self._copies = [(self._xin[at[k] : at[k] + decl[k].size], k) for k in names]
        self._pos = tuple(at[k] for k in ("base_pose", "base_d", "contact_force", "door_angle"))
        self._pos += tuple(at[k] for k in ("grasped", "phase", "lambda_d"))

    def _setup_work(self):
        """The work vector [qp (9), vp (8), regressor Theta (15), K (20 x NZ)] and its views; its
        part up to K's last gathered row is ``_xin`` taken at ``_widx``."""
        at, z = self._at, self._zero

        def zeta(base, arm):
            return [at[base], at[base] + 1, *range(at[arm], at[arm] + 5)]

        def joints(name):
            return [*range(at[name], at[name] + 5)]

        bp, bv = at["base_pose"], at["base_vel"]
        qp = [bp, bp + 1, z, z, *joints("q")]  # the heading's cos, sin are set per step
        vp = [bv, z, bv + 1, *joints("qd")]  # no lateral velocity
        theta = zeta("base_acc_d", "qdd_d") + zeta("base_vel_d", "qd_d") + [self._one]
        rows = {self.Q: [z, z, *joints("q")], self.QR: [z, z, *joints("q_d")]}
        rows[self.ZD] = rows[self.ZD2] = zeta("base_vel", "qd")
        rows[self.ZD_D] = rows[self.ZD_D2] = zeta("base_vel_d", "qd_d")
        rows[self.ZDD_D] = zeta("base_acc_d", "qdd_d")
        gathered = [i for r in range(max(rows) + 1) for i in rows.get(r, [z] * NZ)]
        self._widx = np.array(qp + vp + theta + gathered, dtype=np.intp)
        w = np.zeros(9 + 8 + 15 + (self.WH + 1) * NZ)
        self._w_gathered = w[: len(self._widx)]
        self._qp, self._vp, self._theta = w[0:9], w[9:17], w[17:32]
        self.nom.qp, self.nom.vp = self._qp, self._vp  # the nominal model reads them in place
        K = self._K = w[32:].reshape(-1, NZ)
        self.nom.G = K[self.G]  # and writes G^ in place

        def rows_of(first, last):
            return K[first : last + 1]

        self._x_meas, self._x_ref = rows_of(self.Q, self.ZD), rows_of(self.QR, self.ZD_D)
        self._e2 = rows_of(self.E, self.ED)
        self._err_in, self._err_out = rows_of(self.E, self.ZDD_D), rows_of(self.ZR_D, self.SF)
        self._c_in, self._c_out = rows_of(self.ZD2, self.ZR_D), rows_of(self.CZD, self.CZR)
        self._m_in, self._m_out = rows_of(self.ZR_DD, self.SF), rows_of(self.MZR, self.MSF)
        self._law_in, self._law_out = rows_of(self.SF, self.UM), rows_of(self.W, self.WH)
        self._err_coef = np.zeros((3, 4))  # [zeta_r', zeta_r'', s] on [e, e', zeta_d', zeta_d'']
        self._err_coef[0, 2] = self._err_coef[1, 3] = self._err_coef[2, 1] = 1.0
        self._lam = None
        # [w, w - h] on [s_f, C zeta', C zeta_r', M zeta_r'', M s_f, G, u_m] (s_f, M s_f: per step)
        self._law_coef = np.array([[0.0, 0, 1, 1, 0, 1, 1], [0.0, -1, 1, 1, 0, 0, 1]])
        self._k_s = self._g_sf = None

    def _setup_constraints(self):
        """Buffers of the constraint algebra, per number of constraints m = 1, 2."""
        self._nrows = np.zeros(6)
        N = self._nrows.reshape(2, 3)
        self._N = {m: N[:m] for m in (1, 2)}
        self._J1 = {m: np.zeros((m, NZ)) for m in (1, 2)}
        self._S = {m: np.zeros((m, m)) for m in (1, 2)}
        self._Zt = {m: np.zeros((NZ, m)) for m in (1, 2)}
        self._vm = {m: np.zeros(m) for m in (1, 2)}  # J1 s, then u_f
        self._zwh = {m: np.zeros(m) for m in (1, 2)}
        self._sinvT = np.zeros((2, 2))
        self._t7, self._jf = np.zeros(NZ), np.zeros(NZ)

    def _setup_outputs(self):
        """The output vector: [F_fwd, T_yaw] then the ports of _OUTS in order (``_out``), written by
        one ``take`` when the ports tile one slice of one buffer (in whatever order)."""
        decl = self.port_declarations()
        at, n = {}, 0
        for name in self._OUTS:
            at[name] = n
            n += decl[name].size
        self._oext = np.zeros(n + 2)
        out = self._out = self._oext[2:]
        self._tau_z, self._tau = self._oext[:NZ], out[at["tau"] : at["tau"] + 5]
        self._tau_force = out[at["tau_force"] : at["tau_force"] + 5]
        self._scalars = out[at["tau_wheel"] : at["s_norm"] + 1]  # tau_wheel .. s_norm, contiguous
        self._oat = at
        span = self._output_span(self._OUTS)
        self._span = None
        if span is not None:
            buf, lo, off = span
            self._span = buf[lo : lo + n]
            self._perm = np.zeros(n, dtype=np.intp)  # span[i] = out[perm[i]]
            for name, a in at.items():
                self._perm[off[name] : off[name] + decl[name].size] = range(a, a + decl[name].size)
        self._out_ports = [(k, out[a : a + decl[k].size], decl[k].is_array) for k, a in at.items()]

    # ----------------------------------------------------------------- the law
    def _read(self):
        """Inputs into ``_xin`` (the measurements ``measurement_delay`` steps old)."""
        if self._gather is not None:
            buf, idx = self._gather
            buf.take(idx, out=self._xin_ports, mode="clip")
        else:
            for view, name in self._copies:
                view[:] = getattr(self, name)
        if self._delay:
            meas = self._xin[: self._n_meas]
            self._hist.append(meas.copy())
            if len(self._hist) > self._delay + 1:
                self._hist.pop(0)
            meas[:] = self._hist[0]

    def _constraints(self, v) -> int:
        """m, the number of active constraints (v: the inputs as floats)."""
        if not self.force_control:
            return 0
        _, _, cf, _, gr, ph, _ = self._pos
        m = 0
        phase = int(v[ph])
        if phase != PHASE_APPROACH and v[gr]:
            m = 1 if phase >= PHASE_PULL else 2
        thr = float(self.contact_threshold)
        if thr > 0.0:
            c0, c1, c2 = v[cf : cf + 3]
            fn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            self._touch = fn > (0.5 * thr if self._touch else thr)
            if not self._touch:
                m = 0
        return m

    def _errors(self, v):
        """Rows E, ED (e, e'), ZR_D, ZR_DD (zeta_r', zeta_r'') and SF (s, projected later)."""
        bp, bd = self._pos[:2]
        x, y, th = v[bp : bp + 3]
        xd, yd, thd = v[bd : bd + 3]
        c, s = math.cos(th), math.sin(th)
        self._qp[2], self._qp[3] = c, s
        np.subtract(self._x_meas, self._x_ref, out=self._e2)
        e = self._K[self.E]
        e[0] = c * (x - xd) + s * (y - yd)
        e[1] = _wrap(th - thd)
        # zeta_r' = zeta_d' - Lambda e, zeta_r'' = zeta_d'' - Lambda e', s = e' + Lambda e
        lam = float(self.Lambda)
        if lam != self._lam:
            self._err_coef[0, 0] = self._err_coef[1, 1] = -lam
            self._err_coef[2, 0] = lam
            self._lam = lam
        self._err_coef.dot(self._err_in, out=self._err_out)

    def _project(self, m, nrows):
        """s_f = s - Z^T J1 s in row SF; returns (J1, Z^T) of the m constraints."""
        M = self.nom.M
        self._nrows[:] = nrows
        J1 = self._J1[m]
        self._N[m].dot(self.nom.Jp, out=J1)
        MiJT, info = _lapack.dposv(M, J1.T)[1:]  # M^-1 J1^T (7, m), Cholesky (M^ is SPD)
        if info:
            MiJT = np.linalg.solve(M, J1.T)
        S, Zt = self._S[m], self._Zt[m]
        J1.dot(MiJT, out=S)
        if m == 1:
            np.divide(MiJT, S[0, 0], out=Zt)
        else:  # Z^T = M^-1 J1^T S^-T, the 2 x 2 inverse in closed form
            a, b, c, d = S.ravel().tolist()
            det = a * d - b * c
            self._sinvT.ravel()[:] = (d / det, -c / det, -b / det, a / det)
            MiJT.dot(self._sinvT, out=Zt)
        sf, js = self._K[self.SF], self._vm[m]
        J1.dot(sf, out=js)
        Zt.dot(js, out=self._t7)
        np.subtract(sf, self._t7, out=sf)
        return J1, Zt

    def _law(self, dt, v, ns) -> float:
        """Hook of the subclasses: fill row UM (a torque added to w) and return a gain g added to
        K_p on s_f (w gets - g s_f); called with s_f in row SF, ns = |s_f| and v the inputs."""
        return 0.0

    def _force_law(self, m, dt, v, p, nrows, J1, Zt):
        """tau_z = w + J1^T u_f (into ``_tau_z``, tau_force); returns lambda_a, lambda_d (2 each)."""
        _, _, cf, _, _, _, ld = self._pos
        c0, c1, c2 = v[cf : cf + 3]
        F0, F1, F2 = self.door.force_world_xyz(c0, c1, c2, p[0], p[1])
        if m != self._m_prev:
            self._ilam[m:] = [0.0] * (2 - m)
        zwh = self._zwh[m]
        self._K[self.WH].dot(Zt, out=zwh)  # Z (w - h)
        zw = zwh.tolist()
        lam, lam_d, uf = [0.0, 0.0], [0.0, 0.0], self._vm[m]
        ilam, kl, ki = self._ilam, self.K_lambda, self.K_I
        for i in range(m):
            n0, n1, n2 = nrows[3 * i : 3 * i + 3]
            lam[i] = n0 * F0 + n1 * F1 + n2 * F2
            lam_d[i] = v[ld + i]
            e_lam = lam[i] - lam_d[i]
            ilam[i] += e_lam * dt
            uf[i] = lam_d[i] - zw[i] - kl * e_lam - ki * ilam[i]
        jf = self._jf
        uf.dot(J1, out=jf)
        np.add(self._K[self.W], jf, out=self._tau_z)
        self._tau_force[:] = jf[2:]
        return lam, lam_d

    def _compute(self, dt):
        self._read()
        v = self._xin.tolist()
        self._xin.take(self._widx, out=self._w_gathered, mode="clip")
        self._errors(v)
        m = self._constraints(v)
        nom = self.nom.compute(gripper=m > 0)
        if m:
            p = nom.p.tolist()
            nrows = self.door.normal_rows(p[0], p[1], p[2], v[self._pos[3]])
            J1, Zt = self._project(m, nrows)
        sf = self._K[self.SF]
        ns = math.sqrt(float(sf.dot(sf)))
        self._c_in.dot(nom.Ct, out=self._c_out)  # [C zeta', C zeta_r']
        self._m_in.dot(nom.M, out=self._m_out)  # [M zeta_r'', M s_f] (M symmetric)
        g_sf = float(self.k_floor) + self._law(dt, v, ns)  # K_p s_f = k_s M s_f + k_floor s_f
        k_s = float(self.k_s)
        if k_s != self._k_s:
            self._law_coef[:, 4] = -k_s
            self._k_s = k_s
        if g_sf != self._g_sf:
            self._law_coef[:, 0] = -g_sf
            self._g_sf = g_sf
        self._law_coef.dot(self._law_in, out=self._law_out)  # [w, w - h], h = C^ zeta' + G^
        if m:
            lam, lam_d = self._force_law(m, dt, v, p, nrows, J1, Zt)
        else:
            self._tau_z[:] = self._K[self.W]
            self._tau_force[:] = 0.0
            self._ilam[:] = [0.0, 0.0]
            lam = lam_d = [0.0, 0.0]
        self._m_prev = m
        if self._has_lim:
            np.clip(self._tau, -self._lim_inf, self._lim_inf, out=self._tau)
        F_fwd, T_yaw = self._oext[:2].tolist()
        r, b = self.wheel_radius, self.track_width
        tw = (0.5 * (F_fwd * r - 2.0 * T_yaw * r / b), 0.5 * (F_fwd * r + 2.0 * T_yaw * r / b))
        self._scalars[:] = (*tw, *lam, *lam_d, m, ns)
        self._write_outputs()

    def _write_outputs(self):
        if self._span is not None:
            self._out.take(self._perm, out=self._span, mode="clip")
            return
        for name, view, is_array in self._out_ports:
            setattr(self, name, view if is_array else view[0])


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

    _OUTS = HybridController._OUTS + ("rho_hat", "um_norm")

    def setup_law(self):
        self._U = np.zeros((NZ, 2 * NZ + 1))
        self._Ut = self._U.T  # Fortran order: BLAS updates it in place
        self._a = [float(a) for a in self.a0]
        self._Km = None
        self._km_s = np.zeros(NZ)
        self._zd_at = self._at["base_vel"], self._at["qd"]
        at = self._oat
        self._ra_out = self._out[at["rho_hat"] : at["um_norm"] + 1]

    def _law(self, dt, v, ns):
        K = self._K
        if self._Km is None:  # gains from the inertia at the first configuration
            self._Km = float(self.k_adapt) * np.diag(self.nom.M).copy() + float(self.k_adapt_floor)
            self._Gamma = [float(g) for g in self.Gamma]
            self._amax = [float(a) for a in self.a_max]
        th = self._theta  # [zeta_d'', zeta_d', 1], gathered with the inputs
        if self.regressor == "reference":
            th[:NZ] = K[self.ZR_DD]
            th[NZ : 2 * NZ] = K[self.ZR_D]
        um = K[self.UM]
        self._U.dot(th, out=um)
        s_f = K[self.SF]
        bv, qd = self._zd_at
        zeta_dot = v[bv : bv + 2] + v[qd : qd + 5]  # the measured zeta' as floats
        y0, y1 = math.hypot(*zeta_dot), math.sqrt(NZ - zeta_dot.count(0.0))  # Y_r = [|zeta'|, |sgn zeta'|, 1]
        a0, a1, a2 = self._a
        rho = y0 * a0 + y1 * a1 + a2
        gain = rho * rho / (ns * rho + float(self.delta)) if rho > 0 else 0.0
        if self.adapt and dt > 0:
            g = dt / float(th.dot(th))  # normalised gradient (th[-1] = 1 >= 1)
            sig = float(self.sigma)
            if sig:
                self._U *= 1.0 - dt * sig
            np.multiply(self._Km, s_f, out=self._km_s)
            # U -= g (K_m s_f) Theta^T as one rank-1 update (BLAS dger on U^T, in place)
            Ut = _blas.dger(-g, th, self._km_s, a=self._Ut, overwrite_a=True)
            if Ut is not self._Ut:  # not in place after all (a copying SciPy)
                self._Ut[:] = Ut
            G0, G1, G2 = self._Gamma
            m0, m1, m2 = self._amax
            a0 = min(max(a0 + dt * G0 * y0 * ns, 0.0), m0)
            a1 = min(max(a1 + dt * G1 * y1 * ns, 0.0), m1)
            a2 = min(max(a2 + dt * G2 * ns, 0.0), m2)
            self._a = [a0, a1, a2]
        self._ra_out[:] = (a0, a1, a2, math.sqrt(float(um.dot(um))))
        return gain
