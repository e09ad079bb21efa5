"""The camera ray's tests in their formulations: hit, near root, and the ordering sign.

A camera ray E + t D, D = (x, y, -e), against a sphere (C, r) is the segment
from E to (x, y, 0) in the shadow module's terms: a2 = A_q, b2 = b, c2 = c and
Delta_s = Delta.  So the hit test is :func:`renderers.predicates.shadow.delta_sign` of
that segment, in the same three formulations:

* ``naive``: Delta = b^2 - A_q c, the seed's form; for a far, tiny sphere it
  cancels between terms of size |f|^2 |D|^2 while Delta ~ A_q r^2;
* ``stable``: Delta = A_q r^2 - |f x D|^2 (Lagrange), f = E - C;
* ``certified``: the stable form with its error bound, exact where undecided.

Near root: ``naive`` t = (-b - sqrt(Delta)) / A_q; ``stable`` and ``certified``
t = c / (-b + sqrt(Delta)) with the stable Delta, free of the cancellation
-b - sqrt(Delta) when the camera is close to the sphere (b < 0 for a sphere in
front).  Its relative error is at most (see :func:`near_root_error_bound`)

    rel(c) + rel(-b + sqrt(Delta)) + 2u,
    rel(c) <= gamma(5) (|f|^2 + r^2) / |c|,
    rel(-b + sqrt(Delta)) <= max(gamma(6) sum|f_i D_i| / |b|, rho(Delta) / (2 Delta)) + u,

with rho(Delta) the certified filter's bound.  The ordering sign
t_A - t_B is certified when |t_A - t_B| exceeds the sum of the two bounds
(times 2 for the second-order terms), and decided exactly in
Q(sqrt(Delta_A), sqrt(Delta_B)) otherwise.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..formulas import algebra
from ..formulas.floats import U, gamma
from . import shadow
from .exact import sign_u_plus_root_minus_root

METHODS = ("naive", "stable", "certified")


def _segment(e, x, y):
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    e = np.broadcast_to(np.asarray(e, dtype=float), x.shape)
    p = np.stack([np.zeros_like(x), np.zeros_like(x), e], axis=-1)
    l = np.stack([x, y, np.zeros_like(x)], axis=-1)
    return p, l


def hit_sign(e, x, y, c, r, *, method: str = "certified", stats: dict | None = None) -> np.ndarray:
    """sign(Delta) of the camera ray through pixel (x, y): 1 hit, 0 grazing, -1 miss."""
    p, l = _segment(e, x, y)
    return shadow.delta_sign(p, l, np.asarray(c, dtype=float), np.asarray(r, dtype=float), method=method,
                             stats=stats)


def _coefficients(e, x, y, c, r):
    p, l = _segment(e, x, y)
    c = np.broadcast_to(np.asarray(c, dtype=float), p.shape)
    r = np.broadcast_to(np.asarray(r, dtype=float), p.shape[:-1])
    q = shadow.coefficients(p, l, c, r)
    f = p - c
    d = l - p
    return p, l, c, r, d, f, q.a, q.b, q.c


def near_root(e, x, y, c, r, *, method: str = "stable") -> np.ndarray:
    """The near root t of the camera ray (NaN on a miss)."""
    p, l, c, r, d, f, aq, b, cc = _coefficients(e, x, y, c, r)
    with np.errstate(invalid="ignore", divide="ignore"):
        if method == "naive":
            q = algebra.Quadratic(aq, b, cc)
            return algebra.near_root(q, np.sqrt(algebra.discriminant(q)))
        vals, _errs = shadow.stable_terms(p, l, c, r)
        delta = vals[..., 0]
        return cc / (-b + np.sqrt(delta))


def near_root_error_bound(e, x, y, c, r) -> np.ndarray:
    """The relative error bound of the stable near root (module docstring)."""
    p, l, c, r, d, f, aq, b, cc = _coefficients(e, x, y, c, r)
    vals, errs = shadow.stable_terms(p, l, c, r)
    delta, e_delta = vals[..., 0], errs[..., 0]
    rel_c = gamma(5) * ((f * f).sum(-1) + r * r) / np.abs(cc)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_b = gamma(6) * np.abs(f * d).sum(-1) / np.abs(b)
        rel_sq = e_delta / (2.0 * delta)
    return rel_c + np.maximum(rel_b, rel_sq) + 3.0 * U


def order_sign(e, x, y, c1, r1, c2, r2, *, method: str = "certified", stats: dict | None = None) -> np.ndarray:
    """sign(t_1 - t_2) for pixels both spheres cover: -1 means sphere 1 is nearer."""
    if method == "naive":
        return np.sign(near_root(e, x, y, c1, r1, method="naive") - near_root(e, x, y, c2, r2, method="naive"))
    t1 = near_root(e, x, y, c1, r1)
    t2 = near_root(e, x, y, c2, r2)
    out = np.sign(t1 - t2).astype(np.int8)
    if method == "stable":
        return out
    bound = 2.0 * (near_root_error_bound(e, x, y, c1, r1) * np.abs(t1) + near_root_error_bound(e, x, y, c2, r2) * np.abs(t2))
    undecided = ~(np.abs(t1 - t2) > bound)
    idx = np.argwhere(undecided)
    xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    eb = np.broadcast_to(np.asarray(e, dtype=float), xb.shape)
    for k in map(tuple, idx):
        out[k] = exact_order_sign(float(eb[k]), float(xb[k]), float(yb[k]), c1, r1, c2, r2)
    if stats is not None:
        stats["evaluated"] = stats.get("evaluated", 0) + int(out.size)
        stats["exact_fallbacks"] = stats.get("exact_fallbacks", 0) + len(idx)
    return out


def exact_order_sign(e: float, x: float, y: float, c1, r1, c2, r2) -> int:
    """sign(t_1 - t_2) exactly: sign((b_2 - b_1) + sqrt(Delta_2) - sqrt(Delta_1))."""
    E, X, Y = Fraction(e), Fraction(x), Fraction(y)
    (q1, d1), (q2, d2) = ((q, algebra.discriminant(q)) for q in (
        algebra.camera_quadratic(E, X, Y, tuple(Fraction(float(v)) for v in c), Fraction(float(r)))
        for c, r in ((c1, r1), (c2, r2))))
    return sign_u_plus_root_minus_root(q2.b - q1.b, d2, d1)
