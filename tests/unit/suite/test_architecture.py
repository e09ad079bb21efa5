"""The runtime's shape: stages as subpackages in pipeline order, a small public face, and code that tells the present.

``docs/architecture.md`` draws the stages and their imports; these tests read the same graph from the code's own
import statements, so the picture cannot drift from it.
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PACKAGE = ROOT / "renderers"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
#: the packages whose ``__all__`` is the face a user touches
FACES = ("renderers", "theorems")
#: this file, whose patterns name what they look for
SELF = "tests/unit/suite/test_architecture.py"


def stages() -> list[str]:
    return sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())


def _stage_of(module: str) -> str:
    """The stage a dotted module belongs to: its subpackage, a top-level module's own name, or the root."""
    parts = module.split(".")
    if len(parts) == 1:
        return "renderers"
    return parts[1]


def _module_of(path: Path) -> tuple[str, str]:
    """(the module's dotted name, the package its relative imports start from)."""
    parts = path.relative_to(ROOT).with_suffix("").parts
    if parts[-1] == "__init__":
        name = ".".join(parts[:-1])
        return name, name
    name = ".".join(parts)
    return name, name.rsplit(".", 1)[0]


def import_graph() -> set[tuple[str, str]]:
    """Every (stage, stage it imports) of the runtime, read from the import statements of every module."""
    edges = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        name, package = _module_of(path)
        source = _stage_of(name)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                head = ".".join([*base, node.module] if node.module else base)
                targets = [head] if node.module else [f"{head}.{a.name}" for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("renderers"):
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name.startswith("renderers")]
            else:
                continue
            edges |= {(source, _stage_of(t)) for t in targets if _stage_of(t) != source}
    return edges


def drawn_graph() -> set[tuple[str, str]]:
    """The arrows of the picture in ``docs/architecture.md`` (its mermaid block: ``a --> b`` lines)."""
    block = ARCHITECTURE.read_text().split("```mermaid", 1)[1].split("```", 1)[0]
    return {(a, b) for a, b in re.findall(r"^\s*(\w+)(?:\[[^\]]*\])? --> (\w+)", block, flags=re.M)}


def _mermaid_id(name: str) -> str:
    return name.lstrip("_")


def test_the_runtime_is_at_most_eight_modules_around_at_least_four_stage_subpackages():
    modules = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(modules) <= 8, modules
    assert len(stages()) >= 4, stages()


@pytest.mark.parametrize("stage", stages())
def test_each_stage_says_what_it_takes_and_what_it_gives(stage):
    doc = ast.get_docstring(ast.parse((PACKAGE / stage / "__init__.py").read_text())) or ""
    assert re.search(r"\bTakes\b", doc) and re.search(r"\bgives\b", doc), f"renderers.{stage}: {doc!r}"


def test_the_stages_import_one_another_without_a_circle():
    edges = import_graph()
    order: list[str] = []
    left = {a for a, _ in edges} | {b for _, b in edges}
    while left:
        ready = sorted(s for s in left if not any(a == s and b in left for a, b in edges))
        assert ready, f"a circle among {sorted(left)}: {sorted(e for e in edges if set(e) <= left)}"
        order += ready
        left -= set(ready)
    assert order.index("errors") < order.index("scene") < order.index("effects") < order.index("symbolic")


def test_the_picture_in_docs_architecture_md_draws_every_import_between_stages_and_no_other():
    want = {(_mermaid_id(a), _mermaid_id(b)) for a, b in import_graph()}
    got = drawn_graph()
    lines = "\n".join(f"    {a} --> {b}" for a, b in sorted(want))
    assert got == want, (f"drawn but not imported: {sorted(got - want)}; imported but not drawn: {sorted(want - got)}."
                         f" The arrows, for docs/architecture.md:\n{lines}")


@pytest.mark.parametrize("package", FACES)
def test_each_package_shows_at_most_twelve_names_and_each_one_loads(package):
    module = importlib.import_module(package)
    names = module.__all__
    assert len(names) <= 12, names
    assert len(set(names)) == len(names), names
    for name in names:
        assert getattr(module, name) is not None, name


#: test folders of a kind that are not a stage: the command line, the suite's own rules, the theorems' oracles
NOT_STAGES = {"commands", "suite", "oracles"}


@pytest.mark.parametrize("kind", ["unit", "property"])
def test_the_tests_of_each_kind_sit_in_a_folder_per_stage(kind):
    folders = {p.name for p in (ROOT / "tests" / kind).iterdir() if p.is_dir() and p.name != "__pycache__"}
    loose = sorted(p.name for p in (ROOT / "tests" / kind).glob("test_*.py"))
    assert not loose, f"tests/{kind}: {loose} belong in the folder of their stage"
    assert folders - NOT_STAGES <= set(stages()), sorted(folders - NOT_STAGES - set(stages()))
    assert len(folders - NOT_STAGES) >= 4, sorted(folders)


def test_no_line_of_code_tests_or_docs_names_a_ticket_or_tells_history():
    tracked = subprocess.run(["git", "ls-files", "*.py", "*.md", "*.ipynb", "*.toml", ".ci/*"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout.split()
    history = re.compile(r"\bissue[ _#-]?\d+|\bISSUE_\d|\btest_issue_|\bround \d+\b|\bpreviously\b", re.I)
    found = [f"{name}:{k}: {line.strip()}" for name in tracked if name not in ("CHANGES.md", SELF) and (ROOT / name).is_file()
             for k, line in enumerate((ROOT / name).read_text().splitlines(), 1) if history.search(line)]
    assert found == [], "history belongs in CHANGES.md:\n" + "\n".join(found[:20])
