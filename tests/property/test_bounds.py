"""The cull's distance margin covers the rounding of the separation it tests, checked in exact rationals."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from renderers.effects.bounds import DISTANCE_MARGIN, separation
from renderers.formulas.floats import gamma, gamma_exact
from tests._budget import examples

#: the bound the module docstring derives: gamma(6) of the exact scale, which the computed scale undershoots by
#: at most gamma(3)
CONSTANT = gamma_exact(6) / (1 - gamma_exact(3))

coordinate = st.floats(-1e150, 1e150, allow_nan=False, allow_infinity=False)
radius = st.floats(1e-150, 1e150, allow_nan=False, allow_infinity=False)
spheres = st.lists(st.tuples(st.tuples(coordinate, coordinate, coordinate), radius), min_size=1, max_size=4)


@settings(max_examples=examples(0.5), deadline=None)
@given(spheres, spheres)
def test_the_separation_is_within_gamma_6_of_its_scale_so_the_margin_decides_only_when_right(left, right):
    ci, wi = np.array([c for c, _ in left]), np.array([r for _, r in left])
    cj, rj = np.array([c for c, _ in right]), np.array([r for _, r in right])
    value, scale = separation(ci, cj, wi, rj)
    for i, (c, w) in enumerate(left):
        for j, (d, r) in enumerate(right):
            exact = sum((Fraction(a) - Fraction(b)) ** 2 for a, b in zip(c, d, strict=True)) - \
                (Fraction(w) + Fraction(r)) ** 2
            err = abs(Fraction(value[i, j]) - exact)
            assert err <= CONSTANT * Fraction(scale[i, j]), (c, w, d, r)
            if value[i, j] > DISTANCE_MARGIN * scale[i, j]:
                assert exact > 0, "called apart, but they meet"


def test_the_margin_is_far_above_the_rounding_it_covers():
    assert 1000 * float(CONSTANT) < DISTANCE_MARGIN and gamma(6) < 1e-15
