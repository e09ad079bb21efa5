"""The shadow test in its formulations: is the open segment P -> L blocked by (C, r)?

All methods are vectorized over arrays ``P, L, C`` of shape (..., 3) and
``r`` of shape (...) (or scalars), and return a bool array of shape (...).
With f = P - C, d = L - P, g = L - C::

    a2 = d.d,   b2 = f.d,   c2 = f.f - r^2,   Delta_s = b2^2 - a2 c2

* ``"roots"``: explicit roots s = (-b2 -+ sqrt(Delta_s)) / a2 and the open
  interval test, as classic ray tracers and the numeric renderer do;
* ``"naive"``: the Shadow Predicate's three signs exactly as the seed prints
  them, Delta_s >= 0 and b2 < 0 and a2 + b2 > 0, with Delta_s = b2^2 - a2 c2;
* ``"stable"``: the same three signs from forms without cancellation between
  large terms, by Lagrange's identity |f|^2 |d|^2 - (f.d)^2 = |f x d|^2::

      Delta_s = r^2 a2 - |f x d|^2,     a2 + b2 = g.d

* ``"certified"``: exactly right for the float inputs taken as exact real
  numbers.  The stable forms are evaluated in float64 with a forward error
  bound; every sign the bound decides is accepted, and only the undecided
  elements fall back to exact rational arithmetic (Shewchuk 1997's adaptive
  predicates, CGAL's filtered kernels).

Error bound of the certified filter (standard model, u = 2^-53, gamma(n) =
n u / (1 - n u); the inputs are exact floats):

* each difference d_i, f_i, g_i carries relative error <= u;
* a cross component X = f_y d_z - f_z d_y: |X~ - X| <= gamma(4) X_abs with
  X_abs = |f_y d_z| + |f_z d_y|; its square adds 2 gamma(4) + gamma(4)^2 + u
  relative to X_abs^2 <= gamma(6) X_abs^2; the sum of three squares gamma(8);
* r^2 a2 = r r (d.d): gamma(7) r^2 a2;
* the final subtraction u: in all |Delta~ - Delta| <= gamma(10) (r^2 a2 + sum X_abs^2);
* b2 = f.d and a2 + b2 = g.d: |err| <= gamma(6) sum |f_i d_i| (resp. |g_i d_i|).

The bound itself is computed in float64, so ``FILTER_GAMMA = gamma(12)`` is
used (two orders more than the derivation needs, covering the rounding of the
bound's own sum).  The derivation assumes no underflow or overflow: elements
whose nonzero differences fall outside [2^-250, 2^250] (so a degree-4 term
could leave the normal range) skip the filter and go exact.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

METHODS = ("roots", "naive", "stable", "certified")

U = 2.0**-53


def gamma(n: int) -> float:
    return n * U / (1.0 - n * U)


FILTER_GAMMA = gamma(12)
#: differences outside [2^-250, 2^250] skip the float filter (no underflow or overflow of degree-4 terms)
SAFE_MIN, SAFE_MAX = 2.0**-250, 2.0**250


def _arrays(p, l, c, r):
    p, l, c = (np.asarray(v) for v in (p, l, c))
    dtype = np.result_type(p, l, c, np.asarray(r), np.float32)
    p, l, c = (v.astype(dtype, copy=False) for v in (p, l, c))
    r = np.asarray(r, dtype=dtype)
    shape = np.broadcast_shapes(p.shape[:-1], l.shape[:-1], c.shape[:-1], r.shape)
    return (np.broadcast_to(p, shape + (3,)), np.broadcast_to(l, shape + (3,)),
            np.broadcast_to(c, shape + (3,)), np.broadcast_to(r, shape))


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def coefficients(p, l, c, r):
    """a2, b2, c2 of the shadow quadratic (float, in the inputs' precision)."""
    p, l, c, r = _arrays(p, l, c, r)
    d = l - p
    f = p - c
    return _dot(d, d), _dot(f, d), _dot(f, f) - r * r


def _roots(p, l, c, r) -> np.ndarray:
    a2, b2, c2 = coefficients(p, l, c, r)
    dsc = b2 * b2 - a2 * c2
    real = dsc >= 0
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.where(real, dsc, 0))
        s1 = (-b2 - sq) / a2
        s2 = (-b2 + sq) / a2
    return real & (((s1 > 0) & (s1 < 1)) | ((s2 > 0) & (s2 < 1)))


def _naive(p, l, c, r) -> np.ndarray:
    a2, b2, c2 = coefficients(p, l, c, r)
    return (b2 * b2 - a2 * c2 >= 0) & (b2 < 0) & (a2 + b2 > 0)


