"""Blocks used by the error corpus."""

from cosim.block import Block, Output


class Vector3(Block):
    """A constant 3-vector."""

    y = Output(size=3)

    def step(self, t, dt):
        self.y = (1.0, 2.0, 3.0)


class Wide(Block):
    """A constant 1000-vector (a recording that does not fit in memory at many steps)."""

    y = Output(size=1000)

    def step(self, t, dt):
        pass
