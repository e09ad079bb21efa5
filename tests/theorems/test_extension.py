"""A later chapter adds a theorem as one module: pytest, ``symrender verify`` and the report pick it up.

The module is the template of docs/extending.md, read from the document itself
(so the template stays true), installed as a package of its own in a temporary
folder with an entry point in the group ``symrender.theorems``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import theorems

#: under -n, this module's tests share one worker, so its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_extension")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def chapter4(tmp_path_factory) -> dict:
    doc = (ROOT / "docs" / "extending.md").read_text()
    template = re.search(r"## The template\n\n```python\n(.*?)```", doc, re.S).group(1)
    base = tmp_path_factory.mktemp("chapter4")
    pkg = base / "chapter4_demo"
    pkg.mkdir()
    (pkg / "__init__.py").write_text('"""A later chapter\'s theorems (a test fixture)."""\n')
    (pkg / "power_of_a_point.py").write_text(template)
    info = base / "chapter4_demo-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: chapter4-demo\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[symrender.theorems]\npower-of-a-point = chapter4_demo.power_of_a_point\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_XDIST_", "PYTEST_CURRENT_TEST"))}
    env["PYTHONPATH"] = os.pathsep.join([str(base), str(ROOT)])  # the child pytests are not xdist workers
    return env


def _run(args, env, timeout=600):
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


def test_the_registry_lists_the_new_theorem_after_the_chapter_s(chapter4):
    proc = _run(["-c", "import theorems; print(' '.join(t.id for t in theorems.registry()))"], chapter4)
    assert proc.returncode == 0, proc.stderr
    ids = proc.stdout.split()
    assert ids == [t.id for t in theorems.registry()] + ["4.1"]


def test_pytest_proves_checks_and_searches_the_new_theorem(chapter4):
    proc = _run(["-m", "pytest", "tests/theorems/test_registry.py", "-q", "-p", "no:cacheprovider",
                 "-k", "4.1 or chapter4_demo", "-o", "addopts="], chapter4)
    assert proc.returncode == 0, proc.stdout[-2000:]
    # proof, negative controls, property, necessity, pinned counterexample, its z3 questions recorded,
    # and the module's completeness
    assert re.search(r"\b7 passed\b", proc.stdout), proc.stdout[-500:]


def test_symrender_verify_runs_the_new_theorem(chapter4):
    proc = _run(["-m", "reports", "verify", "--theorem", "4.1", "--profile", "dev"], chapter4)
    assert proc.returncode == 0, proc.stderr
    # proved, its one proof step's negative control rejected, examples, hard, no failures, necessity found
    assert re.search(r"^4\.1\s+proved\s+1/1\s+\d+\s+\d+\s+0\s+1/1 found", proc.stdout, re.M), proc.stdout


def test_the_report_s_theorem_section_includes_the_new_theorem(chapter4):
    # the report runs one task per registered theorem (every other theorem's entry is the report's own tests')
    code = ("import json; from pathlib import Path; from reports.report import Settings, side_by_side_tasks, "
            "theorem_entry, theorems_section; plan = Settings.make(True); "
            "names = [t[0] for t in side_by_side_tasks([], plan, Path('.'))]; "
            "doc = theorems_section([theorem_entry('4.1', plan)], plan); "
            "print(json.dumps([names, [(t['id'], t['proof']['status']) for t in doc['theorems']], doc['failures']]))")
    proc = _run(["-c", code], chapter4, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    names, entries, failures = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "theorem 4.1" in names and "theorem 3.1" in names
    assert entries == [["4.1", "proved"]] and failures == []
