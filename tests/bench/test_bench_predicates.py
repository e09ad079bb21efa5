"""Every Shadow Predicate formulation on 10^6 generic cases, interleaved (measure "predicate").

The target "certified <= 1.1 x naive" is a paired ratio of these rounds with
its bootstrap interval (``symrender report``); it is never asserted as a time.
"""

from __future__ import annotations

from functools import partial

from renderers.predicates import shadow
from tests.bench._interleave import interleaved
from tests.bench.conftest import rounds


def test_every_formulation_of_the_shadow_predicate_on_a_million_generic_cases(benchmark, generic_million):
    b = generic_million
    variants = {m: partial(shadow.blocked, b.p, b.l, b.c, b.r, method=m) for m in shadow.METHODS}
    interleaved(benchmark, variants, rounds=rounds(24), measure="predicate", baseline="naive",
                cases=len(b))
    truth = shadow.blocked(b.p, b.l, b.c, b.r, method="certified")
    for m in ("naive", "stable", "roots"):  # on generic inputs every formulation agrees with the truth
        assert (variants[m]() == truth).mean() > 0.999
