"""The adaptive box rule of renderers.derivatives.quadrature against areas known exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderers.derivatives import quadrature
from tests._bisection import halving_one_per_call
from tests._budget import examples


def half_plane(c: float, slope: float):
    """The indicator of x + slope * y > c, its chamber the indicator itself."""
    def f(x, y):
        inside = x + slope * y > c
        return inside.astype(np.float64)[:, None], inside.astype(np.int64)
    return f


def unit_box_area(c: float, slope: float) -> float:
    """The exact area of {x + slope y > c} in [0, 1]^2 for 0 < c - slope < 1 < c (the line leaves through x = 1 at
    y = (c - 1) / slope and through y = 1 at x = c - slope): a triangle."""
    y_exit, x_top = (c - 1.0) / slope, c - slope
    return 0.5 * (1.0 - x_top) * (1.0 - y_exit)


@pytest.mark.parametrize("gap", [1.7e-3, 1e-4, 1e-6, 0.0, -1e-6, -1.7e-3])
def test_a_kink_where_a_curve_leaves_through_the_box_s_side_just_off_a_halving_point_is_integrated_to_tolerance(gap):
    # the line integral along y kinks where the line leaves through x = 1, at y = 1/2 - gap: right beside the
    # rule's first halving point, between the last node of each half and its end (the deep profile's failure: the
    # two orders agreed on the smooth continuation, 1.5e-7 off at a claimed 1e-12)
    slope = 1.7
    c = 1.0 + slope * (0.5 - gap)
    area = unit_box_area(c, slope)
    one = np.array([0.0]), np.array([1.0])
    got, err = quadrature.box_averages(half_plane(c, slope), *one, *one, 1e-10)
    assert abs(got[0, 0] - area) <= 1e-10 + err[0, 0], (
        f"box average {got[0, 0]!r} against the exact {area!r}: off by {abs(got[0, 0] - area):.3g}, "
        f"estimate {err[0, 0]:.3g}")


def test_the_sequence_of_chambers_along_a_line_changes_exactly_where_the_curve_leaves_through_the_side():
    slope, y_exit = 1.7, 0.5 - 1.7e-3
    c = 1.0 + slope * y_exit
    f = half_plane(c, slope)
    a, b, box, _sites = quadrature._line_breakpoints(lambda x, y: f(x, y)[1], np.array([0.0]), np.array([1.0]),
                                                     np.array([0.0]), np.array([1.0]))
    assert box.tolist() == [0, 0]
    assert abs(b[0] - y_exit) <= 2.0 ** -quadrature.BISECTIONS, f"split at {b[0]!r}, the exit is at {y_exit!r}"


def disc(cx: float, cy: float, rho: float):
    """The indicator of the disc of centre (cx, cy) and radius rho, its chamber the indicator itself."""
    def f(x, y):
        inside = (x - cx) ** 2 + (y - cy) ** 2 < rho * rho
        return inside.astype(np.float64)[:, None], inside.astype(np.int64)
    return f


def disc_area_below(cy: float, rho: float, top: float) -> float:
    """The exact area of the disc's part below the line y = top (the disc inside 0 < x < 1): the integral of its
    chord 2 sqrt(rho^2 - (y - cy)^2), in closed form."""
    def antiderivative(y: float) -> float:
        u = min(1.0, max(-1.0, (y - cy) / rho))
        return rho * rho * (math.asin(u) + u * math.sqrt(1.0 - u * u))
    return antiderivative(min(top, cy + rho)) - antiderivative(cy - rho)


@pytest.mark.parametrize("rho", [0.3, 0.03])
@pytest.mark.parametrize("tangent_y", [0.5 - 1.7e-3, 0.37])
def test_a_chamber_born_inside_the_box_at_a_horizontal_tangent_is_integrated_to_tolerance(rho, tangent_y):
    # a disc whose lowest point is at y = tangent_y: the lines just above it cross it in a sliver of width about
    # sqrt(distance), thinner than the scan's step (1/31) within 1e-3 of the tangent.  The chapter scene's shadow
    # of B from L1 has such a tangent at 24^2, where the even scan stepped over the sliver (4e-6 off at a claimed
    # 1e-9); the small disc's top tangent is inside the box too
    cy = tangent_y + rho
    one = np.array([0.0]), np.array([1.0])
    got, err = quadrature.box_averages(disc(0.41, cy, rho), *one, *one, 1e-10)
    area = disc_area_below(cy, rho, 1.0)
    assert abs(got[0, 0] - area) <= 1e-10 + err[0, 0], (
        f"box average {got[0, 0]!r} against the exact {area!r}: off by {abs(got[0, 0] - area):.3g}, "
        f"estimate {err[0, 0]:.3g}")


def disc_area_in_unit_box(cx: float, cy: float, rho: float) -> float:
    """The exact area of the disc inside [0, 1]^2: the integral over y of its x-chord clipped to [0, 1], in
    40-digit mpmath, split where the chord's ends cross x = 0 or 1 and at the disc's lowest point."""
    import mpmath

    with mpmath.workdps(40):
        cx_, cy_, r = mpmath.mpf(cx), mpmath.mpf(cy), mpmath.mpf(rho)

        def chord(y):
            s2 = r * r - (y - cy_) ** 2
            if s2 <= 0:
                return mpmath.mpf(0)
            s = mpmath.sqrt(s2)
            return max(mpmath.mpf(0), min(mpmath.mpf(1), cx_ + s) - max(mpmath.mpf(0), cx_ - s))

        cuts = {mpmath.mpf(0), mpmath.mpf(1)}
        for edge in (mpmath.mpf(0), mpmath.mpf(1)):
            h2 = r * r - (edge - cx_) ** 2
            if h2 > 0:
                cuts |= {cy_ - mpmath.sqrt(h2), cy_ + mpmath.sqrt(h2)}
        cuts |= {cy_ - r, cy_ + r}
        points = sorted(v for v in cuts if 0 <= v <= 1)
        return float(mpmath.quad(chord, points))


@pytest.mark.parametrize("side", ["below", "above"])
def test_a_wide_chamber_s_tangency_beside_the_box_s_side_shares_a_bracket_with_its_side_exit_and_both_are_found(
        side):
    # 3.C6's deep failure after the tangency fix: a silhouette 19 pixels across whose extreme point lies 0.13 of
    # a pixel from the box's right side, between two scan lines; the line that crosses it just past the
    # tangent crosses it inside the box, the next one out through the side, so one bracket of scan lines holds
    # two changes.  With the chamber below its tangent (as there) the bisection starts from the side that
    # crosses it and finds the side exit first: finding only that left the tangent 0.002 inside a piece
    # (8.6e-5 off).  With the chamber above, the tangent is found first
    rho, cx = 9.6, 0.873
    cy = 0.7196 + rho if side == "above" else 0.2804 - rho
    one = np.array([0.0]), np.array([1.0])
    got, err = quadrature.box_averages(disc(cx, cy, rho), *one, *one, 1e-10)
    area = disc_area_in_unit_box(cx, cy, rho)
    assert abs(got[0, 0] - area) <= 1e-10 + err[0, 0], (
        f"box average {got[0, 0]!r} against the exact {area!r}: off by {abs(got[0, 0] - area):.3g}, "
        f"estimate {err[0, 0]:.3g}")


def steps_across(cuts: np.ndarray, tilt: float):
    """A chamber function of the point alone: how many of the cuts lie below x + tilt * y."""
    def chambers(x, y):
        return np.searchsorted(cuts, x + tilt * y, side="right").astype(np.int64)
    return chambers


@settings(max_examples=examples(0.2))
@given(cuts=st.lists(st.floats(-1.0, 1.0), min_size=1, max_size=6, unique=True),
       ends=st.lists(st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-0.5, 0.5)), min_size=1,
                     max_size=40),
       tilt=st.sampled_from([0.0, 0.3, -1.0]), levels=st.integers(0, 40),
       budget=st.sampled_from([1, 3, 64, quadrature.DESCENT_POINTS]))
# 10 brackets within 64 points: 2 levels a round (30 points), where 3 levels (70 points) would pass the budget
@example(cuts=[0.0], ends=[(-1.0, 1.0, 0.0)] * 10, tilt=0.0, levels=20, budget=64)
def test_the_many_level_descent_gives_the_brackets_of_one_halving_per_call_bit_for_bit(cuts, ends, tilt, levels,
                                                                                       budget):
    chambers = steps_across(np.sort(np.array(cuts)), tilt)
    inside = np.array([e[0] for e in ends])
    outside = np.array([e[1] for e in ends])
    ys = np.array([e[2] for e in ends])
    code = chambers(inside, ys)
    calls = []

    def counted(x, y):
        calls.append(x.size)
        return chambers(x, y)

    got = quadrature._descend(counted, inside, outside, ys, code, levels, budget)
    want = halving_one_per_call(chambers, inside, outside, ys, code, levels)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), (got, want)
    # and the call budget is kept: no call over it, except one level of every bracket at once
    assert all(n <= max(budget, inside.size) for n in calls), (calls, budget)
    assert len(calls) <= levels


#: rounding-sized noise: a deterministic function of the point, oscillating far below any piece the rule can
#: afford (a period of 6e-7), of amplitude NOISE, where the line tolerance asks for a tenth of it
NOISE = 1e-9


def noisy_square(counter: list[int]):
    """x^2 along a line, its values off by NOISE (1 + sin(1e7 x)), within 2 NOISE of it and biased (their
    integral is NOISE above the exact 1/3); one chamber; ``counter`` counts the points evaluated."""
    def f(x, y):
        counter[0] += x.size
        return (x * x + NOISE * (1.0 + np.sin(1e7 * x)))[:, None], np.zeros(x.size, dtype=np.int64)
    return f


def rounding_of(radius: float, certain=lambda x0, x1, y, code: np.ones(x0.shape, dtype=bool)) -> quadrature.Rounding:
    return quadrature.Rounding(lambda x, y, code: np.full(x.shape, radius), certain, span=1.0)


def test_values_noisier_than_the_tolerance_stop_the_halving_once_their_rounding_explains_the_orders_difference():
    one = np.array([0.0]), np.array([1.0])
    plain, declared = [0], [0]
    _, _ = quadrature.line_integrals(noisy_square(plain), *one, np.array([0.5]), 1e-11)
    got, err = quadrature.line_integrals(noisy_square(declared), *one, np.array([0.5]), 1e-11,
                                         rounding=rounding_of(2 * NOISE))
    # the estimate covers the distance from the exact function's integral, the values' bias included
    off = abs(got[0, 0] - 1.0 / 3.0)
    assert off <= err[0, 0], f"off the exact 1/3 by {off:.3g}, estimate {err[0, 0]:.3g}"
    # and it is the orders' difference (at most the tolerance and both orders' rounding) and twice the rounding
    assert err[0, 0] <= 12 * NOISE + 1e-11
    assert declared[0] * 10 <= plain[0], f"{declared[0]} points with the rounding declared, {plain[0]} without"


def test_values_declared_exact_leave_the_halving_as_it_was():
    one = np.array([0.0]), np.array([1.0])
    plain, declared = [0], [0]
    want = quadrature.line_integrals(noisy_square(plain), *one, np.array([0.5]), 1e-11)
    got = quadrature.line_integrals(noisy_square(declared), *one, np.array([0.5]), 1e-11,
                                    rounding=rounding_of(0.0))
    assert declared[0] == plain[0]
    assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))


#: a chamber boundary within rounding, exaggerated: the code flips between 0 and 1 at random in a band this wide
#: about x = C (the exact chamber changes at C)
BAND, C = 1e-3, 0.3


def undecided_step(counter: list[int]):
    """The indicator of x > C, undecided (a deterministic coin per point) within BAND / 2 of C."""
    def f(x, y):
        counter[0] += x.size
        coin = (np.floor(np.abs(np.sin(x * 1e13)) * 1e6) % 2).astype(bool)
        inside = np.where(np.abs(x - C) < BAND / 2, coin, x > C)
        return inside.astype(np.float64)[:, None], inside.astype(np.int64)
    return f


def uncertain_near_c(x0, x1, y, code):
    """Certain where the segment keeps out of the band."""
    return (x1 < C - BAND / 2) | (x0 > C + BAND / 2)


def test_a_chamber_boundary_within_rounding_is_bounded_by_the_values_span_where_no_chamber_is_certain():
    one = np.array([0.0]), np.array([1.0])
    plain, declared = [0], [0]
    quadrature.line_integrals(undecided_step(plain), *one, np.array([0.5]), 1e-11)
    got, err = quadrature.line_integrals(undecided_step(declared), *one, np.array([0.5]), 1e-11,
                                         rounding=rounding_of(0.0, uncertain_near_c))
    # the band's pieces are accepted on the span: both orders' weights, doubled, over at most the band's share
    assert abs(got[0, 0] - (1.0 - C)) <= err[0, 0] <= 6 * BAND, f"got {got[0, 0]!r}, estimate {err[0, 0]:.3g}"
    assert declared[0] * 10 <= plain[0], f"{declared[0]} points with the rounding declared, {plain[0]} without"
