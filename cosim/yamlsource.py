"""Read YAML while remembering where each value came from, for error messages."""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import ScenarioError


class YamlSource:
    """The parsed data of one YAML file plus a map from key paths to line numbers."""

    def __init__(self, path: Path):
        self.path = Path(path)
        try:
            self.text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ScenarioError("file not found", where=str(self.path)) from None
        except OSError as exc:
            raise ScenarioError(f"cannot read file: {exc.strerror}", where=str(self.path)) from None
        try:
            root = yaml.compose(self.text, Loader=yaml.SafeLoader)
            self.data = yaml.safe_load(self.text)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = f":{mark.line + 1}" if mark else ""
            problem = exc.problem or exc.context or "invalid YAML"
            if (
                exc.context
                and exc.context_mark
                and exc.problem_mark
                and exc.context_mark.line != exc.problem_mark.line
            ):
                problem += f" ({exc.context} started at line {exc.context_mark.line + 1})"
            raise ScenarioError(f"YAML syntax error: {problem}", where=f"{self.path}{line}") from None
        except yaml.YAMLError as exc:
            raise ScenarioError(f"YAML error: {exc}", where=str(self.path)) from None
        self._lines: dict[tuple, int] = {}
        if root is not None:
            self._index(root, ())

    def _index(self, node, path: tuple):
        self._lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                sub = path + (key.value,)
                self._lines[sub] = key.start_mark.line + 1
                self._index_children(value, sub)
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._index(item, path + (i,))

    def _index_children(self, node, path):
        if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
            line = self._lines[path]
            self._index(node, path)
            self._lines[path] = line  # keep the key's line for the key itself
        # scalars: the key's line is already recorded

    def line(self, path) -> int | None:
        """Line of the deepest recorded prefix of ``path`` (1-based), or None."""
        path = tuple(path)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return self._lines.get(())

    def where(self, path) -> str:
        line = self.line(path)
        return f"{self.path}:{line}" if line else str(self.path)
