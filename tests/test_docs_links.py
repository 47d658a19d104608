"""The README and docs/ hold together: relative links and #anchors resolve, the door study's
table markers are where cosim.door.tables writes, and the README's scenario example is valid."""

import importlib
import re
import shutil
from pathlib import Path

import pytest

from cosim.cli.commands import main
from cosim.door.tables import replace_block

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^```.*?^```", re.S | re.M)
CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"\[[^\]\n]*\]\(([^)\s]+)\)")


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code (links there are not links)."""
    return CODE.sub("", FENCE.sub("", text))


def _anchors(text: str) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces as '-', -1 for repeats."""
    seen: dict[str, int] = {}
    out = set()
    for line in FENCE.sub("", text).splitlines():
        m = re.match(r"^#{1,6} +(.*?) *#*$", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def _links(page: Path):
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
            continue
        yield target


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_resolve(page):
    bad = []
    for target in _links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            bad.append(f"{target}: no file {dest.relative_to(ROOT) if dest.is_relative_to(ROOT) else dest}")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest.read_text()):
            bad.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not bad, f"{page.name}: " + "; ".join(bad)


def test_every_docs_page_is_linked_from_the_readme():
    linked = {(ROOT / t.partition("#")[0]).resolve() for t in _links(ROOT / "README.md")}
    unlinked = [p.name for p in PAGES[1:] if p.resolve() not in linked]
    assert not unlinked


@pytest.mark.parametrize("name", ["comparison", "realistic"])
def test_study_tables_have_their_markers(name):
    # python -m cosim.door.tables ... --doc docs/study.md [--name realistic] writes between them
    text = (ROOT / "docs" / "study.md").read_text()
    assert replace_block(text, name, "| x |").count("| x |") == 1


def test_quick_start_commands_are_make_targets():
    readme, makefile = (ROOT / "README.md").read_text(), (ROOT / "Makefile").read_text()
    for target in ("demo", "test", "lint"):
        assert f"make {target}" in readme
        assert re.search(rf"^{target}:", makefile, re.M)


def test_readme_scenario_example_is_valid(msd2_fmu, tmp_path, capsys):
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```yaml\n(name: msd-feedback.*?)```", readme, re.S)
    assert block, "the README's scenario example (name: msd-feedback) is gone"
    (tmp_path / "fmus").mkdir()
    shutil.copy(msd2_fmu, tmp_path / "fmus" / "MassSpringDamper.fmu")
    (tmp_path / "example.yaml").write_text(block.group(1))
    assert main(["validate", str(tmp_path / "example.yaml")]) == 0, capsys.readouterr().err


DOTTED = re.compile(r"(?<![\w/.-])cosim(?:\.[A-Za-z_]\w*)+(?::[A-Za-z_]\w*)?")
#: dotted names in the docs that are not Python paths (entry-point group, logger names)
NOT_PYTHON = {"cosim.fmu_builders", "cosim.fmu"}


def _resolves(ref: str) -> bool:
    """``cosim.a.b`` or ``cosim.a:b``: the longest importable module, then attributes."""
    dotted, _, attr = ref.partition(":")
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:] + ([attr] if attr else []):
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def test_every_python_path_named_in_the_docs_resolves():
    """Module paths in the README, docs/, examples/ and scenarios/ (``cosim.run_scenario``,
    ``cosim.blocks:Gain``, ``python -m cosim.door.tables``) import: a move keeps them true."""
    files = [*PAGES, *sorted((ROOT / "examples").rglob("*.*")), *sorted((ROOT / "scenarios").glob("*.yaml"))]
    refs = {
        (m.group(0), f.relative_to(ROOT).as_posix())
        for f in files
        if f.suffix in (".md", ".yaml", ".yml", ".ipynb", ".py")
        for m in DOTTED.finditer(f.read_text(encoding="utf-8"))
        if m.group(0) not in NOT_PYTHON
    }
    assert len(refs) > 50  # the pattern finds them
    assert sorted(r for r in refs if not _resolves(r[0])) == []
