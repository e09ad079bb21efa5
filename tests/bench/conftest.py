"""Benchmark fixtures: fixed, seeded inputs shared by every benchmark."""

from __future__ import annotations

import pytest

from theorems.inputs.families import population


@pytest.fixture(scope="session")
def generic_million():
    """10^6 generic shadow configurations (the accuracy table's generic family, seed 0)."""
    return population("generic", 1_000_000, seed=0)
