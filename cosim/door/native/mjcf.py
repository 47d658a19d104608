"""MJCF of the door-and-robot plant, generated from the same URDF files and parameter values as the
Pinocchio plant (build time only; the native FMU reads the XML from its resources).

Two variants, both with the URDF's bodies, masses, inertias, joint placements and axes:

``ideal``  (``door_robot_ideal.xml``) the Pinocchio plant's structure: planar base (slide x, slide y,
           hinge yaw; lateral no-slip enforced by the FMU's constraint force), wheels lumped into
           the base, no collision geometry; the grasp is a MuJoCo ``connect`` equality (3-D point
           weld, like the Pinocchio plant's), the latch a joint equality. Used for the
           cross-validation.
``contact`` (``door_robot.xml``) the contact-engine plant: the base stands on its two wheels (hinge
           joints, spheres rolling on the floor with friction, lateral slip possible) and two
           frictionless casters (base joints slide x, y, z + yaw); a two-finger gripper whose pads
           close on the lever (a capsule) with a grip force and Coulomb friction; door stop and
           handle stops as joint limits; the latch a joint equality.

The door leaf and handle inertias follow the Pinocchio plant's parameter formulas (uniform box from
``door_mass``/``door_width``/``door_height``/``door_thickness``/``door_leaf_offset``; handle
inertia scaled to ``handle_mass``); placements from ``door_hinge_x``/``door_hinge_y``/``door_yaw``,
``handle_distance``/``handle_height``/``handle_lever`` -- the defaults of ``cosim.door.plant``.
"""

from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET
from typing import Any

HERE = pathlib.Path(__file__).resolve().parent
URDF_DIR = HERE.parent / "urdf"

# Values of the Pinocchio plant's parameters that shape the model (same names, same defaults);
# kept in sync by tests/door/test_native_model.py against cosim.door.plant.PARAMETERS.
GEOMETRY_DEFAULTS = {
    "door_hinge_x": 0.76,
    "door_hinge_y": 0.55,
    "door_yaw": 0.0,
    "door_mass": 25.0,
    "door_width": 0.90,
    "door_height": 2.00,
    "door_thickness": 0.04,
    "door_leaf_offset": 0.08,
    "handle_distance": 0.74,
    "handle_height": 1.01,
    "handle_lever": 0.10,
    "handle_mass": 0.3,
    "wheel_radius": 0.10,
    "track_width": 0.50,
}

# contact-variant geometry (not in the URDFs: the Pinocchio plant has no collision shapes)
LEVER_RADIUS = 0.01  # handle lever: capsule from the spindle past the grasp point
# the lever's straight part goes on LEVER_OVERHANG past the grasp point (the Pinocchio plant's
# handle_lever from the spindle): a 30 mm pad centred on the grasp point lies on the lever over its
# whole width (before: half of it hung past the lever's end, and a few mm of creep along the
# lever let it slide off the end)
LEVER_OVERHANG = 0.02
PAD_HALF = (0.015, 0.004, 0.015)  # pad box half-sizes: along the lever, thickness, along the tool
FINGER_OPEN = 0.03  # gap between a pad and the lever when fully open (each side)
FINGER_MASS = 0.05
FINGER_DAMPING = 20.0  # N s/m on each finger slide: closes at ~3 m/s at 60 N, not a slam
CASTER_RADIUS = 0.05
STOP_SOLREF = "0.002 1"  # door stop and handle stops (joint limits): stiff, critically damped
PAD_SOLREF = "0.003 1"  # pad-lever contact: 3 ms time constant (stiff; >= 2 x the 1 ms step)


def _child(el: ET.Element, path: str) -> ET.Element:
    """The element at ``path`` under el, which the file must have."""
    found = el.find(path)
    if found is None:
        raise ValueError(f"<{el.tag} name={el.get('name')!r}> has no {path}")
    return found


