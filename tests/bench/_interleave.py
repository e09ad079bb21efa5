"""Interleaved timing on pytest-benchmark's own timer: A, B, A, B, ... so drift cancels pair by pair.

``interleaved(benchmark, {"naive": fa, "certified": fb}, rounds=20, measure="predicate")``
times ``rounds`` rounds of each variant, one variant per round in turn (a
``setup`` callback picks the next, outside the timing), and stores every
variant's round times in ``benchmark.extra_info`` under the measure's name,
with the time of each variant's first call (its warm-up: a first frame pays
the scene's check, analysis and tile lists, which later frames reuse).
``symrender report`` reads them by that name (never by pytest ids) and
computes paired ratios with bootstrap intervals (:mod:`reports.timing`).
With ``--benchmark-disable`` (ordinary test runs) each variant runs once, as a smoke test.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable


def interleaved(benchmark, variants: dict[str, Callable[[], object]], *, rounds: int, measure: str,
                **info) -> dict[str, list[float]]:
    names = list(variants)
    if benchmark.disabled:  # each variant once, through the fixture, as a smoke test
        benchmark.pedantic(lambda: [fn() for fn in variants.values()])
        return {}
    first = {}
    for name, fn in variants.items():  # compile, load and warm every variant outside the timing; note its first call
        t0 = time.perf_counter()
        fn()
        first[name] = time.perf_counter() - t0
    turn = itertools.count()

    def setup():
        return (variants[names[next(turn) % len(names)]],), {}

    benchmark.pedantic(lambda fn: fn(), setup=setup, rounds=rounds * len(names), iterations=1)
    data = list(benchmark.stats.stats.data)
    per = {n: data[i::len(names)] for i, n in enumerate(names)}
    benchmark.extra_info.update(measure=measure, variants=names, seconds=per, first_seconds=first, **info)
    return per
