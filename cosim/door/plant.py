"""The door-and-robot plant: a differential-drive mobile manipulator that can grasp a door handle.

Plain Python + numpy + Pinocchio; no FMI here (``plant_fmu.py`` / ``plant_fmu3.py`` wrap it).
This module imports nothing from ``cosim`` but its sibling ``robot`` (relative import), so the FMU
build copies ``plant.py``, ``robot.py`` and ``urdf/`` into a package of its own inside the FMU's
resources.

Model
-----
One Pinocchio model: the robot (``mobile_manipulator.urdf`` on a planar root joint) with the door
(``door.urdf``) appended to the world. Generalised velocities of Pinocchio's planar joint are
expressed in the vehicle frame, so the no-lateral-slip constraint of the differential drive is
``v_lateral = 0`` and the reduction ``q_b' = N(q_b) eta'`` is the selection of the forward speed
and the yaw rate: the reduced equations N^T (M N eta'' + h) = N^T Q are exact (N is constant in
these coordinates), the lateral wheel force is the (discarded) multiplier.

State (flat vector, 19 entries): x, y, heading, q1..q5, door angle, handle angle,
forward speed, yaw rate, qd1..qd5, door rate, handle rate.

While the latch is closed the door coordinate is frozen (removed from the active set). It opens
once the handle has been pressed past ``latch_threshold``; it closes again when the door comes
back to 0 with the handle released. The door cannot swing past its frame (door angle >= 0).

Grasp: on a rising ``grasp`` command with the tool tip within ``grasp_tolerance`` of the handle tip,
the gripper point is welded to the handle at the point where it closed (a 3-D point constraint,
three holonomic equations; the anchor is stored in the handle's frame so the initial residual is
zero). The constraint is enforced at acceleration level in a KKT system with Baumgarte
stabilisation (omega = ``baumgarte_omega``, critically damped) and an optional projection of
positions and velocities onto the constraint manifold after every step
(``constraint_projection``). The multipliers are the force of the handle on the gripper; the
reported ``contact_force`` is the force of the gripper on the handle, in the door frame:
radial (from the hinge axis outwards through the grasp point), tangential (horizontal, positive in
the opening direction), vertical (up). A grasp commanded out of tolerance raises ``grasp_refused``
and logs a warning; releasing ``grasp`` frees the gripper.

Forces: wheel torques (left, right) -> forward force (tl + tr)/r and yaw torque (tr - tl) b / (2 r);
arm joints: tau - (c_v qd + c_c sgn(qd)) - A sin(w t) (paper: c_v = 1, c_c = 0.5, A = 1, w = 3),
sgn(qd) is 0 for |qd| < ``friction_zero_velocity`` (1e-6 rad/s, so that round-off does not kick a
body at rest), ``friction_smooth`` replaces sgn by tanh(qd / v_s); optional soft joint limits; door hinge:
- c_d phi' - k_d phi; handle: - k_h theta - c_h theta'.

Integration: fixed-step RK4 with ``substep`` (default 1 ms, each communication step is split into
ceil(h / substep) equal sub-steps), or ``integrator = "solve_ivp"`` (scipy; ``ivp_method``,
``ivp_rtol``, ``ivp_atol``). Discrete events (latch, door stop, grasp) are handled at sub-step
(RK4) or communication-step (solve_ivp) boundaries.

Numerics (the hot path, four times per sub-step): Pinocchio ``crba`` + ``nonLinearEffects`` (free)
or ``computeAllTerms`` (grasped: also the Jacobians and zero-acceleration kinematics for J, gamma,
err), then one ``forwardDynamics(model, data, tau, C, drift)``: the KKT system with the frozen
coordinates (lateral base speed; door while latched) as unit rows of C and, when grasped, the three
grasp rows, solved in C++ (sparse Cholesky of M, Schur complement). This is the reduction by N
exactly; the frozen accelerations are set to 0. The terms of the state reached at the end of a
sub-step serve the next sub-step's first stage. Outputs are computed once per step, on first use
(``refresh`` / ``output_values``).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import robot as _robot  # a sibling module both in cosim.door and in the FMU's copy

_LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Param:
    name: str
    default: object
    unit: str
    description: str
    tunable: bool = False  # may change between steps (otherwise fixed after initialisation)

    @property
    def kind(self) -> str:
        if isinstance(self.default, bool):
            return "bool"
        if isinstance(self.default, int):
            return "int"
        if isinstance(self.default, str):
            return "str"
        return "real"


def _default_q0():
    # start of the paper's approach line, tool horizontal, gamma = pi/2
    return _robot.inverse_kinematics([0.5, -0.09, 0.76], math.pi / 2, math.pi / 2, elbow=1)


_Q0 = _default_q0()
_HINGE_WORLD = _robot.ARM_BASE_IN_BASE[:2] + _robot.HINGE_IN_M

PARAMETERS: tuple[Param, ...] = (
    # files
    Param(
        "robot_urdf",
        "mobile_manipulator.urdf",
        "",
        "robot URDF (file name in the URDF folder or absolute path)",
    ),
    Param("door_urdf", "door.urdf", "", "door URDF (file name in the URDF folder or absolute path)"),
    # robot
    Param("arm_mass_scale", 1.0, "1", "factor on the arm links' masses and inertias"),
    Param("base_mass_scale", 1.0, "1", "factor on the vehicle's mass and inertia"),
    Param("wheel_radius", _robot.WHEEL_RADIUS, "m", "wheel radius"),
    Param("track_width", _robot.TRACK_WIDTH, "m", "distance between the wheels"),
    Param("base_damping", 0.0, "N.s/m", "viscous resistance on the forward speed", True),
    Param("base_yaw_damping", 0.0, "N.m.s/rad", "viscous resistance on the yaw rate", True),
    Param("friction_viscous", 1.0, "N.m.s/rad", "viscous joint friction c_v (paper: 1)", True),
    Param("friction_coulomb", 0.5, "N.m", "Coulomb joint friction c_c (paper: 0.5)", True),
    Param("friction_smooth", False, "", "use tanh(qd/v_s) instead of sgn(qd)", True),
    Param("friction_smooth_velocity", 0.01, "rad/s", "v_s of the smooth sign", True),
    Param(
        "friction_zero_velocity",
        1e-6,
        "rad/s",
        "|qd| below which sgn(qd) = 0 (keeps round-off from kicking a body at rest)",
        True,
    ),
    Param("disturbance_amplitude", 1.0, "N.m", "A of the joint disturbance A sin(w t) (paper: 1)", True),
    Param("disturbance_frequency", 3.0, "rad/s", "w of the joint disturbance (paper: 3)", True),
    Param(
        "joint_limit_stiffness", 0.0, "N.m/rad", "soft joint-limit stiffness (0 = limits not enforced)", True
    ),
    Param("joint_limit_damping", 0.0, "N.m.s/rad", "soft joint-limit damping inside the limit", True),
    # door
    Param("door_hinge_x", float(_HINGE_WORLD[0]), "m", "hinge axis x in the world"),
    Param("door_hinge_y", float(_HINGE_WORLD[1]), "m", "hinge axis y in the world"),
    Param("door_yaw", 0.0, "rad", "door frame yaw in the world (0: door normal along world x)"),
    Param("door_mass", 25.0, "kg", "door leaf mass"),
    Param("door_width", 0.90, "m", "door leaf width"),
    Param("door_height", 2.00, "m", "door leaf height"),
    Param("door_thickness", 0.04, "m", "door leaf thickness"),
    Param("door_leaf_offset", 0.08, "m", "leaf mid-plane behind the hinge/handle plane"),
    Param("door_damping", 1.0, "N.m.s/rad", "hinge damping", True),
    Param("door_spring", 0.0, "N.m/rad", "closing spring on the hinge (0 = none)", True),
    Param("handle_distance", 0.74, "m", "handle spindle distance from the hinge axis"),
    Param("handle_height", _robot.HANDLE_HEIGHT_ABOVE_FLOOR, "m", "handle spindle height above the floor"),
    Param("handle_lever", _robot.HANDLE_LEVER, "m", "handle lever (spindle to tip)"),
    Param("handle_mass", 0.3, "kg", "handle mass (balanced about its spindle)"),
    Param(
        "handle_spring",
        16.5 * 0.1 / math.radians(60.0),
        "N.m/rad",
        "handle torsional spring k (k * 60 deg / lever = 16.5 N)",
        True,
    ),
    Param("handle_damping", 0.02, "N.m.s/rad", "handle spindle damping", True),
    Param("latch_enabled", True, "", "door held shut by a latch until the handle is pressed"),
    Param(
        "latch_threshold",
        math.radians(45.0),
        "rad",
        "handle angle (pressed down) that releases the latch",
        True,
    ),
    # grasp and constraint
    Param("grasp_tolerance", 0.02, "m", "largest tip-to-handle distance at which a grasp closes", True),
    Param("baumgarte_omega", 50.0, "1/s", "Baumgarte stabilisation frequency (critically damped)", True),
    Param(
        "constraint_projection",
        True,
        "",
        "project positions/velocities onto the grasp constraint after each sub-step",
        True,
    ),
    # integration
    Param("integrator", "rk4", "", "'rk4' (fixed sub-steps) or 'solve_ivp' (scipy)"),
    Param("substep", 1e-3, "s", "RK4 sub-step (upper bound; steps are split evenly)", True),
    Param("ivp_method", "LSODA", "", "solve_ivp method (RK45, Radau, BDF, LSODA, ...)"),
    Param("ivp_rtol", 1e-8, "1", "solve_ivp relative tolerance"),
    Param("ivp_atol", 1e-10, "1", "solve_ivp absolute tolerance"),
    # initial state
    Param("base_x0", 0.0, "m", "initial base x (world)"),
    Param("base_y0", 0.0, "m", "initial base y (world)"),
    Param("base_heading0", 0.0, "rad", "initial base heading (world)"),
    Param("base_v0", 0.0, "m/s", "initial forward speed"),
    Param("base_omega0", 0.0, "rad/s", "initial yaw rate"),
    *(Param(f"q0[{i + 1}]", float(_Q0[i]), "rad", f"initial q{i + 1}") for i in range(5)),
    *(Param(f"qd0[{i + 1}]", 0.0, "rad/s", f"initial qd{i + 1}") for i in range(5)),
    Param("door_angle0", 0.0, "rad", "initial door angle (> 0 open)"),
    Param("handle_angle0", 0.0, "rad", "initial handle angle (< 0 pressed down)"),
    Param("grasp0", False, "", "start grasped (the tip must be within grasp_tolerance)"),
)
PARAM_BY_NAME = {p.name: p for p in PARAMETERS}

# state layout
NPOS, NVEL = 10, 9
IX, IY, ITH, IQ, IDOOR, IHANDLE = 0, 1, 2, 3, 8, 9
IV, IW, IQD, IDOORD, IHANDLED = 10, 11, 12, 17, 18


class DoorRobotPlant:
    """The plant. Set ``params`` (dict), call ``initialize()``, then set inputs and ``do_step``.

    Inputs: ``tau`` (5,), ``tau_wheel`` (2,), ``grasp`` (bool). Outputs are attributes updated by
    ``initialize`` and every ``do_step`` (see ``OUTPUTS``).
    """

    def __init__(self, urdf_dir=None, log=None):
        self.urdf_dir = pathlib.Path(urdf_dir) if urdf_dir else _robot.URDF_DIR
        self.log = log or (lambda msg, level="info": None)
        self.params = {p.name: p.default for p in PARAMETERS}
        self.tau = np.zeros(5)
        self.tau_wheel = np.zeros(2)
        self.grasp = False
        self.time = 0.0
        self._built_key = None
        self.initialized = False

    # ------------------------------------------------------------------ setup
    def _urdf(self, name):
        p = pathlib.Path(name)
        return p if p.is_absolute() else self.urdf_dir / p

    def _build_model(self):
        P = self.params
        robot = pin.buildModelFromUrdf(str(self._urdf(P["robot_urdf"])), pin.JointModelPlanar())
        door = pin.buildModelFromUrdf(str(self._urdf(P["door_urdf"])))
        if robot.nv != 8 or robot.joints[1].nv != 3:
            raise ValueError("robot URDF must give a planar base plus 5 arm joints")
        for i in range(1, robot.njoints):
            s = P["base_mass_scale"] if i == 1 else P["arm_mass_scale"]
            if s != 1.0:
                I = robot.inertias[i]
                robot.inertias[i] = pin.Inertia(I.mass * s, I.lever.copy(), I.inertia * s)
        # door leaf: uniform box
        jd = door.getJointId(_robot.DOOR_HINGE_JOINT)
        jh = door.getJointId(_robot.HANDLE_JOINT)
        m, w, hgt, t = P["door_mass"], P["door_width"], P["door_height"], P["door_thickness"]
        Ic = np.diag([m * (w * w + hgt * hgt) / 12, m * (t * t + hgt * hgt) / 12, m * (t * t + w * w) / 12])
        door.inertias[jd] = pin.Inertia(m, np.array([P["door_leaf_offset"], -w / 2, hgt / 2]), Ic)
        door.jointPlacements[jh] = pin.SE3(
            np.eye(3), np.array([0.0, -P["handle_distance"], P["handle_height"]])
        )
        Ih = door.inertias[jh]
        mh = P["handle_mass"]
        door.inertias[jh] = pin.Inertia(mh, np.zeros(3), Ih.inertia * (mh / Ih.mass))
        ftip = door.getFrameId(_robot.HANDLE_TIP_FRAME)
        door.frames[ftip].placement = pin.SE3(np.eye(3), np.array([0.0, P["handle_lever"], 0.0]))
        door.addFrame(
            pin.Frame(
                "grasp_anchor", jh, door.getFrameId("handle"), pin.SE3.Identity(), pin.FrameType.OP_FRAME
            )
        )
        c, s = math.cos(P["door_yaw"]), math.sin(P["door_yaw"])
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        wMd = pin.SE3(R, np.array([P["door_hinge_x"], P["door_hinge_y"], 0.0]))
        model = pin.appendModel(robot, door, 0, wMd)
        self.model = model
        self.data = model.createData()
        self.f_grip = model.getFrameId(_robot.GRIPPER_FRAME)
        self.f_M = model.getFrameId(_robot.ARM_BASE_FRAME)
        self.f_tip = model.getFrameId(_robot.HANDLE_TIP_FRAME)
        self.f_anchor = model.getFrameId("grasp_anchor")
        self.j_handle = model.getJointId(_robot.HANDLE_JOINT)
        self.j_door = model.getJointId(_robot.DOOR_HINGE_JOINT)
        self.j_root = 1
        self.f_base = model.getFrameId(_robot.BASE_FRAME)
        self.hinge_xy = np.array([P["door_hinge_x"], P["door_hinge_y"]])
        assert model.joints[self.j_door].idx_v == 8 and model.joints[self.j_handle].idx_v == 9
        self.q_lower = robot.lowerPositionLimit[4:9].copy()
        self.q_upper = robot.upperPositionLimit[4:9].copy()

    def _read_tunables(self):
        P = self.params
        self.cv = float(P["friction_viscous"])
        self.cc = float(P["friction_coulomb"])
        self.fsmooth = bool(P["friction_smooth"])
        self.fvs = float(P["friction_smooth_velocity"])
        self.fzero = float(P["friction_zero_velocity"])
        self.dA = float(P["disturbance_amplitude"])
        self.dw = float(P["disturbance_frequency"])
        self.klim = float(P["joint_limit_stiffness"])
        self.clim = float(P["joint_limit_damping"])
        self.cbase = float(P["base_damping"])
        self.cyaw = float(P["base_yaw_damping"])
        self.cdoor = float(P["door_damping"])
        self.kdoor = float(P["door_spring"])
        self.kh = float(P["handle_spring"])
        self.ch = float(P["handle_damping"])
        self.latch_thr = float(P["latch_threshold"])
        self.grasp_tol = float(P["grasp_tolerance"])
        w = float(P["baumgarte_omega"])
        self.bg_kp, self.bg_kd = w * w, 2.0 * w
        self.project = bool(P["constraint_projection"])
        self.substep = float(P["substep"])
        self.rw = float(P["wheel_radius"])
        self.track = float(P["track_width"])
        self._tunables_dirty = False

    def set_param(self, name, value):
        p = PARAM_BY_NAME[name]
        if self.initialized and not p.tunable:
            raise ValueError(f"parameter {name!r} is fixed after initialisation")
        self.params[name] = value
        if p.tunable:
            self._tunables_dirty = True

    def initialize(self, start_time=0.0):
        P = self.params
        key = tuple(
            P[p.name] for p in PARAMETERS if not p.tunable and not p.name.endswith("0") and "0[" not in p.name
        )
        if key != self._built_key:
            self._build_model()
            self._built_key = key
        self._read_tunables()
        self.integrator = str(P["integrator"]).lower()
        if self.integrator not in ("rk4", "solve_ivp"):
            raise ValueError(f"integrator must be 'rk4' or 'solve_ivp', not {P['integrator']!r}")
        self.time = float(start_time)
        y = np.zeros(NPOS + NVEL)
        y[IX], y[IY], y[ITH] = P["base_x0"], P["base_y0"], P["base_heading0"]
        y[IQ : IQ + 5] = [P[f"q0[{i + 1}]"] for i in range(5)]
        y[IDOOR], y[IHANDLE] = P["door_angle0"], P["handle_angle0"]
        y[IV], y[IW] = P["base_v0"], P["base_omega0"]
        y[IQD : IQD + 5] = [P[f"qd0[{i + 1}]"] for i in range(5)]
        self.y = y
        self.latched = bool(P["latch_enabled"]) and y[IDOOR] <= 0.0 and y[IHANDLE] > -self.latch_thr
        if self.latched:
            y[IDOOR] = 0.0
            y[IDOORD] = 0.0
        # buffers
        self.qp = np.zeros(self.model.nq)
        self.vp = np.zeros(self.model.nv)
        self.Q = np.zeros(self.model.nv)
        self.afull = np.zeros(self.model.nv)
        self.dy = np.zeros(NPOS + NVEL)
        self.lam = np.zeros(3)
        self._tau_list = self.tau.tolist()
        self._tw = self.tau_wheel.tolist()
        self._zero5 = np.zeros(5)
        self._k = [np.zeros(NPOS + NVEL) for _ in range(5)]
        # constraint rows for pinocchio's KKT solve: the frozen coordinates (unit rows), then the
        # 3 grasp rows; one set per (grasped, latched) combination, preallocated
        nv = self.model.nv
        self._cons = {}
        for grasped in (False, True):
            for latched in (False, True):
                frozen = [1, 8] if latched else [1]
                C = np.zeros((len(frozen) + (3 if grasped else 0), nv))
                for r, c in enumerate(frozen):
                    C[r, c] = 1.0
                self._cons[grasped, latched] = (
                    C,
                    np.zeros(C.shape[0]),
                    np.zeros(C.shape[0]),
                    len(frozen),
                    C[len(frozen) :],
                )
        self.err = [0.0, 0.0, 0.0]
        self.edot = [0.0, 0.0, 0.0]
        self._outs_real = None
        self._outs_bool = None
        self.grasped = False
        self.grasp_refused = False
        self._grasp_prev = False
        self.anchor_local = np.zeros(3)
        self._set_active()
        self.initialized = True
        if P["grasp0"]:
            self.grasp = True
        self._handle_grasp()
        self._update_outputs()

    def _set_active(self):
        """Frozen velocity coordinates: the lateral base speed (always) and the door (latched).

        The dynamics are solved in all 10 Pinocchio coordinates with each frozen coordinate held
        by a unit constraint row (zero acceleration) in the same KKT system as the grasp; this is
        the reduction by the selection N (the frozen rows' multipliers are the discarded reactions).
        """
        self._select_constraints()

    def _select_constraints(self):
        """Constraint rows for the current (grasped, latched) combination."""
        self._C, self._drift, self._rdrift, self._nfrozen, self._Jv = self._cons[
            bool(self.grasped), bool(self.latched)
        ]
        self._cache_valid = False

    def _load(self, yl):
        """Pinocchio configuration and velocity from the state (as a list)."""
        th = yl[ITH]
        self.qp[:] = [yl[IX], yl[IY], math.cos(th), math.sin(th), *yl[IQ : IQ + 7]]
        self.vp[:] = [yl[IV], 0.0, *yl[IW:]]

    def _terms(self, yl):
        """State-dependent terms in ``self.data``: M and h and, when grasped, the constraint
        Jacobian J (in the constraint rows), the residual err and its rate edot (lists) and the
        drift gamma + 2 w edot + w^2 err."""
        model, data = self.model, self.data
        qp, vp = self.qp, self.vp
        th = yl[ITH]
        qp[:] = [yl[IX], yl[IY], math.cos(th), math.sin(th), *yl[IQ : IQ + 7]]
        vp[:] = [yl[IV], 0.0, *yl[IW:]]
        if not self.grasped:
            pin.crba(model, data, qp)
            pin.nonLinearEffects(model, data, qp, vp)
            return
        pin.computeAllTerms(model, data, qp, vp)  # M, h, kinematics with zero acceleration, J
        fg, fa = self.f_grip, self.f_anchor
        Jv = self._Jv
        np.subtract(
            pin.getFrameJacobian(model, data, fg, _LWA)[:3],
            pin.getFrameJacobian(model, data, fa, _LWA)[:3],
            out=Jv,
        )
        if self.latched:
            Jv[:, 8] = 0.0  # the door does not move while latched
        g0, g1, g2 = (
            pin.getFrameClassicalAcceleration(model, data, fg, _LWA).linear
            - pin.getFrameClassicalAcceleration(model, data, fa, _LWA).linear
        ).tolist()
        e0, e1, e2 = self.err = (
            pin.updateFramePlacement(model, data, fg).translation
            - pin.updateFramePlacement(model, data, fa).translation
        ).tolist()
        d0, d1, d2 = self.edot = (Jv @ vp).tolist()
        kp, kd = self.bg_kp, self.bg_kd
        # J a = -(gamma + kd edot + kp err): pinocchio's drift convention is J a + drift = 0
        self._drift[self._nfrozen :] = [
            g0 + kd * d0 + kp * e0,
            g1 + kd * d1 + kp * e1,
            g2 + kd * d2 + kp * e2,
        ]

    def _forces(self, t, yl):
        """Generalised forces (10 Pinocchio coordinates, into self.Q) from the inputs, friction,
        disturbance, soft limits, hinge and handle. Scalar Python on purpose: for 5 joints it is
        faster than a chain of small numpy operations."""
        cv, cc, fz = self.cv, self.cc, self.fzero
        dist = self.dA * math.sin(self.dw * t) if self.dA != 0.0 else 0.0
        qd = yl[IQD : IQD + 5]
        fa = [ti - cv * w - dist for ti, w in zip(self._tau_list, qd)]
        if cc != 0.0:
            if self.fsmooth:
                vs = self.fvs
                fa = [f - cc * math.tanh(w / vs) for f, w in zip(fa, qd)]
            else:
                fa = [f - cc if w > fz else (f + cc if w < -fz else f) for f, w in zip(fa, qd)]
        if self.klim != 0.0:
            q = yl[IQ : IQ + 5]
            for i in range(5):
                pen = min(q[i] - self.q_lower[i], 0.0) + max(q[i] - self.q_upper[i], 0.0)
                if pen != 0.0:
                    fa[i] -= self.klim * pen + self.clim * qd[i]
        tl, tr = self._tw
        rw = self.rw
        Q = self.Q
        Q[:] = [
            (tl + tr) / rw - self.cbase * yl[IV],
            0.0,
            (tr - tl) * 0.5 * self.track / rw - self.cyaw * yl[IW],
            *fa,
            0.0 if self.latched else -self.cdoor * yl[IDOORD] - self.kdoor * yl[IDOOR],
            -self.kh * yl[IHANDLE] - self.ch * yl[IHANDLED],
        ]
        return Q

    def _accel(self, t, yl):
        """Accelerations in the 10 Pinocchio velocity coordinates (a list; the frozen ones are 0)
        from the terms in ``self.data``; sets self.lam when grasped. One KKT solve in Pinocchio
        (sparse Cholesky of M, Schur complement of the constraint rows)."""
        a = pin.forwardDynamics(self.model, self.data, self._forces(t, yl), self._C, self._drift).tolist()
        if self.grasped:
            self.lam = self.data.lambda_c[self._nfrozen :].copy()
        a[1] = 0.0
        if self.latched:
            a[8] = 0.0
        return a

    def _deriv(self, t, y, out=None):
        """dy/dt at (t, y) into ``out``: the free-motion terms, forces and KKT solve inlined
        (this is the hot path: four calls per RK4 sub-step)."""
        yl = y.tolist()
        model, data = self.model, self.data
        if not self._cache_valid:
            if self.grasped:
                self._terms(yl)
            else:
                qp, vp = self.qp, self.vp
                th = yl[ITH]
                qp[:] = [yl[IX], yl[IY], math.cos(th), math.sin(th), *yl[IQ : IQ + 7]]
                vp[:] = [yl[IV], 0.0, *yl[IW:]]
                pin.crba(model, data, qp)
                pin.nonLinearEffects(model, data, qp, vp)
        self._cache_valid = False
        a = pin.forwardDynamics(model, data, self._forces(t, yl), self._C, self._drift).tolist()
        if self.grasped:
            self.lam = data.lambda_c[self._nfrozen :].copy()
        v, th = yl[IV], yl[ITH]
        dy = np.empty(NPOS + NVEL) if out is None else out
        if self.latched:
            a[8] = 0.0
        dy[:] = [v * math.cos(th), v * math.sin(th), yl[IW], *yl[IQD:], a[0], a[2], *a[3:]]
        return dy

    def _ensure_terms(self):
        if not self._cache_valid:
            self._terms(self.y.tolist())
            self._cache_valid = True

    # ------------------------------------------------------------ stepping
    def do_step(self, t, h):
        """Advance from t to t + h with the inputs held. Returns True on success."""
        if self._tunables_dirty:
            self._read_tunables()
            self._cache_valid = False
        self._handle_grasp()
        self._tau_list = self.tau.tolist()
        self._tw = self.tau_wheel.tolist()
        if self.integrator == "rk4":
            n = max(1, int(math.ceil(h / self.substep - 1e-9)))
            dt = h / n
            hdt = 0.5 * dt
            k1, k2, k3, k4, yt = self._k
            for k in range(n):
                y = self.y
                tk = t + k * dt
                self._deriv(tk, y, k1)  # uses the cached terms of y when valid
                np.multiply(k1, hdt, out=yt)
                yt += y
                self._deriv(tk + hdt, yt, k2)
                np.multiply(k2, hdt, out=yt)
                yt += y
                self._deriv(tk + hdt, yt, k3)
                np.multiply(k3, dt, out=yt)
                yt += y
                self._deriv(tk + dt, yt, k4)
                k2 += k3
                k2 *= 2.0
                k2 += k1
                k2 += k4
                k2 *= dt / 6.0
                np.add(y, k2, out=self.y)
                self.time = tk + dt
                self._after_substep()
        else:
            from scipy.integrate import solve_ivp

            P = self.params
            sol = solve_ivp(
                lambda tt, yy: self._deriv(tt, yy),
                (t, t + h),
                self.y,
                method=str(P["ivp_method"]),
                rtol=float(P["ivp_rtol"]),
                atol=float(P["ivp_atol"]),
            )
            if not sol.success:
                self.log(f"solve_ivp failed at t={t}: {sol.message}", "error")
                return False
            self.y = sol.y[:, -1].copy()
            self._cache_valid = False
            self.time = t + h
            self._after_substep()
        self.time = t + h
        self._update_outputs()
        return True

    def _after_substep(self):
        y = self.y
        # latch and door stop (before the projection, which then repairs the grasp)
        if self.latched:
            if y[IHANDLE] <= -self.latch_thr:
                self.latched = False
                self._set_active()
                self.log(f"t={self.time:.4f}: latch released (handle {math.degrees(y[IHANDLE]):.1f} deg)")
        else:
            if y[IDOOR] < 0.0 or (y[IDOOR] == 0.0 and y[IDOORD] < 0.0):
                y[IDOOR] = 0.0
                if y[IDOORD] < 0.0:
                    y[IDOORD] = 0.0
                self._cache_valid = False
            if self.params["latch_enabled"] and y[IDOOR] <= 0.0 and y[IHANDLE] > -self.latch_thr:
                y[IDOOR] = 0.0
                y[IDOORD] = 0.0
                self.latched = True
                self._set_active()
                self.log(f"t={self.time:.4f}: latch closed")
        # terms at the new state: the next stage 1 (or the outputs) reuse them
        self._cache_valid = False
        self._ensure_terms()
        if self.grasped and self.project:
            e0, e1, e2 = self.err
            d0, d1, d2 = self.edot
            if max(abs(e0), abs(e1), abs(e2)) > 1e-10 or max(abs(d0), abs(d1), abs(d2)) > 1e-9:
                self._project()
                self._ensure_terms()

    def _constraint_correction(self, r):
        """-M^-1 J^T (J M^-1 J^T)^-1 r along the admissible motions (frozen coordinates held),
        in the 10 velocity coordinates (terms must be current): the KKT solve with a zero
        right-hand side (tau = h) and the drift r on the grasp rows."""
        rd = self._rdrift
        rd[self._nfrozen :] = r
        data = self.data
        dv = pin.forwardDynamics(self.model, data, data.nle.copy(), self._C, rd).tolist()
        dv[1] = 0.0
        if self.latched:
            dv[8] = 0.0
        return dv

    def _apply_increment(self, dq=None, dv=None):
        y = self.y
        if dq is not None:
            # dq[0] is a forward displacement, dq[2] a heading change, dq[3:] joint increments
            th = y[ITH]
            y[IX] += dq[0] * math.cos(th)
            y[IY] += dq[0] * math.sin(th)
            y[ITH] += dq[2]
            y[IQ : IQ + 7] += dq[3:10]
        if dv is not None:
            y[IV] += dv[0]
            y[IW] += dv[2]
            y[IQD : IQD + 7] += dv[3:10]
        self._cache_valid = False

    def _project(self):
        """One Gauss-Newton step on the positions (mass-weighted, along admissible motions) and
        an exact projection of the velocities onto J v = 0. Uses the current terms."""
        self._apply_increment(self._constraint_correction(self.err), self._constraint_correction(self.edot))

    def _handle_grasp(self):
        cmd = bool(self.grasp)
        if not cmd:
            if self.grasped:
                self.grasped = False
                self._select_constraints()
                self.log(f"t={self.time:.4f}: grasp released")
            self.grasp_refused = False
            self.lam[:] = 0.0
            self._grasp_prev = False
            return
        if self.grasped:
            return
        # commanded and not grasped: try to close
        model, data = self.model, self.data
        self._load(self.y.tolist())
        pin.framesForwardKinematics(model, data, self.qp)
        oMg = data.oMf[self.f_grip]
        oMt = data.oMf[self.f_tip]
        dist = float(np.linalg.norm(oMg.translation - oMt.translation))
        if dist <= self.grasp_tol:
            oMh = data.oMi[self.j_handle]
            local = oMh.actInv(oMg.translation)
            model.frames[self.f_anchor].placement = pin.SE3(np.eye(3), local)
            self.anchor_local = local.copy()
            self.grasped = True
            self.grasp_refused = False
            self._select_constraints()
            # plastic impact: remove the relative velocity at the grasp point
            self._terms(self.y.tolist())
            self._apply_increment(dv=self._constraint_correction(self.edot))
            self.log(f"t={self.time:.4f}: grasp closed ({dist * 1000:.2f} mm from the handle tip)")
        else:
            if not self.grasp_refused:
                self.log(
                    f"t={self.time:.4f}: grasp refused: gripper {dist * 1000:.1f} mm from the handle tip "
                    f"(tolerance {self.grasp_tol * 1000:.1f} mm)",
                    "warning",
                )
            self.grasp_refused = True
        self._grasp_prev = cmd

    # ------------------------------------------------------------- outputs
    def _update_outputs(self):
        """End-of-step outputs. The constraint force (which depends on the inputs held during the
        step) is computed now; the state-only outputs lazily, on the first ``refresh()``."""
        y = self.y
        if not math.isfinite(y @ y):
            raise FloatingPointError(
                f"non-finite state at t={self.time} (singular mass matrix or constraint Jacobian?)"
            )
        self._ensure_terms()  # also kept for the next step's first stage
        self.q = y[IQ : IQ + 5]
        self.qd = y[IQD : IQD + 5]
        self.base_pose = y[IX : ITH + 1]
        self.base_vel = y[IV : IW + 1]
        self.handle_angle = float(y[IHANDLE])
        self.door_angle = float(y[IDOOR])
        self.latch_closed = bool(self.latched)
        if self.grasped:
            self._tau_list = self.tau.tolist()
            self._tw = self.tau_wheel.tolist()
            self._accel(self.time, y.tolist())
            lam = self.lam
            self.contact_force_norm = float(math.sqrt(lam @ lam))
            e0, e1, e2 = self.err
            self.constraint_residual = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            self.tau_contact = lam @ self._Jv[:, 3:8]
        else:
            self.contact_force_norm = 0.0
            self.constraint_residual = 0.0
            self.tau_contact = self._zero5
        self._out_dirty = True

    def refresh(self):
        """Compute the state-only outputs (kinematics, energy, contact-force components) and the
        flat output lists of ``output_values``. Once per step, on first use."""
        if not self._out_dirty:
            return self
        self._out_dirty = False
        yl = self.y.tolist()
        # the kinematics below overwrite placements and velocities in self.data but not M and h,
        # which are all that the cached terms of this state (the next stage 1) need
        model, data = self.model, self.data
        qp, vp = self.qp, self.vp
        self._load(yl)
        pin.forwardKinematics(model, data, qp, vp)
        Mg = pin.updateFramePlacement(model, data, self.f_M).actInv(
            pin.updateFramePlacement(model, data, self.f_grip)
        )  # gripper in {M}
        ee_pos = Mg.translation.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = Mg.rotation.tolist()
        # ZYZ Euler angles, as robot.zyz_euler
        c = min(1.0, max(-1.0, r22))
        sb = math.hypot(r02, r12)
        if sb > 1e-12:
            ee_euler = [math.atan2(r12, r02), math.atan2(sb, c), math.atan2(r21, -r20)]
        else:
            ee_euler = [0.0, math.atan2(sb, c), math.atan2(r10, r00) if c > 0 else math.atan2(-r10, -r00)]
        lat = pin.getFrameVelocity(model, data, self.f_base, pin.LOCAL).linear[1]
        ke = pin.computeKineticEnergy(model, data)  # from the kinematics above
        if self.grasped:
            l0, l1, l2 = self.lam.tolist()  # -lam: the force of the gripper on the handle, world axes
            pa0, pa1, _ = pin.updateFramePlacement(model, data, self.f_anchor).translation.tolist()
            r0, r1 = pa0 - self.hinge_xy[0], pa1 - self.hinge_xy[1]
            nr = math.hypot(r0, r1)
            er0, er1 = r0 / nr, r1 / nr
            # radial er, tangential et = (-z) x er (the opening direction), vertical
            cf = [-l0 * er0 - l1 * er1, -l0 * er1 + l1 * er0, -l2]
        else:
            cf = [0.0, 0.0, 0.0]
        pe = pin.computePotentialEnergy(model, data)  # from the kinematics above
        energy = ke + pe + 0.5 * self.kh * yl[IHANDLE] ** 2 + 0.5 * self.kdoor * yl[IDOOR] ** 2
        self.ee_pos = np.array(ee_pos)
        self.ee_euler = np.array(ee_euler)
        self.base_lateral_velocity = float(lat)
        self.contact_force = np.array(cf)
        self.energy = energy
        self._outs_real = [
            *yl[IQ : IQ + 5],
            *yl[IQD : IQD + 5],
            *yl[IX : ITH + 1],
            yl[IV],
            yl[IW],
            self.base_lateral_velocity,
            *ee_pos,
            *ee_euler,
            *cf,
            self.contact_force_norm,
            self.constraint_residual,
            self.handle_angle,
            self.door_angle,
            energy,
            *self.tau_contact.tolist(),
        ]
        self._outs_bool = [bool(self.latched), bool(self.grasped), bool(self.grasp_refused)]
        return self

    def output_values(self):
        """All outputs as two flat lists, (reals, booleans), in the order of ``REAL_OUTPUTS`` /
        ``BOOL_OUTPUTS`` (the FMU wrappers serve their getters from these); built once per step.
        The lists are the plant's own: do not modify them."""
        if self._out_dirty:
            self.refresh()
        return self._outs_real, self._outs_bool

    # convenience for tests and tools
    def gripper_to_handle_distance(self):
        model, data = self.model, self.data
        self._load(self.y.tolist())
        pin.framesForwardKinematics(model, data, self.qp)
        return float(np.linalg.norm(data.oMf[self.f_grip].translation - data.oMf[self.f_tip].translation))

    def handle_tip_in_M(self):
        """Handle tip position in {M} at the current state."""
        model, data = self.model, self.data
        self._load(self.y.tolist())
        pin.framesForwardKinematics(model, data, self.qp)
        oMM = data.oMf[self.f_M]
        return oMM.actInv(data.oMf[self.f_tip].translation).copy()


# FMU ports: (name, size (0 = scalar), type, unit, description); arrays become name[1..size]
INPUT_PORTS = (
    ("tau", 5, "real", "N.m", "arm joint torques"),
    ("tau_wheel", 2, "real", "N.m", "wheel torques (left, right)"),
    ("grasp", 0, "bool", "", "close the gripper on the handle (true) / release (false)"),
)
OUTPUT_PORTS = (
    ("q", 5, "real", "rad", "arm joint angles"),
    ("qd", 5, "real", "rad/s", "arm joint velocities"),
    ("base_pose", 3, "real", "m|m|rad", "base x, y, heading in the world"),
    ("base_vel", 2, "real", "m/s|rad/s", "base forward speed, yaw rate"),
    ("base_lateral_velocity", 0, "real", "m/s", "lateral velocity of the axle midpoint (no-slip check)"),
    ("ee_pos", 3, "real", "m", "gripper position in the arm base frame {M}"),
    ("ee_euler", 3, "real", "rad", "gripper ZYZ Euler angles relative to {M}"),
    ("contact_force", 3, "real", "N", "gripper force on the handle: radial, tangential (opening), vertical"),
    ("contact_force_norm", 0, "real", "N", "norm of the contact force"),
    ("constraint_residual", 0, "real", "m", "grasp constraint position residual"),
    ("handle_angle", 0, "real", "rad", "handle angle (< 0 pressed down)"),
    ("door_angle", 0, "real", "rad", "door opening angle (> 0 towards the robot)"),
    ("latch_closed", 0, "bool", "", "the latch holds the door"),
    ("grasped", 0, "bool", "", "the gripper holds the handle"),
    ("grasp_refused", 0, "bool", "", "grasp commanded but the gripper is out of tolerance"),
    ("energy", 0, "real", "J", "total mechanical energy (kinetic + gravity + springs)"),
    ("tau_contact", 5, "real", "N.m", "joint-space contact torque J^T lambda on the arm joints"),
)

# scalar output names (arrays flattened as name[1..n]) in OUTPUT_PORTS order, per type
REAL_OUTPUTS = tuple(
    nm if n == 0 else f"{nm}[{i + 1}]"
    for nm, n, typ, _, _ in OUTPUT_PORTS
    if typ == "real"
    for i in range(max(n, 1))
)
BOOL_OUTPUTS = tuple(nm for nm, n, typ, _, _ in OUTPUT_PORTS if typ == "bool")

OUTPUTS = (
    "q",
    "qd",
    "base_pose",
    "base_vel",
    "base_lateral_velocity",
    "ee_pos",
    "ee_euler",
    "contact_force",
    "contact_force_norm",
    "constraint_residual",
    "handle_angle",
    "door_angle",
    "latch_closed",
    "grasped",
    "grasp_refused",
    "energy",
    "tau_contact",
)
