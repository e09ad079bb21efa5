"""The tree reads one way: ruff's rules ([tool.ruff] in pyproject.toml) hold over every file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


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
