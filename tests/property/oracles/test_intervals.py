"""The float64 interval stage of the theorems' oracles encloses the exact result of every operation.

Each operation is checked against exact rationals (:class:`fractions.Fraction`)
at the corners of its operands' intervals, where the extremes of ``+ - * /``
lie, across the whole double range: subnormals, values whose products
overflow, and zero-width intervals (the exact inputs the oracles start from).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from theorems.intervals import Interval, enclose, where

#: any finite double, with the edges of the range drawn often
doubles = st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                    st.floats(-1e-300, 1e-300), st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308]))


@st.composite
def intervals(draw) -> tuple[float, float]:
    a, b = draw(doubles), draw(st.one_of(st.none(), doubles))
    return (a, a) if b is None else (min(a, b), max(a, b))


def encloses(result: Interval, exact: Fraction) -> bool:
    lo, hi = float(result.lo), float(result.hi)
    return (lo == -math.inf or Fraction(lo) <= exact) and (hi == math.inf or exact <= Fraction(hi))


def corners(a: tuple[float, float], b: tuple[float, float]):
    return [(Fraction(x), Fraction(y)) for x in a for y in b]


@given(intervals(), intervals(), st.sampled_from(["+", "-", "*", "/"]))
def test_every_operation_encloses_its_exact_result_at_every_corner(a, b, op):
    ia, ib = Interval(*a), Interval(*b)
    got = {"+": ia + ib, "-": ia - ib, "*": ia * ib, "/": ia / ib}[op]
    assert float(got.lo) <= float(got.hi)
    for x, y in corners(a, b):
        if op == "/" and y == 0:
            assert (float(got.lo), float(got.hi)) == (-math.inf, math.inf)  # a divisor that may be 0: no bound
            continue
        exact = {"+": x + y, "-": x - y, "*": x * y, "/": x / y if y else None}[op]
        assert encloses(got, exact), (a, b, op, got)


@given(intervals())
def test_the_square_of_one_interval_encloses_every_square_and_is_never_negative(a):
    ia = Interval(*a)
    got = ia * ia
    assert float(got.lo) >= 0.0
    for x in (Fraction(a[0]), Fraction(a[1])):
        assert encloses(got, x * x)
    if a[0] < 0 < a[1]:
        assert float(got.lo) == 0.0  # the square reaches 0 inside


@given(intervals())
def test_the_square_root_encloses_the_exact_root_of_every_end(a):
    assume(a[0] >= 0)
    got = Interval(*a).sqrt()
    for x in (Fraction(a[0]), Fraction(a[1])):
        lo, hi = Fraction(float(got.lo)), float(got.hi)
        assert lo >= 0 and lo * lo <= x and (hi == math.inf or x <= Fraction(hi) ** 2)


@given(intervals(), st.sampled_from([0, 1, -1, 2, 0.1, -3.5]))
def test_a_constant_factor_on_either_side_encloses_the_product(a, k):
    ia = Interval(*a)
    left, right = k * ia, ia * k
    for x in (Fraction(a[0]), Fraction(a[1])):
        assert encloses(left, Fraction(k) * x) and encloses(right, Fraction(k) * x)


@given(st.fractions(), st.integers(-1100, 1000))
def test_a_rounded_input_is_enclosed_by_one_float_either_side(q, shift):
    exact = q * Fraction(2) ** shift
    assume(abs(exact) < Fraction(2) ** 1023)
    value = float(exact)
    got = enclose(np.array([value]), np.array([Fraction(value) == exact]))
    assert Fraction(float(got.lo[0])) <= exact <= Fraction(float(got.hi[0]))
    if Fraction(value) == exact:
        assert float(got.lo[0]) == float(got.hi[0]) == value


def test_a_sign_is_certain_only_where_the_interval_excludes_zero():
    iv = Interval(np.array([1e-300, -2.0, 0.0, -1.0, -5e-324]), np.array([1.0, -1e-300, 0.0, 1.0, 0.0]))
    assert iv.sign().tolist() == [1, -1, 0, 0, 0]
    assert where(np.array([True, False, True, False, True]), iv, -iv).sign().tolist() == [1, 1, 0, 0, 0]


def test_an_undefined_corner_leaves_the_result_unbounded():
    big = Interval(np.array([0.0]), np.array([math.inf]))
    got = big * Interval(np.array([-1.0]), np.array([0.0]))  # 0 * inf at a corner
    diff = big - Interval(np.array([1.0]), np.array([math.inf]))  # inf - inf
    assert (got.lo.tolist(), got.hi.tolist()) == ([-math.inf], [math.inf])
    assert (diff.lo.tolist(), diff.hi.tolist()) == ([-math.inf], [math.inf])
