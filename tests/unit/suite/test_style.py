"""The tree reads one way: ruff's rules ([tool.ruff] in pyproject.toml) hold over every file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_ruff_finds_nothing_to_change_in_the_tree():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--quiet", str(ROOT)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert out.returncode == 0, f"ruff check found what to change:\n{out.stdout}{out.stderr}"


def test_mypy_finds_no_type_error_in_the_package():
    # [tool.mypy] in pyproject.toml: renderers, theorems and reports; the cache goes to a temporary folder so
    # that concurrent workers and a read-only checkout are safe
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", cache], capture_output=True, text=True,
                             cwd=ROOT, timeout=900)
    assert out.returncode == 0, f"mypy found type errors:\n{out.stdout}{out.stderr}"


def test_no_hypothesis_test_returns_early_so_every_case_counted_was_checked():
    """A ``return`` inside an ``@given`` test passes the case unchecked, yet Hypothesis counts it: use
    ``assume()`` (an invalid case, not counted) or a strategy that draws only valid cases."""
    import ast

    early = []
    for path in sorted([*(ROOT / "tests").rglob("*.py"), *(ROOT / "theorems").rglob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            if not any(ast.unparse(d).startswith("given") for d in node.decorator_list):
                continue
            stack = list(node.body)
            while stack:
                sub = stack.pop()
                if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                    continue  # a helper's own return
                if isinstance(sub, ast.Return):
                    early.append(f"{path.relative_to(ROOT)}:{sub.lineno} ({node.name})")
                stack.extend(ast.iter_child_nodes(sub))
    assert early == [], early
