"""Oracles shared by theorem modules: exact or certain answers to the questions the renderers decide.

* :func:`root_in_open_interval`: does A s^2 + 2 B s + C have a root in the open
  interval (0, 1)?  Decided from the *explicit roots*, enclosed in mpmath
  interval arithmetic at rising precision and exactly in Q(sqrt(Delta_s)) past
  it: an oracle independent of the sign logic it checks;
* :func:`exact_segment`: the segment quadratic (a2, b2, c2) of float inputs
  taken as exact rationals (the one formula, :func:`renderers.formulas.algebra.segment_quadratic`);
* :func:`root_ahead`: does a ray's quadratic, with coefficients rational or in
  Q(sqrt(d)) (:class:`renderers.predicates.exact.Surd`), have a root s > 0?  Decided from
  the explicit roots the same way (Cell 8(b)'s mirror ray);
* :func:`pixel_averages`: the box-filtered image, integrated from the
  renderer's image function alone (Cell 6's check of the derivative);
* :func:`chambers`: a whole frame's exact chambers, a filtered oracle: every
  pixel decided first in float64 interval arithmetic (:mod:`theorems.intervals`),
  and in exact rationals (:class:`renderers.predicates.exact.Oracle`) only where an
  interval holds 0.

Each oracle reports how many decisions each of its stages made
(:func:`theorems.proof.count_decided`); the report shows the counts per theorem.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import mpmath
import numpy as np

from renderers import Scene
from renderers.derivatives import quadrature
from renderers.effects.rounding import shading_radius
from renderers.formulas import algebra
from renderers.formulas.chambers import light_bit, lit_of, surface_of
from renderers.predicates.exact import Oracle, Surd, sign, sign_surd
from renderers.scene.assumptions import normalizing_exponent
from renderers.scene.camera import pixel_centres
from renderers.symbolic.renderer import shade_points

from .intervals import Interval, enclose, where
from .proof import count_decided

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
        _count_digits(0)
        if B == 0:
            return C == 0, 0
        root = -C / (2 * B)
        return 0 < root < 1, 0
    if C == 0:  # a root exactly at s = 0: the explicit roots are 0 and -2B/A, rational
        _count_digits(0)
        other = -2 * B / A
        return 0 < other < 1, 0
    disc = B * B - A * C
    if disc < 0:
        _count_digits(0)  # the discriminant's sign, exactly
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
                _count_digits(digits)
                return answer, digits
            digits *= 2
    finally:
        iv.prec = saved
    _count_digits(0)
    # exact: s > 0 <=> -B -+ sqrt(disc) > 0 ; s < 1 <=> -B - A -+ sqrt(disc) < 0
    for root_sign in (-1, 1):
        if sign_surd(-B, Fraction(root_sign), disc) > 0 and sign_surd(-B - A, Fraction(root_sign), disc) < 0:
            return True, 0
    return False, 0


def _count_digits(digits: int) -> None:
    """One decision of the explicit roots, by the stage that made it: mpmath intervals at START_DIGITS, at more
    digits, or exact arithmetic (digits 0)."""
    if digits == 0:
        stage = "exact rationals"
    elif digits == START_DIGITS:
        stage = f"mpmath intervals, {START_DIGITS} digits"
    else:
        stage = f"mpmath intervals, more than {START_DIGITS} digits"
    count_decided({stage: 1})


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
                _count_digits(digits)
                return False, digits
            if disc.a > 0:
                sq = iv.sqrt(disc)
                roots = ((-b - sq) / a, (-b + sq) / a)
                if all(r.a > 0 or r.b < 0 for r in roots):
                    _count_digits(digits)
                    return any(r.a > 0 for r in roots), digits
            digits *= 2
    finally:
        iv.prec = saved
    _count_digits(0)
    if sign(algebra.discriminant(q)) < 0:
        return False, 0
    return sign(q.b) < 0 or sign(q.c) < 0, 0



def _clipped(scene, x, y):
    colour, code = shade_points(scene, x, y)
    clipped = np.clip(colour, 0.0, 1.0)  # np.clip(np.nan_to_num(colour), 0, 1), in two passes instead of six
    np.copyto(clipped, 0.0, where=np.isnan(clipped))
    return clipped, code


def _clipped_rounding(scene) -> quadrature.Rounding:
    """How far each clipped value may be from the exact image's: where float64 intervals certify the point's
    chamber (or a whole segment's: the intervals then hold every point of it) and it is the one its float code
    names, the value is that chamber's formula rounded, within
    :func:`renderers.effects.rounding.shading_radius` (clipping moves no two values further apart); elsewhere it may be
    another chamber's, and both lie in [0, 1] per channel."""
    n = len(scene.spheres)

    def radius(x, y, code):
        lit = np.zeros(code.shape + (len(scene.lights),), dtype=bool)
        for l in range(len(scene.lights)):
            lit[..., l] = lit_of(code, n, l).astype(bool)
        return shading_radius(scene, x, y, surface_of(code, n) - 1, lit)

    def certain(x0, x1, y, code):
        certified, unsure = _interval_codes(scene, Interval(x0, x1), Interval.point(y))
        return ~unsure & (certified == code)

    return quadrature.Rounding(radius, certain, span=1.0)


def pixel_averages(scene, width: int, height: int, pixels: list[tuple[int, int]], *, tol: float = 1e-10,
                   errors: bool = False):
    """(len(pixels), 3): the average of the clipped image over each pixel (j, i), independently of the derivative
    (with ``errors``, also the integrator's own estimate of each one's error).

    The image is the reference backend's values (:func:`renderers.symbolic.renderer.shade_points`, whose point kernel
    gives them bit for bit, clipped as a frame is), its chambers give the breakpoints, and
    :func:`renderers.derivatives.quadrature.box_averages` integrates it to ``tol``: the image is continuous inside a chamber
    and goes like sqrt(distance) at a silhouette.  The values' rounding is declared to it
    (:func:`_clipped_rounding`), so that it stops halving where only rounding is left.  The scene is the one
    the renderers evaluate (normalized); no curve function, gradient or derivative enters.
    """
    xs, ys = pixel_centres(scene, width, height)
    hx, hy = xs[1] - xs[0], ys[0] - ys[1]
    j = np.array([p[0] for p in pixels])
    i = np.array([p[1] for p in pixels])
    values, error = quadrature.box_averages(lambda x, y: _clipped(scene, x, y), xs[i] - hx / 2, xs[i] + hx / 2,
                                            ys[j] - hy / 2, ys[j] + hy / 2, tol,
                                            rounding=_clipped_rounding(scene))
    return (values, error) if errors else values


# ---------------------------------------------------------------------------------------
# A frame's exact chambers, filtered
# ---------------------------------------------------------------------------------------

#: the names of :func:`chambers`' two stages, as the report counts them
INTERVAL_STAGE, EXACT_STAGE = "float64 intervals", "exact rationals"


@dataclass(frozen=True)
class Chambers:
    """A frame's exact chambers: ``codes`` and ``ties`` (H, W) as :meth:`renderers.predicates.exact.Oracle.decide` gives
    them, and ``exact`` (H, W), the pixels the interval stage left to exact arithmetic."""

    codes: np.ndarray
    ties: np.ndarray
    exact: np.ndarray


def chambers(scene: Scene, width: int, height: int) -> Chambers:
    """Every pixel's exact chamber: :meth:`renderers.predicates.exact.Oracle.decide` at the oracle's pixel centres, for a
    whole frame.

    The decision reads signs only: of each Delta, of t_k - t_owner between the spheres hit, and of
    (Delta_s, b2, a2 + b2) per light and blocker at the exact hit point.  Each is first evaluated in float64
    interval arithmetic on the exact inputs (the scene's floats and the oracle's pixel centres), through the
    one formula of :mod:`renderers.formulas.algebra`, for every pixel at once.  A pixel is decided there when every sign
    it reads is certain, or, for a shadow, when the predicate comes out the same however its uncertain signs
    fall (it is monotone in each of them); such a pixel has no tie, since no sign it depends on is 0.  Every
    other pixel (a sign within rounding of 0, every exact tie among them) is decided by the exact oracle.
    """
    oracle = Oracle(scene)
    k = normalizing_exponent(scene)
    xs, ys = pixel_centres(scene.normalized(), width, height)  # the renderers' floats; the oracle's are 2^k times
    centres = [v.ravel() for v in np.meshgrid(xs, ys)]
    scaled = [np.ldexp(v, k) for v in centres]
    x, y = (enclose(g, (np.ldexp(g, -k) == v) & np.isfinite(g)) for g, v in zip(scaled, centres, strict=True))
    codes, unsure = _interval_codes(scene, x, y)
    ties = np.zeros(codes.shape, dtype=bool)
    for p in np.flatnonzero(unsure):
        j, i = divmod(int(p), width)
        dec = oracle.decide(*oracle.pixel_centre(i, j, width, height))
        codes[p], ties[p] = dec.code, dec.tie
    left = int(unsure.sum())
    count_decided({INTERVAL_STAGE: codes.size - left, EXACT_STAGE: left})
    shape = (height, width)
    return Chambers(codes.reshape(shape), ties.reshape(shape), unsure.reshape(shape))


def camera_intervals(scene: Scene, x: Interval, y: Interval):
    """The camera rays through the image-plane points (x, y) in intervals: the eye distance e, each sphere's
    (centre, radius), its camera quadratic and its Delta (:func:`renderers.formulas.algebra.camera_quadratic`), all as
    :class:`theorems.intervals.Interval`; the scene's floats are exact inputs."""
    e = Interval.point(scene.e)
    spheres = [(tuple(Interval.point(v) for v in s.center), Interval.point(s.radius)) for s in scene.spheres]
    quads = [algebra.camera_quadratic(e, x, y, c, r) for c, r in spheres]
    return e, spheres, quads, [algebra.discriminant(q) for q in quads]


def _interval_codes(scene: Scene, x: Interval, y: Interval) -> tuple[np.ndarray, np.ndarray]:
    """(codes, unsure) per pixel: the chamber code where every sign it reads is certain in intervals, and where
    it is not (those codes are to be decided exactly)."""
    e, spheres, quads, deltas = camera_intervals(scene, x, y)
    n = len(spheres)
    signs = [d.sign() for d in deltas]
    unsure = np.any([s == 0 for s in signs], axis=0)  # a silhouette within rounding: hit or miss, or a tie
    owner = np.full(x.lo.shape, -1)
    owner_b, owner_delta = quads[0].b, deltas[0]
    for kk in range(n):
        hit = signs[kk] > 0
        # sign(t_k - t_owner) = sign((b_owner - b_k) + sqrt(Delta_owner) - sqrt(Delta_k)); the first listed keeps a tie
        later = (owner_b - quads[kk].b + owner_delta.sqrt() - deltas[kk].sqrt()).sign()
        unsure |= hit & (owner >= 0) & (later == 0)
        take = hit & ((owner < 0) | (later < 0))
        owner = np.where(take, kk, owner)
        owner_b, owner_delta = where(take, quads[kk].b, owner_b), where(take, deltas[kk], owner_delta)
    t = algebra.near_root(algebra.Quadratic(quads[0].a, owner_b, None), owner_delta.sqrt())
    p = algebra.hit_point(e, x, y, t)
    codes = np.where(owner >= 0, owner + 1, 0).astype(np.int64)
    for l, light in enumerate(scene.lights):
        if not light.enabled:
            continue
        lit = owner >= 0
        if scene.effects.shadows:
            pos = tuple(Interval.point(v) for v in light.position)
            for j, (c, r) in enumerate(spheres):
                q = algebra.segment_quadratic(p, pos, c, r)
                s_delta, s_b2, s_ab = algebra.discriminant(q).sign(), q.b.sign(), (q.a + q.b).sign()
                # the predicate is monotone in each factor: its two extremes over the uncertain signs
                surely = algebra.shadow_signs(np.where(s_delta == 0, -1, s_delta), np.where(s_b2 == 0, 1, s_b2),
                                              np.where(s_ab == 0, -1, s_ab))
                maybe = algebra.shadow_signs(np.where(s_delta == 0, 1, s_delta), np.where(s_b2 == 0, -1, s_b2),
                                             np.where(s_ab == 0, 1, s_ab))
                blocker = (owner >= 0) & (owner != j)
                unsure |= blocker & (surely != maybe)
                lit &= ~(blocker & surely)
        codes |= np.where(lit, light_bit(n, l), 0)
    return codes, unsure
