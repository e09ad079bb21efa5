"""Oracles shared by theorem modules: exact or certain answers to the questions the renderers decide.

* :func:`root_in_open_interval`: does A s^2 + 2 B s + C have a root in the open
  interval (0, 1)?  Decided from the *explicit roots*, enclosed in mpmath
  interval arithmetic at rising precision and exactly in Q(sqrt(Delta_s)) past
  it: an oracle independent of the sign logic it checks;
* :func:`exact_segment`: the segment quadratic (a2, b2, c2) of float inputs
  taken as exact rationals (the one formula, :func:`renderers.algebra.segment_quadratic`);
* :func:`root_ahead`: does a ray's quadratic, with coefficients rational or in
  Q(sqrt(d)) (:class:`renderers.exact.Surd`), have a root s > 0?  Decided from
  the explicit roots the same way (Cell 8(b)'s mirror ray);
* :func:`pixel_averages`: the box-filtered image, integrated from the
  renderer's image function alone (Cell 6's check of the derivative).
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np

from renderers import algebra, quadrature
from renderers.camera import pixel_centres
from renderers.exact import Surd, sign, sign_surd
from renderers.symbolic import shade_points

#: digits of the first interval evaluation of the explicit roots; doubled until certain
START_DIGITS = 50
MAX_DIGITS = 1600


def exact_segment(p, l, c, r) -> algebra.Quadratic:
    """(a2, b2, c2) of the segment from p to l against the sphere (c, r), in exact rationals."""
    def fr(v):
        return tuple(Fraction(x) for x in v)

    return algebra.segment_quadratic(fr(p), fr(l), fr(c), Fraction(r))


def root_in_open_interval(A: Fraction, B: Fraction, C: Fraction) -> tuple[bool, int]:
    """Truth: does A s^2 + 2 B s + C have a root in (0, 1)?  Returns (answer, digits; 0 = exact).

    The explicit roots s = (-b2 -+ sqrt(Delta_s)) / a2 are enclosed with mpmath
    interval arithmetic at START_DIGITS digits, doubled until every comparison
    with 0 and 1 is certain; past MAX_DIGITS (a root exactly at 0 or 1, or a
    double root) the signs are decided exactly in Q(sqrt(Delta_s)).
    """
    if A == 0:  # linear: 2 B s + C
        if B == 0:
            return C == 0, 0
        root = -C / (2 * B)
        return 0 < root < 1, 0
    if C == 0:  # a root exactly at s = 0: the explicit roots are 0 and -2B/A, rational
        other = -2 * B / A
        return 0 < other < 1, 0
    disc = B * B - A * C
    if disc < 0:
        return False, START_DIGITS
    digits = START_DIGITS
    iv = mpmath.iv
    saved = iv.prec
    try:
        while digits <= MAX_DIGITS:
            iv.dps = digits
            a, b, dd = (iv.mpf(q.numerator) / q.denominator for q in (A, B, disc))
            sq = iv.sqrt(dd)
            decided, answer = True, False
            for root in ((-b - sq) / a, (-b + sq) / a):
                gt0, le0 = root.a > 0, root.b <= 0
                lt1, ge1 = root.b < 1, root.a >= 1
                if (gt0 or le0) and (lt1 or ge1):
                    answer = answer or (gt0 and lt1)
                else:
                    decided = False
            if decided:
                return answer, digits
            digits *= 2
    finally:
        iv.prec = saved
    # exact: s > 0 <=> -B -+ sqrt(disc) > 0 ; s < 1 <=> -B - A -+ sqrt(disc) < 0
    for root_sign in (-1, 1):
        if sign_surd(-B, Fraction(root_sign), disc) > 0 and sign_surd(-B - A, Fraction(root_sign), disc) < 0:
            return True, 0
    return False, 0


def _interval(v: Fraction | Surd):
    """An mpmath interval around a rational or a surd a + b sqrt(d), at the current iv precision."""
    iv = mpmath.iv
    if isinstance(v, Surd):
        return _interval(v.a) + _interval(v.b) * iv.sqrt(_interval(v.d))
    v = Fraction(v)
    return iv.mpf(v.numerator) / v.denominator


def root_ahead(q: algebra.Quadratic) -> tuple[bool, int]:
    """Truth: does a s^2 + 2 b s + c (a > 0) have a real root s > 0?  Returns (answer, digits; 0 = exact).

    The explicit roots (-b -+ sqrt(b^2 - a c)) / a are enclosed in interval
    arithmetic at START_DIGITS, doubled until the discriminant's sign and each
    root's sign are certain; past MAX_DIGITS (a tangency or a root at s = 0)
    the signs are decided exactly: a real root exists iff b^2 - a c >= 0, and
    then the far root is positive iff b < 0 or c < 0.
    """
    iv = mpmath.iv
    saved = iv.prec
    digits = START_DIGITS
    try:
        while digits <= MAX_DIGITS:
            iv.dps = digits
            a, b, c = (_interval(v) for v in q)
            disc = algebra.discriminant(algebra.Quadratic(a, b, c))
            if disc.b < 0:
                return False, digits
            if disc.a > 0:
                sq = iv.sqrt(disc)
                roots = ((-b - sq) / a, (-b + sq) / a)
                if all(r.a > 0 or r.b < 0 for r in roots):
                    return any(r.a > 0 for r in roots), digits
            digits *= 2
    finally:
        iv.prec = saved
    if sign(algebra.discriminant(q)) < 0:
        return False, 0
    return sign(q.b) < 0 or sign(q.c) < 0, 0



def _clipped(scene, x, y):
    colour, code = shade_points(scene, x, y)
    return np.clip(np.nan_to_num(colour), 0.0, 1.0), code


def pixel_averages(scene, width: int, height: int, pixels: list[tuple[int, int]], *, tol: float = 1e-10,
                   errors: bool = False):
    """(len(pixels), 3): the average of the clipped image over each pixel (j, i), independently of the derivative
    (with ``errors``, also the integrator's own estimate of each one's error).

    The image is the reference backend's values (:func:`renderers.symbolic.shade_points`, whose point kernel
    gives them bit for bit, clipped as a frame is), its chambers give the breakpoints, and
    :func:`renderers.quadrature.box_averages` integrates it to ``tol``: the image is continuous inside a chamber and goes like sqrt(distance) at a silhouette.  The scene is the one the
    renderers evaluate (normalized); no curve function, gradient or derivative enters.
    """
    xs, ys = pixel_centres(scene, width, height)
    hx, hy = xs[1] - xs[0], ys[0] - ys[1]
    j = np.array([p[0] for p in pixels])
    i = np.array([p[1] for p in pixels])
    values, error = quadrature.box_averages(lambda x, y: _clipped(scene, x, y), xs[i] - hx / 2, xs[i] + hx / 2,
                                            ys[j] - hy / 2, ys[j] + hy / 2, tol)
    return (values, error) if errors else values
