"""SI decomposition (exponents of kg, m, s, rad) of every unit the two door plants declare.

One table for the Pinocchio plant's FMUs (FMI 3 unit definitions in ``plant_fmu3.py``, the units
patched into the FMI 2 description by ``build.py``) and the native plant's (``native/build.py``);
each description lists only the units its variables use. Copied into the Pinocchio FMUs'
package ``doorrobot_model``: standard library only.
"""

UNIT_DEFS = {
    "m": dict(m=1),
    "rad": dict(rad=1),
    "s": dict(s=1),
    "kg": dict(kg=1),
    "J": dict(kg=1, m=2, s=-2),
    "N": dict(kg=1, m=1, s=-2),
    "N.m": dict(kg=1, m=2, s=-2),
    "m/s": dict(m=1, s=-1),
    "rad/s": dict(rad=1, s=-1),
    "1/s": dict(s=-1),
    "Hz": dict(s=-1),
    "N.s/m": dict(kg=1, s=-1),
    "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1),
    "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1),
    "1": dict(),
}
