"""Read YAML safely and strictly, remembering where each value came from, for error messages.

Scenario and sweep files (and ``--set`` values) are read by a loader that never trusts its input:

* the file must be a regular file of at most ``MAX_FILE_BYTES``, in UTF-8;
* nodes are composed from the parser's events by a loop (no recursion), so nesting deeper
  than ``MAX_DEPTH`` is refused at the line where it happens, and no input can raise
  ``RecursionError``;
* aliases are counted as the nodes they expand to: more than ``MAX_NODES`` (an alias bomb of
  a few hundred bytes reaches billions) is refused before anything is built from them;
* mapping keys are names: a plain key is always the string it spells (``off``, ``yes``, ``1``
  and ``null`` are the strings ``"off"``, ``"yes"``, ``"1"``, ``"null"``, not YAML 1.1 booleans,
  numbers or null); a duplicated key (with the line of its first use), an empty key, an alias,
  a list or a mapping as a key, or an explicitly tagged key is refused;
* ``1e-3`` is a number (YAML 1.1 would read it as text);
* every failure is a ``ScenarioError`` naming the file and line.

Events come from libyaml when PyYAML has it (about ten times faster); a syntax error in a small
file is located again by PyYAML's own parser, whose messages the corpus documents.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import yaml
from yaml import events as ev
from yaml.constructor import SafeConstructor
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode
from yaml.resolver import Resolver

from cosim.errors import ScenarioError
from cosim.fmi.inputs import kind_of

MAX_FILE_BYTES = 2 * 1024 * 1024  # a scenario or sweep file is a few kB
MAX_DEPTH = 50  # scenarios nest about 7 deep
MAX_NODES = 100_000  # after expanding aliases

STR_TAG = "tag:yaml.org,2002:str"
MERGE_TAG = "tag:yaml.org,2002:merge"


class _PyLoader(yaml.SafeLoader):
    """SafeLoader whose composer is replaced by ``_compose`` below (the constructor is reused:
    it builds nested containers through a queue of generators, not by recursion)."""


try:  # libyaml's parser is about ten times faster; only its events are used
    from yaml._yaml import CParser

    class _CLoader(CParser, SafeConstructor, Resolver):
        def __init__(self, stream):
            CParser.__init__(self, stream)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)

    _Loader = _CLoader
except ImportError:  # pragma: no cover - PyYAML built without libyaml
    _Loader = _PyLoader  # type: ignore[misc]

# ``1e-3`` is a number, as in YAML 1.2 and JSON (YAML 1.1 wants ``1.0e-3`` and reads it as text)
for _cls in {_PyLoader, _Loader}:
    _cls.add_implicit_resolver(
        "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$"), list("-+0123456789")
    )


def _fail(message: str, name: str, mark=None) -> ScenarioError:
    where = f"{name}:{mark.line + 1}" if mark is not None else name
    return ScenarioError(message, where=where)


class _Frame:
    __slots__ = ("node", "anchor", "size", "height", "key", "keys")

    def __init__(self, node, anchor):
        self.node, self.anchor = node, anchor
        self.size, self.height = 1, 1
        self.key = None  # mappings: the key node waiting for its value
        self.keys = {}  # mappings: key text -> key node (duplicates)


def _compose(loader: _Loader, name: str):
    """The single document of the stream as a node tree (None when empty), built iteratively."""
    return _Composer(loader, name).compose()


class _Composer:
    """The node tree of one stream, from the parser's events: a stack of open collections
    (``_Frame``), the anchors defined so far, and the size budget (aliases expanded)."""

    def __init__(self, loader: _Loader, name: str):
        self.loader, self.name = loader, name
        self.anchors: dict[str, tuple] = {}  # anchor -> (node, expanded size, height)
        self.open_anchors: set[str] = set()
        self.stack: list[_Frame] = []
        self.total = 0
        self.root = None

    def compose(self):
        seen_document = False
        while True:
            event = self.loader.get_event()
            kind = type(event)
            if kind is ev.StreamEndEvent:
                break
            if kind is ev.StreamStartEvent or kind is ev.DocumentEndEvent:
                continue
            if kind is ev.DocumentStartEvent:
                if seen_document:
                    raise _fail(
                        "expected a single YAML document, found a second one ('---')",
                        self.name,
                        event.start_mark,
                    )
                seen_document = True
                continue
            if kind is ev.AliasEvent:
                self._alias(event)
            elif kind is ev.ScalarEvent:
                self._scalar(event)
            elif isinstance(event, (ev.SequenceStartEvent, ev.MappingStartEvent)):
                self._start(event)
            elif isinstance(event, (ev.SequenceEndEvent, ev.MappingEndEvent)):
                self._end(event)
            else:  # pragma: no cover - the parser emits nothing else
                raise _fail(f"unexpected YAML event {type(event).__name__}", self.name, event.start_mark)
        return self.root

    def _budget(self, n: int, mark) -> None:
        self.total += n
        if self.total > MAX_NODES:
            raise _fail(
                f"the document expands to more than {MAX_NODES} values (aliases included); "
                "a scenario or sweep file needs far fewer -- is an alias (*name) repeated "
                "inside itself?",
                self.name,
                mark,
            )

    def _add(self, node, size: int, height: int, anchor) -> None:
        """Attach a finished node to its parent (or make it the root)."""
        if anchor is not None:
            self.anchors[anchor] = (node, size, height)
        if not self.stack:
            self.root = node
            return
        parent = self.stack[-1]
        parent.size += size
        parent.height = max(parent.height, height + 1)
        if isinstance(parent.node, SequenceNode):
            parent.node.value.append(node)
        elif parent.key is None:
            _check_key(node, parent, self.name)
            parent.key = node
        else:
            parent.node.value.append((parent.key, node))
            parent.key = None

    def _awaits_key(self) -> bool:
        """Whether the next node is a key of the innermost open mapping."""
        return (
            bool(self.stack) and isinstance(self.stack[-1].node, MappingNode) and self.stack[-1].key is None
        )

    def _alias(self, event) -> None:
        name, mark = self.name, event.start_mark
        if event.anchor in self.open_anchors:
            raise _fail(
                f"alias *{event.anchor} refers to a node that contains it (a recursive structure)", name, mark
            )
        if event.anchor not in self.anchors:
            raise _fail(
                f"alias *{event.anchor} names no anchor (&{event.anchor}) defined before it", name, mark
            )
        if self._awaits_key():
            raise _fail(f"an alias (*{event.anchor}) cannot be a key; write the name", name, mark)
        node, size, height = self.anchors[event.anchor]
        self._budget(size, mark)
        if len(self.stack) + height > MAX_DEPTH:
            raise _fail(
                f"alias *{event.anchor} nests the document deeper than {MAX_DEPTH} levels", name, mark
            )
        self._add(node, size, height, None)

    def _scalar(self, event) -> None:
        self._budget(1, event.start_mark)
        tag = event.tag
        if tag is None or tag == "!":
            tag = self.loader.resolve(ScalarNode, event.value, event.implicit)
        node = ScalarNode(tag, event.value, event.start_mark, event.end_mark, style=event.style)
        node.explicit_tag = event.tag not in (None, "!")
        self._add(node, 1, 1, event.anchor)

    def _start(self, event) -> None:
        """A sequence or mapping opens: a new frame on the stack."""
        self._budget(1, event.start_mark)
        if self._awaits_key():
            what = "a list" if isinstance(event, ev.SequenceStartEvent) else "a mapping"
            raise _fail(f"{what} cannot be a key; keys are names", self.name, event.start_mark)
        if len(self.stack) >= MAX_DEPTH:
            raise _fail(f"the document is nested deeper than {MAX_DEPTH} levels", self.name, event.start_mark)
        cls = SequenceNode if isinstance(event, ev.SequenceStartEvent) else MappingNode
        tag = event.tag
        if tag is None or tag == "!":
            tag = self.loader.resolve(cls, None, event.implicit)
        node = cls(tag, [], event.start_mark, event.end_mark, flow_style=event.flow_style)
        if event.anchor is not None:
            self.open_anchors.add(event.anchor)
        self.stack.append(_Frame(node, event.anchor))

    def _end(self, event) -> None:
        """A sequence or mapping closes: its frame's node is attached to the parent."""
        frame = self.stack.pop()
        frame.node.end_mark = event.end_mark
        if frame.anchor is not None:
            self.open_anchors.discard(frame.anchor)
        self._add(frame.node, frame.size, frame.height, frame.anchor)


