"""ODE solvers for Model Exchange FMUs: CVode (SUNDIALS, via fmpy's bindings), RK4, Euler.

A solver integrates the continuous states of one ME FMU between events. It talks to the
FMU only through an :class:`OdeCalls` object (raw FMI calls on preallocated buffers), so
the per-evaluation cost is a few ctypes calls:

* ``reset(t)`` -- read the states from the FMU and restart at ``t`` (after an event, or
  when the held inputs changed: the right-hand side jumped, so the multistep history is
  void);
* ``advance(t_stop)`` -- integrate to ``t_stop`` or to the first state event (a sign change
  of an event indicator) before it; returns ``(t_reached, state_event)`` and leaves the FMU
  at that time with those states.

CVode uses BDF with a dense linear solver and root finding on the event indicators, with
``rtol`` and ``atol = rtol * nominal`` per state (as fmpy does). The fixed-step methods take
steps of ``step`` (the last one clipped) and locate a state event by bisection on the step
length to ``1e-12`` s.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, byref, c_double

import numpy as np

SOLVERS = ("cvode", "rk4", "euler")


class SolverError(RuntimeError):
    """The solver failed (or an FMI call inside it did); the message says which."""


class OdeCalls:
    """Raw FMI calls of one instance, as solvers need them. Each returns the FMI status.

    ``set_time(t)``, ``set_x(ptr, n)``, ``get_x(ptr, n)``, ``get_dx(ptr, n)``,
    ``get_z(ptr, n)``, ``get_nominals(ptr, n)``; ``check(status, call)`` raises on errors.
    """

    def __init__(self, inst, set_time, set_x, get_x, get_dx, get_z, get_nominals, check):
        self.inst = inst
        self._st, self._sx, self._gx, self._gdx, self._gz, self._gn = (
            set_time,
            set_x,
            get_x,
            get_dx,
            get_z,
            get_nominals,
        )
        self.check = check

    def set_time(self, t):
        return self._st(self.inst, t)

    def set_x(self, p, n):
        return self._sx(self.inst, p, n)

    def get_x(self, p, n):
        return self._gx(self.inst, p, n)

    def get_dx(self, p, n):
        return self._gdx(self.inst, p, n)

    def get_z(self, p, n):
        return self._gz(self.inst, p, n)

    def get_nominals(self, p, n):
        return self._gn(self.inst, p, n)


def make_solver(
    name: str,
    calls: OdeCalls,
    nx: int,
    nz: int,
    t0: float,
    *,
    rtol: float = 1e-6,
    step: float | None = None,
    max_step: float = float("inf"),
):
    if name == "cvode":
        return CVodeSolver(calls, nx, nz, t0, rtol=rtol, max_step=max_step)
    if name in ("rk4", "euler"):
        return FixedStepSolver(calls, nx, nz, t0, method=name, step=step)
    raise ValueError(f"unknown solver {name!r}; use one of {', '.join(SOLVERS)}")


class CVodeSolver:
    """SUNDIALS CVode (BDF, dense Newton) with root finding on the event indicators."""

    def __init__(
        self,
        calls: OdeCalls,
        nx: int,
        nz: int,
        t0: float,
        rtol: float = 1e-6,
        max_step: float = float("inf"),
        max_num_steps: int = 100000,
    ):
        from fmpy import sundials as sd

        self._sd = sd
        self.calls, self.nz = calls, nz
        self.discrete = nx == 0  # CVode needs a state: integrate a dummy one
        self.nx = nx if nx else 1
        self.t = t0
        self.error: Exception | None = None
        self.ctx = sd.SUNContext()
        self._ok(sd.SUNContext_Create(sd.SUN_COMM_NULL, byref(self.ctx)), "SUNContext_Create")
        self.y = sd.N_VNew_Serial(self.nx, self.ctx)
        self.abstol = sd.N_VNew_Serial(self.nx, self.ctx)
        self.py = sd.NV_DATA_S(self.y)
        self.x = np.ctypeslib.as_array(self.py, (self.nx,))
        self.atol = np.ctypeslib.as_array(sd.NV_DATA_S(self.abstol), (self.nx,))
        self.rtol = rtol
        self._load_states()
        self.mem = sd.CVodeCreate(sd.CV_BDF, self.ctx)
        self._f = sd.CVRhsFn(self._rhs_discrete if self.discrete else self._rhs)
        self._g = sd.CVRootFn(self._roots)
        self._eh = sd.SUNErrHandlerFn(self._on_error)
        self._ok(sd.SUNContext_PushErrHandler(self.ctx, self._eh, None), "PushErrHandler")
        self._ok(sd.CVodeInit(self.mem, self._f, t0, self.y), "CVodeInit")
        self._ok(sd.CVodeSVtolerances(self.mem, rtol, self.abstol), "CVodeSVtolerances")
        if nz:
            self._ok(sd.CVodeRootInit(self.mem, nz, self._g), "CVodeRootInit")
            sd.CVodeSetNoInactiveRootWarn(self.mem)
        self.A = sd.SUNDenseMatrix(self.nx, self.nx, self.ctx)
        self.LS = sd.SUNLinSol_Dense(self.y, self.A, self.ctx)
        self._ok(sd.CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        if np.isfinite(max_step):
            self._ok(sd.CVodeSetMaxStep(self.mem, max_step), "CVodeSetMaxStep")
        self._ok(sd.CVodeSetMaxNumSteps(self.mem, max_num_steps), "CVodeSetMaxNumSteps")
        self._tret = sd.realtype(0.0)
        self._tret_ref = byref(self._tret)
        self._roots_found = np.zeros(max(nz, 1), dtype=np.int32)
        self._cvode, self._normal = sd.CVode, sd.CV_NORMAL
        from fmpy.sundials.libraries import sundials_cvode

        self._set_stop = sundials_cvode.CVodeSetStopTime  # not wrapped by fmpy: bind it here
        self._set_stop.argtypes = [ctypes.c_void_p, sd.realtype]
        self._set_stop.restype = ctypes.c_int
        self.stop_at_targets = False
        self._sd_data = sd.NV_DATA_S
        self._last_error = ""

    def _ok(self, flag, call):
        if flag < 0:
            raise SolverError(f"{call} failed (flag {flag}){self._detail()}")

    def _detail(self):
        return f": {self._last_error}" if getattr(self, "_last_error", "") else ""

    def _on_error(self, line, func, file, msg, code, user_data, ctx):
        self._last_error = (msg or b"").decode("utf-8", "replace")

    def _load_states(self):
        c = self.calls
        if self.discrete:
            self.x[:] = 0.0
            self.atol[:] = self.rtol
            return
        c.check(c.get_x(self.py, self.nx), "getContinuousStates")
        c.check(
            c.get_nominals(self.atol.ctypes.data_as(POINTER(c_double)), self.nx),
            "getNominalsOfContinuousStates",
        )
        np.abs(self.atol, out=self.atol)
        self.atol[self.atol == 0] = 1.0
        self.atol *= self.rtol

    # -- callbacks from CVode (must not raise) ------------------------------------------
    def _rhs(self, t, y, ydot, user_data):
        c = self.calls
        try:
            st = c.set_time(t)
            if st < 2:
                st = c.set_x(self._sd_data(y), self.nx)
            if st < 2:
                st = c.get_dx(self._sd_data(ydot), self.nx)
            if st >= 2:
                self.error = SolverError(
                    f"an FMI call in the right-hand side returned status {st} at t={t:g}"
                )
                return -1
            return 0
        except Exception as exc:  # noqa: BLE001 -- reported after CVode returns
            self.error = exc
            return -1

    def _rhs_discrete(self, t, y, ydot, user_data):
        np.ctypeslib.as_array(self._sd_data(ydot), (self.nx,))[:] = 0.0
        return 0

    def _roots(self, t, y, gout, user_data):
        c = self.calls
        try:
            st = c.set_time(t)
            if st < 2 and not self.discrete:
                st = c.set_x(self._sd_data(y), self.nx)
            if st < 2:
                st = c.get_z(gout, self.nz)
            if st >= 2:
                self.error = SolverError(f"an FMI call in the root function returned status {st} at t={t:g}")
                return -1
            return 0
        except Exception as exc:  # noqa: BLE001
            self.error = exc
            return -1

    # -- protocol ----------------------------------------------------------------------------
    def reset(self, t: float) -> None:
        self._load_states()
        self.t = t
        self._ok(self._sd.CVodeReInit(self.mem, t, self.y), "CVodeReInit")

    def advance(self, t_stop: float) -> tuple[float, bool]:
        if self.stop_at_targets:  # never step past t_stop (the inputs may change there)
            self._set_stop(self.mem, t_stop)
        flag = self._cvode(self.mem, t_stop, self.y, self._tret_ref, self._normal)
        if flag < 0:
            err, self.error = self.error, None
            if err is not None:
                raise SolverError(f"CVode failed at t={self._tret.value:g}: {err}") from None
            raise SolverError(f"CVode failed at t={self._tret.value:g} (flag {flag}){self._detail()}")
        t = self._tret.value
        if flag == 1:  # CV_TSTOP_RETURN: returned exactly at t_stop
            flag = 0
        c = self.calls
        c.check(c.set_time(t), "setTime")
        if not self.discrete:
            c.check(c.set_x(self.py, self.nx), "setContinuousStates")
        self.t = t
        return t, flag == 2  # CV_ROOT_RETURN

    def free(self) -> None:
        sd = self._sd
        if getattr(self, "mem", None) is not None:
            sd.CVodeFree(byref(ctypes.c_void_p(self.mem)))
            self.mem = None


class FixedStepSolver:
    """Classical RK4 or explicit Euler with fixed steps; state events located by bisection."""

    def __init__(
        self, calls: OdeCalls, nx: int, nz: int, t0: float, method: str = "rk4", step: float | None = None
    ):
        self.calls, self.nx, self.nz = calls, nx, nz
        self.method, self.h = method, step
        self.t = t0
        self.x = np.zeros(nx)
        self.x0 = np.zeros(nx)
        self.xn = np.zeros(nx)
        self.k = np.zeros((4, nx))
        self.z = np.zeros(nz)
        self.zn = np.zeros(nz)
        self._px = self.x.ctypes.data_as(POINTER(c_double))
        self._pxn = self.xn.ctypes.data_as(POINTER(c_double))
        self._pz = self.z.ctypes.data_as(POINTER(c_double))
        self._pzn = self.zn.ctypes.data_as(POINTER(c_double))
        self._stage = np.zeros(nx)
        self._pstage = self._stage.ctypes.data_as(POINTER(c_double))
        self._pk = [self.k[i].ctypes.data_as(POINTER(c_double)) for i in range(4)]
        self.reset(t0)

    def reset(self, t: float) -> None:
        c = self.calls
        self.t = t
        if self.nx:
            c.check(c.get_x(self._px, self.nx), "getContinuousStates")
        if self.nz:
            c.check(c.get_z(self._pz, self.nz), "getEventIndicators")

    def _f(self, t, x_ptr, k_ptr):
        c = self.calls
        c.check(c.set_time(t), "setTime")
        if self.nx:
            c.check(c.set_x(x_ptr, self.nx), "setContinuousStates")
            c.check(c.get_dx(k_ptr, self.nx), "getDerivatives")

    def _one_step(self, t, h):
        """xn = one step of length h from (t, x0)."""
        x0, k, s = self.x0, self.k, self._stage
        if self.nx == 0:
            return
        if self.method == "euler":
            self._f(t, self._px, self._pk[0])
            np.multiply(k[0], h, out=self.xn)
            self.xn += x0
            return
        self._f(t, self._px, self._pk[0])
        np.multiply(k[0], 0.5 * h, out=s)
        s += x0
        self._f(t + 0.5 * h, self._pstage, self._pk[1])
        np.multiply(k[1], 0.5 * h, out=s)
        s += x0
        self._f(t + 0.5 * h, self._pstage, self._pk[2])
        np.multiply(k[2], h, out=s)
        s += x0
        self._f(t + h, self._pstage, self._pk[3])
        self.xn[:] = x0 + (h / 6.0) * (k[0] + 2.0 * k[1] + 2.0 * k[2] + k[3])

    def _land(self, t):
        """Put the FMU at (t, xn) and read the event indicators into zn."""
        c = self.calls
        c.check(c.set_time(t), "setTime")
        if self.nx:
            c.check(c.set_x(self._pxn, self.nx), "setContinuousStates")
        if self.nz:
            c.check(c.get_z(self._pzn, self.nz), "getEventIndicators")

    def _crossed(self) -> bool:
        z, zn = self.z, self.zn
        return bool(np.any(((z < 0) & (zn >= 0)) | ((z > 0) & (zn <= 0))))

    def advance(self, t_stop: float) -> tuple[float, bool]:
        t = self.t
        h_max = self.h if self.h else t_stop - t
        while t < t_stop:
            last = t + h_max >= t_stop - 1e-12 * max(1.0, abs(t_stop))
            h = t_stop - t if last else h_max
            t_new = t_stop if last else t + h
            self.x0[:] = self.x
            self._one_step(t, h)
            self._land(t_new)
            if self.nz and self._crossed():
                lo, hi = 0.0, h
                while hi - lo > 1e-12 * max(1.0, abs(t)) and hi - lo > 1e-14:
                    mid = 0.5 * (lo + hi)
                    self._one_step(t, mid)
                    self._land(t + mid)
                    if self._crossed():
                        hi = mid
                    else:
                        lo = mid
                self._one_step(t, hi)
                self._land(t + hi)
                self.x[:] = self.xn
                self.t = t + hi
                self.z[:] = self.zn
                return self.t, True
            self.x[:] = self.xn
            if self.nz:
                self.z[:] = self.zn
            t = t_new
        self.t = t
        return t, False

    def free(self) -> None:
        pass
