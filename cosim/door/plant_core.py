"""ctypes binding of the plant's native core (``libplant_core.so``, compiled from ``plant_core.cpp``
by ``cosim.door.plant_core_build``): one C++ call per communication step for the common paths of
``plant.DoorRobotPlant`` (see ``plant_core.cpp`` for what it covers and why).

Copied with ``plant.py`` into the FMUs' package ``doorrobot_model``, with the library beside it;
imports nothing from ``cosim``. ``load()`` finds the library (``$DOORROBOT_PLANT_CORE``: a path to
a library, or ``python`` to force the Python path; else the library beside this file) and returns
it with the reason when it cannot: the plant then runs in Python.
"""

from __future__ import annotations

import ctypes
import os
import pathlib

import numpy as np

LIB_NAME = "libplant_core.so"
ENV = "DOORROBOT_PLANT_CORE"  # "python": force the Python path; a path: that library
NY, NAUX = 19, 3
# the plant attributes of plant_core.cpp's struct Params, in its order (then q_lower[5], q_upper[5])
PARAM_ORDER = (
    "cv",
    "cc",
    "fsmooth",
    "fvs",
    "fzero",
    "dA",
    "dw",
    "klim",
    "clim",
    "cbase",
    "cyaw",
    "cdoor",
    "kdoor",
    "kh",
    "ch",
    "latch_thr",
    "bg_kp",
    "bg_kd",
    "project",
    "rw",
    "track",
    "door_closer",
    "door_fric",
    "h_preload",
    "h_fric",
    "latch_fric",
    "crr",
    "crr_v",
    "handle_lever",
    "latch_enabled",
    "hinge_x",
    "hinge_y",
    "g_k",
    "g_c",
    "g_delay",
    "g_ramp",
    "g_force",
    "g_mu",
    "stick_slip",
)
NPARAM = len(PARAM_ORDER) + 10
MAX_EVENTS = 16

_D = ctypes.POINTER(ctypes.c_double)
_loaded: dict[str, tuple[ctypes.CDLL | None, str]] = {}


def library_path() -> tuple[pathlib.Path | None, str]:
    """(library to load, or None; why not)."""
    env = os.environ.get(ENV, "").strip()
    if env.lower() == "python":
        return None, f"${ENV}=python"
    path = pathlib.Path(env) if env else pathlib.Path(__file__).resolve().with_name(LIB_NAME)
    if not path.is_file():
        return None, f"no {path}"
    return path, ""


def load(path: str | os.PathLike | None = None, n_real_outputs: int | None = None):
    """(the library, "") or (None, reason). Checks the Pinocchio version it was compiled against
    and its sizes against this binding (and ``n_real_outputs``, the plant's REAL_OUTPUTS)."""
    if path is None:
        path, why = library_path()
        if path is None:
            return None, why
    elif not pathlib.Path(path).is_file():
        return None, f"no {path}"
    key = str(path)
    if key not in _loaded:
        _loaded[key] = _open(pathlib.Path(path))
    lib, why = _loaded[key]
    if lib is not None and n_real_outputs is not None:
        sizes = (ctypes.c_int * 4)()
        lib.dr_sizes(sizes)
        if sizes[1] != n_real_outputs:
            return None, f"{path} serves {sizes[1]} outputs, the plant has {n_real_outputs} (stale build)"
    return lib, why


def _open(path: pathlib.Path):
    import pinocchio

    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:  # the message names the file
        return None, f"cannot load the library: {exc}"
    lib.dr_pinocchio_version.restype = ctypes.c_char_p
    built = lib.dr_pinocchio_version().decode()
    if built != pinocchio.__version__:
        return None, f"{path} was compiled for Pinocchio {built}, this is {pinocchio.__version__}"
    sizes = (ctypes.c_int * 4)()
    lib.dr_sizes(sizes)
    if (sizes[0], sizes[2], sizes[3]) != (NY, NAUX, NPARAM):
        return None, f"{path} does not match this binding (sizes {list(sizes)}; stale build)"
    lib.dr_create.restype = ctypes.c_void_p
    lib.dr_create.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), ctypes.c_char_p, ctypes.c_int]
    lib.dr_destroy.argtypes = [ctypes.c_void_p]
    lib.dr_error.restype = ctypes.c_char_p
    lib.dr_error.argtypes = [ctypes.c_void_p]
    lib.dr_set_params.argtypes = [ctypes.c_void_p, _D, ctypes.c_int]
    lib.dr_set_anchor.argtypes = [ctypes.c_void_p, _D]
    lib.dr_step.argtypes = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_void_p,
        ctypes.POINTER(ctypes.c_int),
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_void_p,
        ctypes.c_int,
    ]
    lib.dr_outputs.argtypes = [
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_void_p,
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_int,
        ctypes.c_void_p,
    ]
    _I = ctypes.POINTER(ctypes.c_int)
    lib.dr_set_mode.argtypes = [ctypes.c_void_p, _I, _I, ctypes.c_int, _I, _D, ctypes.c_double, _D]
    lib.dr_deriv.argtypes = [ctypes.c_void_p, ctypes.c_double, *[ctypes.c_void_p] * 5]
    return lib, ""


MAX_ROWS = 13  # constraint rows: up to 10 frozen coordinates and 3 welded grasp rows


