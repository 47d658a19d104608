"""The dependency order of the components, and the algebraic loops that have none."""

from __future__ import annotations

from cosim.components import Component
from cosim.errors import ScenarioError
from cosim.scenario.schema import LoadedScenario
from cosim.system.connections import Connection


def _through(
    conn_in: Connection, conn_out: Connection, feedthrough: dict[str, dict[str, tuple[set[str], bool]]]
) -> bool | None:
    """Does ``conn_out``'s source output depend on ``conn_in``'s target input (same component)
    within a step? True if declared, None if only assumed (no ModelStructure dependencies),
    False if not."""
    deps, declared = feedthrough[conn_out.src.component.name].get(conn_out.src.port.name, (set(), True))
    if conn_in.dst.port.name not in deps:
        return False
    return True if declared else None


def dependency_order(
    components: list[Component], connections: list[Connection], loaded: LoadedScenario
) -> list[Component]:
    """Dependency order: sources before their targets. Loops are broken at a component none
    of whose connected outputs depends on its connected inputs; else at one whose dependency
    is only assumed (an FMU without ModelStructure dependencies, e.g. pythonfmu); a loop of
    declared direct-feedthrough paths is an algebraic loop and refused."""
    feedthrough = {c.name: c.feedthrough() for c in components}
    preds: dict[str, set[str]] = {c.name: set() for c in components}
    leaving: dict[str, list[Connection]] = {c.name: [] for c in components}
    for conn in connections:
        src, dst = conn.src.component, conn.dst.component
        if src is not dst:
            preds[dst.name].add(src.name)
        leaving[src.name].append(conn)
    level = {c.name: 0 for c in components}  # 0 none, 1 assumed, 2 declared feedthrough
    declared_next: dict[int, list[Connection]] = {}
    for conn in connections:
        target = conn.dst.component.name
        declared_next[id(conn)] = []
        for out in leaving[target]:
            kind = _through(conn, out, feedthrough)
            if kind is not False:
                level[target] = max(level[target], 2 if kind else 1)
            if kind:
                declared_next[id(conn)].append(out)
    _check_algebraic_loops(connections, declared_next, loaded)
    remaining = list(components)
    order = []
    while remaining:
        names = {c.name for c in remaining}
        ready = [c for c in remaining if not (preds[c.name] & names)]
        if not ready:  # a loop: break it at the least feedthrough component
            ready = sorted(remaining, key=lambda c: level[c.name])
        pick = ready[0]
        order.append(pick)
        remaining.remove(pick)
    return order


def _check_algebraic_loops(
    connections: list[Connection], declared_next: dict[int, list[Connection]], loaded: LoadedScenario
) -> None:
    """A cycle of connections joined by declared direct feedthrough (a Python block with
    ``direct_feedthrough = True``, an FMU output whose ModelStructure lists the input) has no
    solution order: report it."""
    state: dict[int, int] = {}
    stack: list[Connection] = []

    def visit(conn: Connection) -> None:
        state[id(conn)] = 1
        stack.append(conn)
        for nxt in declared_next[id(conn)]:
            if state.get(id(nxt)) == 1:
                cycle = stack[next(i for i, c in enumerate(stack) if c is nxt) :]
                spelled = " -> ".join(f"{c.src.text} -> {c.dst.text}" for c in cycle)
                raise ScenarioError(
                    "algebraic loop: these direct-feedthrough connections form a cycle: "
                    + spelled
                    + ". Break it with a component that is not direct feedthrough (a delay, an FMU "
                    "whose outputs do not depend on its inputs), or declare direct_feedthrough = "
                    "False where an output does not depend on the inputs of the same step",
                    where=str(loaded.path),
                )
            if state.get(id(nxt)) is None:
                visit(nxt)
        stack.pop()
        state[id(conn)] = 2

    for conn in connections:
        if state.get(id(conn)) is None:
            visit(conn)