def _cross(f: np.ndarray, d: np.ndarray):
    x = f[..., 1] * d[..., 2] - f[..., 2] * d[..., 1]
    y = f[..., 2] * d[..., 0] - f[..., 0] * d[..., 2]
    z = f[..., 0] * d[..., 1] - f[..., 1] * d[..., 0]
    return x, y, z


def stable_terms(p, l, c, r):
    """The stable forms and their forward error bounds (see the module docstring)."""
    p, l, c, r = _arrays(p, l, c, r)
    d = l - p
    f = p - c
    g = l - c
    a2 = _dot(d, d)
    x, y, z = _cross(f, d)
    delta = r * r * a2 - (x * x + y * y + z * z)
    b2 = _dot(f, d)
    ab = _dot(g, d)
    fd = np.abs(f * d)
    gd = np.abs(g * d)
    xa = np.abs(f[..., 1] * d[..., 2]) + np.abs(f[..., 2] * d[..., 1])
    ya = np.abs(f[..., 2] * d[..., 0]) + np.abs(f[..., 0] * d[..., 2])
    za = np.abs(f[..., 0] * d[..., 1]) + np.abs(f[..., 1] * d[..., 0])
    err_delta = FILTER_GAMMA * (r * r * a2 + xa * xa + ya * ya + za * za)
    err_b2 = FILTER_GAMMA * fd.sum(axis=-1)
    err_ab = FILTER_GAMMA * gd.sum(axis=-1)
    diffs = np.abs(np.concatenate([d, f, g], axis=-1))
    safe = np.all((diffs == 0) | ((diffs >= SAFE_MIN) & (diffs <= SAFE_MAX)), axis=-1)
    safe &= (r >= SAFE_MIN) & (r <= SAFE_MAX)
    return delta, b2, ab, err_delta, err_b2, err_ab, safe


def _stable(p, l, c, r) -> np.ndarray:
    delta, b2, ab, *_ = stable_terms(p, l, c, r)
    return (delta >= 0) & (b2 < 0) & (ab > 0)


def exact_blocked(p, l, c, r) -> bool:
    """The three signs in exact rational arithmetic, for one configuration."""
    P = [Fraction(float(v)) for v in p]
    L = [Fraction(float(v)) for v in l]
    C = [Fraction(float(v)) for v in c]
    R = Fraction(float(r))
    d = [L[i] - P[i] for i in range(3)]
    f = [P[i] - C[i] for i in range(3)]
    a2 = sum(v * v for v in d)
    b2 = sum(f[i] * d[i] for i in range(3))
    c2 = sum(v * v for v in f) - R * R
    return b2 * b2 - a2 * c2 >= 0 and b2 < 0 and a2 + b2 > 0


def certified(p, l, c, r, *, stats: dict | None = None) -> np.ndarray:
    """The filtered predicate; ``stats`` (if given) receives the fallback count."""
    p, l, c, r = _arrays(np.asarray(p, dtype=np.float64), np.asarray(l, dtype=np.float64),
                         np.asarray(c, dtype=np.float64), np.asarray(r, dtype=np.float64))
    delta, b2, ab, e_d, e_b, e_ab, safe = stable_terms(p, l, c, r)
    d_pos, d_neg = delta > e_d, delta < -e_d
    b_neg, b_pos = b2 < -e_b, b2 > e_b
    ab_pos, ab_neg = ab > e_ab, ab < -e_ab
    sure_true = np.array(d_pos & b_neg & ab_pos, dtype=bool)
    sure_false = np.array(d_neg | b_pos | ab_neg, dtype=bool)
    out = sure_true.copy()
    undecided = ~(sure_true | sure_false) | ~np.asarray(safe)
    idx = np.argwhere(undecided)
    for k in map(tuple, idx):
        out[k] = exact_blocked(p[k], l[k], c[k], r[k])
    if stats is not None:
        stats["evaluated"] = stats.get("evaluated", 0) + int(out.size)
        stats["exact_fallbacks"] = stats.get("exact_fallbacks", 0) + len(idx)
    return out


def blocked(p, l, c, r, *, method: str = "certified") -> np.ndarray:
    """Is the open segment from P to L blocked by the sphere (C, r)?  See the module docstring.

    ``roots``, ``naive`` and ``stable`` compute in the inputs' precision
    (float32 inputs stay float32); ``certified`` is exact for float64 inputs.
    """
    if method == "roots":
        return _roots(p, l, c, r)
    if method == "naive":
        return _naive(p, l, c, r)
    if method == "stable":
        return _stable(p, l, c, r)
    if method == "certified":
        return certified(p, l, c, r)
    from .scene import SceneError

    raise SceneError(f"unknown shadow method {method!r}; choose one of {', '.join(METHODS)}")
