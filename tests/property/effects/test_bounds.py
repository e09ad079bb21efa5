"""The culls' margins cover the rounding of what they test, checked in exact rationals and 50-digit mpmath."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from renderers.effects.bounds import ANGLE_SLACK, DISTANCE_MARGIN, RELATIVE_SLACK, angle_between, separation
from renderers.formulas.floats import U, gamma, gamma_exact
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


@settings(max_examples=examples(0.5), deadline=None)
@given(st.floats(0.05, 20.0), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0),
       st.one_of(st.floats(-1.0, 1.0), st.sampled_from([0.0, 1e-300, 1e-12, 1e-9])),
       st.one_of(st.floats(-1.0, 1.0), st.sampled_from([0.0, -1e-15, 1e-6])))
def test_the_angle_between_two_computed_pixel_directions_is_within_16_u_of_the_exact_angle(e, xc, yc, dx, dy):
    # the rounding ANGLE_SLACK covers: two pixel rays (x, y, -e), each made a unit vector in float64 as the tiles
    # make them, then angle_between; the exact angle is between the exact rays, in 50-digit mpmath
    x, y = xc + dx, yc + dy
    rays = np.array([[xc, yc, -e], [x, y, -e]])
    units = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
    got = float(angle_between(units[:1], units[1:])[0])
    with mpmath.workdps(50):
        a, b = ([mpmath.mpf(float(v)) for v in ray] for ray in rays)
        cross = (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
        exact = mpmath.atan2(mpmath.sqrt(sum(c * c for c in cross)), sum(p * q for p, q in zip(a, b, strict=True)))
        assert abs(mpmath.mpf(got) - exact) <= 16 * U, (got, exact)


def test_the_angle_and_relative_slacks_are_far_above_the_rounding_they_cover():
    assert 500 * 16 * U < ANGLE_SLACK and 1000 * gamma(20) < RELATIVE_SLACK
