"""Test-only block: a component that kills its own process (as a crashing FMU would)."""

import os
import signal
from pathlib import Path

from cosim.block import Block, Output, Parameter


class Killer(Block):
    """mode 'never' | 'once' (SIGKILL unless ``marker`` exists; creates it) | 'always'."""

    y = Output()
    mode = Parameter("never")
    marker = Parameter("")
    at = Parameter(0.05)

    def setup(self, t0):
        self.y = 0.0

    def step(self, t, dt):
        if self.mode == "never" or t < self.at:
            return
        if self.mode == "once":
            marker = Path(self.marker)
            if marker.exists():
                return
            marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
