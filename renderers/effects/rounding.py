"""A priori rounding radii: how far a float64 evaluation may stray from the truth.

Every tolerance the suite uses to compare renderers is computed here, from
the chapter's formulas and the standard model of floating-point arithmetic
(Higham, *Accuracy and Stability of Numerical Algorithms*, §2-3): each
operation returns ``op(a, b) (1 + d)`` with ``|d| <= u = 2^-53``, so a sum or
dot product of ``n`` terms has error at most ``gamma(n) * sum |terms|`` with
``gamma(n) = n u / (1 - n u)``.

The radii below are first-order; every use multiplies by ``SAFETY`` once.
They bound *any* renderer that evaluates the same formulas in a
different but comparable order (the numeric renderer's hand-written loops,
sympy's expression trees), which is why the operation counts below are
generous (``OPS``) and a safety factor ``SAFETY`` multiplies the first-order
result.  Where a radius feeds a test, the test states which.

* camera ray, per sphere: ``rho(Delta) = gamma(OPS) (b_abs^2 + A_q (|f|^2 + r^2))``
  with f = E - C and b_abs = |f_x x| + |f_y y| + |f_z e| the magnitudes of b's terms.  For the
  generated hit test (``renderers/formulas/generated.py``: f_z = e - c_z, then b, A_q, c and
  b^2 - A_q c in that order) the standard model gives |b~ - b| <= gamma(4) b_abs,
  |b~^2 - b^2| <= gamma(9) b_abs^2, |c~ - c| <= gamma(6) (|f|^2 + r^2), A_q~ within gamma(3), their
  product within gamma(10), the difference one more u: gamma(11) in all, so gamma(OPS) with
  OPS = 16 covers it with room for another order of evaluation (the numeric renderer's).
  b_abs, not |b|: where b's terms cancel (a ray nearly perpendicular to E - C, a sphere grazing
  the camera plane) the error follows the terms, not the sum;
  ``rho(sqrt Delta) = min(rho(Delta) / (2 sqrt Delta), sqrt(rho(Delta)))``;
  ``rho(t) = (rho(b) + rho(sqrt Delta)) / A_q + gamma(OPS) t``;
* hit point: ``rho(P) = rho(t) |D| + gamma(OPS) (t |D| + e)``;
* shadow quadratic (P carries rho(P)): first-order sensitivities of
  a2 = |L-P|^2, b2 = (P-C).(L-P), c2 = |P-C|^2 - r^2 and Delta_s = b2^2 - a2 c2 to
  P, plus their own evaluation error;
* shading: the Lipschitz constants of mu, the specular cosine and the power
  applied to the errors of N, w and V (see :func:`shading_radius`).

A quantity whose exact value is within its radius of zero is *within
rounding of a boundary*: a renderer may legitimately take either side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..formulas import algebra
from ..formulas.floats import U, gamma
from ..scene.model import Scene

#: operations counted per quantity (generous: several orders of evaluation)
OPS = 16
#: multiplies a first-order radius once, where it is used, for the second-order terms it drops
SAFETY = 4.0


G = gamma(OPS)


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u . v over the last axis (length 3), summed left to right: the values of np.sum(u * v, axis=-1), whose
    reduction over so short an axis is the same sequence of additions, at several times its cost."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def _norm(v: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(v, v))


@dataclass(frozen=True)
class CameraRadii:
    """Float values and rounding radii of the camera-ray quantities for one sphere."""

    b: np.ndarray
    delta: np.ndarray
    rho_delta: np.ndarray
    t: np.ndarray
    rho_t: np.ndarray


def camera_radii(scene: Scene, k: int, x: np.ndarray, y: np.ndarray) -> CameraRadii:
    e = scene.e
    s = scene.spheres[k]
    c, r = np.asarray(s.center), s.radius
    f = np.array([-c[0], -c[1], e - c[2]])
    quad = algebra.camera_quadratic(e, x, y, s.center, r)
    aq, b = quad.a, quad.b
    delta = algebra.discriminant(quad)
    fn2 = float(f @ f)
    b_abs = np.abs(f[0] * x) + np.abs(f[1] * y) + np.abs(f[2] * e)
    rho_b = G * b_abs
    rho_delta = G * (b_abs * b_abs + aq * (fn2 + r * r))
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.maximum(delta, 0.0))
        rho_sq = np.minimum(np.where(sq > 0, rho_delta / (2.0 * sq), np.inf), np.sqrt(rho_delta)) + U * sq
    t = algebra.near_root(quad, sq)
    rho_t = (rho_b + rho_sq) / aq + G * np.abs(t)
    return CameraRadii(b, delta, rho_delta, t, rho_t)


def delta_radius_over_image(scene: Scene) -> np.ndarray:
    """Per sphere, a bound on the rounding of the hit test's Delta at every pixel centre of every frame.

    ``rho(Delta) = G (b_abs^2 + A_q (|f|^2 + r^2))`` with b_abs = |f_z| e + |c_x| |x| + |c_y| |y|
    the sum of the magnitudes of b's terms, maximized over the image square
    |x|, |y| <= h, where A_q <= 2 h^2 + e^2.  Used by the per-tile cull of
    surfaces (:mod:`renderers.symbolic.tiles`).
    """
    e, h = float(scene.e), float(scene.half_width)
    c = np.array([s.center for s in scene.spheres], dtype=np.float64).reshape(-1, 3)
    r = np.array([s.radius for s in scene.spheres], dtype=np.float64)
    f = np.stack([-c[:, 0], -c[:, 1], e - c[:, 2]], axis=-1)
    b_abs = np.abs(f[:, 2]) * e + (np.abs(f[:, 0]) + np.abs(f[:, 1])) * h
    aq = 2.0 * h * h + e * e
    return G * (b_abs * b_abs + aq * (_dot(f, f) + r * r))


@dataclass(frozen=True)
class ShadowRadii:
    a2: np.ndarray
    b2: np.ndarray
    c2: np.ndarray
    delta_s: np.ndarray
    rho_a2: np.ndarray
    rho_b2: np.ndarray
    rho_c2: np.ndarray
    rho_delta_s: np.ndarray

    @property
    def rho_ab(self) -> np.ndarray:
        return self.rho_a2 + self.rho_b2


def shadow_radii(p: np.ndarray, rho_p: np.ndarray, l: np.ndarray, c: np.ndarray, r: float) -> ShadowRadii:
    """Radii of the shadow quadratic's coefficients for points ``p`` (shape (..., 3))."""
    w = l - p
    f = p - c
    wn, fn = _norm(w), _norm(f)
    pb, lb, cb = (tuple(v[..., k] for k in range(3)) for v in np.broadcast_arrays(p, l, c))
    a2, b2, c2 = algebra.segment_quadratic(pb, lb, cb, r)
    scale_w = wn + _norm(l) + _norm(p)      # |L - P| and the cancellation in forming it
    scale_f = fn + _norm(c) + _norm(p)
    rho_a2 = 2.0 * wn * rho_p + G * scale_w * scale_w
    rho_b2 = (wn + fn) * rho_p + G * scale_w * scale_f
    rho_c2 = 2.0 * fn * rho_p + G * (scale_f * scale_f + r * r)
    rho_ds = 2.0 * np.abs(b2) * rho_b2 + a2 * rho_c2 + np.abs(c2) * rho_a2 + G * (b2 * b2 + a2 * np.abs(c2))
    return ShadowRadii(a2, b2, c2, algebra.discriminant(algebra.Quadratic(a2, b2, c2)), rho_a2, rho_b2, rho_c2,
                       rho_ds)


