"""A stand-in for a third-party door plant: ``ThirdPartyDoorRobot.fmu``, the FMI 2.0 door plant
with other port names (what another tool's export would call them).

It is ``DoorRobot.fmu`` with the variables renamed in its modelDescription.xml (the binary
addresses variables by value reference only, so the renamed FMU behaves identically).
``scenarios/swap_plant.yaml`` swaps it in for the project's plant by port aliases alone.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

#: the project's name -> the "third-party" name
RENAMES = {
    **{f"q[{i}]": f"joint_position[{i}]" for i in range(1, 6)},
    **{f"qd[{i}]": f"joint_velocity[{i}]" for i in range(1, 6)},
    **{f"tau[{i}]": f"joint_torque[{i}]" for i in range(1, 6)},
    **{f"tau_wheel[{i}]": f"wheel_torque[{i}]" for i in range(1, 3)},
    **{f"contact_force[{i}]": f"handle_force[{i}]" for i in range(1, 4)},
    "base_pose[1]": "base_x",
    "base_pose[2]": "base_y",
    "base_pose[3]": "base_yaw",
    "grasp": "grip_command",
    "grasped": "gripping",
    "door_angle": "door_hinge_angle",
    "friction_viscous": "joint_viscous_friction",
}


def build_thirdparty_plant(source: Path, out: Path) -> Path:
    """Write ``out`` (ThirdPartyDoorRobot.fmu) from ``source`` (DoorRobot.fmu); cached by mtime."""
    source, out = Path(source), Path(out)
    if out.exists() and out.stat().st_mtime > max(source.stat().st_mtime, Path(__file__).stat().st_mtime):
        return out
    with zipfile.ZipFile(source) as zin:
        root = ET.fromstring(zin.read("modelDescription.xml"))
        for sv in root.iter("ScalarVariable"):
            name = sv.get("name")
            if name in RENAMES:
                sv.set("name", RENAMES[name])
        root.set("modelName", "ThirdPartyDoorRobot")
        root.set("description", "The door plant with third-party port names (cosim.door.thirdparty)")
        part = out.with_suffix(".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = (
                    ET.tostring(root, encoding="UTF-8", xml_declaration=True)
                    if item.filename == "modelDescription.xml"
                    else zin.read(item.filename)
                )
                zout.writestr(item, data)
    os.replace(part, out)
    return out
