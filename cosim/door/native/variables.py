"""The native plant FMU's variables: the Pinocchio plant's inputs and outputs (same names, same
units, same order and value references as ``DoorRobot.fmu``), then its parameters.

One table generates ``dr_vars.h`` (compiled into the FMU) and both model descriptions, so the C code
and the XML cannot disagree. Value references are one space for all types (FMI 3 needs them
unique): inputs and outputs first in the Pinocchio plant's order, then parameters.
"""

from __future__ import annotations

import math
import re
from typing import NamedTuple

from ..plant import INPUT_PORTS, OUTPUT_PORTS, PARAM_BY_NAME


class Var(NamedTuple):
    name: str
    vr: int
    kind: str  # real | bool | int
    causality: str  # input | output | parameter
    variability: str  # continuous | discrete | fixed | tunable
    start: bool | int | float | str | None  # None for outputs
    unit: str
    description: str
    cname: str  # C identifier (VR_<cname>)


def _units(unit, n):
    parts = unit.split("|") if unit else [""]
    return [parts[min(i, len(parts) - 1)] for i in range(max(n, 1))]


def _pin(name):
    p = PARAM_BY_NAME[name]
    return (name, p.default, p.unit, p.description, p.tunable)


# (name, default, unit, description, tunable); names shared with the Pinocchio plant keep its
# defaults (read from cosim.door.plant.PARAMETERS, not retyped)
PARAMETERS = (
    (
        "model",
        0,
        "",
        "0 = contact (wheels on the floor, gripper pads on the lever), 1 = ideal "
        "(the Pinocchio plant's structure: no-slip planar base, point-weld grasp, no contacts)",
        False,
    ),
    (
        "integrator",
        0,
        "",
        "MuJoCo integrator: 0 = implicitfast (default: one MuJoCo step per 1 ms; damping implicit, "
        "contacts and stick-slip friction solved in the step), 2 = RK4 (as the Pinocchio plant; 4 "
        "forward passes a step, about 3x slower; the cross-validation uses it), 1 = semi-implicit Euler",
        False,
    ),
    _pin("substep"),
    _pin("base_damping"),
    _pin("base_yaw_damping"),
    _pin("friction_viscous"),
    _pin("friction_coulomb"),
    _pin("friction_zero_velocity"),
    (
        "friction_stick_slip",
        False,
        "",
        "arm joints' Coulomb friction with stiction: MuJoCo frictionloss, a constraint row per joint "
        "whose force is the friction torque (|f| <= friction_coulomb; solved with the contacts, so "
        "implicit in the step; 5 more constraint rows). Takes precedence over friction_smooth",
        True,
    ),
    _pin("disturbance_amplitude"),
    _pin("disturbance_frequency"),
    _pin("door_damping"),
    _pin("door_spring"),
    _pin("door_closer_preload"),
    ("door_friction", 0.0, "N.m", "hinge Coulomb friction (MuJoCo frictionloss)", True),
    _pin("handle_spring"),
    _pin("handle_damping"),
    ("handle_stop_lower", -math.radians(90.0), "rad", "handle down-stop (joint limit; contact model)", True),
    ("handle_stop_upper", 0.2, "rad", "handle up-stop (joint limit; contact model)", True),
    (
        "door_stop",
        True,
        "",
        "door stop at 0 (joint limit in the contact model, inelastic clamp in the ideal one)",
        True,
    ),
    _pin("latch_enabled"),
    _pin("latch_threshold"),
    _pin("grasp_tolerance"),
    ("pad_grip_force", 60.0, "N", "finger closing force of each pad (contact model)", True),
    ("grip_friction", 1.0, "1", "pad-lever Coulomb friction coefficient (contact model)", True),
    ("wheel_friction", 1.0, "1", "wheel-floor Coulomb friction coefficient (contact model)", True),
    (
        "lateral_stabilization",
        50.0,
        "1/s",
        "ideal model: feedback rate on the lateral base velocity "
        "(the no-slip constraint force is exact; this only removes integration drift)",
        True,
    ),
    _pin("base_x0"),
    _pin("base_y0"),
    _pin("base_heading0"),
    _pin("base_v0"),
    _pin("base_omega0"),
    *(_pin(f"q0[{i + 1}]") for i in range(5)),
    *(_pin(f"qd0[{i + 1}]") for i in range(5)),
    _pin("door_angle0"),
    _pin("handle_angle0"),
    _pin("grasp0"),
    # appended (value references of the parameters above unchanged)
    _pin("handle_preload"),
    _pin("force_sensor_noise"),
    _pin("force_sensor_cutoff"),
    _pin("force_sensor_seed"),
    (
        "friction_smooth",
        True,
        "",
        "arm joints' Coulomb friction friction_coulomb tanh(qd/friction_smooth_velocity) (the Pinocchio "
        "plant's smooth sign), semi-implicit: a joint damping refreshed before every MuJoCo step "
        "(c = friction_coulomb tanh(|qd|/v_s)/|qd|), no constraint rows. Default True here (the "
        "Pinocchio plant: False). With both False: friction_coulomb sgn(qd) (0 below "
        "friction_zero_velocity) in the force callback, the Pinocchio plant's default; explicit, it "
        "chatters on the light wrist under high-gain control at 1 ms with implicitfast (use RK4)",
        True,
    ),
    _pin("friction_smooth_velocity"),
)