class NativeCore:
    """One plant's core: a copy of its Pinocchio model in C++ and the buffers the calls share.

    ``y`` (the plant's state array, updated in place), ``u`` (tau[5], tau_wheel[2]) and ``out``
    (the real outputs, then lambda) are numpy arrays whose addresses are passed once per call."""

    def __init__(self, lib, model, frames, n_out):
        self.lib = lib
        err = ctypes.create_string_buffer(512)
        ids = (ctypes.c_int * 4)(*frames)
        h = lib.dr_create(model.saveToString().encode(), ids, err, len(err))
        if not h:
            raise RuntimeError(f"plant core: cannot load the model: {err.value.decode()}")
        self.h: ctypes.c_void_p | None = ctypes.c_void_p(h)  # None once destroyed
        self.u = np.zeros(7)
        self.out = np.zeros(n_out + NAUX)
        self.events = np.zeros(3 * MAX_EVENTS)
        self._latched = ctypes.c_int(0)
        self._y = None
        self._p_u = self.u.ctypes.data
        self._p_out = self.out.ctypes.data
        self._p_ev = self.events.ctypes.data
        self._step = lib.dr_step
        self._pbuf = np.zeros(NPARAM)
        # per-derivative path (dr_deriv): the multipliers of every row, and aux = lambda (3),
        # then the compliant contact state (touching, excess over the friction cap, grip force)
        self.lam_c = np.zeros(MAX_ROWS)
        self.aux = np.zeros(6)
        self._deriv = lib.dr_deriv
        self._p_lc = self.lam_c.ctypes.data
        # fixed state / derivative buffers: copying into them is cheaper than arr.ctypes.data
        self.y_in = np.zeros(NY)
        self.dy = np.zeros(NY)
        self._p_yin = self.y_in.ctypes.data
        self._p_dy = self.dy.ctypes.data
        self._p_aux = self.aux.ctypes.data
        self._flags = (ctypes.c_int * 4)()
        self._frozen = (ctypes.c_int * 10)()
        self._locked = (ctypes.c_int * 10)()
        self._slip = (ctypes.c_double * 10)()
        self._anchor = (ctypes.c_double * 3)()

    def __del__(self):
        h, self.h = getattr(self, "h", None), None
        if h:
            self.lib.dr_destroy(h)

    def _check(self, rc):
        if rc == -1:
            raise RuntimeError(f"plant core: {self.lib.dr_error(self.h).decode()}")
        return rc

    def bind_state(self, y):
        self._y = y
        self._p_y = y.ctypes.data

    def set_params(self, plant):
        p = self._pbuf
        p[: len(PARAM_ORDER)] = [float(getattr(plant, n)) for n in PARAM_ORDER]
        p[len(PARAM_ORDER) :] = [*plant.q_lower, *plant.q_upper]
        self._check(self.lib.dr_set_params(self.h, p.ctypes.data_as(_D), NPARAM))

    def set_anchor(self, local):
        a = np.ascontiguousarray(local, dtype=float)
        self._check(self.lib.dr_set_anchor(self.h, a.ctypes.data_as(_D)))

    def step(self, t, h, n, latched, welded):
        """n RK4 sub-steps over [t, t + h] and the outputs at t + h; returns the latch events
        [(time, released?, handle angle)] and the final latch state."""
        lat = self._latched
        lat.value = int(latched)
        rc = self._step(
            self.h, t, h, n, self._p_y, self._p_u, lat, welded, self._p_out, self._p_ev, MAX_EVENTS
        )
        if rc == 0:
            return (), bool(lat.value)
        if rc == -2:
            raise FloatingPointError(
                f"non-finite state at t={t + h} (singular mass matrix or constraint Jacobian?)"
            )
        self._check(rc)
        ev = self.events[: 3 * rc].tolist()
        return [(ev[3 * i], ev[3 * i + 1] == 1.0, ev[3 * i + 2]) for i in range(rc)], bool(lat.value)

    def outputs(self, t, latched, welded):
        self._check(
            self.lib.dr_outputs(self.h, t, self._p_y, self._p_u, int(latched), int(welded), self._p_out)
        )

    def set_mode(self, grasped, welded, latched, hybrid, frozen, locks, slip_dir, t_grasp, anchor):
        """The modes of ``deriv``: contact kind, latch, frozen coordinates (row order), holds
        (velocity indices), slip directions ({index: +-1}), grasp time, anchor (handle frame)."""
        self._flags[:] = [int(grasped), int(welded), int(latched), int(hybrid)]
        self._frozen[: len(frozen)] = list(frozen)
        self._locked[:] = [int(i in locks) for i in range(10)]
        self._slip[:] = [float(slip_dir.get(i, 0)) for i in range(10)]
        self._anchor[:] = [float(v) for v in anchor]
        self._check(
            self.lib.dr_set_mode(
                self.h,
                self._flags,
                self._frozen,
                len(frozen),
                self._locked,
                self._slip,
                t_grasp,
                self._anchor,
            )
        )

    def deriv(self, t, y, dy):
        """dy/dt at (t, y) into dy with the inputs in ``u``, in the modes of ``set_mode``; the
        multipliers into ``lam_c``, lambda and the contact state into ``aux``."""
        self.y_in[:] = y
        if self._deriv(self.h, t, self._p_yin, self._p_u, self._p_dy, self._p_lc, self._p_aux):
            self._check(-1)
        dy[:] = self.dy
