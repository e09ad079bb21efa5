"""Benchmark fixtures: fixed, seeded inputs shared by every benchmark, and the round budget."""

from __future__ import annotations

import os

import pytest

from theorems.inputs.families import population


def pytest_collection_modifyitems(items):
    """Under -n, every benchmark shares one worker: the session's seeded populations are built once."""
    for item in items:
        if "tests/bench/" in item.nodeid.replace("\\", "/"):
            item.add_marker(pytest.mark.xdist_group("bench"))


def rounds(n: int) -> int:
    """Rounds per variant: ``n``, or a quarter (at least 3) when SYMRENDER_BENCH_QUICK is set (the quick report)."""
    return max(3, n // 4) if os.environ.get("SYMRENDER_BENCH_QUICK") else n


@pytest.fixture(scope="session")
def generic_million():
    """10^6 generic shadow configurations (the accuracy table's generic family, seed 0)."""
    return population("generic", 1_000_000, seed=0)
