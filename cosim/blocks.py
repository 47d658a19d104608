"""Small general-purpose Python blocks for wiring scenarios (sources, gains, couplings)."""

from __future__ import annotations

import math

from cosim.block import Block, Input, Output, Parameter


class Constant(Block):
    """y = value"""

    y = Output()
    value = Parameter(0.0)

    def setup(self, t0: float) -> None:
        self.y = self.value

    def step(self, t: float, dt: float) -> None:
        self.y = self.value


class Sine(Block):
    """y = offset + amplitude sin(2 pi f t + phase), evaluated at the end of each step."""

    y = Output()
    amplitude = Parameter(1.0)
    frequency = Parameter(1.0, unit="Hz")
    phase = Parameter(0.0, unit="rad")
    offset = Parameter(0.0)

    def _at(self, t):
        return self.offset + self.amplitude * math.sin(2 * math.pi * self.frequency * t + self.phase)

    def setup(self, t0: float) -> None:
        self.y = self._at(t0)

    def step(self, t: float, dt: float) -> None:
        self.y = self._at(t + dt)


class Gain(Block):
    """y = k u (direct feedthrough)."""

    u = Input()
    y = Output()
    k = Parameter(1.0)
    direct_feedthrough = True

    def setup(self, t0: float) -> None:
        self.y = self.k * self.u

    def step(self, t: float, dt: float) -> None:
        self.y = self.k * self.u


class Spring(Block):
    """Linear spring-damper between two bodies: f1 = k (x2 - x1) + c (v2 - v1), f2 = -f1.

    Direct feedthrough: the forces follow the positions of the same instant.
    """

    x1 = Input(unit="m")
    v1 = Input(unit="m/s")
    x2 = Input(unit="m")
    v2 = Input(unit="m/s")
    f1 = Output(unit="N")
    f2 = Output(unit="N")
    k = Parameter(1.0, unit="N/m")
    c = Parameter(0.0, unit="N s/m")
    direct_feedthrough = True

    def _update(self):
        f = self.k * (self.x2 - self.x1) + self.c * (self.v2 - self.v1)
        self.f1 = f
        self.f2 = -f

    def setup(self, t0: float) -> None:
        self._update()

    def step(self, t: float, dt: float) -> None:
        self._update()
