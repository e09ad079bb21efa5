"""The chapter's expressions, derived once in sympy: the single source of truth.

The symbolic renderer compiles these; the theorems reason about these very
objects.  Nothing here knows a scene's numbers: every quantity is a symbol.

Notation (seed §3)::

    E = (0, 0, e),  D = (x, y, -e),  A_q = D.D = x^2 + y^2 + e^2
    b = (E - C).D,  c = |E - C|^2 - r^2,  Delta = b^2 - A_q c,
    t = (-b - sqrt(Delta)) / A_q,  P = E + t D,  N = (P - C) / r,
    V = -D / sqrt(A_q),  nu = N.V = sqrt(Delta) / (r sqrt(A_q))

and for a receiver point P, a light L and a blocker (C_b, r_b)::

    a2 = (L - P).(L - P),  b2 = (P - C_b).(L - P),  c2 = |P - C_b|^2 - r_b^2,
    Delta_s = b2^2 - a2 c2,   f(s) = a2 s^2 + 2 b2 s + c2.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import sympy as sp

Root = Callable[[sp.Expr], sp.Expr]

#: the pixel coordinates and the camera distance
x, y = sp.symbols("x y", real=True)
e = sp.Symbol("e", positive=True)
#: the Blinn/Phong exponent
shininess = sp.Symbol("n_s", positive=True)


def raw_root(v: sp.Expr) -> sp.Expr:
    """sqrt(v) as written: NaN in float arithmetic where v < 0."""
    return sp.sqrt(v)


def regularized_root(v: sp.Expr) -> sp.Expr:
    """sqrt(max(v, 0)): total, equal to sqrt(v) wherever v >= 0."""
    return sp.sqrt(sp.Max(v, 0))


@dataclass(frozen=True)
class SphereSymbols:
    center: sp.Matrix
    radius: sp.Symbol

    @property
    def params(self) -> tuple[sp.Symbol, ...]:
        return (*self.center, self.radius)  # type: ignore[return-value]


@dataclass(frozen=True)
class LightSymbols:
    position: sp.Matrix

    @property
    def params(self) -> tuple[sp.Symbol, ...]:
        return tuple(self.position)  # type: ignore[return-value]


@cache
def sphere(k: int) -> SphereSymbols:
    cx, cy, cz = sp.symbols(f"c_{k}x c_{k}y c_{k}z", real=True)
    return SphereSymbols(sp.Matrix([cx, cy, cz]), sp.Symbol(f"r_{k}", positive=True))


@cache
def light(l: int) -> LightSymbols:
    return LightSymbols(sp.Matrix(sp.symbols(f"l_{l}x l_{l}y l_{l}z", real=True)))


def eye() -> sp.Matrix:
    return sp.Matrix([0, 0, e])


def ray_direction() -> sp.Matrix:
    return sp.Matrix([x, y, -e])


def a_q() -> sp.Expr:
    d = ray_direction()
    return d.dot(d)


@dataclass(frozen=True)
class CameraHit:
    """The camera ray against one sphere: coefficients, discriminant, near root."""

    b: sp.Expr
    c: sp.Expr
    delta: sp.Expr
    t: sp.Expr
    point: sp.Matrix
    normal: sp.Matrix
    nu: sp.Expr


def camera_hit(s: SphereSymbols, root: Root = raw_root) -> CameraHit:
    ec = eye() - s.center
    d = ray_direction()
    b = ec.dot(d)
    c = ec.dot(ec) - s.radius**2
    delta = b**2 - a_q() * c
    sq = root(delta)
    t = (-b - sq) / a_q()
    point = eye() + t * d
    normal = (point - s.center) / s.radius
    nu = sq / (s.radius * sp.sqrt(a_q()))
    return CameraHit(b, c, delta, t, point, normal, nu)


@cache
def stage_symbols(k: int) -> tuple[sp.Symbol, sp.Symbol]:
    """The symbols standing for sphere k's near root t and root sqrt(Delta) in staged code."""
    return sp.Symbol(f"t_{k}", real=True), sp.Symbol(f"q_{k}", real=True)


def staged_hit(s: SphereSymbols, t: sp.Symbol, q: sp.Symbol) -> CameraHit:
    """The camera hit with its near root ``t`` and ``q = sqrt(Delta)`` as given symbols.

    The compiled code computes t and sqrt(Delta) once, in the hit stage, and
    passes them on: the point, the normal and the shading terms below are the
    same expressions as :func:`camera_hit`'s with those two values substituted.
    """
    full = camera_hit(s)
    point = eye() + t * ray_direction()
    normal = (point - s.center) / s.radius
    return CameraHit(full.b, full.c, full.delta, t, point, normal, q / (s.radius * sp.sqrt(a_q())))


def view_vector() -> sp.Matrix:
    """V = (E - P)/|E - P| = -D/|D| for every point on the ray."""
    return -ray_direction() / sp.sqrt(a_q())


@dataclass(frozen=True)
class ShadowQuadratic:
    a2: sp.Expr
    b2: sp.Expr
    c2: sp.Expr

    @property
    def delta_s(self) -> sp.Expr:
        return self.b2**2 - self.a2 * self.c2

    def f(self, s: sp.Expr) -> sp.Expr:
        return self.a2 * s**2 + 2 * self.b2 * s + self.c2


def shadow_quadratic(p: sp.Matrix, l: sp.Matrix, c: sp.Matrix, r: sp.Expr) -> ShadowQuadratic:
    """The segment P + s (L - P) against the blocker (c, r)."""
    w = l - p
    f = p - c
    return ShadowQuadratic(w.dot(w), f.dot(w), f.dot(f) - r**2)


def shadow_predicate(q: ShadowQuadratic) -> sp.Boolean:
    """Theorem 3.1's right-hand side: three signs, no square root."""
    return sp.And(sp.Ge(q.delta_s, 0), sp.Lt(q.b2, 0), sp.Gt(q.a2 + q.b2, 0))


def shadow_predicate_stable(p: sp.Matrix, l: sp.Matrix, c: sp.Matrix, r: sp.Expr) -> sp.Boolean:
    """The same three signs from Lagrange's forms (Theorem 3.1's last proof step):
    Delta_s = r^2 a2 - |(P - C) x (L - P)|^2 and a2 + b2 = (L - C).(L - P)."""
    d = l - p
    f = p - c
    cr = f.cross(d)
    return sp.And(sp.Ge(r**2 * d.dot(d) - cr.dot(cr), 0), sp.Lt(f.dot(d), 0), sp.Gt((l - c).dot(d), 0))


@dataclass(frozen=True)
class LightTerms:
    """The ungated per-light terms: mu = N.w and the specular cosine."""

    mu: sp.Expr
    spec_cos: sp.Expr

    @property
    def diffuse(self) -> sp.Expr:
        return sp.Max(0, self.mu)

    @property
    def spec(self) -> sp.Expr:
        return sp.Max(0, self.spec_cos) ** shininess


def light_terms(hit: CameraHit, l: sp.Matrix, model: str) -> LightTerms:
    w = l - hit.point
    wn = sp.sqrt(w.dot(w))
    w_hat = w / wn
    n = hit.normal
    mu = n.dot(w_hat)
    v = view_vector()
    if model == "phong":
        # R = 2 mu N - w, R.V = 2 mu nu - w.V, with nu in its closed form
        spec_cos = 2 * mu * hit.nu - w_hat.dot(v)
    else:
        h = w_hat + v
        spec_cos = n.dot(h) / sp.sqrt(h.dot(h))
    return LightTerms(mu, spec_cos)
