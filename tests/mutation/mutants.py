"""The mutation run: one test per sampled mutant, which fails when the mutant survives its module's tests.

Not part of the suite (pytest collects only ``test_*.py``); a long job, run by
naming this file, on every core through pytest-xdist (docs/usage.md, "The mutation run")::

    MUTATION_RESULTS=mutation-results pytest tests/mutation/mutants.py -n auto
    python -m tests.mutation.report mutation-results --out docs/mutation.md

Each worker copies the repository's tracked files to its own scratch folder
once.  For each mutant it writes the mutated file there, runs the module's tests
(:data:`catalogue.CORE`, ci profile, ``-x``) in a new process on that copy, and
puts the file back.  The mutant is *killed* when those tests fail or run past
their time limit, and *survives* when they pass.  Before its first mutant of a
module, a worker runs the same tests on the unmutated copy: they must pass, or
every mutant would look killed.  Each result is written to
``$MUTATION_RESULTS/<key>.json``; a survivor that ``equivalent.toml`` argues
equivalent passes, any other survivor fails with its line and mutation.
``MUTATION_SAMPLE`` (default 200) and ``MUTATION_SEED`` (default 0) choose the sample; the
items run in the order drawn, and a mutant already judged on the same commit is not run again, so a
stopped run resumes and a larger sample extends a smaller one.  ``MUTATION_REJUDGE=1`` judges the
recorded survivors again on the current commit, keeping each one's first verdict: the report gives the
score as first judged (an estimate for the whole core) and after (for these mutants, once tests were
written for them).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.mutation import catalogue

SAMPLE = int(os.environ.get("MUTATION_SAMPLE", "200"))
SEED = int(os.environ.get("MUTATION_SEED", "0"))
RESULTS = Path(os.environ.get("MUTATION_RESULTS", "mutation-results"))
#: a mutant's tests may take this many times the unmutated run's time, plus SLACK seconds (numba recompiles
#: every kernel when a runtime file changes), before the mutant counts as killed by a time-out
TIME_FACTOR, SLACK = 3.0, 60.0



def _commit() -> str:
    def git(*a):
        return subprocess.run(["git", *a], cwd=catalogue.ROOT, capture_output=True, text=True).stdout.strip()

    return git("rev-parse", "--short", "HEAD") + (" with uncommitted changes" if git("status", "--porcelain") else "")


COMMIT = _commit()
#: MUTATION_REJUDGE=1: rather than draw the sample, judge again on this commit the survivors that RESULTS holds from
#: an earlier one (after tests were written for them), and any mutant recorded there as "unjudged"; each survivor
#: keeps its first verdict under "first", and a mutant whose line no longer exists is recorded as "removed"
REJUDGE = os.environ.get("MUTATION_REJUDGE") == "1"
#: a re-judged mutant's earlier record (its key may have moved with its line)
EARLIER: dict[str, dict] = {}


def _first(record: dict) -> dict:
    return record.get("first") or {k: record[k] for k in ("status", "commit", "line_number")}


def _rejudged() -> list:
    out = []
    for path in sorted(RESULTS.glob("*.json")):
        record = json.loads(path.read_text())
        why = catalogue.equivalents().get((record["path"], record["line"].strip(), record["mutated"].strip()))
        if record["status"] not in ("survived", "unjudged") or why or record["commit"] == COMMIT:
            continue
        m = catalogue.relocate(record)
        if m is None:  # every xdist process collects: replace the file whole, so none reads it half written
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            tmp.write_text(json.dumps({**record, "status": "removed", "by": "the line is gone",
                                       "first": _first(record), "commit": COMMIT}, indent=1))
            tmp.replace(path)
            continue
        EARLIER[m.key] = {**record, "file": path}
        out.append(m)
    return out


MUTANTS = _rejudged() if REJUDGE else catalogue.sampled(SAMPLE, SEED)


def _pytest(scratch: Path, tests: tuple[str, ...], timeout: float | None) -> tuple[str, float, str]:
    """Run ``tests`` on the scratch copy in a new process: ("passed" | "failed" | "timeout", seconds, output tail)."""
    env = {**os.environ, "CI": "true", "PYTHONPATH": str(scratch), "SYMRENDER_CACHE": str(scratch / ".cache"),
           "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("PYTEST_XDIST_WORKER", None)
    cmd = [sys.executable, "-m", "pytest", *tests, "-x", "-q", "-n", "0", "-p", "no:cacheprovider",
           "--hypothesis-profile", "ci"]
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    tail = "\n".join((out.stdout + out.stderr).strip().splitlines()[-12:])
    return ("passed" if out.returncode == 0 else "failed"), time.perf_counter() - t0, tail


@pytest.fixture(scope="session")
def scratch(tmp_path_factory) -> Path:
    """This worker's copy of the repository's tracked files, importing from itself (checked)."""
    root = tmp_path_factory.mktemp("mutation") / "repo"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=catalogue.ROOT, capture_output=True, text=True,
                           check=True).stdout.split("\0")
    for f in filter(None, files):
        src = catalogue.ROOT / f
        if src.is_file():
            (root / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, root / f)
    probe = subprocess.run([sys.executable, "-c", "import renderers, theorems; print(renderers.__file__)"],
                           cwd=root, env={**os.environ, "PYTHONPATH": str(root)}, capture_output=True, text=True)
    assert Path(probe.stdout.strip()).is_relative_to(root), f"the scratch copy imports {probe.stdout!r}, not itself"
    return root


@pytest.fixture(scope="session")
def baselines() -> dict:
    return {}


def _baseline(scratch: Path, baselines: dict, tests: tuple[str, ...]) -> float:
    if tests not in baselines:
        status, seconds, tail = _pytest(scratch, tests, None)
        assert status == "passed", f"the unmutated tests {tests} do not pass on the scratch copy:\n{tail}"
        baselines[tests] = seconds
    return baselines[tests]


def _prune(cache: Path, keep: set[str]) -> None:
    """Drop the kernel caches of mutated sources (one per mutant of a runtime file)."""
    for d in (cache / "numba").glob("*") if (cache / "numba").is_dir() else ():
        if d.name not in keep:
            shutil.rmtree(d, ignore_errors=True)


def _result_path(mutant) -> Path:
    if mutant.key in EARLIER:
        return EARLIER[mutant.key]["file"]
    return RESULTS / f"{mutant.key.replace('/', '.').replace(':', '_')}.json"


def _done(mutant) -> dict | None:
    """The result of an earlier run on the same code, if there is one (a stopped run resumes)."""
    path = _result_path(mutant)
    if not path.exists():
        return None
    record = json.loads(path.read_text())
    return record if catalogue.reusable(record, mutant, COMMIT) else None


def _verdict(mutant, record: dict) -> None:
    why = catalogue.equivalents().get((mutant.path, mutant.line, mutant.mutated))
    assert record["status"] == "killed" or why, (
        f"{mutant.key} survived {', '.join(record['tests'])}:\n  {mutant.line}\n  -> {mutant.mutated}\n"
        "(kill it with a test, or argue it equivalent in tests/mutation/equivalent.toml)")


@pytest.mark.parametrize("mutant", MUTANTS, ids=[m.key for m in MUTANTS])
def test_the_mutant_is_killed_by_its_module_s_tests(mutant, request):
    record = _done(mutant)
    if record is None:
        record = _run(mutant, request.getfixturevalue("scratch"), request.getfixturevalue("baselines"))
    _verdict(mutant, record)


def _run(mutant, scratch: Path, baselines: dict) -> dict:
    tests = catalogue.tests_for(mutant.path, scratch)
    seconds = _baseline(scratch, baselines, tests)
    keep = {d.name for d in (scratch / ".cache" / "numba").glob("*")}
    target = scratch / mutant.path
    original = target.read_text()
    target.write_text(catalogue.apply(original, mutant))
    try:
        status, took, tail = _pytest(scratch, tests, TIME_FACTOR * seconds + SLACK)
    finally:
        target.write_text(original)
        _prune(scratch / ".cache", keep)
    killed = status != "passed"
    RESULTS.mkdir(parents=True, exist_ok=True)
    record = {"key": mutant.key, "path": mutant.path, "line_number": mutant.line_number + 1, "index": mutant.index,
              "line": mutant.line, "mutated": mutant.mutated, "status": "killed" if killed else "survived",
              "by": status, "seconds": round(took, 1), "baseline_seconds": round(seconds, 1), "tests": list(tests),
              "equivalent": catalogue.equivalents().get((mutant.path, mutant.line, mutant.mutated)), "sample": SAMPLE, "seed": SEED, "commit": COMMIT, "output": tail if killed else ""}
    if mutant.key in EARLIER:  # judged again: the sample it came from, and its first verdict
        earlier = EARLIER[mutant.key]
        record.update(sample=earlier["sample"], seed=earlier["seed"])
        if earlier["status"] != "unjudged":  # a mutant of the sample that its run never judged has no first verdict
            record["first"] = _first(earlier)
    _result_path(mutant).write_text(json.dumps(record, indent=1))
    return record
