"""Python blocks used by the core tests (loaded by file path from scenarios)."""

import numpy as np

from cosim.block import Block, Input, Output, Parameter


class StepCounter(Block):
    """Counts its own steps and remembers when it was called."""

    n = Output(type="Integer")
    last_t = Output(unit="s")

    calls: list

    def setup(self, t0):
        self.calls = []
        self.n = 0

    def step(self, t, dt):
        self.calls.append((t, dt))
        self.n = self.n + 1
        self.last_t = t


class VectorSum(Block):
    """s = sum of a 2-vector input; y = the vector itself (array in, array out)."""

    u = Input(size=2)
    s = Output()
    y = Output(size=2)
    direct_feedthrough = True

    def setup(self, t0):
        self.step(t0, 0.0)

    def step(self, t, dt):
        self.s = float(np.sum(self.u))
        self.y = self.u


class Exploding(Block):
    """Raises in step once t reaches ``at``."""

    y = Output()
    at = Parameter(0.5)

    def step(self, t, dt):
        if t >= self.at:
            raise RuntimeError("controller diverged")
        self.y = t
