"""How many Hypothesis examples a costly property gets under the active profile.

A property that renders whole frames per example takes ``fraction`` of the
profile's ``max_examples`` (at least ``minimum``), so ``dev`` stays quick,
``ci`` is thorough and ``deep`` scales every property by the same factor.
"""

from __future__ import annotations

from hypothesis import settings


def examples(fraction: float, minimum: int = 10) -> int:
    return max(minimum, int(settings.default.max_examples * fraction))


def batch_size(n: int) -> int:
    """The size of a fixed, seeded population under the active profile.

    ``n`` is the size under ``ci`` (and ``dev``); ``deep`` checks 100 times
    as many cases, so its "100x longer" covers the populations as well as the
    Hypothesis draws.
    """
    return n * max(1, settings.default.max_examples // 1000)
