"""The conservative geometry every cull rests on: cones, powers, silhouette boxes, margins.

Used by the scene-wide analysis (:mod:`renderers.effects.analysis`) and the per-tile
lists (:mod:`renderers.symbolic.tiles`); each bound is derived where it is defined.

Margins, each applied once:

* the renderers test shadows at the *float* hit point, which lies within
  rho(P) <= sqrt(3 gamma(16)) |E - C| ~ 7e-8 |E - C| of the receiver's skin
  (the rounding of sqrt(Delta) near a silhouette, :mod:`renderers.effects.rounding`;
  checked against exact arithmetic in tests/property/test_rounding.py), so a
  receiver is widened to radius r + ``POINT_SLACK`` |E - C|, ``POINT_SLACK`` = 1e-6;
* half-angles are asin(r / d), accurate to 1e-12 rad while r / d <= ``WIDE_CONE``
  = 1 - 1e-6; a cone closer to a half-space is never culled; cones must be
  apart by ``ANGLE_MARGIN`` = 1e-9 rad.  Two cones of half-angles a, b about
  unit axes u, w can share a direction only if u . w >= cos(a + b); the tests
  keep a pair when u . w >= cos(a + b + ANGLE_MARGIN) - ``DOT_SLACK``, where
  ``DOT_SLACK`` = 1e-15 exceeds the rounding of the computed unit vectors and
  their dot product (a few u), so rounding can only keep more;
* a computed angle is widened by ``ANGLE_SLACK`` = 1e-12 rad (its rounding is 16 u) and a computed angle or
  length by ``RELATIVE_SLACK`` = 1e-9 of itself (its rounding is gamma(20) at most);
* powers are float sums of three squares minus a square, each within
  gamma(5) of |O - C|^2 + r^2: one power must exceed the other by
  ``POWER_MARGIN`` = 1e-9 times the sum of both scales;
* two spheres are apart when |C_i - C_j|^2 > (r_i' + r_j)^2, computed as
  d2 - reach with d2 = |C_i|^2 + |C_j|^2 - 2 C_i . C_j and reach = (r_i' + r_j)^2:
  the three sums of three products carry gamma(3) each of their terms (the dot
  product's terms bounded by (|C_i|^2 + |C_j|^2) / 2), two more additions make
  gamma(5) of |C_i|^2 + |C_j|^2, the square gamma(2) of reach and the final
  subtraction one u, so |error| <= gamma(6) (|C_i|^2 + |C_j|^2 + reach), with the
  scale itself computed within gamma(3) (tested against exact rationals in
  ``tests/property/effects/test_bounds.py``); ``DISTANCE_MARGIN`` = 1e-12 is a
  thousand times gamma(6), and a larger margin only calls fewer pairs apart.
"""

from __future__ import annotations

import numpy as np

from ..formulas import algebra
from ..scene.model import Scene
from .rounding import delta_radius_over_image

ANGLE_MARGIN = 1e-9
POWER_MARGIN = 1e-9
DISTANCE_MARGIN = 1e-12
POINT_SLACK = 1e-6
#: the rounding of a dot product of two computed unit vectors is a few u, well inside this
DOT_SLACK = 1e-15
#: a cone of half-angle asin(r / d) with r / d above this is treated as a half-space (never culled)
WIDE_CONE = 1.0 - 1e-6
#: the absolute widening of an angle computed by :func:`angle_between` from two computed unit directions: it is
#: within 16 u (1.8e-15 rad) of the angle between the exact directions (each direction carries 3 u, the cross and
#: dot products gamma(3), atan2 one rounding); tests/property/effects/test_bounds.py checks it in 50-digit mpmath
ANGLE_SLACK = 1e-12
#: the relative widening of a computed angle or length that has passed at most 20 roundings (gamma(20) < 2.3e-15 of
#: it): a tile's ray-bundle half-angle and bounding-ball radius (:mod:`renderers.symbolic.tiles`), the image
#: square of the in-view test (:mod:`renderers.effects.analysis`); tests/property/effects/test_effects.py checks
#: that the balls hold the exact hit points
RELATIVE_SLACK = 1e-9