def hit_point_radius(scene: Scene, x: np.ndarray, y: np.ndarray, cam: CameraRadii) -> tuple[np.ndarray, np.ndarray]:
    """Hit points P = E + t D and their rounding radius."""
    e = scene.e
    dn = np.sqrt(x * x + y * y + e * e)
    t = cam.t
    p = np.stack([t * x, t * y, e - t * e], axis=-1)
    rho_p = cam.rho_t * dn + G * (np.abs(t) * dn + e)
    return p, rho_p


def shading_radius(scene: Scene, x: np.ndarray, y: np.ndarray, owner: np.ndarray, lit: np.ndarray) -> np.ndarray:
    """A bound on |I_float - I_exact| per pixel, for pixels whose chamber is right.

    ``owner`` (-1 background) and ``lit`` (bool, shape (..., K)) give the chamber.
    With N, w, V the unit normal, light and view vectors and dN, dw, dV their
    errors: d(mu) <= dN + dw; Blinn's cos = N.H/|H| moves by at most
    dN + 2 (dw + dV) / |H|; Phong's R.V by 2 d(mu) + 2 dN + dw + dV;
    max(0, cos)^n by n max(0, cos + d)^(n - 1) d; the pixel by
    sum_l |c_l| (kd m d(mu) + ks d(spec)) plus the sum's own rounding.
    """
    sh = scene.shading
    out = np.zeros(x.shape)
    e = scene.e
    eye = np.array([0.0, 0.0, e])
    for k, s in enumerate(scene.spheres):
        sel = owner == k
        if not sel.any():
            continue
        xs, ys = x[sel], y[sel]
        cam = camera_radii(scene, k, xs, ys)
        p, rho_p = hit_point_radius(scene, xs, ys, cam)
        c = np.asarray(s.center)
        pn = _norm(p)
        dn_ = (rho_p + G * (pn + _norm(c))) / s.radius + G
        v = eye - p
        vn = _norm(v)
        dv = (rho_p + G * (pn + e)) / vn + G
        bound = np.zeros(xs.shape)
        total = np.full(xs.shape, sh.ka * max(sh.ambient))
        nrm = (p - c) / s.radius
        vh = v / vn[:, None]
        lit_here = lit[sel]
        for l, light in enumerate(scene.lights):
            if not light.enabled:
                continue
            on = lit_here[:, l]
            lp = np.asarray(light.position)
            w = lp - p
            wn = _norm(w)
            wh = w / wn[:, None]
            dw = (rho_p + G * (_norm(lp) + pn)) / wn + G
            dmu = dn_ + dw + G
            mu = _dot(nrm, wh)
            if sh.model == "phong":
                cos = _dot(2.0 * mu[:, None] * nrm - wh, vh)
                dcos = 2.0 * dmu + 2.0 * dn_ + dw + dv + G
            else:
                hv = wh + vh
                hn = _norm(hv)
                with np.errstate(divide="ignore"):
                    cos = _dot(nrm, hv) / hn
                    dcos = dn_ + 2.0 * (dw + dv) / hn + G
            n = sh.shininess
            with np.errstate(invalid="ignore", over="ignore"):
                if n >= 1.0:  # Lipschitz on [0, 1 + d]
                    top = np.minimum(np.maximum(0.0, cos + dcos), 1.0 + dcos)
                    dspec = n * top ** (n - 1.0) * dcos + G
                elif n > 0.0:  # Hoelder: |a^n - b^n| <= |a - b|^n
                    dspec = dcos**n + G
                else:  # cos^0 = 1 exactly
                    dspec = np.zeros_like(dcos)
            cmax = max(light.color)
            mmax = max(s.material)
            bound += np.where(on, cmax * (sh.kd * mmax * dmu + sh.ks * dspec), 0.0)
            total += np.where(on, cmax * (sh.kd * mmax + sh.ks), 0.0)
        out[sel] = SAFETY * (bound + gamma(4 * (len(scene.lights) + 2)) * total)
    return out