def _attr(el: ET.Element, key: str) -> str:
    """The attribute ``key`` of el, which the file must give."""
    value = el.get(key)
    if value is None:
        raise ValueError(f"<{el.tag} name={el.get('name')!r}> has no attribute {key!r}")
    return value


def _floats(s, n=3):
    v = [float(x) for x in (s or "").split()]
    return v if v else [0.0] * n


def _rpy_to_quat(rpy):
    r, p, y = rpy
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


class Urdf:
    """The links and joints of a URDF file (only what the plant needs)."""

    def __init__(self, path):
        root = ET.parse(path).getroot()
        # link name -> pos, rpy (of the inertial frame), mass, I (ixx iyy izz ixy ixz iyz); None
        # for a link without inertial
        self.links: dict[str, dict[str, Any] | None] = {}
        for ln in root.findall("link"):
            inert = ln.find("inertial")
            if inert is None:
                self.links[_attr(ln, "name")] = None
                continue
            o = inert.find("origin")
            i = _child(inert, "inertia")
            self.links[_attr(ln, "name")] = {
                "pos": _floats(o.get("xyz") if o is not None else None),
                "rpy": _floats(o.get("rpy") if o is not None else None),
                "mass": float(_attr(_child(inert, "mass"), "value")),
                "I": [float(_attr(i, k)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")],
            }
        self.joints: dict[str, dict[str, Any]] = {}  # name -> the keys of d below
        self.children: dict[str, list[dict[str, Any]]] = {}  # parent link -> its joints
        for j in root.findall("joint"):
            o = j.find("origin")
            ax = j.find("axis")
            lim = j.find("limit")
            rng = (float(_attr(lim, "lower")), float(_attr(lim, "upper"))) if lim is not None else None
            d = {
                "name": _attr(j, "name"),
                "type": j.get("type"),
                "parent": _attr(_child(j, "parent"), "link"),
                "child": _attr(_child(j, "child"), "link"),
                "pos": _floats(o.get("xyz") if o is not None else None),
                "rpy": _floats(o.get("rpy") if o is not None else None),
                "axis": _floats(ax.get("xyz")) if ax is not None else [1.0, 0.0, 0.0],
                "range": rng,
            }
            self.joints[d["name"]] = d
            self.children.setdefault(d["parent"], []).append(d)
        kids = {d["child"] for d in self.joints.values()}
        self.root = next(n for n in self.links if n not in kids)


def _fmt(v):
    return " ".join(f"{x:.12g}" for x in v)


def _inertial(parent, li, scale_mass=None):
    mass = li["mass"]
    I = li["I"]
    e = ET.SubElement(parent, "inertial", pos=_fmt(li["pos"]), mass=f"{mass:.12g}", fullinertia=_fmt(I))
    if any(li["rpy"]):
        e.set("quat", _fmt(_rpy_to_quat(li["rpy"])))
    return e


def _place(el, j):
    el.set("pos", _fmt(j["pos"]))
    if any(j["rpy"]):
        el.set("quat", _fmt(_rpy_to_quat(j["rpy"])))


def _add_link(urdf, parent_el, link, contact, joint_filter=None, site_only=()):
    """Bodies for the children of ``link`` (recursively): a revolute joint -> a MuJoCo hinge; a
    fixed joint to a massless link -> a site; a fixed joint to a massive link -> a welded body."""
    for j in urdf.children.get(link, []):
        child = j["child"]
        li = urdf.links.get(child)
        if joint_filter and joint_filter(j, parent_el, li):
            continue
        if j["type"] == "fixed" and li is None and not urdf.children.get(child):
            s = ET.SubElement(parent_el, "site", name=child, size="0.005")
            _place(s, j)
            continue
        b = ET.SubElement(parent_el, "body", name=child)
        _place(b, j)
        if li is not None:
            _inertial(b, li)
        else:  # a massless frame with children ({M} = arm_base): keep its name as a site
            ET.SubElement(b, "site", name=child, size="0.005")
        if j["type"] in ("revolute", "continuous"):
            jt = ET.SubElement(b, "joint", name=j["name"], type="hinge", axis=_fmt(j["axis"]))
            if j["range"] is not None:
                jt.set("range", _fmt(j["range"]))
        elif j["type"] == "prismatic":
            jt = ET.SubElement(b, "joint", name=j["name"], type="slide", axis=_fmt(j["axis"]))
        _add_link(urdf, b, child, contact, joint_filter, site_only)
    return parent_el


def generate(variant="contact", robot_urdf=None, door_urdf=None, params=None) -> str:
    """The MJCF text of one variant ("ideal" or "contact")."""
    if variant not in ("ideal", "contact"):
        raise ValueError(f"variant must be 'ideal' or 'contact', not {variant!r}")
    contact = variant == "contact"
    P = dict(GEOMETRY_DEFAULTS, **(params or {}))
    robot = Urdf(robot_urdf or URDF_DIR / "mobile_manipulator.urdf")
    door = Urdf(door_urdf or URDF_DIR / "door.urdf")

    mj = ET.Element("mujoco", model=f"door_robot_{variant}")
    ET.SubElement(
        mj,
        "compiler",
        angle="radian",
        autolimits="true",
        inertiafromgeom="false",
        boundmass="0",
        boundinertia="0",
    )
    opt = ET.SubElement(
        mj,
        "option",
        timestep="0.001",
        gravity="0 0 -9.81",
        integrator="implicitfast",
        # elliptic friction cones with impratio 10 (friction rows 10x stiffer than the normal
        # rows): MuJoCo's recommended setting against slip in grasps. With pyramidal cones and
        # impratio 1 the soft friction of the pads crept under a ~10 N tangential load at several
        # mm/s, far inside the Coulomb cone (2 x 60 N x mu 1), and the lever crept out of the pads
        # in the study at door ~34 deg (docs/native_plant.md, "The lever slip")
        cone="elliptic",
        impratio="10",
        solver="Newton",
        iterations="20",
        tolerance="1e-10",
        jacobian="dense",
    )
    # energy is computed on demand by the FMU (outputs), not in every step
    ET.SubElement(opt, "flag", energy="disable", contact="enable" if contact else "disable")
    ET.SubElement(mj, "size", nuserdata="2")
    dflt = ET.SubElement(mj, "default")
    # no geom collides by its contype/conaffinity: the contact pairs are listed explicitly below
    ET.SubElement(dflt, "geom", contype="0", conaffinity="0", density="0", rgba="0.7 0.7 0.7 1")
    ET.SubElement(dflt, "joint", limited="false", armature="0", damping="0")
    wb = ET.SubElement(mj, "worldbody")

    # ---------------------------------------------------------------- robot
    base = ET.SubElement(wb, "body", name=robot.root, pos="0 0 0")
    _inertial(base, robot.links[robot.root])
    ET.SubElement(base, "joint", name="base_x", type="slide", axis="1 0 0")
    ET.SubElement(base, "joint", name="base_y", type="slide", axis="0 1 0")
    if contact:
        ET.SubElement(base, "joint", name="base_z", type="slide", axis="0 0 1")
    ET.SubElement(base, "joint", name="base_yaw", type="hinge", axis="0 0 1")
    ET.SubElement(
        base, "geom", name="chassis", type="box", size="0.3 0.23 0.1", pos="0 0 0.15", rgba="0.3 0.4 0.6 1"
    )

    def wheel_filter(j, parent_el, li):
        # wheels: a fixed link in the URDF (lumped, spin inertia neglected in the Pinocchio plant);
        # in the contact variant they turn on hinges about the axle and roll on the floor
        if not (contact and j["child"].startswith("wheel")):
            return False
        b = ET.SubElement(parent_el, "body", name=j["child"])
        _place(b, j)
        _inertial(b, li)
        ET.SubElement(b, "joint", name=j["child"] + "_spin", type="hinge", axis="0 1 0")
        ET.SubElement(
            b,
            "geom",
            name=j["child"] + "_tyre",
            type="sphere",
            size=f"{P['wheel_radius']:.12g}",
            condim="3",
            friction="1 0.005 0.0001",
            rgba="0.1 0.1 0.1 1",
        )
        return True

    _add_link(robot, base, robot.root, contact, wheel_filter)
    if contact:
        for nm, x in (("caster_front", 0.25), ("caster_rear", -0.25)):
            ET.SubElement(
                base,
                "geom",
                name=nm,
                type="sphere",
                size=f"{CASTER_RADIUS}",
                pos=f"{x} 0 {CASTER_RADIUS}",
                condim="1",
                rgba="0.2 0.2 0.2 1",
            )
    # the gripper: URDF site -> a body (anchor of the grasp; carries the fingers when contact)
    grip_site = _child(base, ".//site[@name='gripper']")
    link4 = _child(base, ".//body[@name='link4']")
    link4.remove(grip_site)
    grip = ET.SubElement(link4, "body", name="gripper", pos=_attr(grip_site, "pos"))
    quat = grip_site.get("quat")
    if quat:
        grip.set("quat", quat)
    ET.SubElement(grip, "site", name="gripper_tip", size="0.005")
    if contact:
        y0 = LEVER_RADIUS + PAD_HALF[1] + FINGER_OPEN
        Ipad = FINGER_MASS * (PAD_HALF[0] ** 2 + PAD_HALF[2] ** 2) / 3
        for nm, sgn in (("finger_a", 1.0), ("finger_b", -1.0)):
            fb = ET.SubElement(grip, "body", name=nm, pos=f"0 {sgn * y0:.12g} 0")
            ET.SubElement(
                fb, "inertial", pos="0 0 0", mass=f"{FINGER_MASS}", diaginertia=_fmt([Ipad, Ipad, Ipad])
            )
            ET.SubElement(
                fb,
                "joint",
                name=nm + "_slide",
                type="slide",
                axis=f"0 {-sgn:g} 0",
                range=f"0 {FINGER_OPEN + LEVER_RADIUS:.12g}",
                limited="true",
                damping=f"{FINGER_DAMPING}",
            )
            ET.SubElement(
                fb,
                "geom",
                name=nm + "_pad",
                type="box",
                size=_fmt(PAD_HALF),
                condim="4",
                friction="1 0.005 0.0001",
                solref=PAD_SOLREF,
                rgba="0.8 0.3 0.3 1",
            )

    # ---------------------------------------------------------------- door
    dframe = ET.SubElement(
        wb,
        "body",
        name="door_frame",
        pos=_fmt([P["door_hinge_x"], P["door_hinge_y"], 0.0]),
        quat=_fmt([math.cos(P["door_yaw"] / 2), 0, 0, math.sin(P["door_yaw"] / 2)]),
    )
    hinge = door.joints["door_hinge"]
    leaf = ET.SubElement(dframe, "body", name="door_leaf")
    _place(leaf, hinge)
    m, w, hgt, t = P["door_mass"], P["door_width"], P["door_height"], P["door_thickness"]
    ET.SubElement(
        leaf,
        "inertial",
        pos=_fmt([P["door_leaf_offset"], -w / 2, hgt / 2]),
        mass=f"{m:.12g}",
        diaginertia=_fmt(
            [m * (w * w + hgt * hgt) / 12, m * (t * t + hgt * hgt) / 12, m * (t * t + w * w) / 12]
        ),
    )
    ET.SubElement(
        leaf,
        "joint",
        name="door_hinge",
        type="hinge",
        axis=_fmt(hinge["axis"]),
        range=_fmt(hinge["range"]),
        limited="true" if contact else "false",
        solreflimit=STOP_SOLREF,
    )
    ET.SubElement(
        leaf,
        "geom",
        name="leaf",
        type="box",
        size=_fmt([t / 2, w / 2, hgt / 2]),
        pos=_fmt([P["door_leaf_offset"], -w / 2, hgt / 2]),
        rgba="0.6 0.45 0.3 1",
    )
    hj = door.joints["handle_joint"]
    hli = door.links["handle"]
    assert hli is not None, "the door URDF's handle link has an inertial"
    hb = ET.SubElement(
        leaf, "body", name="handle", pos=_fmt([0.0, -P["handle_distance"], P["handle_height"]])
    )
    mh = P["handle_mass"]
    Ih = [x * mh / hli["mass"] for x in hli["I"]]
    ET.SubElement(hb, "inertial", pos="0 0 0", mass=f"{mh:.12g}", fullinertia=_fmt(Ih))
    ET.SubElement(
        hb,
        "joint",
        name="handle_joint",
        type="hinge",
        axis=_fmt(hj["axis"]),
        range=_fmt(hj["range"]),
        limited="true" if contact else "false",
        solreflimit=STOP_SOLREF,
    )
    lever = P["handle_lever"]
    ET.SubElement(hb, "site", name="handle_tip", pos=_fmt([0.0, lever, 0.0]), size="0.005")
    ET.SubElement(
        hb,
        "geom",
        name="lever",
        type="capsule",
        fromto=_fmt([0, 0, 0, 0, lever + (LEVER_OVERHANG if contact else 0.0), 0]),
        size=f"{LEVER_RADIUS}",
        condim="4",
        friction="1 0.005 0.0001",
        solref=PAD_SOLREF,
        rgba="0.8 0.8 0.2 1",
    )
    if contact:
        ET.SubElement(
            wb,
            "geom",
            name="floor",
            type="plane",
            size="5 5 0.1",
            condim="3",
            friction="1 0.005 0.0001",
            solref="0.004 1",
            rgba="0.9 0.9 0.9 1",
        )

        # the only contacts: explicit pairs (no broad phase; the FMU sets their friction at run time)
        cp = ET.SubElement(mj, "contact")
        for w in ("wheel_left_tyre", "wheel_right_tyre"):
            ET.SubElement(
                cp,
                "pair",
                name=w,
                geom1="floor",
                geom2=w,
                condim="3",
                friction="1 1 0.005 0.0001 0.0001",
                solref="0.004 1",
            )
        for c in ("caster_front", "caster_rear"):
            ET.SubElement(cp, "pair", name=c, geom1="floor", geom2=c, condim="1", solref="0.004 1")
        for f in ("finger_a_pad", "finger_b_pad"):
            ET.SubElement(
                cp,
                "pair",
                name=f,
                geom1=f,
                geom2="lever",
                condim="4",
                friction="1 1 0.005 0.0001 0.0001",
                solref=PAD_SOLREF,
            )

    # ------------------------------------------------------------ equalities
    eq = ET.SubElement(mj, "equality")
    ET.SubElement(
        eq, "joint", name="latch", joint1="door_hinge", polycoef="0 0 0 0 0", active="false", solref="0.002 1"
    )
    ET.SubElement(
        eq,
        "connect",
        name="grasp",
        body1="handle",
        body2="gripper",
        anchor="0 0.1 0",
        active="false",
        solref="0.002 1",
    )
    if contact:
        # parallel gripper: the two fingers are geared to move symmetrically (a rack), so a
        # sideways load on the pads goes into the gripper instead of sliding the finger pair
        ET.SubElement(
            eq,
            "joint",
            name="finger_gear",
            joint1="finger_a_slide",
            joint2="finger_b_slide",
            polycoef="0 1 0 0 0",
            solref="0.002 1",
        )
    ET.indent(mj)
    return ET.tostring(mj, encoding="unicode") + "\n"


def write(out_dir) -> list[pathlib.Path]:
    """Write ``door_robot.xml`` (contact) and ``door_robot_ideal.xml`` into out_dir."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for variant, name in (("contact", "door_robot.xml"), ("ideal", "door_robot_ideal.xml")):
        p = out_dir / name
        p.write_text(generate(variant))
        paths.append(p)
    return paths


if __name__ == "__main__":
    import sys

    print(generate(sys.argv[1] if len(sys.argv) > 1 else "contact"))
