"""Each formula of the chapter, written once, for any arithmetic.

The functions use only ``+``, ``-``, ``*`` (and, in :func:`near_root`, the
square root and division the caller passes), so the same code runs over float,
numpy arrays (components first), :class:`fractions.Fraction`, mpmath's ``mpf``,
the exact oracle's surds (:class:`renderers.predicates.exact.Surd`), sympy expressions,
and inside numba kernels (:mod:`renderers.machine.jit` compiles them).  The seed's
notation (§3)::

    segment P + s (L - P) against a sphere (C, r):
        f(s) = a2 s^2 + 2 b2 s + c2,
        a2 = (L - P).(L - P),  b2 = (P - C).(L - P),  c2 = |P - C|^2 - r^2,
        Delta_s = b2^2 - a2 c2

    camera ray E + t D, E = (0, 0, e), D = (x, y, -e), against (C, r):
        A_q t^2 + 2 b t + c,  A_q = D.D,  b = (E - C).D,  c = |E - C|^2 - r^2

The camera ray *is* the segment from E to the pixel's point (x, y, 0) on the
image plane, so :func:`camera_quadratic` is :func:`segment_quadratic` of that
segment: one quadratic, not two.  The power of a point O with respect to a
sphere, |O - C|^2 - r^2 (Theorem 3.3c's quantity), is the quadratic's ``c``.

Vectors are 3-sequences indexed 0, 1, 2 (tuples, sympy matrices, or numpy
arrays whose first axis is the component).  The independent numeric baseline
(:mod:`renderers.numeric.baseline`) deliberately does not use this module.
"""

from __future__ import annotations

from typing import Any, NamedTuple

Vector = Any  # a 3-sequence over some arithmetic

#: the functions numba kernels may call (registered by renderers.machine.jit)
JITABLE = ("dot", "sub", "cross", "discriminant", "value", "power", "ray_quadratic", "segment_quadratic", "eye",
           "image_point",
           "camera_quadratic", "near_root", "hit_point", "stable_terms", "shadow_signs", "whole_exponent",
           "specular_power",
           "mirror_direction", "ray_meets_ahead")


def dot(u: Vector, v: Vector) -> Any:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def sub(u: Vector, v: Vector) -> tuple[Any, Any, Any]:
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def cross(u: Vector, v: Vector) -> tuple[Any, Any, Any]:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


class Quadratic(NamedTuple):
    """a s^2 + 2 b s + c: the seed's (a2, b2, c2) for a segment, (A_q, b, c) for a camera ray."""

    a: Any
    b: Any
    c: Any


def discriminant(q: Quadratic) -> Any:
    """b^2 - a c: Delta_s for a segment, Delta for a camera ray."""
    return q.b * q.b - q.a * q.c


def value(q: Quadratic, s: Any) -> Any:
    """f(s) = a s^2 + 2 b s + c."""
    return q.a * s * s + 2 * q.b * s + q.c


def power(o: Vector, c: Vector, r: Any) -> Any:
    """The power |O - C|^2 - r^2 of the point O with respect to the sphere (C, r)."""
    f = sub(o, c)
    return dot(f, f) - r * r


def ray_quadratic(o: Vector, d: Vector, c: Vector, r: Any) -> Quadratic:
    """The ray O + s D against the sphere (C, r): (D.D, (O - C).D, |O - C|^2 - r^2)."""
    f = sub(o, c)
    return Quadratic(dot(d, d), dot(f, d), dot(f, f) - r * r)


def segment_quadratic(p: Vector, l: Vector, c: Vector, r: Any) -> Quadratic:
    """The segment P + s (L - P) against the sphere (C, r): (a2, b2, c2), the ray from P along L - P."""
    return ray_quadratic(p, sub(l, p), c, r)


def mirror_direction(d: Vector, p: Vector, c: Vector, r: Any) -> tuple[Any, Any, Any]:
    """D reflected about the normal of the sphere (C, r) at its point P: D - 2 (D.F) F / r^2, F = P - C.

    F / r is the unit normal because |F| = r on the sphere; written with r^2
    so that no square root or normalization enters (Cell 8(b)).
    """
    f = sub(p, c)
    k = dot(d, f) * (2 / (r * r))
    return (d[0] - k * f[0], d[1] - k * f[1], d[2] - k * f[2])


