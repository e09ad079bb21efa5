"""The bisection the integrator's many-level descent must reproduce: one halving, one call of the chamber function
(``tests/unit/derivatives/test_quadrature.py`` checks the descent against it bit for bit; ``tests/bench`` times the two)."""

from __future__ import annotations

import numpy as np


def halving_one_per_call(chambers, inside, outside, ys, code, levels):
    """Each bracket between ``inside`` (chamber ``code``) and ``outside`` halved ``levels`` times, one call each."""
    for _ in range(levels):
        mid = 0.5 * (inside + outside)
        keep = chambers(mid, ys) == code
        inside, outside = np.where(keep, mid, inside), np.where(keep, outside, mid)
    return inside, outside
