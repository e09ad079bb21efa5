"""The exact oracle renderer: every chamber decided with certainty.

For a pixel, the inputs are the float pixel centre and the float scene
values, taken as exact rational numbers.  Every sign the chamber depends on
is then decided exactly, in the field Q(sqrt(Delta)):

* Delta_k = b_k^2 - A_q c_k is a polynomial in the inputs: a rational;
* the ordering sign t_i - t_j = ((b_j - b_i) + sqrt(Delta_j) - sqrt(Delta_i)) / A_q
  is decided by squaring twice (:func:`sign_u_plus_root_minus_root`);
* the hit point P = E + t D with t = (-b - sqrt(Delta)) / A_q has coordinates
  alpha + beta sqrt(Delta) with alpha, beta rational, so every shadow quantity
  a2, b2, c2, Delta_s, a2 + b2 is an element alpha + beta sqrt(Delta) whose
  sign is decided by :func:`sign_surd`.

No rounding happens anywhere in the chamber decision.  A sign that is
*exactly* zero is a **tie**: the chamber then follows the shared conventions
(``>=`` for hits, first listed for order, the predicate's own strictness), and
the pixel is reported as a tie when some way of resolving the zero would change
the chamber, never guessed.  Shading is evaluated with mpmath at
``SHADING_DIGITS`` significant digits and rounded once to float64.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from itertools import product

import mpmath
import numpy as np

from ..formulas import algebra
from ..formulas.chambers import light_bit
from ..frame import Frame
from ..scene.assumptions import normalizing_exponent
from ..scene.camera import pixel_x, pixel_y
from ..scene.model import Scene

#: significant digits of the oracle's shading (at least 30)
SHADING_DIGITS = 40


def _sgn(v: Fraction | int) -> int:
    return (v > 0) - (v < 0)


def sign_surd(a: Fraction, b: Fraction, d: Fraction) -> int:
    """The exact sign of a + b sqrt(d), for rationals a, b and d >= 0."""
    sa = _sgn(a)
    sb = _sgn(b) if d != 0 else 0
    if sb == 0:
        return sa
    if sa == 0 or sa == sb:
        return sb
    # opposite signs: |a| against |b| sqrt(d)
    return sa * _sgn(a * a - b * b * d)


def sign_u_plus_root_minus_root(u: Fraction, p: Fraction, q: Fraction) -> int:
    """The exact sign of u + sqrt(p) - sqrt(q), for rationals u and p, q >= 0."""
    sx = sign_surd(u, Fraction(1), p)  # the sign of X = u + sqrt(p)
    if q == 0:
        return sx
    if sx <= 0:
        return -1
    # X > 0 and sqrt(q) > 0: sign(X^2 - q) = sign((u^2 + p - q) + 2u sqrt(p))
    return sign_surd(u * u + p - q, 2 * u, p)


@dataclass(frozen=True)
class Surd:
    """a + b sqrt(d) for a fixed rational d >= 0."""

    a: Fraction
    b: Fraction
    d: Fraction

    def __add__(self, o: Surd | Fraction | int) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a + o.a, self.b + o.b, self.d)
        return Surd(self.a + o, self.b, self.d)

    def __sub__(self, o: Surd | Fraction | int) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a - o.a, self.b - o.b, self.d)
        return Surd(self.a - o, self.b, self.d)

    def __rsub__(self, o: Fraction | int) -> Surd:
        return Surd(o - self.a, -self.b, self.d)

    def __radd__(self, o: Fraction | int) -> Surd:
        return Surd(o + self.a, self.b, self.d)

    def __neg__(self) -> Surd:
        return Surd(-self.a, -self.b, self.d)

    def __mul__(self, o: Surd | Fraction) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a * o.a + self.b * o.b * self.d, self.a * o.b + self.b * o.a, self.d)
        return Surd(self.a * o, self.b * o, self.d)

    __rmul__ = __mul__

    def sign(self) -> int:
        return sign_surd(self.a, self.b, self.d)

    # exact comparisons, so that renderers.formulas.algebra's sign formulas run on surds as on floats
    def __lt__(self, o: Surd | Fraction | int) -> bool:
        return (self - o).sign() < 0

    def __le__(self, o: Surd | Fraction | int) -> bool:
        return (self - o).sign() <= 0

    def __gt__(self, o: Surd | Fraction | int) -> bool:
        return (self - o).sign() > 0

    def __ge__(self, o: Surd | Fraction | int) -> bool:
        return (self - o).sign() >= 0


def near_root_surd(quad: algebra.Quadratic) -> Surd:
    """The near root t = (-b - sqrt(Delta)) / a of a rational quadratic, as an element of Q(sqrt(Delta))."""
    return Surd(-quad.b / quad.a, Fraction(-1) / quad.a, algebra.discriminant(quad))


def sign(v: Surd | Fraction | int) -> int:
    """The exact sign of a rational or a surd."""
    return v.sign() if isinstance(v, Surd) else _sgn(v)


def to_mpf(q: Fraction) -> mpmath.mpf:
    """A rational as an mpf at the working precision."""
    return mpmath.mpf(q.numerator) / q.denominator


@dataclass(frozen=True)
class PixelDecision:
    """The oracle's verdict for one pixel."""

    code: int
    tie: bool
    owner: int                 # -1 background
    t: Surd | None             # the owner's near root, exactly


