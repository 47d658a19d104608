"""The door-and-robot plant: a differential-drive mobile manipulator that can grasp a door handle.

Plain Python + numpy + Pinocchio; no FMI here (``plant_fmu.py`` / ``plant_fmu3.py`` wrap it).
This module imports nothing from ``cosim`` but its siblings ``robot`` and ``plant_core`` (relative
imports), so the FMU build copies them, ``urdf/`` and the compiled core into a package of its own
inside the FMU's resources.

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

Native core: on the paths it covers (fixed-step RK4, no hybrid events, free or welded grasp) the
whole ``do_step`` -- the same stages, forces, latch logic, projection and outputs -- is one call
into ``libplant_core.so`` (``plant_core.cpp``, bound by ``plant_core.py``), which agrees with this
Python code to round-off. With hybrid events or the compliant grasp the core computes only
``_deriv`` (``dr_deriv``: terms, contact kinematics, forces, KKT solve in the modes Python pushes
when they change); event location, mode switching and anchor updates stay here. ``core_status``
says which path runs (docs/plant.md, "Native core").
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from . import plant_core as _plant_core  # siblings both in cosim.door and in the FMU's copy
from . import robot as _robot

_LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Param:
    name: str
    default: bool | int | float | str  # its type gives the kind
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
    Param(
        "rolling_resistance",
        0.0,
        "N",
        "wheel rolling resistance (smoothed Coulomb force on the forward speed)",
        True,
    ),
    Param("rolling_resistance_velocity", 0.01, "m/s", "speed scale of the rolling-resistance tanh", True),
    Param("wheel_torque_max", 0.0, "N.m", "wheel motor torque limit (0 = none)", True),
    *(
        Param(f"tau_max[{i + 1}]", 0.0, "N.m", f"joint {i + 1} motor torque limit (0 = none)", True)
        for i in range(5)
    ),
    Param("payload_mass", 0.0, "kg", "unknown payload carried at the gripper (a point mass at the tool tip)"),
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
    Param(
        "friction_stick_slip",
        False,
        "",
        "Coulomb friction with stiction: a sticking joint is held by a constraint row whose multiplier "
        "is the friction torque; sticking and slipping switch at located events (False: c_c sgn(qd) at "
        "every evaluation, the paper's model, or tanh with friction_smooth)",
    ),
    Param(
        "friction_static", -1.0, "N.m", "breakaway (static) joint friction in 'stick_slip' (< 0: = c_c)", True
    ),
    Param(
        "event_tolerance", 1e-12, "s", "time tolerance of the located events (stick/slip, stops, latch)", True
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
    Param(
        "door_closer_preload",
        0.0,
        "N.m",
        "door closer: constant closing torque at the hinge (0 = none)",
        True,
    ),
    Param("door_friction", 0.0, "N.m", "Coulomb friction torque of the hinge (0 = none)", True),
    Param(
        "door_stop_unilateral",
        False,
        "",
        "the door stop as a constraint that only pushes (plastic impact on arrival, released when its "
        "multiplier would pull); False: door angle and rate clipped at 0 (the baseline)",
    ),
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
    Param(
        "handle_preload",
        0.0,
        "N.m",
        "handle return-spring preload (pushes the handle up onto its upper stop)",
        True,
    ),
    Param("handle_friction", 0.0, "N.m", "Coulomb friction torque of the handle spindle", True),
    Param(
        "latch_friction",
        0.0,
        "N.m",
        "extra Coulomb friction on the handle while the latch bolt is engaged",
        True,
    ),
    Param("handle_stops", False, "", "unilateral handle stops at handle_stop_lower / handle_stop_upper"),
    Param("handle_stop_lower", math.radians(-70.0), "rad", "lowest handle angle (pressed fully down)"),
    Param("handle_stop_upper", 0.0, "rad", "highest handle angle (rest position)"),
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
    Param(
        "grasp_compliant",
        False,
        "",
        "compliant grasp: a spring-damper contact that only presses on the lever until the clench, a "
        "grip force that builds up over the clench, Coulomb slip (False: the rigid 3-row weld, baseline)",
    ),
    Param("grasp_stiffness", 2.0e4, "N/m", "compliant grasp: contact stiffness", True),
    Param("grasp_damping", 150.0, "N.s/m", "compliant grasp: contact damping", True),
    Param(
        "grasp_clench_delay",
        7.0,
        "s",
        "compliant grasp: time from the grasp to the start of the clench",
        True,
    ),
    Param("grasp_clench_time", 1.0, "s", "compliant grasp: duration of the grip-force ramp", True),
    Param("grasp_force", 40.0, "N", "compliant grasp: full grip (squeeze) force", True),
    Param(
        "grasp_friction",
        0.8,
        "1",
        "compliant grasp: friction coefficient mu of the fingers on the lever",
        True,
    ),
    # force sensor
    Param("force_sensor_noise", 0.0, "N", "std of white noise on contact_force_measured (per sample)", True),
    Param(
        "force_sensor_cutoff", 0.0, "Hz", "first-order low-pass of contact_force_measured (0 = none)", True
    ),
    Param("force_sensor_seed", 1, "", "seed of the force-sensor noise"),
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
_EV_VEL_TOL = 1e-10  # rad/s: a slipping coordinate sticks once its velocity has changed sign by this
_EV_FORCE_TOL = 1e-9  # N.m: a hold is released once its multiplier leaves its range by this
IX, IY, ITH, IQ, IDOOR, IHANDLE = 0, 1, 2, 3, 8, 9
IV, IW, IQD, IDOORD, IHANDLED = 10, 11, 12, 17, 18


class DoorRobotPlant:
    """The plant. Set ``params`` (dict), call ``initialize()``, then set inputs and ``do_step``.

    Inputs: ``tau`` (5,), ``tau_wheel`` (2,), ``grasp`` (bool). Outputs are attributes updated by
    ``initialize`` and every ``do_step`` (see ``OUTPUTS``).
    """

    def __init__(self, urdf_dir=None, log=None, core=None):
        """``core``: the native core's library (a path), False for the Python path, None to use
        ``plant_core.library_path()`` (``$DOORROBOT_PLANT_CORE`` or the library beside the module)."""
        self.urdf_dir = pathlib.Path(urdf_dir) if urdf_dir else _robot.URDF_DIR
        self.log = log or (lambda msg, level="info": None)
        self.core_spec = core
        self._native = None  # plant_core.NativeCore while the native path is active
        self._native_model = None  # the model the core holds a copy of
        # the core for single derivatives (hybrid / compliant paths: _deriv only), and whether the
        # modes it holds are stale (set by every mode change: _select_constraints, _update_anchor)
        self._nderiv = None
        self._nd_dirty = True
        # the (_tau_list, _tw) lists last copied into the core
        self._nd_inputs: tuple[list[float] | None, list[float] | None] = (None, None)
        self.core_status = ""  # "native" or "python (<why>)", set by initialize
        # by name, each value of its parameter's kind (bool, int, real or str; set_param may hold
        # any value the FMU was given until initialize reads it)
        self.params: dict[str, Any] = {p.name: p.default for p in PARAMETERS}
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
        mp = float(P["payload_mass"])
        if mp > 0.0:
            fg = robot.frames[robot.getFrameId(_robot.GRIPPER_FRAME)]
            jp = fg.parentJoint
            lever = fg.placement.translation.copy()
            robot.inertias[jp] = robot.inertias[jp] + pin.Inertia(mp, lever, np.eye(3) * mp * 1e-4)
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
        self.stick_slip = bool(P["friction_stick_slip"])
        fs = float(P["friction_static"])
        self.fstatic = self.cc if fs < 0 else fs
        self.door_closer = float(P["door_closer_preload"])
        self.door_fric = float(P["door_friction"])
        self.h_preload = float(P["handle_preload"])
        self.h_fric = float(P["handle_friction"])
        self.latch_fric = float(P["latch_friction"])
        self.ev_tol = float(P["event_tolerance"])
        self.crr = float(P["rolling_resistance"])
        self.crr_v = float(P["rolling_resistance_velocity"])
        self.tw_max = float(P["wheel_torque_max"])
        self.tau_max = [float(P[f"tau_max[{i + 1}]"]) for i in range(5)]
        self._sat = bool(self.tw_max > 0 or any(v > 0 for v in self.tau_max))
        self.g_k = float(P["grasp_stiffness"])
        self.g_c = float(P["grasp_damping"])
        self.g_delay = float(P["grasp_clench_delay"])
        self.g_ramp = float(P["grasp_clench_time"])
        self.g_force = float(P["grasp_force"])
        self.g_mu = float(P["grasp_friction"])
        self.fs_noise = float(P["force_sensor_noise"])
        self.fs_fc = float(P["force_sensor_cutoff"])
        self._update_extra_flag()
        self._tunables_dirty = False
        native, nderiv = getattr(self, "_native", None), getattr(self, "_nderiv", None)
        if native is not None:
            native.set_params(self)
        if nderiv is not None:
            nderiv.set_params(self)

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
        self._Jrel = np.zeros((3, self.model.nv))
        self._d = np.zeros(3)
        self._dd = np.zeros(3)
        self._n_press = np.array([0.0, 0.0, -1.0])
        self._contact_state = (False, 0.0, 0.0)
        # constraint rows for pinocchio's KKT solve: the frozen coordinates (unit rows), then the
        # 3 grasp rows; one set per (grasped, latched) combination, preallocated
        nv = self.model.nv
        self._cons = {}
        for grasped in (False, True):
            for latched in (False, True):
                frozen = [1, 8] if latched else [1]
                C = np.zeros((len(frozen) + (3 if grasped else 0), nv), order="F")  # Eigen's layout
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
        # hybrid (event) mode: stick/slip, unilateral door stop, handle stops
        self.door_stop = "unilateral" if P["door_stop_unilateral"] else "clamp"
        self.h_stops = bool(P["handle_stops"])
        self.h_lo, self.h_hi = float(P["handle_stop_lower"]), float(P["handle_stop_upper"])
        self.hybrid = self.stick_slip or self.door_stop == "unilateral" or self.h_stops
        if self.hybrid:
            self.door_stop = "unilateral"  # events handle the stop whenever any hold is on
        self._scratch = np.zeros(NPOS + NVEL)
        self._update_extra_flag()
        if self.hybrid and self.integrator != "rk4":
            raise ValueError(
                "friction_stick_slip, door_stop_unilateral and handle_stops need integrator 'rk4'"
            )
        self.locks = {}  # Pinocchio velocity index -> "stick" | "lo" | "hi" (held by a constraint row)
        self.slip_dir = {}  # velocity index -> +1 / -1 while slipping (Coulomb coordinates)
        self.impulses = []  # (time, coordinate, impulse, kinetic energy lost) of the stop impacts
        self.n_events = 0
        self._cons_cache = {}
        self.compliant = bool(P["grasp_compliant"])
        self.welded = False
        self.t_grasp = 0.0
        self.grip_force = 0.0
        self.grasp_slip = 0.0
        self.grasp_contact = False
        self._rng = np.random.default_rng(int(P["force_sensor_seed"]))
        self._cf_meas: np.ndarray | None = None  # the force sensor's last sample (None: none yet)
        self._sensor_pending = True
        self._last_h = 1e-3
        self.handle_lever = float(P["handle_lever"])
        self.latch_enabled = bool(P["latch_enabled"])
        self.hinge_x, self.hinge_y = (float(v) for v in self.hinge_xy)
        self.door_stop_torque = 0.0
        self._set_active()
        self._select_core()
        self.initialized = True
        if self.hybrid:
            self._init_modes()
        if P["grasp0"]:
            self.grasp = True
        self._handle_grasp()
        self._update_outputs()

    def _select_core(self):
        """The native core with fixed-step RK4, else the Python path. Not hybrid and with a rigid
        grasp it does whole steps (``_native``); hybrid or with a compliant grasp only the state
        derivatives (``_nderiv``: the event and mode logic stays in Python). ``core_status`` says
        which (and why not native); a change is logged."""
        why = ""
        if self.core_spec is False:
            why = "core=False"
        elif self.integrator != "rk4":
            why = "integrator solve_ivp not covered by the core"
        per_deriv = self.hybrid or self.compliant
        native = None
        if not why:
            current = self._native if self._native is not None else self._nderiv
            if current is not None and self._native_model is self.model:
                native = current
            else:
                lib, why = _plant_core.load(
                    None if self.core_spec is None else self.core_spec, len(REAL_OUTPUTS)
                )
                if lib is not None:
                    frames = (self.f_grip, self.f_anchor, self.f_M, self.f_base)
                    native = _plant_core.NativeCore(lib, self.model, frames, len(REAL_OUTPUTS))
        self._native = native if not per_deriv else None
        self._nderiv = native if per_deriv else None
        self._nd_dirty = True
        self._nd_inputs = (None, None)
        if native is None:
            status = f"python ({why})"
            if status != self.core_status:
                self.log(f"plant core: Python path ({why})")
        else:
            status = "native"
            scope = "derivatives; events and modes in Python" if per_deriv else "whole steps"
            if (status, per_deriv) != (self.core_status, getattr(self, "_core_per_deriv", None)):
                self.log(f"plant core: native ({native.lib._name}; {scope})")
            self._native_model = self.model
            native.set_params(self)
            if not per_deriv:
                native.bind_state(self.y)
                self.lam = native.out[len(REAL_OUTPUTS) :]  # lambda, written by every native call
        self._core_per_deriv = per_deriv if native is not None else None
        self.core_status = status

    def _set_active(self):
        """Frozen velocity coordinates: the lateral base speed (always) and the door (latched).

        The dynamics are solved in all 10 Pinocchio coordinates with each frozen coordinate held
        by a unit constraint row (zero acceleration) in the same KKT system as the grasp; this is
        the reduction by the selection N (the frozen rows' multipliers are the discarded reactions).
        """
        self._select_constraints()

    def _select_constraints(self):
        """Constraint rows for the current (grasped, latched) combination (and, in hybrid mode, the
        coordinates held by stiction or a stop)."""
        if not getattr(self, "hybrid", False) or not self.locks:
            self._C, self._drift, self._rdrift, self._nfrozen, self._Jv = self._cons[
                bool(self.welded), bool(self.latched)
            ]
            self._frozen: tuple[int, ...] = (1, 8) if self.latched else (1,)
        else:
            held = {1} | set(self.locks)
            if self.latched:
                held.add(8)
            frozen = tuple(sorted(held))
            key = (bool(self.welded), frozen)
            entry = self._cons_cache.get(key)
            if entry is None:
                nv = self.model.nv
                C = np.zeros((len(frozen) + (3 if self.welded else 0), nv), order="F")
                for r, c in enumerate(frozen):
                    C[r, c] = 1.0
                entry = (C, np.zeros(C.shape[0]), np.zeros(C.shape[0]), len(frozen), C[len(frozen) :])
                self._cons_cache[key] = entry
            self._C, self._drift, self._rdrift, self._nfrozen, self._Jv = entry
            self._frozen = frozen
        self._cache_valid = False
        self._nd_dirty = True  # the per-derivative core needs the new modes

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
        if not self.welded:  # compliant grasp: contact kinematics
            self._contact_kinematics()
            return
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

    def _contact_kinematics(self):
        """Compliant grasp (terms current): deflection d = p_gripper - p_anchor, its rate, the
        relative Jacobian and the pressing direction n (the anchor's motion for a decreasing
        handle angle: pushing the lever down)."""
        model, data = self.model, self.data
        Jg = pin.getFrameJacobian(model, data, self.f_grip, _LWA)[:3]
        Ja = pin.getFrameJacobian(model, data, self.f_anchor, _LWA)[:3]
        Jr = self._Jrel
        np.subtract(Jg, Ja, out=Jr)
        n = -Ja[:, 9]
        self._n_press = n / math.sqrt(float(n @ n))
        d = (
            pin.updateFramePlacement(model, data, self.f_grip).translation
            - pin.updateFramePlacement(model, data, self.f_anchor).translation
        )
        self.err = d.tolist()
        self._d = d
        self._dd = Jr @ self.vp
        self.edot = self._dd.tolist()

    def _grip(self, t):
        """Grip (squeeze) force at time t: 0 until the clench starts, then a Hermite ramp."""
        t0 = self.t_grasp + self.g_delay
        if t <= t0:
            return 0.0
        if self.g_ramp <= 0 or t >= t0 + self.g_ramp:
            return self.g_force
        u = (t - t0) / self.g_ramp
        return self.g_force * (3 * u * u - 2 * u**3)

    def _contact_force(self, t):
        """Force of the gripper on the handle (world axes) of the compliant grasp: spring-damper
        on the deflection; before the clench only while it presses on the lever (unilateral along
        n), the part across n limited to mu times the normal load (grip force + pressing)."""
        f = self.g_k * self._d + self.g_c * self._dd
        n = self._n_press
        P = float(f @ n)
        Ng = self._grip(t)
        if Ng <= 0.0 and P <= 0.0:
            self._contact_state = (False, 0.0, Ng)
            return np.zeros(3)
        ft = f - P * n
        cap = self.g_mu * (Ng + max(P, 0.0))
        nt = math.sqrt(float(ft @ ft))
        if nt > cap:
            f = f - ft * (1.0 - cap / nt)
        self._contact_state = (True, nt - cap, Ng)
        return f

    def _update_anchor(self):
        """After a sub-step (compliant grasp): slip and separation move the anchor along the lever
        surface so that the stored deflection matches the force the contact could carry."""
        self._ensure_terms()
        d = self._d
        n = self._n_press
        self._contact_force(self.time)
        contact, excess, Ng = self._contact_state
        self.grip_force = Ng
        self.grasp_contact = contact
        dn = float(d @ n)
        dt_ = d - dn * n
        ndt = math.sqrt(float(dt_ @ dt_))
        shift = None
        if not contact:
            shift = dt_  # not touching: slides freely along the lever
        elif excess > 0.0 and ndt > 0.0:
            keep = max(0.0, (ndt * self.g_k - excess) / self.g_k) / ndt
            shift = dt_ * (1.0 - keep)  # Coulomb slip: the elastic deflection is capped
        if shift is not None and float(shift @ shift) > 0.0:
            model, data = self.model, self.data
            pa = data.oMf[self.f_anchor].translation + shift
            local = data.oMi[self.j_handle].actInv(pa)
            # the fingers stay on the lever: between 10 % of its length from the spindle and its tip
            local[1] = min(max(local[1], 0.1 * self.handle_lever), self.handle_lever)
            model.frames[self.f_anchor].placement = pin.SE3(np.eye(3), local)
            self.anchor_local = local.copy()
            self.grasp_slip += math.sqrt(float(shift @ shift)) if contact else 0.0
            self._cache_valid = False
            self._nd_dirty = True  # the anchor moved
            self._ensure_terms()

    def _forces(self, t, yl):
        """Generalised forces (10 Pinocchio coordinates, into self.Q) from the inputs, friction,
        disturbance, soft limits, hinge and handle. Scalar Python on purpose: for 5 joints it is
        faster than a chain of small numpy operations."""
        cv, cc, fz = self.cv, self.cc, self.fzero
        dist = self.dA * math.sin(self.dw * t) if self.dA != 0.0 else 0.0
        qd = yl[IQD : IQD + 5]
        tau = self._tau_list
        if cc == 0.0:
            fa = [ti - cv * w - dist for ti, w in zip(tau, qd)]
        elif self.fsmooth:
            vs = self.fvs
            fa = [ti - cv * w - dist - cc * math.tanh(w / vs) for ti, w in zip(tau, qd)]
        else:  # sgn(qd) with a dead zone; (x - cc, x + cc, x) exactly as three separate terms
            fa = [
                ti - cv * w - dist - (cc if w > fz else (-cc if w < -fz else 0.0)) for ti, w in zip(tau, qd)
            ]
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
        if self._extra_forces:
            self._add_extra_forces(yl, Q)
        if self.grasped and not self.welded:
            f = self._contact_force(t)  # on the handle; -f on the gripper
            self.lam = -f
            Q += self._Jrel.T @ (-f)
        return Q

    def _saturate(self):
        """Motor torque limits on the held inputs."""
        tm, wm = self.tau_max, self.tw_max
        self._tau_list = [min(max(v, -m), m) if m > 0 else v for v, m in zip(self._tau_list, tm)]
        if wm > 0:
            self._tw = [min(max(v, -wm), wm) for v in self._tw]

    def _update_extra_flag(self):
        self._extra_forces = bool(
            getattr(self, "hybrid", False)
            or self.door_closer
            or self.door_fric
            or self.h_preload
            or self.h_fric
            or self.latch_fric
            or self.crr
        )

    def _coulomb(self, i):
        """Coulomb level of velocity coordinate i (arm joints 3..7, door 8, handle 9)."""
        if i == 8:
            return self.door_fric
        if i == 9:
            return self.h_fric + (self.latch_fric if self.latched else 0.0)
        return self.cc if self.stick_slip else 0.0

    def _add_extra_forces(self, yl, Q):
        """Door closer, handle preload, hinge/handle/latch friction and, in 'stick_slip', the
        Coulomb torque of the slipping arm joints (replacing the sgn term of ``_forces``)."""
        if not self.latched:
            Q[8] -= self.door_closer
        Q[9] += self.h_preload
        if self.crr:
            Q[0] -= self.crr * math.tanh(yl[IV] / self.crr_v)
        if self.hybrid:
            for i in (8, 9):
                f = self._coulomb(i)
                if f and i not in self.locks and not (i == 8 and self.latched):
                    Q[i] -= f * self.slip_dir.get(i, 0)
            if self.stick_slip:
                cc, fz = self.cc, self.fzero
                for i in range(3, 8):
                    w = yl[9 + i]
                    # undo the sgn term of _forces, then apply the mode's Coulomb torque
                    Q[i] += cc if w > fz else (-cc if w < -fz else 0.0)
                    if i not in self.locks:
                        Q[i] -= cc * self.slip_dir.get(i, 0)
        else:
            fz = self.fzero
            for i, f in (
                (8, 0.0 if self.latched else self.door_fric),
                (9, self.h_fric + (self.latch_fric if self.latched else 0.0)),
            ):
                if f:
                    w = yl[9 + i]
                    Q[i] -= f if w > fz else (-f if w < -fz else 0.0)

    def _accel(self, t, yl):
        """Accelerations in the 10 Pinocchio velocity coordinates (a list; the frozen ones are 0)
        from the terms in ``self.data``; sets self.lam when grasped. One KKT solve in Pinocchio
        (sparse Cholesky of M, Schur complement of the constraint rows)."""
        a = pin.forwardDynamics(self.model, self.data, self._forces(t, yl), self._C, self._drift).tolist()
        if self.welded:
            self.lam = self.data.lambda_c[self._nfrozen :].copy()
        for i in self._frozen:
            a[i] = 0.0
        return a

    def _deriv(self, t, y, out=None):
        """dy/dt at (t, y) into ``out`` (the hot path: four calls per RK4 sub-step, ~90 per step
        with located events): on the per-derivative native core when loaded, else in Python."""
        nd = self._nderiv
        if nd is None:
            return self._deriv_python(t, y, out)
        if self._nd_dirty:
            nd.set_mode(
                self.grasped,
                self.welded,
                self.latched,
                self.hybrid,
                self._frozen,
                self.locks,
                self.slip_dir,
                self.t_grasp,
                self.anchor_local,
            )
            self._nd_dirty = False
        if self._nd_inputs[0] is not self._tau_list or self._nd_inputs[1] is not self._tw:
            nd.u[:5] = self._tau_list  # (every change of the held inputs makes new lists)
            nd.u[5:] = self._tw
            self._nd_inputs = (self._tau_list, self._tw)
        dy = np.empty(NPOS + NVEL) if out is None else out
        nd.deriv(t, y, dy)
        self._cache_valid = False  # self.data does not hold the terms of y (nor of anything new)
        if self.grasped and not self.welded:  # what _forces leaves behind
            aux = nd.aux.tolist()
            self.lam = np.array(aux[:3])
            self._contact_state = (aux[3] > 0.0, aux[4], aux[5])
        return dy

    def _deriv_python(self, t, y, out=None):
        """_deriv in Python: the free-motion terms, forces and KKT solve inlined."""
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
        # (the multipliers of a stage are not kept: ``lam`` is the end-of-step one, see _update_outputs)
        a = pin.forwardDynamics(model, data, self._forces(t, yl), self._C, self._drift).tolist()
        v, th = yl[IV], yl[ITH]
        dy = np.empty(NPOS + NVEL) if out is None else out
        if self.latched:
            a[8] = 0.0
        if self.locks:
            for i in self.locks:
                a[i] = 0.0
        dy[:] = [v * math.cos(th), v * math.sin(th), yl[IW], *yl[IQD:], a[0], a[2], *a[3:]]
        return dy

    def _ensure_terms(self):
        if not self._cache_valid:
            self._terms(self.y.tolist())
            self._cache_valid = True

    # ------------------------------------------------------------ stepping
    def do_step(self, t, h):
        """Advance from t to t + h with the inputs held. Returns True on success."""
        self._last_h = h
        if self._tunables_dirty:
            self._read_tunables()
            self._cache_valid = False
        self._handle_grasp()
        self._tau_list = self.tau.tolist()
        self._tw = self.tau_wheel.tolist()
        if self._sat:
            self._saturate()
        if self._native is not None:
            return self._step_native(t, h)
        if self.hybrid:
            n = max(1, int(math.ceil(h / self.substep - 1e-9)))
            dt = h / n
            self._consistent_modes(t)  # the held inputs changed: re-check the holds
            for k in range(n):
                self._substep_hybrid(t + k * dt, dt)
                self.time = t + (k + 1) * dt
                self._after_substep_hybrid()
            self.time = t + h
            self._update_outputs()
            return True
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

    def _step_native(self, t, h):
        """do_step on the native core: all sub-steps (with _after_substep's latch, door stop and
        projection) and the end-of-step outputs in one C++ call."""
        nc = self._native
        assert nc is not None  # do_step calls this on the native path only
        if nc._y is not self.y:  # the state array was replaced
            nc.bind_state(self.y)
        u = nc.u
        u[:5] = self._tau_list
        u[5:] = self._tw
        n = max(1, int(math.ceil(h / self.substep - 1e-9)))
        events, latched = nc.step(t, h, n, self.latched, self.welded)
        self._cache_valid = False  # self.data no longer holds the terms of self.y
        if events:
            self._native_events(events, latched)
        self.time = t + h
        self._native_outputs_done()
        return True

    def _native_events(self, events, latched):
        for te, released, handle in events:
            if released:
                self.log(f"t={te:.4f}: latch released (handle {math.degrees(handle):.1f} deg)")
            else:
                self.log(f"t={te:.4f}: latch closed")
        self.latched = latched
        self._set_active()

    def _native_outputs_done(self):
        """The eager part of _update_outputs from the core's output buffer (the rest: refresh)."""
        assert self._native is not None  # the native path's outputs
        y, o = self.y, self._native.out
        self.handle_angle = float(y[IHANDLE])
        self.door_angle = float(y[IDOOR])
        self.latch_closed = bool(self.latched)
        self.contact_force_norm = float(o[_O_CFN])
        self.constraint_residual = float(o[_O_RES])
        self.door_stop_torque = float(o[_O_STOP])
        self.tau_contact = o[_O_TAUC : _O_TAUC + 5].copy()
        self._out_dirty = True
        self._attrs_dirty = True
        self._sensor_pending = True
        if self.fs_noise > 0.0 or self.fs_fc > 0.0:
            self.refresh()  # the sensor samples every step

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
        if self.grasped and not self.welded:
            self._update_anchor()
        if self.welded and self.project:
            e0, e1, e2 = self.err
            d0, d1, d2 = self.edot
            if max(abs(e0), abs(e1), abs(e2)) > 1e-10 or max(abs(d0), abs(d1), abs(d2)) > 1e-9:
                self._project()
                self._ensure_terms()

    # ------------------------------------------------ hybrid mode (located events)
    def _coulomb_coords(self):
        out = [i for i in (8, 9) if self._coulomb(i) > 0.0]
        if self.stick_slip and self.cc > 0.0:
            out += [3, 4, 5, 6, 7]
        return out

    def _static(self, i):
        return self.fstatic if 3 <= i <= 7 else self._coulomb(i)

    def _init_modes(self):
        """Initial holds: Coulomb coordinates at rest stick, a door on its stop or a handle on a
        stop is held; then the holds whose multiplier is out of range are released."""
        y = self.y
        for i in self._coulomb_coords():
            if i == 8 and self.latched:
                continue
            w = y[9 + i]
            if abs(w) <= self.fzero:
                y[9 + i] = 0.0
                self.locks[i] = "stick"
            else:
                self.slip_dir[i] = 1 if w > 0 else -1
        if self.door_stop == "unilateral" and not self.latched and y[IDOOR] <= 0.0:
            y[IDOOR] = 0.0
            y[IDOORD] = 0.0
            self.locks[8] = "lo"
        if self.h_stops:
            if y[IHANDLE] <= self.h_lo:
                y[IHANDLE], y[IHANDLED] = self.h_lo, 0.0
                self.locks[9] = "lo"
            elif y[IHANDLE] >= self.h_hi:
                y[IHANDLE], y[IHANDLED] = self.h_hi, 0.0
                self.locks[9] = "hi"
        self._select_constraints()
        self._consistent_modes(self.time)

    def _multipliers(self, t, y):
        """Multipliers of the held coordinates at (t, y): {velocity index: generalised force}."""
        self._cache_valid = False
        self._deriv(t, y, self._scratch)
        lc = self.data.lambda_c if self._nderiv is None else self._nderiv.lam_c
        return {i: float(lc[r]) for r, i in enumerate(self._frozen) if i in self.locks}

    def _release(self, i, lam):
        kind = self.locks.pop(i)
        if kind == "stick":
            self.slip_dir[i] = -1 if lam > 0 else 1  # moves against the hold's force
        elif kind == "lo":
            self.slip_dir[i] = 1
        else:
            self.slip_dir[i] = -1

    def _out_of_range(self, i, lam):
        kind = self.locks[i]
        ft = _EV_FORCE_TOL
        if kind == "stick":
            return abs(lam) > self._static(i) + ft
        if kind == "lo":
            return lam < -ft
        return lam > ft

    def _consistent_modes(self, t):
        """Release every hold whose multiplier leaves its range (one at a time, largest violation
        first, re-solving after each release)."""
        for _ in range(12):
            if not self.locks:
                break
            lams = self._multipliers(t, self.y)
            bad = [(abs(l), i) for i, l in lams.items() if self._out_of_range(i, l)]
            if not bad:
                break
            _, i = max(bad)
            self._release(i, lams[i])
            self.n_events += 1
            self._select_constraints()
        self._cache_valid = False

    def _event_values(self, t, y):
        """Event functions at (t, y): each >= 0 while the current modes are valid. A list of
        (value, kind, coordinate)."""
        ev = []
        vt, ft = _EV_VEL_TOL, _EV_FORCE_TOL  # hysteresis against round-off re-triggering
        for i, d in self.slip_dir.items():
            if i not in self.locks and not (i == 8 and self.latched) and self._coulomb(i) > 0.0:
                ev.append((d * y[9 + i] + vt, "stop_slip", i))
        if self.door_stop == "unilateral" and not self.latched and 8 not in self.locks:
            ev.append((y[IDOOR] + 1e-12, "door_stop", 8))
        if self.h_stops and 9 not in self.locks:
            ev.append((y[IHANDLE] - self.h_lo + 1e-12, "handle_lo", 9))
            ev.append((self.h_hi - y[IHANDLE] + 1e-12, "handle_hi", 9))
        if self.latched:
            ev.append((y[IHANDLE] + self.latch_thr, "unlatch", 8))
        if self.locks:
            lams = self._multipliers(t, y)
            for i, lam in lams.items():
                kind = self.locks[i]
                if kind == "stick":
                    ev.append((self._static(i) - abs(lam) + ft, "release", i))
                elif kind == "lo":
                    ev.append((lam + ft, "release", i))
                else:
                    ev.append((ft - lam, "release", i))
        return ev

    def _rk4_from(self, t, y0, dt, out):
        """One RK4 step of size dt from (t, y0) with the current modes into ``out``."""
        k1, k2, k3, _, yt = self._k
        k4 = np.empty_like(y0)
        self._cache_valid = False
        self._deriv(t, y0, k1)
        np.multiply(k1, 0.5 * dt, out=yt)
        yt += y0
        self._deriv(t + 0.5 * dt, yt, k2)
        np.multiply(k2, 0.5 * dt, out=yt)
        yt += y0
        self._deriv(t + 0.5 * dt, yt, k3)
        np.multiply(k3, dt, out=yt)
        yt += y0
        self._deriv(t + dt, yt, k4)
        out[:] = y0 + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        for i in self.locks:  # held coordinates: exactly at rest
            out[9 + i] = 0.0
        return out

    def _substep_hybrid(self, t, dt):
        """One sub-step with located events: integrate, and if an event function changed sign,
        find the earliest crossing (Illinois on the minimum of the event functions, each trial a
        fresh RK4 step from the start), step to it, switch the mode, and go on with the rest."""
        tt, rest = t, dt
        y1 = np.empty_like(self.y)
        for _ in range(50):
            if rest <= 0.0:
                break
            y0 = self.y.copy()
            self._rk4_from(tt, y0, rest, y1)
            ev1 = self._event_values(tt + rest, y1)
            g1 = min((v for v, _, _ in ev1), default=1.0)
            if g1 >= 0.0:
                self.y[:] = y1
                break
            # bracket [a, b] in fractions of rest; g(a) >= 0 > g(b)
            a, ga, b, gb = (
                0.0,
                max(min((v for v, _, _ in self._event_values(tt, y0)), default=1.0), 0.0),
                1.0,
                g1,
            )
            side = 0
            tol = self.ev_tol / rest
            evb = ev1
            yb = y1.copy()
            for _ in range(60):
                if b - a <= tol:
                    break
                c = b - gb * (b - a) / (gb - ga) if gb != ga else 0.5 * (a + b)
                if not (a < c < b):
                    c = 0.5 * (a + b)
                self._rk4_from(tt, y0, c * rest, y1)
                evc = self._event_values(tt + c * rest, y1)
                gc = min((v for v, _, _ in evc), default=1.0)
                if gc >= 0.0:
                    a, ga = c, gc
                    if side == 1:
                        gb *= 0.5
                    side = 1
                else:
                    b, gb, evb = c, gc, evc
                    yb[:] = y1
                    if side == -1:
                        ga *= 0.5
                    side = -1
            self.y[:] = yb
            te = tt + b * rest
            self.time = te
            for v, kind, i in evb:
                if v < 0.0:
                    self._handle_event(kind, i, te)
            self._consistent_modes(te)
            rest -= b * rest
            tt = te
        self._cache_valid = False

    def _handle_event(self, kind, i, t):
        y = self.y
        self.n_events += 1
        if kind == "stop_slip":  # a slipping coordinate comes to rest: stick
            if i in self.locks:
                return
            y[9 + i] = 0.0
            self.slip_dir.pop(i, None)
            self.locks[i] = "stick"
        elif kind == "release":
            if i in self.locks:
                lam = self._multipliers(t, y).get(i, 0.0)
                self._release(i, lam)
        elif kind == "door_stop":  # the door reaches its frame: plastic impact
            y[IDOOR] = 0.0
            self.slip_dir.pop(8, None)
            if self.params["latch_enabled"] and y[IHANDLE] > -self.latch_thr:
                self.latched = True
                self.log(f"t={t:.4f}: latch closed")
            else:
                self.locks[8] = "lo"
            self._impact(8, t)
            return
        elif kind in ("handle_lo", "handle_hi"):
            y[IHANDLE] = self.h_lo if kind == "handle_lo" else self.h_hi
            self.slip_dir.pop(9, None)
            self.locks[9] = "lo" if kind == "handle_lo" else "hi"
            self._impact(9, t)
            return
        elif kind == "unlatch":
            self.latched = False
            self.log(f"t={t:.4f}: latch released (handle {math.degrees(y[IHANDLE]):.1f} deg)")
            if self.door_stop == "unilateral":
                self.locks[8] = "lo"
            if self._coulomb(8) > 0 and 8 not in self.locks:
                self.locks[8] = "stick"
        self._select_constraints()

    def _impact(self, i, t):
        """Plastic impact on arrival at a stop: the velocities jump to the M-orthogonal projection
        onto the admissible motions (every held coordinate at rest, grasp rows J v = 0); the
        impulse is the multiplier of the stop's row, the kinetic energy lost is 1/2 dv^T M dv."""
        self._select_constraints()
        yl = self.y.tolist()
        self._terms(yl)
        data = self.data
        vp = self.vp.copy()
        r = self._C @ vp
        dv = pin.forwardDynamics(self.model, data, data.nle.copy(), self._C, r)
        row = self._frozen.index(i)
        M = np.triu(data.M) + np.triu(data.M, 1).T
        lost = 0.5 * float(dv @ M @ dv)
        self._apply_increment(dv=dv.tolist())
        self.y[9 + i] = 0.0
        self.impulses.append((t, i, float(data.lambda_c[row]), lost))
        self._cache_valid = False

    def _after_substep_hybrid(self):
        self._cache_valid = False
        self._ensure_terms()
        if self.grasped and not self.welded:
            self._update_anchor()
        if self.welded and self.project:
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
        for i in self._frozen:
            dv[i] = 0.0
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
                self.welded = False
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
            if self._native is not None:
                self._native.set_anchor(local)
            self.grasped = True
            self.welded = not self.compliant
            self.t_grasp = self.time
            self.grasp_refused = False
            self._select_constraints()
            if self.welded:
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
        self.q = y[IQ : IQ + 5]
        self.qd = y[IQD : IQD + 5]
        self.base_pose = y[IX : ITH + 1]
        self.base_vel = y[IV : IW + 1]
        if self._native is not None:
            nc = self._native
            self._tau_list = self.tau.tolist()
            self._tw = self.tau_wheel.tolist()
            if self._sat:
                self._saturate()
            nc.u[:5] = self._tau_list
            nc.u[5:] = self._tw
            nc.outputs(self.time, self.latched, self.welded)
            self._native_outputs_done()
            return
        self._ensure_terms()  # also kept for the next step's first stage
        self.handle_angle = float(y[IHANDLE])
        self.door_angle = float(y[IDOOR])
        self.latch_closed = bool(self.latched)
        if self.grasped:
            self._tau_list = self.tau.tolist()
            self._tw = self.tau_wheel.tolist()
            if self._sat:
                self._saturate()
            self._accel(self.time, y.tolist())
            lam = self.lam
            self.contact_force_norm = float(math.sqrt(lam @ lam))
            e0, e1, e2 = self.err
            self.constraint_residual = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            self.tau_contact = lam @ (self._Jv if self.welded else self._Jrel)[:, 3:8]
        else:
            self.contact_force_norm = 0.0
            self.constraint_residual = 0.0
            self.tau_contact = self._zero5
        # door hold multiplier (latch or unilateral stop), from the last KKT solve at this state
        self.door_stop_torque = 0.0
        if 8 in self._frozen and (self.welded or self.hybrid):
            if not self.grasped:
                self._accel(self.time, y.tolist())
            self.door_stop_torque = float(self.data.lambda_c[self._frozen.index(8)])
        self._out_dirty = True
        self._sensor_pending = True
        if self.fs_noise > 0.0 or self.fs_fc > 0.0:
            self.refresh()  # the sensor samples every step

    def refresh(self):
        """Compute the state-only outputs (kinematics, energy, contact-force components) and the
        flat output lists of ``output_values``. Once per step, on first use."""
        if self._native is not None:
            self._native_lists()
            if self._attrs_dirty:
                self._native_attrs()
            return self
        if not self._out_dirty:
            return self
        self._out_dirty = False
        yl = self.y.tolist()
        model, data = self.model, self.data
        # grasped, the cached terms of this state come from computeAllTerms: its kinematics and
        # energies are those of forwardKinematics + compute*Energy, already in self.data
        current = self.grasped and self._cache_valid
        if not current:
            # the kinematics below overwrite placements and velocities in self.data but not M and
            # h, which are all that the cached terms of this state (the next stage 1) need
            self._load(yl)
            pin.forwardKinematics(model, data, self.qp, self.vp)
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
        ke = data.kinetic_energy if current else pin.computeKineticEnergy(model, data)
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
        if self._sensor_pending:
            self._sensor_pending = False
            self._sample_sensor(cf)
        meas = self._cf_meas
        assert meas is not None  # sampled at the first refresh after initialize (_sensor_pending)
        self.contact_force_measured = meas
        self.hybrid_events = float(self.n_events)
        self.handle_reaction = (-self.kh * yl[IHANDLE] + self.h_preload) / self.handle_lever
        pe = data.potential_energy if current else pin.computePotentialEnergy(model, data)
        energy = (
            ke
            + pe
            + 0.5 * self.kh * yl[IHANDLE] ** 2
            + 0.5 * self.kdoor * yl[IDOOR] ** 2
            + self.door_closer * yl[IDOOR]
            - self.h_preload * yl[IHANDLE]
        )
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
            *meas.tolist(),
            self.handle_reaction,
            self.grip_force,
            self.grasp_slip,
            self.door_stop_torque,
            self.hybrid_events,
        ]
        self._outs_bool = [
            bool(self.latched),
            bool(self.grasped),
            bool(self.grasp_refused),
            bool(self.grasp_contact),
        ]
        return self

    def _sample_sensor(self, cf) -> np.ndarray:
        """One force-sensor sample of cf: noise, then the first-order filter (into _cf_meas, also
        returned)."""
        x = np.array(cf)
        if self.fs_noise > 0.0:
            x = x + self.fs_noise * self._rng.standard_normal(3)
        if self._cf_meas is None or self.fs_fc <= 0.0:
            self._cf_meas = x
        else:
            alpha = 1.0 - math.exp(-2.0 * math.pi * self.fs_fc * max(self._last_h, 1e-12))
            self._cf_meas = self._cf_meas + alpha * (x - self._cf_meas)
        return self._cf_meas

    def output_values(self):
        """All outputs as two flat lists, (reals, booleans), in the order of ``REAL_OUTPUTS`` /
        ``BOOL_OUTPUTS`` (the FMU wrappers serve their getters from these); built once per step.
        The lists are the plant's own: do not modify them."""
        if self._out_dirty:
            if self._native is not None:
                self._native_lists()
            else:
                self.refresh()
        return self._outs_real, self._outs_bool

    def _native_lists(self):
        """output_values' lists from the core's buffer (the force sensor, if on, applied here)."""
        if not self._out_dirty:
            return
        self._out_dirty = False
        assert self._native is not None  # the native path's outputs
        vals = self._native.out[: len(REAL_OUTPUTS)].tolist()
        if self._sensor_pending:
            self._sensor_pending = False
            if self.fs_noise > 0.0 or self.fs_fc > 0.0:
                meas = self._sample_sensor(vals[_O_CF : _O_CF + 3])
                vals[_O_CFM : _O_CFM + 3] = meas.tolist()
            else:
                self._cf_meas = np.array(vals[_O_CF : _O_CF + 3])
        self._outs_real = vals
        self._outs_bool = [
            bool(self.latched),
            bool(self.grasped),
            bool(self.grasp_refused),
            bool(self.grasp_contact),
        ]

    def _native_attrs(self):
        """The output attributes (``refresh``) from the lists of _native_lists."""
        self._attrs_dirty = False
        v, meas = self._outs_real, self._cf_meas
        assert v is not None and meas is not None  # refresh ran _native_lists first
        self.base_lateral_velocity = v[_O_LAT]
        self.ee_pos = np.array(v[_O_EE : _O_EE + 3])
        self.ee_euler = np.array(v[_O_EE + 3 : _O_EE + 6])
        self.contact_force = np.array(v[_O_CF : _O_CF + 3])
        self.energy = v[_O_ENERGY]
        self.handle_reaction = v[_O_HR]
        self.contact_force_measured = meas
        self.hybrid_events = float(self.n_events)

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
    (
        "contact_force_measured",
        3,
        "real",
        "N",
        "force-sensor reading of contact_force (noise, first-order filter; = contact_force when both are off)",
    ),
    (
        "handle_reaction",
        0,
        "real",
        "N",
        "handle return-spring torque over the lever: the force the spring puts on the tip",
    ),
    ("grip_force", 0, "real", "N", "compliant grasp: grip (squeeze) force"),
    ("grasp_slip", 0, "real", "m", "compliant grasp: accumulated slip of the fingers along the lever"),
    ("door_stop_torque", 0, "real", "N.m", "unilateral door stop (or latch): multiplier holding the door"),
    ("hybrid_events", 0, "real", "1", "located events so far (stick/slip, stops, latch)"),
    ("grasp_contact", 0, "bool", "", "compliant grasp: the fingers touch the lever"),
)

