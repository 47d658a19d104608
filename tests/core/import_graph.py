"""cosim's own import graph, read from the source (no import is executed): who imports whom,
at module level or inside a function, and each module's layer.

The layers, bottom to top (``docs/architecture.md``); a module may import its own layer's
modules (without a cycle) and any layer below it, never one above:
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

#: (layer name, module prefixes), bottom to top
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    (
        "base",
        (
            "cosim.errors",
            "cosim.ports",
            "cosim.block",
            "cosim.blocks",
            "cosim.checks",
            "cosim.units",
            "cosim.builders",
        ),
    ),
    ("runtime", ("cosim.runtime",)),
    ("fmi", ("cosim.fmi",)),
    ("components", ("cosim.components",)),
    ("scenario", ("cosim.scenario",)),
    ("system", ("cosim.system",)),
    ("execution", ("cosim.execution",)),
    ("results", ("cosim.results",)),
    ("report", ("cosim.report",)),
    ("api", ("cosim.api", "cosim.interactive")),
    ("sweep", ("cosim.sweep",)),
    ("cli", ("cosim.cli",)),
    ("applications", ("cosim.door", "cosim.testing")),
]
#: the package facade: ``cosim.run_scenario`` and friends, resolved on first use
FACADE = "cosim"
#: applications on top of the core: their lazy imports keep heavy dependencies optional
APPLICATIONS = ("cosim.door", "cosim.testing")


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int
    in_function: bool


def module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer_of(module: str) -> int | None:
    for rank, (_, prefixes) in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return rank
    return None


def _function_imports(tree: ast.AST) -> set[int]:
    inside = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            inside |= {id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))}
    return inside


def edges(root: Path, sources: dict[str, str] | None = None) -> tuple[set[str], list[Edge]]:
    """Every cosim module under ``root`` (the ``cosim`` folder) and every import between them.

    ``sources`` (module name -> source text) adds or replaces modules, for tests of the checker.
    """
    texts = {module_name(root, p): p.read_text(encoding="utf-8") for p in root.rglob("*.py")}
    texts.update(sources or {})
    modules = set(texts)

    def known(name: str) -> str | None:
        while name:
            if name in modules:
                return name
            name = name.rpartition(".")[0]
        return None

    found = []
    for mod, text in texts.items():
        tree = ast.parse(text)
        package = mod if text is texts.get(mod) and _is_package(root, mod) else mod.rpartition(".")[0]
        inside = _function_imports(tree)
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")
                    parts = parts[: len(parts) - (node.level - 1)]
                    base = ".".join(parts + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" for a in node.names]
            for t in targets:
                hit = known(t)
                if hit and hit != mod and hit.split(".")[0] == "cosim":
                    found.append(Edge(mod, hit, node.lineno, id(node) in inside))
    return modules, found


def _is_package(root: Path, mod: str) -> bool:
    return (root.parent / mod.replace(".", "/") / "__init__.py").is_file()


def cycles(modules: set[str], found: list[Edge]) -> list[list[str]]:
    """Every strongly connected group of two or more modules (Tarjan), each as a sorted list."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for e in found:
        graph[e.source].add(e.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:  # recursion depth is bounded by the module count (~100)
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for m in sorted(modules):
        if m not in index:
            visit(m)
    return sorted(groups)


def upward(found: list[Edge]) -> list[str]:
    """Imports that reach a higher layer (or a module that belongs to no layer)."""
    bad = []
    for e in found:
        if e.source == FACADE:
            continue
        src, dst = layer_of(e.source), layer_of(e.target)
        if src is None or dst is None or dst > src:
            where = LAYERS[src][0] if src is not None else "no layer"
            to = LAYERS[dst][0] if dst is not None else "no layer"
            bad.append(f"{e.source}:{e.line} ({where}) imports {e.target} ({to})")
    return bad


def function_level(found: list[Edge]) -> list[str]:
    """Imports of cosim's own modules written inside functions, outside the applications."""
    return [
        f"{e.source}:{e.line} imports {e.target} inside a function"
        for e in found
        if e.in_function and not e.source.startswith(APPLICATIONS)
    ]