# ---------------------------------------------------------------------------------------
# Running error bounds: the generated float64 text, run in an arithmetic that carries its error
# ---------------------------------------------------------------------------------------

#: each bound update below is a sum of at most 6 products of non-negative floats; computed in float64 it is
#: within gamma(6) of its exact value, and (1 + 8u) covers that, so the bound carried is an upper bound
_UP = 1.0 + 8.0 * U
#: |fl(w) - w| <= u |w| + eta <= u / (1 - u) |fl(w)| + eta, eta = 2^-1074 the least subnormal (the standard
#: model with gradual underflow: a result below 2^-1022 may lose its relative accuracy, never more than eta)
_ROUND = U / (1.0 - U)
_ETA = 2.0**-1074


class Running:
    """A float64 value together with a rigorous bound on its distance from the exact value of the same
    expression at the same (exact) inputs: a running error analysis (Higham, *Accuracy and Stability*, §3.3).

    Run the generated text (:mod:`renderers.formulas.generated`) on ``Running`` inputs and every operation of it
    rounds its value exactly as float64 does (the same correctly rounded +, -, *, / and sqrt, in the same
    order), while its bound grows by the standard model: ``|fl(w) - w| <= u |w| + eta`` plus what the operands'
    errors carry, second-order terms included (no first-order truncation).  So ``value`` is bit for bit the
    float64 result, and ``|value - exact| <= bound`` at every element: the a posteriori tolerance of an
    evaluation, with no measured constant (the a priori radii above bound a whole family of orders of
    evaluation, this one the text that runs).  A bound is ``inf`` where the analysis cannot bound the result
    (a divisor within its own error of 0, a square root of a negative value).
    """

    __slots__ = ("bound", "value")
    __array_priority__ = 100

    def __init__(self, value, bound=0.0):
        self.value = np.asarray(value, dtype=np.float64)
        self.bound = np.broadcast_to(np.asarray(bound, dtype=np.float64), self.value.shape)

    @staticmethod
    def of(v) -> Running:
        return v if isinstance(v, Running) else Running(v)  # a float64 input is exact: bound 0

    def _rounded(self, value, carried) -> Running:
        return Running(value, (carried + _ROUND * np.abs(value) + _ETA) * _UP)

    def __neg__(self) -> Running:
        return Running(-self.value, self.bound)

    def __add__(self, other) -> Running:
        o = Running.of(other)
        return self._rounded(self.value + o.value, self.bound + o.bound)

    __radd__ = __add__

    def __sub__(self, other) -> Running:
        o = Running.of(other)
        return self._rounded(self.value - o.value, self.bound + o.bound)

    def __rsub__(self, other) -> Running:
        return Running.of(other) - self

    def __mul__(self, other) -> Running:
        o = Running.of(other)
        carried = np.abs(self.value) * o.bound + np.abs(o.value) * self.bound + self.bound * o.bound
        return self._rounded(self.value * o.value, carried)

    __rmul__ = __mul__

    def __truediv__(self, other) -> Running:
        # |x/y - x~/y~| = |x y~ - x~ y| / |y y~| <= (|y~| bx + |x~| by) / (|y~| (|y~| - by))
        o = Running.of(other)
        with np.errstate(divide="ignore", invalid="ignore"):
            value = self.value / o.value
            room = np.abs(o.value) - o.bound
            carried = np.where(room > 0, (np.abs(o.value) * self.bound + np.abs(self.value) * o.bound)
                               / (np.abs(o.value) * np.where(room > 0, room, 1.0)), np.inf)
        return self._rounded(value, carried)

    def __rtruediv__(self, other) -> Running:
        return Running.of(other) / self

    def sqrt(self) -> Running:
        # |sqrt x - sqrt x~| = |x - x~| / (sqrt x + sqrt x~) <= bx / sqrt x~, and <= sqrt(bx) always
        with np.errstate(divide="ignore", invalid="ignore"):
            value = np.sqrt(self.value)
            carried = np.minimum(np.where(value > 0, self.bound / np.where(value > 0, value, 1.0), np.inf),
                                 np.sqrt(self.bound))
            carried = np.where(self.value >= 0, carried, np.inf)
        return self._rounded(value, carried)

    def __pow__(self, p: float) -> Running:
        # x -> x^p is monotone on [0, inf) for every real p, so over the interval the error allows (widened by
        # an ulp each way against the rounding of its ends, and clipped at 0, where the generated text's
        # operands are max(., 0)) it moves at most to one end.  libm's pow is within 1 ulp (glibc's documented
        # bound), 2u of each power computed: the ends' and the result's
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            value = np.power(self.value, p)
            lo = np.power(np.maximum(np.nextafter(self.value - self.bound, -np.inf), 0.0), p)
            hi = np.power(np.nextafter(self.value + self.bound, np.inf), p)
            carried = (np.maximum(np.abs(lo - value), np.abs(hi - value))
                       + 2.0 * _ROUND * (np.maximum(np.abs(lo), np.abs(hi)) + np.abs(value)) + 3.0 * _ETA)
            carried = np.where((self.value >= 0) & ~np.isnan(carried), carried, np.inf)
        return Running(value, (carried + 2.0 * _ROUND * np.abs(value) + _ETA) * (1.0 + 16.0 * U))

    def __getitem__(self, index) -> Running:
        return Running(self.value[index], self.bound[index])

    def maximum(self, other) -> Running:
        o = Running.of(other)  # max is 1-Lipschitz in each argument, and exact
        return Running(np.maximum(self.value, o.value), np.maximum(self.bound, o.bound))

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        # the ufuncs the generated text calls (np.sqrt, np.maximum), and numpy's own operators on a
        # mixed ndarray-Running operation
        ops = {np.sqrt: lambda a: Running.of(a).sqrt(), np.maximum: lambda a, b: Running.of(a).maximum(b),
               np.add: lambda a, b: Running.of(a) + b, np.subtract: lambda a, b: Running.of(a) - b,
               np.multiply: lambda a, b: Running.of(a) * b, np.true_divide: lambda a, b: Running.of(a) / b,
               np.negative: lambda a: -Running.of(a)}
        if method != "__call__" or kwargs or ufunc not in ops:
            return NotImplemented
        return ops[ufunc](*inputs)


def value(v) -> np.ndarray:
    """The float64 value of ``v``, a float64 array or a :class:`Running`."""
    return v.value if isinstance(v, Running) else np.asarray(v)


def select(mask: np.ndarray, v):
    """``v`` where ``mask``, exactly 0 elsewhere, in ``v``'s arithmetic (``np.where(mask, v, 0.0)``)."""
    if isinstance(v, Running):
        return Running(np.where(mask, v.value, 0.0), np.where(mask, v.bound, 0.0))
    return np.where(mask, v, 0.0)


def running(fn, *args) -> list[Running]:
    """``fn`` (a function of :mod:`renderers.formulas.generated`) at float64 ``args`` in :class:`Running` arithmetic:
    each output's float64 value and its rigorous error bound."""
    out = fn(*(Running(a) for a in args))
    return [Running.of(o) for o in (out if isinstance(out, tuple) else (out,))]
