"""Python blocks for the fault tests."""

import os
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


class DiskFiller(Block):
    """From ``at`` seconds of simulated time on, fills the disk holding ``path`` (one file,
    written until the disk is full): the next space the run reserves is refused."""

    u = Input()
    y = Output()
    at = Parameter(1.0)
    path = Parameter("")
    direct_feedthrough = True

    def setup(self, t0):
        self._done = False

    def step(self, t, dt):
        self.y = self.u
        if t >= self.at and not getattr(self, "_done", False):
            self._done = True
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT, 0o644)
            try:
                while os.write(fd, b"\0" * 4096):
                    pass
            except OSError:
                pass
            finally:
                os.close(fd)
