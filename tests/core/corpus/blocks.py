"""Blocks used by the error corpus."""

from cosim.block import Block, Output


class Vector3(Block):
    """A constant 3-vector."""

    y = Output(size=3)

    def step(self, t, dt):
        self.y = (1.0, 2.0, 3.0)
