"""A small, self-contained tracking problem for sweep examples, tests and the benchmark.

A mass on a spring with viscous and Coulomb friction and a sinusoidal disturbance force
(``Plant``) follows a minimum-jerk reference (``Reference``) under a controller
(``Controller``) that adds model-based feed-forward (with its own, possibly wrong, model
``m_hat``, ``c_hat``, ``k_hat``) to PID feedback. ``tracking_metrics`` is a scenario
``metrics:`` hook. Nothing here needs an FMU or a compiler.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cosim.block import Block, Input, Output, Parameter
from cosim.results.store import Results


class Reference(Block):
    """Minimum-jerk move from 0 to ``target`` over ``duration`` seconds, starting at ``t0``."""

    r = Output(unit="m")
    rd = Output(unit="m/s")
    rdd = Output(unit="m/s2")
    target = Parameter(0.5, unit="m")
    duration = Parameter(1.0, unit="s")
    t0 = Parameter(0.1, unit="s")

    def _at(self, t):
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        inside = 0.0 < s < 1.0
        self.r = self.target * (10 * s**3 - 15 * s**4 + 6 * s**5)
        self.rd = self.target * (30 * s**2 - 60 * s**3 + 30 * s**4) / T if inside else 0.0
        self.rdd = self.target * (60 * s - 180 * s**2 + 120 * s**3) / T**2 if inside else 0.0

    def setup(self, t0: float) -> None:
        self._at(t0)

    def step(self, t: float, dt: float) -> None:
        self._at(t + dt)


class Plant(Block):
    """m a = F - c v - k x - mu m g tanh(v / v_eps) + d sin(2 pi f t); ``substeps`` per step."""

    F = Input(unit="N")
    x = Output(unit="m")
    v = Output(unit="m/s")
    m = Parameter(2.0, unit="kg")
    c = Parameter(1.0, unit="N s/m")
    k = Parameter(5.0, unit="N/m")
    mu = Parameter(0.05, description="Coulomb friction coefficient")
    disturbance = Parameter(0.5, unit="N")
    frequency = Parameter(1.5, unit="Hz")
    substeps = Parameter(4)

    def setup(self, t0: float) -> None:
        if self.m <= 0:
            raise ValueError(f"mass must be positive, got {self.m}")
        self._x, self._v = 0.0, 0.0
        self.x, self.v = 0.0, 0.0

    def step(self, t: float, dt: float) -> None:
        n = int(self.substeps)
        h = dt / n
        x, v, m = self._x, self._v, self.m
        F = self.F
        for i in range(n):
            ti = t + i * h
            d = self.disturbance * math.sin(2 * math.pi * self.frequency * ti)
            a = (F - self.c * v - self.k * x - self.mu * m * 9.81 * math.tanh(v / 1e-3) + d) / m
            v += h * a  # semi-implicit Euler
            x += h * v
        self._x, self._v = x, v
        self.x, self.v = x, v


class Controller(Block):
    """F = m_hat rdd + c_hat rd + k_hat r + kp e + kd de + ki int(e), clipped to +-f_max."""

    r = Input(unit="m")
    rd = Input(unit="m/s")
    rdd = Input(unit="m/s2")
    x = Input(unit="m")
    v = Input(unit="m/s")
    F = Output(unit="N")
    kp = Parameter(40.0)
    kd = Parameter(8.0)
    ki = Parameter(0.0)
    m_hat = Parameter(2.0, unit="kg")
    c_hat = Parameter(1.0, unit="N s/m")
    k_hat = Parameter(5.0, unit="N/m")
    f_max = Parameter(50.0, unit="N")
    direct_feedthrough = True

    def _law(self):
        e, ed = self.r - self.x, self.rd - self.v
        f = (
            self.m_hat * self.rdd
            + self.c_hat * self.rd
            + self.k_hat * self.r
            + self.kp * e
            + self.kd * ed
            + self.ki * self._integral
        )
        self.F = max(-self.f_max, min(self.f_max, f))

    def setup(self, t0: float) -> None:
        self._integral = 0.0
        self._law()

    def step(self, t: float, dt: float) -> None:
        self._integral += (self.r - self.x) * dt
        self._law()


def tracking_metrics(results: Results, scenario: Any) -> dict:
    """RMS and peak tracking error, RMS force, final error."""
    e = results["ref.r"] - results["plant.x"]
    f = results["ctrl.F"]
    return {
        "rms_error": float(np.sqrt(np.mean(e**2))),
        "max_error": float(np.max(np.abs(e))),
        "rms_force": float(np.sqrt(np.mean(f**2))),
        "final_error": float(abs(e[-1])),
    }


tracking_metrics.meta = {  # type: ignore[attr-defined]
    "rms_error": {"unit": "m", "better": "lower", "label": "RMS tracking error"},
    "max_error": {"unit": "m", "better": "lower", "label": "peak tracking error"},
    "rms_force": {"unit": "N", "better": "lower", "label": "RMS control force"},
    "final_error": {"unit": "m", "better": "lower", "label": "final error"},
}
