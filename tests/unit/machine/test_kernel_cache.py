"""The kernel cache is not trusted: a damaged entry is a miss, compiled again and rewritten, with one warning line."""

from __future__ import annotations

import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
#: one small kernel, so that each case compiles in about a second: the naive shadow test on a few segments
SCRIPT = """
import hashlib
import numpy as np
from renderers.predicates import shadow
rng = np.random.default_rng(7)
p, l, c = (rng.normal(size=(64, 3)) for _ in range(3))
r = rng.uniform(0.1, 1.0, size=64)
print(hashlib.sha256(shadow.blocked(p, l + 4.0, c + 2.0, r, method="naive").tobytes()).hexdigest())
"""


def _run(cache: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, env={**os.environ, "SYMRENDER_CACHE": str(cache)},
                          capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def filled(tmp_path_factory):
    cache = tmp_path_factory.mktemp("kernels") / "cache"
    first = _run(cache)
    assert first.returncode == 0 and first.stderr == "", first.stderr
    return cache, first.stdout


def _entry(cache: Path, suffix: str) -> Path:
    found = sorted(cache.rglob(f"shadow._naive_kernel-*{suffix}"))
    assert len(found) == 1, found
    return found[0]


def _damage(path: Path, how: str) -> None:
    raw = bytearray(path.read_bytes())
    rng = random.Random(f"{path.name} {how}")
    if how == "truncated":
        path.write_bytes(bytes(raw[: len(raw) // 2]))
    elif how == "random bytes":
        path.write_bytes(rng.randbytes(len(raw)))
    else:  # one flipped bit, past the checksum
        i = rng.randrange(32, len(raw))
        raw[i] ^= 1 << rng.randrange(8)
        path.write_bytes(bytes(raw))


@pytest.mark.parametrize("how", ["truncated", "random bytes", "a flipped bit"])
@pytest.mark.parametrize("suffix", [".nbi", ".nbc"])
def test_a_damaged_cache_entry_is_compiled_again_with_one_warning_and_rewritten(filled, tmp_path, suffix, how):
    source, answer = filled
    cache = tmp_path / "cache"
    shutil.copytree(source, cache)
    entry = _entry(cache, suffix)
    _damage(entry, how)
    damaged = _run(cache)
    assert damaged.returncode == 0 and damaged.stdout == answer, damaged.stderr
    warnings = damaged.stderr.strip().splitlines()
    assert len(warnings) == 1 and warnings[0].startswith("symrender: warning: the kernel cache entry"), warnings
    assert entry.name in warnings[0] and warnings[0].endswith("compiling it again")
    again = _run(cache)  # the entry was rewritten whole: loaded with no warning
    assert again.returncode == 0 and again.stdout == answer and again.stderr == "", again.stderr


def test_every_file_the_cache_holds_carries_the_checksum_of_its_contents(filled):
    import hashlib

    cache, _ = filled
    files = [p for p in cache.rglob("*") if p.is_file()]
    assert files and all(p.suffix in (".nbi", ".nbc") for p in files), files
    for path in files:
        raw = path.read_bytes()
        assert hashlib.sha256(raw[32:]).digest() == raw[:32], path


def test_cold_starts_side_by_side_share_one_cache_safely(tmp_path):
    import hashlib

    cache = tmp_path / "cache"
    env = {**os.environ, "SYMRENDER_CACHE": str(cache)}
    starts = [subprocess.Popen([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True) for _ in range(4)]
    results = [(p.communicate(timeout=300), p.returncode) for p in starts]
    assert all(code == 0 and err == "" for (_, err), code in results), results
    assert len({out for (out, _), _ in results}) == 1, "the processes disagree"
    for path in (p for p in cache.rglob("*") if p.is_file()):  # whichever wrote last, each file is whole
        raw = path.read_bytes()
        assert hashlib.sha256(raw[32:]).digest() == raw[:32], path
    written = {p: p.stat().st_mtime_ns for p in cache.rglob("*") if p.is_file()}
    after = _run(cache)
    assert after.returncode == 0 and after.stderr == "" and after.stdout == results[0][0][0]
    assert {p: p.stat().st_mtime_ns for p in cache.rglob("*") if p.is_file()} == written, "loaded, not compiled again"
