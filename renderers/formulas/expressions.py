"""The chapter's expressions, derived once in sympy: the single source of truth.

Every quantity is a symbol, the scene's numbers included, so one generic
expression serves every sphere, light and blocker of every scene:

* :func:`camera_hit` of the generic sphere (c_x, c_y, c_z, r) seen from (0, 0, e)
  through pixel (x, y): A_q, b, c, Delta, the near root t, the point and normal;
* :func:`light_terms` of the generic light (l_x, l_y, l_z) at that point:
  mu = N.w and the Blinn or Phong specular term;
* :func:`shadow_predicate` of the generic blocker (b_x, b_y, b_z, b_r) for the
  segment from a point (p_x, p_y, p_z) to the light: Theorem 3.1's three signs.

The formulas themselves are :mod:`renderers.formulas.algebra`'s, applied to symbols.
:mod:`renderers.formulas.codegen` prints these expressions once into
``renderers/formulas/generated.py``; both backends of the symbolic renderer run that
code, and the theorems and derivatives reason about these very objects.

Notation (seed §3)::

    E = (0, 0, e),  D = (x, y, -e),  A_q = D.D = x^2 + y^2 + e^2
    b = (E - C).D,  c = |E - C|^2 - r^2,  Delta = b^2 - A_q c,
    t = (-b - sqrt(Delta)) / A_q,  P = E + t D,  N = (P - C) / r,
    V = -D / sqrt(A_q),  nu = N.V = sqrt(Delta) / (r sqrt(A_q))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import sympy as sp

from . import algebra

Root = Callable[[sp.Expr], sp.Expr]

#: the pixel coordinates and the camera distance
x, y = sp.symbols("x y", real=True)
e = sp.Symbol("e", positive=True)
#: the staged near root t and q = sqrt(Delta), computed once per pixel and passed on
t_staged, q_staged = sp.Symbol("t", real=True), sp.Symbol("q", real=True)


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
        return (*self.center, self.radius)


@dataclass(frozen=True)
class LightSymbols:
    position: sp.Matrix

    @property
    def params(self) -> tuple[sp.Symbol, ...]:
        return tuple(self.position)


def _sphere(prefix: str, radius: str) -> SphereSymbols:
    cx, cy, cz = sp.symbols(f"{prefix}x {prefix}y {prefix}z", real=True)
    return SphereSymbols(sp.Matrix([cx, cy, cz]), sp.Symbol(radius, positive=True))


#: the generic receiver sphere, light, blocker and receiver point
SPHERE = _sphere("c_", "r")
LIGHT = LightSymbols(sp.Matrix(sp.symbols("l_x l_y l_z", real=True)))
BLOCKER = _sphere("b_", "b_r")
POINT = sp.Matrix(sp.symbols("p_x p_y p_z", real=True))


@cache
def sphere(k: int) -> SphereSymbols:
    """Sphere k's own symbols, for derivations about several spheres at once."""
    return _sphere(f"c_{k}", f"r_{k}")


@cache
def light(l: int) -> LightSymbols:
    """Light l's own symbols."""
    return LightSymbols(sp.Matrix(sp.symbols(f"l_{l}x l_{l}y l_{l}z", real=True)))


def ray_direction() -> sp.Matrix:
    return sp.Matrix(algebra.sub(algebra.image_point(e, x, y), algebra.eye(e)))


def a_q() -> sp.Expr:
    return algebra.camera_quadratic(e, x, y, SPHERE.center, SPHERE.radius).a


@dataclass(frozen=True)
class CameraHit:
    """The camera ray against one sphere: coefficients, discriminant, near root, point, normal."""

    b: sp.Expr
    c: sp.Expr
    delta: sp.Expr
    t: sp.Expr
    q: sp.Expr
    point: sp.Matrix
    normal: sp.Matrix
    nu: sp.Expr


def camera_hit(s: SphereSymbols = SPHERE, root: Root = raw_root) -> CameraHit:
    quad = algebra.camera_quadratic(e, x, y, s.center, s.radius)
    delta = algebra.discriminant(quad)
    q = root(delta)
    t = algebra.near_root(quad, q)
    return _hit(s, quad, delta, t, q)