# scalar output names (arrays flattened as name[1..n]) in OUTPUT_PORTS order, per type
REAL_OUTPUTS = tuple(
    nm if n == 0 else f"{nm}[{i + 1}]"
    for nm, n, typ, _, _ in OUTPUT_PORTS
    if typ == "real"
    for i in range(max(n, 1))
)
BOOL_OUTPUTS = tuple(nm for nm, n, typ, _, _ in OUTPUT_PORTS if typ == "bool")
# positions in REAL_OUTPUTS of what the native path reads back from the core's output buffer
_O_LAT = REAL_OUTPUTS.index("base_lateral_velocity")
_O_EE = REAL_OUTPUTS.index("ee_pos[1]")
_O_CF = REAL_OUTPUTS.index("contact_force[1]")
_O_CFN = REAL_OUTPUTS.index("contact_force_norm")
_O_RES = REAL_OUTPUTS.index("constraint_residual")
_O_ENERGY = REAL_OUTPUTS.index("energy")
_O_TAUC = REAL_OUTPUTS.index("tau_contact[1]")
_O_CFM = REAL_OUTPUTS.index("contact_force_measured[1]")
_O_HR = REAL_OUTPUTS.index("handle_reaction")
_O_STOP = REAL_OUTPUTS.index("door_stop_torque")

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
    "contact_force_measured",
    "handle_reaction",
    "grip_force",
    "grasp_slip",
    "door_stop_torque",
    "hybrid_events",
    "grasp_contact",
)
