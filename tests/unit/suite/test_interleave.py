"""The benchmarks' interleaving starts each timed call once no other thread of the process is running."""

from __future__ import annotations

import hashlib
import sys
import threading
import time

import pytest

from tests.bench._interleave import QUIET_LIMIT, QUIET_SAMPLES, QUIET_STEP, quiet


class FakeClock:
    """A clock that moves only when the code under test sleeps."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


def test_quiet_waits_for_a_whole_run_of_samples_that_find_no_other_thread_running():
    clock = FakeClock()
    states = iter([1, 1, 0, 0, 1] + [0] * QUIET_SAMPLES + [1] * 100)
    asked = []

    def running():
        asked.append(clock())
        return next(states)

    waited = quiet(running=running, clock=clock, sleep=clock.sleep)
    assert len(asked) == 5 + QUIET_SAMPLES  # the run of two quiet samples was broken; the next run completed
    assert waited == pytest.approx((len(asked) - 1) * QUIET_STEP)


def test_quiet_gives_up_at_its_limit_when_another_thread_never_stops():
    clock = FakeClock()
    waited = quiet(running=lambda: 1, clock=clock, sleep=clock.sleep)
    assert QUIET_LIMIT <= waited < QUIET_LIMIT + 2 * QUIET_STEP


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="threads' states are read from Linux's /proc")
def test_a_thread_busy_outside_the_gil_holds_the_next_timed_call_back_until_it_stops():
    data = bytes(1 << 22)
    started, stopped = threading.Event(), threading.Event()

    def spin():  # hashing releases the GIL: the thread runs while the waiting one samples
        started.set()
        end = time.perf_counter() + 0.1
        while time.perf_counter() < end:
            hashlib.sha256(data).digest()
        stopped.set()

    worker = threading.Thread(target=spin)
    worker.start()
    started.wait()
    quiet()
    assert stopped.is_set(), "quiet returned while the other thread was still running"
    worker.join()