def staged_hit(s: SphereSymbols = SPHERE) -> CameraHit:
    """The camera hit with its near root and sqrt(Delta) as the symbols ``t`` and ``q``.

    Compiled code takes the root once, in the hit stage, and passes t and q on:
    the point, the normal and the light terms are :func:`camera_hit`'s
    expressions with those two values substituted.
    """
    quad = algebra.camera_quadratic(e, x, y, s.center, s.radius)
    return _hit(s, quad, algebra.discriminant(quad), t_staged, q_staged)


def _hit(s: SphereSymbols, quad: algebra.Quadratic, delta, t, q) -> CameraHit:
    point = sp.Matrix(algebra.hit_point(e, x, y, t))
    normal = (point - s.center) / s.radius
    nu = q / (s.radius * sp.sqrt(quad.a))
    return CameraHit(quad.b, quad.c, delta, t, q, point, normal, nu)


def view_vector() -> sp.Matrix:
    """V = (E - P)/|E - P| = -D/|D| for every point on the ray."""
    return -ray_direction() / sp.sqrt(a_q())


def shadow_quadratic(p, l, c, r) -> algebra.Quadratic:
    """The segment P + s (L - P) against the blocker (c, r), as sympy expressions."""
    return algebra.segment_quadratic(p, l, c, r)


def shadow_predicate(q: algebra.Quadratic) -> sp.Boolean:
    """Theorem 3.1's right-hand side: three signs, no square root."""
    return sp.And(sp.Ge(algebra.discriminant(q), 0), sp.Lt(q.b, 0), sp.Gt(q.a + q.b, 0))


def shadow_predicate_stable(p, l, c, r) -> sp.Boolean:
    """The same three signs from Lagrange's forms (:func:`renderers.formulas.algebra.stable_terms`)."""
    st = algebra.stable_terms(p, l, c, r)
    return sp.And(sp.Ge(st.delta_s, 0), sp.Lt(st.b2, 0), sp.Gt(st.ab, 0))


@dataclass(frozen=True)
class LightTerms:
    """The ungated per-light terms: mu = N.w and the specular cosine."""

    mu: sp.Expr
    spec_cos: sp.Expr


MODELS = ("blinn", "phong")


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
    elif model == "blinn":
        h = w_hat + v
        spec_cos = n.dot(h) / sp.sqrt(h.dot(h))
    else:
        raise ValueError(f"unknown shading model {model!r}")
    return LightTerms(mu, spec_cos)


# ---------------------------------------------------------------------------------------
# What the renderers run: the generic functions printed by renderers.formulas.codegen
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Generated:
    """One function of ``renderers/formulas/generated.py``: its name, arguments and outputs."""

    name: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[sp.Expr, ...]
    doc: str


def light_terms_function(model: str) -> Generated:
    """``light_terms_<model>``: (mu, specular cosine) of the generic light at the staged hit point."""
    lt = light_terms(staged_hit(SPHERE), LIGHT.position, model)
    return Generated(f"light_terms_{model}", (x, y, e, t_staged, q_staged, *SPHERE.params, *LIGHT.params),
                     (lt.mu, lt.spec_cos),
                     f"(mu, specular cosine) of a light at the staged hit point ({model}); the specular term "
                     "is renderers.formulas.algebra.specular_power of the cosine")


