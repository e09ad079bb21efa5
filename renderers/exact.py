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

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import product

import mpmath
import numpy as np

from .camera import pixel_x, pixel_y
from .chambers import light_bit
from .frame import Frame
from .scene import Scene

#: significant digits of the oracle's shading (>= 30, the issue's floor)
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

    def __add__(self, o: Surd | Fraction) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a + o.a, self.b + o.b, self.d)
        return Surd(self.a + o, self.b, self.d)

    def __sub__(self, o: Surd | Fraction) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a - o.a, self.b - o.b, self.d)
        return Surd(self.a - o, self.b, self.d)

    def __rsub__(self, o: Fraction) -> Surd:
        return Surd(o - self.a, -self.b, self.d)

    def __mul__(self, o: Surd | Fraction) -> Surd:
        if isinstance(o, Surd):
            return Surd(self.a * o.a + self.b * o.b * self.d, self.a * o.b + self.b * o.a, self.d)
        return Surd(self.a * o, self.b * o, self.d)

    def sign(self) -> int:
        return sign_surd(self.a, self.b, self.d)


def _mpq(q: Fraction) -> mpmath.mpf:
    return mpmath.mpf(q.numerator) / q.denominator


def _dot(u: Sequence, v: Sequence):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@dataclass(frozen=True)
class PixelDecision:
    """The oracle's verdict for one pixel."""

    code: int
    tie: bool
    owner: int                 # -1 background
    t: Surd | None             # the owner's near root, exactly


