"""The exact oracle: sign decisions in Q(sqrt d), ties, and arbitration."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from renderers import Scene, against_oracle, census, render
from renderers.exact import Oracle, sign_surd, sign_u_plus_root_minus_root

rationals = st.fractions(min_value=-100, max_value=100, max_denominator=1000)
squares = st.fractions(min_value=0, max_value=100, max_denominator=1000)


@given(rationals, rationals, squares)
def test_sign_surd_is_the_sign_of_a_plus_b_root_d(a, b, d):
    import mpmath
    with mpmath.workdps(80):
        v = mpmath.mpf(a.numerator) / a.denominator + mpmath.mpf(b.numerator) / b.denominator * mpmath.sqrt(
            mpmath.mpf(d.numerator) / d.denominator)
        expected = 0 if abs(v) < mpmath.mpf(10) ** -60 else (1 if v > 0 else -1)
    assert sign_surd(a, b, d) == expected


@given(rationals, squares, squares)
def test_sign_of_u_plus_root_p_minus_root_q(u, p, q):
    import mpmath
    with mpmath.workdps(80):
        v = (mpmath.mpf(u.numerator) / u.denominator + mpmath.sqrt(mpmath.mpf(p.numerator) / p.denominator)
             - mpmath.sqrt(mpmath.mpf(q.numerator) / q.denominator))
        expected = 0 if abs(v) < mpmath.mpf(10) ** -60 else (1 if v > 0 else -1)
    assert sign_u_plus_root_minus_root(u, p, q) == expected


@pytest.mark.parametrize("a, b, d, s", [
    (F(3), F(-1), F(9), 0),      # 3 - sqrt 9 is exactly zero: a tie, not a guess
    (F(-2), F(1), F(4), 0),
    (F(1), F(-1), F(2), -1),
    (F(0), F(0), F(5), 0),
])
def test_exact_zeros_are_exact(a, b, d, s):
    assert sign_surd(a, b, d) == s


def test_the_oracle_agrees_with_both_renderers_on_a_small_default_frame():
    o = render(Scene.default(), 32, method="exact")
    assert o.stats["tie_pixels"] == 0
    for method in ("numeric", "symbolic"):
        f = render(Scene.default(), 32, method=method)
        cmp = against_oracle(f, o)
        c = census(f, o, arbiter="exact")
        # every pixel where a renderer differs from the oracle is an arbitrated flip it lost
        assert cmp.wrong_chambers == c.flips == c.arbitration["b_right"] + c.arbitration["tie"]
        assert cmp.max_error_eps < 1e4
        assert np.array_equal(f.chambers, o.chambers)


def test_a_pixel_exactly_on_a_silhouette_is_reported_as_a_tie():
    # sphere A of radius 3 seen from e = 5: Delta_A(x, 0) = 225 - 16 x^2 = 0 at x = 15/4, a float
    scene = Scene(e=5.0, spheres=(Scene.default().spheres[0].__class__("A", (0.0, 0.0, 0.0), 3.0, (1, 0, 0)),))
    dec = Oracle(scene).decide(3.75, 0.0)
    assert dec.tie and dec.owner == 0
    off = Oracle(scene).decide(3.75 + 2**-40, 0.0)
    assert not off.tie and off.owner == -1


def test_census_labels_flips_by_the_boundary_they_lie_on():
    from renderers.census import boundary_label
    s = Scene.default()
    assert boundary_label(s, 0, 13) == "silhouette A"
    assert boundary_label(s, 14, 13) == "order A|B"
    assert boundary_label(s, 13, 9) == "shadow on A from L1"
    assert boundary_label(s, 13, 1) == "shadow on A from L1+L2"