def _predicate(s_delta: int, s_b2: int, s_ab: int) -> bool:
    """Theorem 3.1's predicate on the exact signs of (Delta_s, b2, a2 + b2): the renderers' own formula."""
    return bool(algebra.shadow_signs(s_delta, s_b2, s_ab))


def _predicate_tie(signs: tuple[int, int, int]) -> bool:
    """True when resolving a zero sign either way could change the predicate."""
    if 0 not in signs:
        return False
    options = [(-1, 1) if s == 0 else (s,) for s in signs]
    outcomes = {_predicate(*o) for o in product(*options)}
    return len(outcomes) > 1 or _predicate(*signs) not in outcomes


class Oracle:
    """Exact chamber decisions and high-precision shading for one scene."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        fr = Fraction
        self.e = fr(scene.e)
        self.spheres = [(tuple(fr(c) for c in s.center), fr(s.radius)) for s in scene.spheres]
        self.lights = [tuple(fr(c) for c in li.position) for li in scene.lights]

    def pixel_centre(self, i: int, j: int, width: int, height: int) -> tuple[Fraction, Fraction]:
        """The pixel centre the renderers evaluate, in the scene's own units, exactly (as rationals).

        They render the exactly normalized scene (:meth:`Scene.normalized`); its
        float centre times the power of two is this one.  The product is taken
        in rationals: as a float it would round to the subnormal grid in a tiny
        scene that is not normalized, and so name a different ray.
        """
        k = normalizing_exponent(self.scene)
        h = self.scene.normalized().half_width
        scale = Fraction(2) ** k
        return Fraction(float(pixel_x(h, i, width))) * scale, Fraction(float(pixel_y(h, j, height))) * scale

    # -- the camera ray -------------------------------------------------------------------
    def camera(self, x: Fraction, y: Fraction) -> list[algebra.Quadratic]:
        """Each sphere's camera quadratic (A_q, b, c) at the pixel (x, y), exactly."""
        return [algebra.camera_quadratic(self.e, x, y, c, r) for c, r in self.spheres]

    def near_root(self, quad: algebra.Quadratic) -> Surd:
        """t = (-b - sqrt(Delta)) / A_q as an element of Q(sqrt(Delta))."""
        return near_root_surd(quad)

    def shadow_signs(self, p, light: int, blocker: int) -> tuple[int, int, int]:
        """Exact signs of (Delta_s, b2, a2 + b2) for the segment from p to the light, against the blocker."""
        c, r = self.spheres[blocker]
        q = algebra.segment_quadratic(p, self.lights[light], c, r)
        return sign(algebra.discriminant(q)), sign(q.b), sign(q.a + q.b)

    def decide(self, x: float | Fraction, y: float | Fraction) -> PixelDecision:
        """The exact chamber at the pixel centre (x, y)."""
        fx, fy = Fraction(x), Fraction(y)
        quads = self.camera(fx, fy)
        deltas = [algebra.discriminant(q) for q in quads]
        tie = any(d == 0 for d in deltas)  # a silhouette pixel: hit by convention (>=), a miss by a hair
        hit_ids = [k for k, d in enumerate(deltas) if d >= 0]
        if not hit_ids:
            return PixelDecision(0, tie, -1, None)
        owner = hit_ids[0]
        for k in hit_ids[1:]:
            # sign(t_k - t_owner) = sign((b_owner - b_k) + sqrt(D_owner) - sqrt(D_k))
            s = sign_u_plus_root_minus_root(quads[owner].b - quads[k].b, deltas[owner], deltas[k])
            if s == 0:
                tie = True  # first listed keeps the pixel
            elif s < 0:
                owner = k
        t = self.near_root(quads[owner])
        p = algebra.hit_point(self.e, fx, fy, t)
        code = owner + 1
        n = len(self.spheres)
        for l in range(len(self.lights)):
            if not self.scene.lights[l].enabled:
                continue
            lit = True
            if self.scene.effects.shadows:
                for j in range(n):
                    if j == owner:
                        continue
                    signs = self.shadow_signs(p, l, j)
                    tie = tie or _predicate_tie(signs)
                    if _predicate(*signs):
                        lit = False
            if lit:
                code |= light_bit(n, l)
        return PixelDecision(code, tie, owner, t)

    # -- the deciding quantities, to many digits ----------------------------------------
    def quantities(self, x: float | Fraction, y: float | Fraction, receiver: int) -> dict[tuple, mpmath.mpf]:
        """Exact values (as 60-digit mpf) of every quantity a chamber decision reads.

        Keys: ``("delta", k)``; ``("order", i, j)`` for t_i - t_j of two hit
        spheres; and for the given receiver sphere, its hit point taken exactly,
        ``("delta_s" | "b2" | "ab", light, blocker)``.
        """
        fx, fy = Fraction(x), Fraction(y)
        quads = self.camera(fx, fy)
        deltas = [algebra.discriminant(q) for q in quads]
        out: dict[tuple, mpmath.mpf] = {}
        with mpmath.workdps(60):
            def val(v: Surd | Fraction) -> mpmath.mpf:
                if isinstance(v, Surd):
                    return to_mpf(v.a) + to_mpf(v.b) * mpmath.sqrt(to_mpf(v.d))
                return to_mpf(v)

            for k, delta in enumerate(deltas):
                out[("delta", k)] = val(delta)
            for i, di in enumerate(deltas):
                for j, dj in enumerate(deltas):
                    if i < j and di >= 0 and dj >= 0:
                        out[("order", i, j)] = (val(quads[j].b - quads[i].b) + mpmath.sqrt(to_mpf(dj))
                                                - mpmath.sqrt(to_mpf(di))) / to_mpf(quads[0].a)
            if deltas[receiver] >= 0:
                p = algebra.hit_point(self.e, fx, fy, self.near_root(quads[receiver]))
                for l, lpos in enumerate(self.lights):
                    for j, (c, r) in enumerate(self.spheres):
                        if j == receiver:
                            continue
                        q = algebra.segment_quadratic(p, lpos, c, r)
                        out[("delta_s", l, j)] = val(algebra.discriminant(q))
                        out[("b2", l, j)] = val(q.b)
                        out[("ab", l, j)] = val(q.a + q.b)
        return out

    # -- shading ----------------------------------------------------------------------------
    def shade(self, x: float | Fraction, y: float | Fraction, decision: PixelDecision) -> np.ndarray:
        """The pixel's colour at SHADING_DIGITS digits, rounded once to float64.

        The light terms are the renderer's own sympy expressions
        (:func:`renderers.formulas.expressions.light_terms`) evaluated in mpmath at the
        exact near root: one formula in a second arithmetic.  The numeric
        renderer's hand-written shading is the independent check of the formula.
        """
        if decision.owner < 0:
            return np.zeros(3)
        assert decision.t is not None
        sc = self.scene
        sh = sc.shading
        s = sc.spheres[decision.owner]
        terms = _mp_light_terms(sh.model)
        mpf = mpmath.mpf
        with mpmath.workdps(SHADING_DIGITS):
            t = decision.t
            tv = to_mpf(t.a) + to_mpf(t.b) * mpmath.sqrt(to_mpf(t.d))
            qv = mpmath.sqrt(to_mpf(t.d))
            col = [mpf(sh.ka) * a for a in sh.ambient]
            for l, li in enumerate(sc.lights):
                if not (decision.code & light_bit(len(sc.spheres), l)):
                    continue
                mu, cos = terms(to_mpf(Fraction(x)), to_mpf(Fraction(y)), mpf(sc.e), tv, qv, *map(mpf, s.center), mpf(s.radius),
                                *map(mpf, li.position))
                spec = max(mpf(0), cos) ** mpf(sh.shininess)
                for m in range(3):
                    col[m] += li.color[m] * (mpf(sh.kd) * s.material[m] * max(mpf(0), mu) + mpf(sh.ks) * spec)
            return np.array([float(min(max(c, 0), 1)) for c in col])


