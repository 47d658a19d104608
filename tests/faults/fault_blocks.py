"""Python blocks for the fault tests."""

import time

from cosim.block import Block, Input, Output, Parameter


class SlowGain(Block):
    """y = k u, sleeping ``sleep`` seconds per step (a run that takes wall time)."""

    u = Input()
    y = Output()
    k = Parameter(1.0)
    sleep = Parameter(0.0)
    direct_feedthrough = True

    def step(self, t, dt):
        if self.sleep:
            time.sleep(self.sleep)
        self.y = self.k * self.u
