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

Each timed call starts once the process is quiet (:func:`quiet`): no other thread of it is running.  A peer's
worker threads may go on spinning after its call returns: one of Mitsuba 3's stays running for about 20 ms on
this machine, and the fused renderer's 1024^2 frame of the chapter scene took 20.6 ms right after it where it
takes 14.8 ms after a pause.  Without the wait, the next variant would pay for the peer's spin.  The fused
renderer's own threads block when idle.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from pathlib import Path

#: quiet means: QUIET_SAMPLES samples in a row, QUIET_STEP seconds apart, find no other thread of the process running
#: (a runnable thread waiting for a core counts as running); past QUIET_LIMIT seconds the round starts anyway
QUIET_SAMPLES, QUIET_STEP, QUIET_LIMIT = 5, 0.001, 1.0


def running_threads() -> int:
    """How many threads of this process other than the calling one are running or runnable (Linux's
    ``/proc/self/task/*/stat`` state R).  Elsewhere 0: the wait is then only its samples, about 5 ms."""
    tasks = Path("/proc/self/task")
    if not tasks.is_dir():
        return 0
    me, n = threading.get_native_id(), 0
    for task in tasks.iterdir():
        if task.name == str(me):
            continue
        try:
            stat = (task / "stat").read_bytes()
        except OSError:  # the thread ended
            continue
        n += stat[stat.rindex(b")") + 2:stat.rindex(b")") + 3] == b"R"  # the state follows the name in parentheses
    return n


def quiet(*, running: Callable[[], int] = running_threads, clock: Callable[[], float] = time.perf_counter,
          sleep: Callable[[float], None] = time.sleep) -> float:
    """Wait until no other thread of this process is running; the seconds waited (the arguments are for tests)."""
    start, clean = clock(), 0
    while clean < QUIET_SAMPLES and clock() - start < QUIET_LIMIT:
        clean = clean + 1 if running() == 0 else 0
        if clean < QUIET_SAMPLES:
            sleep(QUIET_STEP)
    return clock() - start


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
    waited: dict[str, float] = dict.fromkeys(names, 0.0)

    def setup():
        name = names[next(turn) % len(names)]
        waited[name] = max(waited[name], quiet())
        return (variants[name],), {}

    benchmark.pedantic(lambda fn: fn(), setup=setup, rounds=rounds * len(names), iterations=1)
    data = list(benchmark.stats.stats.data)
    per = {n: data[i::len(names)] for i, n in enumerate(names)}
    benchmark.extra_info.update(measure=measure, variants=names, seconds=per, first_seconds=first,
                                longest_quiet_wait=waited, **info)
    return per
