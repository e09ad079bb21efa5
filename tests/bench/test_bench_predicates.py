"""Every Shadow Predicate formulation on 10^6 generic cases (group "predicate").

Run with ``pytest tests/bench --benchmark-enable``; ordinary runs execute each
once as a smoke test.  The target "certified <= 1.5x naive" is a ratio of
these measurements in one run (``symrender report`` computes it); it is never
asserted as a time.
"""

from __future__ import annotations

import pytest

from renderers import shadow


@pytest.mark.benchmark(group="predicate")
@pytest.mark.parametrize("method", shadow.METHODS)
def test_predicate_on_a_million_generic_cases(benchmark, generic_million, method):
    b = generic_million
    shadow.blocked(b.p[:8], b.l[:8], b.c[:8], b.r[:8], method=method)  # compile outside the timing
    result = benchmark(shadow.blocked, b.p, b.l, b.c, b.r, method=method)
    assert result.shape == (len(b),)
    if method != "roots":  # the three signs agree with the certified truth on generic inputs
        assert (result == shadow.blocked(b.p, b.l, b.c, b.r, method="certified")).all()
