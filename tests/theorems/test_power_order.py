"""Theorems 3.3c's exact sign helpers against 60-digit arithmetic, zeros and ties included."""

from __future__ import annotations

import itertools
from fractions import Fraction

import mpmath

from theorems.power_order import _sign_sum_of_roots

VALUES = [Fraction(v) for v in (0, 1, 2, 4, 9)] + [Fraction(1, 4), Fraction(1, 2), Fraction(9, 4), Fraction(3, 7)]


def _mp(x: Fraction):
    return mpmath.mpf(x.numerator) / x.denominator


def test_the_sign_of_u_plus_two_roots_is_exact_on_a_grid_with_zeros_and_ties():
    with mpmath.workdps(60):
        for u0, p, q in itertools.product(VALUES, VALUES, VALUES):
            for u in (u0, -u0):
                value = _mp(u) + mpmath.sqrt(_mp(p)) + mpmath.sqrt(_mp(q))
                want = 0 if abs(value) < mpmath.mpf(10) ** -50 else (1 if value > 0 else -1)
                assert _sign_sum_of_roots(u, p, q) == want, f"sign({u} + sqrt({p}) + sqrt({q})) is {want}"