def _cname(name):
    return re.sub(r"\W", "_", name.replace("[", "_").replace("]", "")).strip("_")


def variables() -> list[Var]:
    out = []
    vr = 0
    for name, n, typ, unit, desc in INPUT_PORTS:
        units = _units(unit, n)
        for i in range(max(n, 1)):
            nm = name if n == 0 else f"{name}[{i + 1}]"
            out.append(
                Var(
                    nm,
                    vr,
                    typ,
                    "input",
                    "discrete" if typ == "bool" else "continuous",
                    False if typ == "bool" else 0.0,
                    units[i],
                    desc if n == 0 else f"{desc} ({i + 1})",
                    _cname(nm),
                )
            )
            vr += 1
    for name, n, typ, unit, desc in OUTPUT_PORTS:
        units = _units(unit, n)
        for i in range(max(n, 1)):
            nm = name if n == 0 else f"{name}[{i + 1}]"
            out.append(
                Var(
                    nm,
                    vr,
                    typ,
                    "output",
                    "discrete" if typ == "bool" else "continuous",
                    None,
                    units[i],
                    desc if n == 0 else f"{desc} ({i + 1})",
                    _cname(nm),
                )
            )
            vr += 1
    for name, default, unit, desc, tunable in PARAMETERS:
        kind = (
            "bool"
            if isinstance(default, bool)
            else "int"
            if isinstance(default, int)
            else "str"
            if isinstance(default, str)
            else "real"
        )
        out.append(
            Var(
                name,
                vr,
                kind,
                "parameter",
                "tunable" if tunable else "fixed",
                float(default) if kind == "real" else default,
                unit,
                desc,
                "P_" + _cname(name),
            )
        )
        vr += 1
    return out


def c_header() -> str:
    """``dr_vars.h``: VR defines, the variable table (kind, causality, tunable, start)."""
    vs = variables()
    kinds = {"real": 0, "bool": 1, "str": 2, "int": 3}
    caus = {"input": 0, "output": 1, "parameter": 2}
    lines = [
        "/* generated by cosim.door.native.variables: do not edit */",
        "#ifndef DR_VARS_H",
        "#define DR_VARS_H",
        f"#define DR_NVARS {len(vs)}",
    ]
    for v in vs:
        lines.append(f"#define VR_{v.cname} {v.vr}")
    lines.append(
        "typedef struct { const char* name; int kind; int causality; int tunable; double start; "
        "const char* sstart; } dr_var_t;"
    )
    lines.append("static const dr_var_t DR_VARS[DR_NVARS] = {")
    for v in vs:
        start = 0.0 if v.start is None or isinstance(v.start, str) else float(v.start)  # ints, bools too
        sstart = f'"{v.start}"' if isinstance(v.start, str) else "0"
        lines.append(
            f'  {{"{v.name}", {kinds[v.kind]}, {caus[v.causality]}, '
            f"{1 if v.variability == 'tunable' else 0}, {start!r}, {sstart}}},"
        )
    lines += ["};", "#endif", ""]
    return "\n".join(lines)
