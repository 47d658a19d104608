"""Stepping rules: how one communication step moves values between components.

An algorithm is chosen by the scenario's ``algorithm:`` key. The master owns time, events
and observers; an algorithm only knows, for the step ``t -> t + h`` of tick ``k``, which
component reads its inputs when, and when each one steps. Every name was resolved by
``system.build_system``; per step an algorithm only moves numbers.

Each due component's inputs are gathered once per step, right before its ``push_inputs``:
one ``take`` of its bus slots into its input buffer, then its connection transforms
(factor/offset, unit conversion: :class:`cosim.system.wiring.Gather`), if it has any.

A new rule subclasses :class:`Algorithm` and registers itself with :func:`register`::

    @register("my-rule")
    class MyRule(Algorithm):
        def step(self, k, t): ...
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from cosim.components.base import Component
    from cosim.system.build import System
    from cosim.system.transforms import InputTransform

_NO_GATHER = np.zeros(0, dtype=np.intp)  # a component that reads nothing from the bus per step

#: algorithm name (as written in scenarios) -> class
ALGORITHMS: dict[str, type[Algorithm]] = {}


def register(name: str) -> Callable[[type[Algorithm]], type[Algorithm]]:
    """Class decorator: make an algorithm selectable as ``algorithm: <name>``."""

    def add(cls: type[Algorithm]) -> type[Algorithm]:
        cls.name = name
        ALGORITHMS[name] = cls
        return cls

    return add


class Algorithm:
    """One communication step of a built System. Call order: ``setup`` once, then ``step``."""

    name = ""

    def __init__(self, system: System):
        self.system = system
        self.n = system.n_steps
        self.h = system.scenario.time.step
        gather = {g.component.name: g for g in system.gathers}
        #: per component, in stepping order: (component, bus slots of its gather, its input
        #: buffer, its input transform or None, every); the gather is inlined in ``step``
        self.plan: list[tuple[Component, np.ndarray, np.ndarray, InputTransform | None, int]] = []
        for c in self.stepping_order():
            g = gather[c.name]
            slots = g.slots if getattr(c, "gathers_inputs", True) else _NO_GATHER
            # a component that gathers nothing has no connected float input to transform
            self.plan.append((c, slots, g.buf, g.transform if len(slots) else None, c.every))

    def stepping_order(self) -> list[Component]:
        """The order in which components are visited within a step."""
        return self.system.components

    def dt(self, k: int, every: int) -> float:
        """Step size of a component stepped every ``every`` ticks, clipped to the stop time."""
        return self.h if every == 1 else min(every, self.n - k) * self.h

    def step(self, k: int, t: float) -> None:
        """Advance every due component from ``t`` (tick ``k``) to the next communication point."""
        raise NotImplementedError


@register("jacobi")
class Jacobi(Algorithm):
    """Every due component reads the outputs at t, then every due component steps.

    Components that step in another process (``isolation: process``) are started first and
    collected last, so that they compute while the others step."""

    def stepping_order(self) -> list[Component]:
        comps = self.system.components
        return [c for c in comps if c.steps_elsewhere] + [c for c in comps if not c.steps_elsewhere]

    def step(self, k: int, t: float) -> None:
        take = self.system.bus.take
        active = []
        for c, idx, buf, tr, every in self.plan:
            if every == 1 or k % every == 0:
                if len(idx):
                    take(idx, out=buf)
                    if tr is not None:
                        tr.apply(buf)
                c.push_inputs()
                active.append((c, every))
        for c, every in active:
            c.start_step(t, self.dt(k, every))
        for c, _ in active:
            c.finish_step()
            c.pull_outputs()


@register("gauss-seidel")
class GaussSeidel(Algorithm):
    """Components step in dependency order; later ones see this step's outputs of earlier ones."""

    def stepping_order(self) -> list[Component]:
        return self.system.order

    def step(self, k: int, t: float) -> None:
        take = self.system.bus.take
        for c, idx, buf, tr, every in self.plan:
            if every == 1 or k % every == 0:
                if len(idx):
                    take(idx, out=buf)
                    if tr is not None:
                        tr.apply(buf)
                c.push_inputs()
                c.do_step(t, self.dt(k, every))
                c.pull_outputs()


def make_algorithm(system: System) -> Algorithm:
    """The stepping rule the system's scenario asks for."""
    name = system.scenario.algorithm
    try:
        cls = ALGORITHMS[name]
    except KeyError:
        raise ValueError(f"unknown algorithm {name!r}; known: {', '.join(ALGORITHMS)}") from None
    return cls(system)