@cache
def _mp_light_terms(model: str):
    """(mu, specular cosine) of the generic light at the staged hit point, lambdified for mpmath.

    sympy is imported here, not at the top: rendering never needs it, and the
    oracle shades only when asked to.
    """
    import sympy as sp

    from ..formulas import expressions as ex

    g = ex.light_terms_function(model)  # the generated file's own function, derived alone (no gradients)
    return sp.lambdify(g.args, list(g.outputs), modules="mpmath")


def oracle_pixels(scene: Scene, width: int, height: int, pixels: Iterable[tuple[int, int]], *,
                  shade: bool = False, progress: bool | None = None):
    """Decide the listed (row, column) pixels; returns codes, ties and (optionally) colours."""
    oracle = Oracle(scene)
    pixels = list(pixels)
    codes = np.zeros(len(pixels), dtype=np.int64)
    ties = np.zeros(len(pixels), dtype=bool)
    colours = np.zeros((len(pixels), 3)) if shade else None
    for n, (j, i) in enumerate(_progress(pixels, progress, "exact oracle")):
        x, y = oracle.pixel_centre(i, j, width, height)
        dec = oracle.decide(x, y)
        codes[n], ties[n] = dec.code, dec.tie
        if colours is not None:
            colours[n] = oracle.shade(x, y, dec)
    return codes, ties, colours


def _progress(items: list, show: bool | None, desc: str):
    if show is False or len(items) < 2000:
        return items
    from tqdm import tqdm

    return tqdm(items, desc=desc, unit="px", disable=None if show is None else not show, leave=False)


def render_exact(scene: Scene, width: int, height: int, *, progress: bool | None = None) -> Frame:
    """The oracle over a whole (small) frame: slow by nature, exact by construction."""
    pixels = [(j, i) for j in range(height) for i in range(width)]
    codes, ties, colours = oracle_pixels(scene, width, height, pixels, shade=True, progress=progress)
    assert colours is not None
    return Frame(colours.reshape(height, width, 3), codes.reshape(height, width), scene, "exact",
                 {}, {"ties": ties.reshape(height, width), "tie_pixels": int(ties.sum())})