def ray_meets_ahead(q: Quadratic) -> Any:
    """For a ray starting outside the sphere (c > 0): it meets the sphere at some s > 0 iff Delta >= 0 and b < 0."""
    return (discriminant(q) >= 0) & (q.b < 0)


def half_width(e: Any, r: Any, sqrt: Any) -> Any:
    """h = 1.25 e R / sqrt(e^2 - R^2): the image plane's half-width (seed Cell 1), ``sqrt`` the caller's root."""
    return 1.25 * e * r / sqrt(e * e - r * r)


def eye(e: Any) -> tuple[Any, Any, Any]:
    """The camera E = (0, 0, e)."""
    return (0 * e, 0 * e, e)


def image_point(e: Any, x: Any, y: Any) -> tuple[Any, Any, Any]:
    """The pixel's point (x, y, 0) on the image plane; the camera ray is the segment from E to it."""
    return (x, y, 0 * e)


def camera_quadratic(e: Any, x: Any, y: Any, c: Vector, r: Any) -> Quadratic:
    """The camera ray through pixel (x, y) against the sphere (C, r): (A_q, b, c)."""
    return segment_quadratic(eye(e), image_point(e, x, y), c, r)


def near_root(q: Quadratic, root: Any) -> Any:
    """The near root t = (-b - sqrt(Delta)) / a, given ``root`` = sqrt(Delta) (taken once, by the caller)."""
    return (-q.b - root) / q.a


def hit_point(e: Any, x: Any, y: Any, t: Any) -> tuple[Any, Any, Any]:
    """P = E + t D on the camera ray through pixel (x, y)."""
    d = sub(image_point(e, x, y), eye(e))
    o = eye(e)
    return (o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2])


class StableTerms(NamedTuple):
    """The Shadow Predicate's three quantities in forms free of cancellation between large terms."""

    delta_s: Any   # r^2 a2 - |(P - C) x (L - P)|^2   (Lagrange's identity)
    b2: Any        # (P - C).(L - P)
    ab: Any        # a2 + b2 = (L - C).(L - P)


def stable_terms(p: Vector, l: Vector, c: Vector, r: Any) -> StableTerms:
    """Delta_s, b2 and a2 + b2 by Lagrange's identity (proved in :mod:`theorems.shadow_predicate`)."""
    d = sub(l, p)
    f = sub(p, c)
    g = sub(l, c)
    x = cross(f, d)
    return StableTerms(r * r * dot(d, d) - dot(x, x), dot(f, d), dot(g, d))


def shadow_signs(delta_s: Any, b2: Any, ab: Any) -> Any:
    """Theorem 3.1's right-hand side from the signs of its three quantities: Delta_s >= 0, b2 < 0, a2 + b2 > 0.

    Returns ``(delta_s >= 0) & (b2 < 0) & (ab > 0)``: a bool for scalars, an
    array for arrays (use :func:`renderers.formulas.expressions.shadow_predicate` for sympy).
    """
    return (delta_s >= 0) & (b2 < 0) & (ab > 0)


#: exponents below this that are whole numbers are taken by squaring (see :func:`specular_power`)
SQUARING_LIMIT = 1 << 16


def whole_exponent(n: float) -> bool:
    """Whether :func:`specular_power` takes max(0, cos) ** n by squaring: n a whole number below SQUARING_LIMIT."""
    return n == int(n) and 0 <= n < SQUARING_LIMIT


def specular_power(cos: Any, n: float) -> Any:
    """max(0, cos) ** n, the specular term, the same way in every arithmetic.

    A whole exponent below ``SQUARING_LIMIT`` (the chapter's 32, say) is taken
    by binary exponentiation: the same multiplications in numpy and in numba,
    which vectorize, where a call to ``pow`` would be rounded differently by
    numpy's SIMD loop and by libm.  Its relative error is at most (n - 1) u
    (each squaring doubles the relative error so far), below the propagated
    error n |d cos| of the cosine itself whenever |d cos| >= u, which the
    shading radius (:func:`renderers.effects.rounding.shading_radius`) takes as given.
    Other exponents use ``**``.
    """
    x = (cos > 0) * cos  # max(0, cos) without a branch; NaN stays NaN
    if whole_exponent(n):
        k = int(n)
        result = 1.0
        while k:
            if k & 1:
                result = result * x
            x = x * x
            k >>= 1
        return result
    return x**n