def _check_key(node, parent: _Frame, name: str) -> None:
    """Keys are names: plain scalars are read as strings; anything else is refused."""
    mark = node.start_mark
    if not isinstance(node, ScalarNode):  # pragma: no cover - refused at its start event
        raise _fail("keys must be names", name, mark)
    plain = not node.style  # None (PyYAML) or "" (libyaml)
    if node.tag == MERGE_TAG and plain and node.value == "<<":
        text = "<<"
    else:
        if getattr(node, "explicit_tag", False) and node.tag != STR_TAG:
            raise _fail(
                f"key {node.value!r} has the tag {node.tag.rsplit(':', 1)[-1]!r}; keys are "
                "names (plain text)",
                name,
                mark,
            )
        node.tag = STR_TAG  # `off:`, `1:`, `null:` are the names "off", "1", "null"
        text = node.value
        if text == "" and plain:
            raise _fail("empty key: a ':' with no name before it", name, mark)
    first = parent.keys.get(text)
    if first is not None:
        raise _fail(
            f"duplicate key {text!r} (first at line {first.start_mark.line + 1}); "
            "YAML would silently keep only the last one",
            name,
            mark,
        )
    parent.keys[text] = node


def _decode(raw: bytes, name: str) -> str:
    for bom, enc in (
        (b"\xff\xfe\x00\x00", "UTF-32"),
        (b"\x00\x00\xfe\xff", "UTF-32"),
        (b"\xff\xfe", "UTF-16"),
        (b"\xfe\xff", "UTF-16"),
    ):
        if raw.startswith(bom):
            raise ScenarioError(f"the file is {enc} text; save it as UTF-8", where=name)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ScenarioError(
            f"not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line}, column "
            f"{col} cannot be decoded; save the file as UTF-8",
            where=f"{name}:{line}",
        ) from None