def cones(origin: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit axes (n, 3) and half-angles (n,) of the cones of directions from ``origin`` to each ball.

    A ball whose half-angle would exceed asin(WIDE_CONE) (the origin nearly on
    or inside it) gets the half-angle pi: it overlaps every cone.
    """
    v = centers - origin
    d = np.sqrt(np.sum(v * v, axis=-1))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = radii / d
        half = np.where(ratio <= WIDE_CONE, np.arcsin(np.minimum(ratio, 1.0)), np.pi)
        axis = v / d[:, None]
    return np.nan_to_num(axis), half


def angle_between(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The angle between unit vectors, accurate near 0 and pi (atan2 of |u x w| and u . w)."""
    cr = np.cross(u, w)
    return np.arctan2(np.sqrt(np.sum(cr * cr, axis=-1)), np.sum(u * w, axis=-1))


def powers(origin: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Powers |O - C|^2 - r^2 and their scales |O - C|^2 + r^2 (the power's rounding is gamma(5) of it)."""
    f = np.asarray(origin) - centers
    ff = np.sum(f * f, axis=-1)
    return ff - radii * radii, ff + radii * radii


def spheres(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    c = np.array([s.center for s in scene.spheres], dtype=np.float64).reshape(-1, 3)
    r = np.array([s.radius for s in scene.spheres], dtype=np.float64)
    return c, r


def silhouette_boxes(scene: Scene) -> np.ndarray:
    """(n, 4) boxes [x_0, x_1, y_0, y_1] of each widened silhouette ellipse (renderers.symbolic.tiles derives them).

    Written so that no intermediate is of degree above 4 in the lengths (the
    half-width as (e r / w)^2 m + (rho / c)(m / w), m = f_x^2 + f_z^2 - r^2), so nothing
    under- or overflows at any scale the scene checks accept.
    """
    c, r = spheres(scene)
    e = float(scene.e)
    fx, fy, fz = -c[:, 0], -c[:, 1], e - c[:, 2]
    cc = fx * fx + fy * fy + fz * fz - r * r
    w = fz * fz - r * r
    rho = 2.0 * delta_radius_over_image(scene)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc, yc = -fx * (fz / w) * e, -fy * (fz / w) * e
        er_w = e * r / w
        mx, my = fx * fx + fz * fz - r * r, fy * fy + fz * fz - r * r
        hx = np.sqrt(er_w * er_w * mx + (rho / cc) * (mx / w))
        hy = np.sqrt(er_w * er_w * my + (rho / cc) * (my / w))
    # the closed forms' own rounding (a few ulps) is far inside a relative 1e-9
    sx = 1e-9 * (np.abs(xc) + hx) + np.finfo(float).tiny
    sy = 1e-9 * (np.abs(yc) + hy) + np.finfo(float).tiny
    box = np.stack([xc - hx - sx, xc + hx + sx, yc - hy - sy, yc + hy + sy], axis=-1)
    bad = ~np.all(np.isfinite(box), axis=-1) | (w <= 0) | (cc <= 0)
    box[bad] = (-np.inf, np.inf, -np.inf, np.inf)  # outside the theorem's hypotheses: no cull
    return box


def delta(e: float, x: np.ndarray, y: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    q = algebra.camera_quadratic(e, x, y, (c[:, 0], c[:, 1], c[:, 2]), r)
    return algebra.discriminant(q)


def max_over_rectangles(e, c, r, x0, x1, y0, y1) -> np.ndarray:
    """max of the concave Delta over each rectangle [x0, x1] x [y0, y1] (rows of c, r)."""
    fx, fy, fz = -c[:, 0], -c[:, 1], e - c[:, 2]
    cc = fx * fx + fy * fy + fz * fz - r * r
    qxx, qyy, qxy = fx * fx - cc, fy * fy - cc, fx * fy
    lx, ly = -fx * fz * e, -fy * fz * e
    with np.errstate(divide="ignore", invalid="ignore"):
        w = fz * fz - r * r
        xc, yc = -fx * (fz / w) * e, -fy * (fz / w) * e
        inside = (xc >= x0) & (xc <= x1) & (yc >= y0) & (yc <= y1)
        best = np.where(inside, delta(e, np.clip(xc, x0, x1), np.clip(yc, y0, y1), c, r), -np.inf)
        for xe in (x0, x1):  # edges x = const: the maximizer in y, clamped
            ys = np.clip(-(qxy * xe + ly) / qyy, y0, y1)
            best = np.maximum(best, delta(e, xe, ys, c, r))
        for ye in (y0, y1):
            xs = np.clip(-(qxy * ye + lx) / qxx, x0, x1)
            best = np.maximum(best, delta(e, xs, ye, c, r))
    return np.where(np.isnan(best), np.inf, best)  # undecidable: keep


def separation(ci: np.ndarray, cj: np.ndarray, wi: np.ndarray, rj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|C_i - C_j|^2 - (w_i + r_j)^2 for every row i against every row j, and the scale its rounding is bounded by.

    As the module docstring derives: d2 = |C_i|^2 + |C_j|^2 - 2 C_i . C_j (one matrix product for all pairs),
    reach = (w_i + r_j)^2; the value is off by at most gamma(6) times the scale |C_i|^2 + |C_j|^2 + reach, so
    ``value > DISTANCE_MARGIN * scale`` proves the two spheres apart.
    """
    cci, ccj = np.sum(ci * ci, axis=-1), np.sum(cj * cj, axis=-1)
    reach = (wi[:, None] + rj[None, :]) ** 2
    d2 = cci[:, None] + ccj[None, :] - 2.0 * (ci @ cj.T)
    return d2 - reach, cci[:, None] + ccj[None, :] + reach