@cache
def frame_functions() -> tuple[Generated, ...]:
    """The generic functions both backends of the symbolic renderer evaluate per pixel: the camera hit, the hit
    point, the light terms and the shadow signs (built once: sympy's expressions are immutable)."""
    pix = (x, y, e)
    out = []
    for name, root in (("camera_hit", raw_root), ("camera_hit_regularized", regularized_root)):
        hit = camera_hit(SPHERE, root)
        out.append(Generated(name, (*pix, *SPHERE.params), (hit.delta, hit.t, hit.q),
                             f"(Delta, t, sqrt(Delta)) of the camera ray against a sphere ({root.__name__})"))
    staged = staged_hit(SPHERE)
    out.append(Generated("hit_point", (*pix, t_staged), tuple(staged.point), "P = E + t D"))
    mu = light_terms(staged, LIGHT.position, MODELS[0]).mu
    out.append(Generated("light_mu", (*pix, t_staged, *SPHERE.params, *LIGHT.params), (mu,),
                         "mu = N.w of a light at the staged hit point (no specular term)"))
    out += [light_terms_function(model) for model in MODELS]
    seg = (*POINT, *LIGHT.params, *BLOCKER.params)
    out.append(Generated("shadowed_naive", seg,
                         (shadow_predicate(shadow_quadratic(POINT, LIGHT.position, BLOCKER.center, BLOCKER.radius)),),
                         "Theorem 3.1's three signs as the seed prints them"))
    out.append(Generated("shadowed_stable", seg,
                         (shadow_predicate_stable(POINT, LIGHT.position, BLOCKER.center, BLOCKER.radius),),
                         "Theorem 3.1's three signs from Lagrange's forms"))
    return tuple(out)


def generated() -> tuple[Generated, ...]:
    """Every function of ``renderers/formulas/generated.py``: the frame's, then Cell 6's derivatives of them."""
    return frame_functions() + gradients()


# ---------------------------------------------------------------------------------------
# Cell 6: the same expressions, differentiated (renderers.derivatives.image runs them)
# ---------------------------------------------------------------------------------------

#: the arguments of the gradient functions, in the order of their derivative outputs
LIGHT_GRADIENT_ARGS = (x, y, e, *SPHERE.params, *LIGHT.params)
SILHOUETTE_GRADIENT_ARGS = (x, y, e, *SPHERE.params)
SHADOW_GRADIENT_ARGS = (x, y, e, *SPHERE.params, *LIGHT.params, *BLOCKER.params)


@cache
def gradients() -> tuple[Generated, ...]:
    """The chamber expressions' derivatives, differentiated by sympy with the near root written out.

    * ``light_gradient_<model>``: mu and the specular cosine of a light at the
      receiver's hit point, then d mu / d a and d cos / d a for every a of
      LIGHT_GRADIENT_ARGS (t depends on x, y, e and the receiver);
    * ``silhouette_gradient``: Delta and its derivatives (Theorem 3.4's conic);
    * ``shadow_gradient``: the Shadow Predicate's three quantities (Delta_s, b2,
      a2 + b2) at the receiver's hit point, then each one's derivatives.
    """
    hit = camera_hit(SPHERE, raw_root)
    out = []
    for model in MODELS:
        lt = light_terms(hit, LIGHT.position, model)
        outs = (lt.mu, lt.spec_cos, *(sp.diff(lt.mu, a) for a in LIGHT_GRADIENT_ARGS),
                *(sp.diff(lt.spec_cos, a) for a in LIGHT_GRADIENT_ARGS))
        out.append(Generated(f"light_gradient_{model}", LIGHT_GRADIENT_ARGS, outs,
                             f"mu, the specular cosine ({model}) and their derivatives by x, y, e, the receiver and "
                             "the light (the near root written out)"))
    out.append(Generated("silhouette_gradient", SILHOUETTE_GRADIENT_ARGS,
                         (hit.delta, *(sp.diff(hit.delta, a) for a in SILHOUETTE_GRADIENT_ARGS)),
                         "Delta and its derivatives by x, y, e and the sphere"))
    q = shadow_quadratic(hit.point, LIGHT.position, BLOCKER.center, BLOCKER.radius)
    terms = (algebra.discriminant(q), q.b, q.a + q.b)
    out.append(Generated("shadow_gradient", SHADOW_GRADIENT_ARGS,
                         (*terms, *(sp.diff(tm, a) for tm in terms for a in SHADOW_GRADIENT_ARGS)),
                         "Delta_s, b2 and a2 + b2 at the receiver's hit point, then the derivatives of each by x, y, "
                         "e, the receiver, the light and the blocker"))
    return tuple(out)