def _scalar_culprit(root):
    """The first scalar node the constructor cannot build, for a line number."""
    loader = _PyLoader("")
    stack = [root]
    seen = set()
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, ScalarNode):
            try:
                loader.construct_object(node, deep=True)
            except Exception:
                return node
        elif isinstance(node, SequenceNode):
            stack.extend(reversed(node.value))
        elif isinstance(node, MappingNode):
            for k, v in reversed(node.value):
                stack.extend((v, k))
    return None


#: a syntax error found by libyaml is located again by PyYAML's parser (its messages are the
#: familiar ones, and it reports nesting depth as it goes) in files up to this size
REPARSE_BYTES = 64 * 1024


def load_yaml(text: str, name: str, loader_class=None):
    """(data, root node) of one YAML document; ScenarioError with ``name:line`` on any problem."""
    loader_class = loader_class or _Loader
    loader = root = None
    try:
        loader = loader_class(text)
        root = _compose(loader, name)
        data = loader.construct_document(root) if root is not None else None
    except ScenarioError:
        raise
    except yaml.YAMLError as exc:
        if (
            loader_class is not _PyLoader
            and len(text) <= REPARSE_BYTES
            and not isinstance(exc, yaml.constructor.ConstructorError)
        ):
            return load_yaml(text, name, _PyLoader)
        _raise_yaml_error(exc, text, name)
    except RecursionError:  # pragma: no cover - the composer and constructor loop
        raise ScenarioError(f"the document is nested too deeply (limit {MAX_DEPTH})", where=name) from None
    except (ValueError, TypeError, OverflowError, ArithmeticError) as exc:
        node = _scalar_culprit(root) if root is not None else None
        line = f":{node.start_mark.line + 1}" if node is not None else ""
        what = f" {node.value[:80]!r}" if node is not None else ""
        kind = node.tag.rsplit(":", 1)[-1] if node is not None else "value"
        raise ScenarioError(
            f"cannot read the {kind}{what}: {str(exc)[:160]}", where=f"{name}{line}"
        ) from None
    finally:
        if loader is not None:
            loader.dispose()
    return data, root