def _predicate(s_delta: int, s_b2: int, s_ab: int) -> bool:
    return s_delta >= 0 and s_b2 < 0 and s_ab > 0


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

    def pixel_centre(self, i: int, j: int, width: int, height: int) -> tuple[float, float]:
        h = self.scene.half_width
        return float(pixel_x(h, i, width)), float(pixel_y(h, j, height))

    # -- the camera ray -------------------------------------------------------------------
    def _camera(self, x: Fraction, y: Fraction):
        e = self.e
        d = (x, y, -e)
        aq = _dot(d, d)
        out = []
        for c, r in self.spheres:
            f = (-c[0], -c[1], e - c[2])
            b = _dot(f, d)
            cc = _dot(f, f) - r * r
            out.append((b, b * b - aq * cc))
        return d, aq, out

    def decide(self, x: float, y: float) -> PixelDecision:
        """The exact chamber at the pixel centre (x, y)."""
        fx, fy = Fraction(x), Fraction(y)
        d, aq, hits = self._camera(fx, fy)
        tie = False
        hit_ids = []
        for k, (_b, delta) in enumerate(hits):
            if delta == 0:
                tie = True  # a silhouette pixel: hit by convention (>=), a miss by a hair
            if delta >= 0:
                hit_ids.append(k)
        if not hit_ids:
            return PixelDecision(0, tie, -1, None)
        owner = hit_ids[0]
        for k in hit_ids[1:]:
            # sign(t_k - t_owner) = sign((b_owner - b_k) + sqrt(D_owner) - sqrt(D_k))
            s = sign_u_plus_root_minus_root(hits[owner][0] - hits[k][0], hits[owner][1], hits[k][1])
            if s == 0:
                tie = True  # first listed keeps the pixel
            elif s < 0:
                owner = k
        b, delta = hits[owner]
        t = Surd(-b / aq, Fraction(-1) / aq, delta)
        p = (t * d[0], t * d[1], (t * d[2]) + self.e)
        code = owner + 1
        n = len(self.spheres)
        for l, lpos in enumerate(self.lights):
            if not self.scene.lights[l].enabled:
                continue
            lit = True
            if self.scene.effects.shadows:
                w = tuple(lpos[m] - p[m] for m in range(3))
                a2 = _dot(w, w)
                for j, (c, r) in enumerate(self.spheres):
                    if j == owner:
                        continue
                    f = tuple(p[m] - c[m] for m in range(3))
                    b2 = _dot(f, w)
                    c2 = _dot(f, f) - r * r
                    delta_s = b2 * b2 - a2 * c2
                    signs = (delta_s.sign(), b2.sign(), (a2 + b2).sign())
                    tie = tie or _predicate_tie(signs)
                    if _predicate(*signs):
                        lit = False
            if lit:
                code |= light_bit(n, l)
        return PixelDecision(code, tie, owner, t)

    # -- the deciding quantities, to many digits ----------------------------------------
    def quantities(self, x: float, y: float, receiver: int) -> dict[tuple, mpmath.mpf]:
        """Exact values (as 60-digit mpf) of every quantity a chamber decision reads.

        Keys: ``("delta", k)``; ``("order", i, j)`` for t_i - t_j of two hit
        spheres; and for the given receiver sphere, its hit point taken exactly,
        ``("delta_s" | "b2" | "ab", light, blocker)``.
        """
        fx, fy = Fraction(x), Fraction(y)
        d, aq, hits = self._camera(fx, fy)
        out: dict[tuple, mpmath.mpf] = {}
        with mpmath.workdps(60):
            def val(v: Surd | Fraction) -> mpmath.mpf:
                if isinstance(v, Surd):
                    return _mpq(v.a) + _mpq(v.b) * mpmath.sqrt(_mpq(v.d))
                return _mpq(v)

            for k, (_b, delta) in enumerate(hits):
                out[("delta", k)] = val(delta)
            for i, (bi, di) in enumerate(hits):
                for j, (bj, dj) in enumerate(hits):
                    if i < j and di >= 0 and dj >= 0:
                        out[("order", i, j)] = (val(bj - bi) + mpmath.sqrt(_mpq(dj)) - mpmath.sqrt(_mpq(di))) / _mpq(aq)
            b, delta = hits[receiver]
            if delta >= 0:
                t = Surd(-b / aq, Fraction(-1) / aq, delta)
                p = (t * d[0], t * d[1], (t * d[2]) + self.e)
                for l, lpos in enumerate(self.lights):
                    w = tuple(lpos[m] - p[m] for m in range(3))
                    a2 = _dot(w, w)
                    for j, (c, r) in enumerate(self.spheres):
                        if j == receiver:
                            continue
                        f = tuple(p[m] - c[m] for m in range(3))
                        b2 = _dot(f, w)
                        c2 = _dot(f, f) - r * r
                        out[("delta_s", l, j)] = val(b2 * b2 - a2 * c2)
                        out[("b2", l, j)] = val(b2)
                        out[("ab", l, j)] = val(a2 + b2)
        return out

    # -- shading ----------------------------------------------------------------------------
    def shade(self, x: float, y: float, decision: PixelDecision) -> np.ndarray:
        """The pixel's colour at SHADING_DIGITS digits, rounded once to float64."""
        if decision.owner < 0:
            return np.zeros(3)
        sc = self.scene
        sh = sc.shading
        mp = mpmath.mp
        with mpmath.workdps(SHADING_DIGITS):
            e = mp.mpf(sc.e)
            d = [mp.mpf(x), mp.mpf(y), -e]
            t = decision.t
            assert t is not None
            tv = mp.mpf(t.a.numerator) / t.a.denominator + (
                mp.mpf(t.b.numerator) / t.b.denominator) * mp.sqrt(mp.mpf(t.d.numerator) / t.d.denominator)
            p = [tv * d[0], tv * d[1], e + tv * d[2]]
            s = sc.spheres[decision.owner]
            nrm = [(p[m] - s.center[m]) / s.radius for m in range(3)]
            v = [-p[0], -p[1], e - p[2]]
            vn = mp.sqrt(_dot(v, v))
            v = [c / vn for c in v]
            col = [mp.mpf(sh.ka) * a for a in sh.ambient]
            for l, li in enumerate(sc.lights):
                if not (decision.code & light_bit(len(sc.spheres), l)):
                    continue
                w = [li.position[m] - p[m] for m in range(3)]
                wn = mp.sqrt(_dot(w, w))
                w = [c / wn for c in w]
                mu = _dot(nrm, w)
                if sh.model == "phong":
                    r = [2 * mu * nrm[m] - w[m] for m in range(3)]
                    spec = max(mp.mpf(0), _dot(r, v)) ** sh.shininess
                else:
                    hv = [w[m] + v[m] for m in range(3)]
                    hn = mp.sqrt(_dot(hv, hv))
                    spec = max(mp.mpf(0), _dot(nrm, hv) / hn) ** sh.shininess
                for m in range(3):
                    col[m] += li.color[m] * (mp.mpf(sh.kd) * s.material[m] * max(mp.mpf(0), mu) + mp.mpf(sh.ks) * spec)
            return np.array([float(min(max(c, 0), 1)) for c in col])


def oracle_pixels(scene: Scene, width: int, height: int, pixels: Iterable[tuple[int, int]], *,
                  shade: bool = False, progress: bool | None = None):
    """Decide the listed (row, column) pixels; returns codes, ties and (optionally) colours."""
    oracle = Oracle(scene)
    pixels = list(pixels)
    codes = np.zeros(len(pixels), dtype=np.int32)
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
