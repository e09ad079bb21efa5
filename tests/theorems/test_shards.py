"""A property check split into parts (``deep`` spreads them over pytest-xdist's workers) checks as much as the
whole: each part its share of the examples, the pinned ones once, each part from its own seed."""

from __future__ import annotations

import pytest
from hypothesis import strategies as st

from theorems.proof import run_property, sharded

PINNED = (-1, -2)


def drawn(part: tuple[int, int] | None, max_examples: int = 10) -> list[int]:
    seen: list[int] = []

    def check_one(value: int) -> tuple[bool, bool]:
        seen.append(value)
        return True, False

    with sharded(part):
        tally = run_property(st.integers(0, 10**9), check_one, max_examples, explicit=PINNED)
    assert tally.examples == len(seen)
    return seen


def test_the_parts_of_a_check_hold_its_examples_and_the_pinned_ones_exactly_once():
    parts = [drawn((k, 3)) for k in range(3)]
    assert [len(p) for p in parts] == [4, 4, 4]  # ceil((2 pinned + 10) / 3) each
    assert parts[0][:2] == list(PINNED)
    assert not any(v in PINNED for p in parts[1:] for v in p)
    assert len(drawn(None)) == 12  # the whole check: the pinned ones and the 10 drawn


def test_each_part_draws_from_a_seed_of_its_own_and_the_same_on_every_run():
    first, second = drawn((1, 4), 200), drawn((2, 4), 200)
    assert first == drawn((1, 4), 200)
    assert len(set(first) & set(second)) < 5  # different draws, not the same ones twice


def test_a_part_outside_the_range_of_its_parts_is_refused():
    for bad in ((3, 3), (-1, 2), (0, 0)):
        with pytest.raises(ValueError, match="a shard is"), sharded(bad):
            pass