def _raise_yaml_error(exc: yaml.YAMLError, text: str, name: str):
    """The ScenarioError (file:line, what) for a YAML parser, scanner or constructor error."""
    if isinstance(exc, yaml.MarkedYAMLError):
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
        kind = "YAML error" if isinstance(exc, yaml.constructor.ConstructorError) else "YAML syntax error"
        raise ScenarioError(f"{kind}: {problem}", where=f"{name}{line}") from None
    if isinstance(exc, yaml.reader.ReaderError):
        row = text[: exc.position].count("\n") + 1
        raise ScenarioError(
            f"character #x{exc.character:04x} is not allowed in YAML "
            "(control characters must be escaped in double quotes)",
            where=f"{name}:{row}",
        ) from None
    raise ScenarioError(f"YAML error: {str(exc)[:300]}", where=name) from None


class YamlSource:
    """The parsed data of one YAML file plus a map from key paths to line numbers."""

    def __init__(self, path: Path):
        self.path = Path(path)
        name = str(self.path)
        try:
            st = os.stat(self.path)
            if stat.S_ISDIR(st.st_mode):
                raise ScenarioError("is a folder, not a YAML file", where=name)
            if not stat.S_ISREG(st.st_mode):
                raise ScenarioError(
                    f"is {kind_of(st.st_mode)}, not a regular file; give a YAML file", where=name
                )
            if st.st_size > MAX_FILE_BYTES:
                raise ScenarioError(
                    f"the file is {st.st_size / 2**20:.1f} MiB; a scenario or sweep "
                    f"file is limited to {MAX_FILE_BYTES // 2**20} MiB",
                    where=name,
                )
            with open(self.path, "rb") as f:
                raw = f.read(MAX_FILE_BYTES + 1)
        except FileNotFoundError:
            raise ScenarioError("file not found", where=name) from None
        except OSError as exc:
            raise ScenarioError(f"cannot read file: {exc.strerror}", where=name) from None
        if len(raw) > MAX_FILE_BYTES:
            raise ScenarioError(f"the file is larger than {MAX_FILE_BYTES // 2**20} MiB", where=name)
        self.text = _decode(raw, name)
        self.data, root = load_yaml(self.text, name)
        self._lines: dict[tuple, int] = {}
        if root is not None:
            self._index(root)

    def _index(self, root):
        """Line of every key path (a key's own line for the key), walking the tree with a stack;
        aliases are walked as what they expand to (bounded by MAX_NODES)."""
        self._lines[()] = root.start_mark.line + 1
        stack: list[tuple[Node, tuple]] = [(root, ())]  # (node, its key path)
        while stack:
            node, path = stack.pop()
            if isinstance(node, MappingNode):
                for key, value in node.value:
                    if key.tag == MERGE_TAG:  # `<<: *defaults`: its keys live here too
                        merged = value.value if isinstance(value, SequenceNode) else [value]
                        for m in merged:
                            if isinstance(m, MappingNode):
                                for k2, v2 in m.value:
                                    sub = path + (k2.value,)
                                    self._lines.setdefault(sub, k2.start_mark.line + 1)
                                    stack.append((v2, sub))
                        continue
                    sub = path + (key.value,)
                    self._lines[sub] = key.start_mark.line + 1
                    stack.append((value, sub))
            elif isinstance(node, SequenceNode):
                for i, item in enumerate(node.value):
                    sub = path + (i,)
                    self._lines.setdefault(sub, item.start_mark.line + 1)
                    stack.append((item, sub))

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
