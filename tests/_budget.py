"""How many Hypothesis examples a costly property gets under the active profile.

A property that renders whole frames per example takes ``fraction`` of the
profile's ``max_examples`` (at least ``minimum``), so ``dev`` stays quick,
``ci`` is thorough and ``deep`` scales every property by the same factor.
"""

from __future__ import annotations

from hypothesis import settings

from theorems import profiles


def examples(fraction: float, minimum: int = 10) -> int:
    return max(minimum, int(settings.default.max_examples * fraction))


def batch_size(n: int) -> int:
    """The size of a fixed, seeded population under the active profile.

    ``n`` is the size under ``ci`` (and ``dev``); ``deep`` checks 100 times
    as many cases, so its "100x longer" covers the populations as well as the
    Hypothesis draws.
    """
    return n * max(1, settings.default.max_examples // 1000)


def property_parts(theorem, profile: str) -> int:
    """How many tests a theorem's property check is split into under the profile (tests/theorems/test_registry.py):
    the profile's shards (``deep``: 8), or the theorem's own ``shards`` where that is more."""
    return max(profiles.SHARDS.get(profile, 1), theorem.shards)


def property_id(theorem, part: int, parts: int) -> str:
    """The pytest id of part ``part`` of ``parts`` of a theorem's property check: its id alone for the whole."""
    return theorem.id if parts == 1 else f"{theorem.id}-part{part + 1}of{parts}"
