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
  large terms, by Lagrange's identity |f|^2 |d|^2 - (f.d)^2 = |f x d|^2
  (proved in :mod:`theorems.shadow_predicate`)::

      Delta_s = r^2 a2 - |f x d|^2,     a2 + b2 = g.d

* ``"certified"``: exactly right for the float inputs taken as exact real
  numbers.  The stable forms are evaluated in float64 with a forward error
  bound; every sign the bound decides is accepted, and only the undecided
  elements fall back to exact rational arithmetic (Shewchuk 1997's adaptive
  predicates, CGAL's filtered kernels).  Three stages: a branch-free pass with
  a cheap bound (:func:`_filter_kernel`, which vectorizes), the tight bound
  below on what it flags, then exact rationals on what is left.

Error bound of the certified filter (standard model, u = 2^-53, gamma(n) =
n u / (1 - n u); the inputs are exact floats):

* each difference d_i, f_i, g_i carries relative error <= u;
* a cross component X = f_y d_z - f_z d_y: |X~ - X| <= gamma(4) X_abs with
  X_abs = |f_y d_z| + |f_z d_y|; its square: (2 gamma(4) + gamma(4)^2 + u)
  X_abs^2 <= gamma(9) X_abs^2; the sum of three squares adds 2u: gamma(11);
* r^2 a2 = (r r)(d.d): gamma(7) r^2 a2;
* the final subtraction u: in all |Delta~ - Delta| <= gamma(12) (r^2 a2 + sum X_abs^2);
* b2 = f.d and a2 + b2 = g.d: |err| <= gamma(6) sum |f_i d_i| (resp. |g_i d_i|).

The bound is itself computed in float64 from the rounded terms, which can
undershoot the exact magnitudes by a relative gamma(4); ``FILTER_GAMMA =
gamma(16)`` covers the derivation and that.  A test checks the bound against
exact arithmetic on every hard family (``tests/property/test_shadow_methods.py``).
The derivation assumes no underflow or overflow: elements whose nonzero
differences fall outside [2^-250, 2^250] (so a degree-4 term could leave the
normal range) skip the filter and go exact.

The loops are compiled with numba (one pass per element, no temporaries), the
field's standard tool for such kernels; every method uses the same machinery so
their timings compare like with like.
"""

from __future__ import annotations

from fractions import Fraction

import numba
import numpy as np

METHODS = ("roots", "naive", "stable", "certified")

U = 2.0**-53


def gamma(n: int) -> float:
    return n * U / (1.0 - n * U)


FILTER_GAMMA = gamma(16)
#: inputs whose differences exceed 2^250 skip the filter: every intermediate stays below 2^1003, no overflow
SAFE_MAX = 2.0**250
#: absolute error of gradual underflow (each product off by <= 2^-1075, amplified by factors <= 2^503)
TINY_DELTA, TINY_DOT = 2.0**-560, 2.0**-1072

_JIT = dict(nopython=True, cache=True, nogil=True, error_model="numpy")  # IEEE division, as numpy


def _flat(p, l, c, r):
    """Broadcast to (n, 3) and (n,) contiguous arrays of one float dtype; return the shape too."""
    p, l, c, r = (np.asarray(v) for v in (p, l, c, r))
    dtype = np.result_type(p, l, c, r, np.float32)
    shape = np.broadcast_shapes(p.shape[:-1], l.shape[:-1], c.shape[:-1], r.shape)
    n = int(np.prod(shape, dtype=np.int64))

    def vec(v):
        return np.ascontiguousarray(np.broadcast_to(v.astype(dtype, copy=False), shape + (3,)).reshape(n, 3))

    rr = np.ascontiguousarray(np.broadcast_to(r.astype(dtype, copy=False), shape).reshape(n))
    return vec(p), vec(l), vec(c), rr, shape


# ---------------------------------------------------------------------------------------
# Kernels
# ---------------------------------------------------------------------------------------


@numba.jit(**_JIT)
def _roots_kernel(P, L, C, R, out):
    for i in range(P.shape[0]):
        dx, dy, dz = L[i, 0] - P[i, 0], L[i, 1] - P[i, 1], L[i, 2] - P[i, 2]
        fx, fy, fz = P[i, 0] - C[i, 0], P[i, 1] - C[i, 1], P[i, 2] - C[i, 2]
        a2 = dx * dx + dy * dy + dz * dz
        b2 = fx * dx + fy * dy + fz * dz
        c2 = fx * fx + fy * fy + fz * fz - R[i] * R[i]
        dsc = b2 * b2 - a2 * c2
        hit = False
        if dsc >= 0:
            sq = np.sqrt(dsc)
            s1 = (-b2 - sq) / a2
            s2 = (-b2 + sq) / a2
            hit = (s1 > 0 and s1 < 1) or (s2 > 0 and s2 < 1)
        out[i] = hit


@numba.jit(**_JIT)
def _naive_kernel(P, L, C, R, out):
    for i in range(P.shape[0]):
        dx, dy, dz = L[i, 0] - P[i, 0], L[i, 1] - P[i, 1], L[i, 2] - P[i, 2]
        fx, fy, fz = P[i, 0] - C[i, 0], P[i, 1] - C[i, 1], P[i, 2] - C[i, 2]
        a2 = dx * dx + dy * dy + dz * dz
        b2 = fx * dx + fy * dy + fz * dz
        c2 = fx * fx + fy * fy + fz * fz - R[i] * R[i]
        out[i] = (b2 * b2 - a2 * c2 >= 0) and (b2 < 0) and (a2 + b2 > 0)


@numba.jit(**_JIT)
def _stable_one(P, L, C, R, i):
    """Stable Delta_s, b2, a2 + b2 and their error bounds for element i."""
    dx, dy, dz = L[i, 0] - P[i, 0], L[i, 1] - P[i, 1], L[i, 2] - P[i, 2]
    fx, fy, fz = P[i, 0] - C[i, 0], P[i, 1] - C[i, 1], P[i, 2] - C[i, 2]
    gx, gy, gz = L[i, 0] - C[i, 0], L[i, 1] - C[i, 1], L[i, 2] - C[i, 2]
    r = R[i]
    a2 = dx * dx + dy * dy + dz * dz
    x1, x2 = fy * dz, fz * dy
    y1, y2 = fz * dx, fx * dz
    z1, z2 = fx * dy, fy * dx
    cx, cy, cz = x1 - x2, y1 - y2, z1 - z2
    ra = r * r * a2
    delta = ra - (cx * cx + cy * cy + cz * cz)
    b2 = fx * dx + fy * dy + fz * dz
    ab = gx * dx + gy * dy + gz * dz
    xa, ya, za = abs(x1) + abs(x2), abs(y1) + abs(y2), abs(z1) + abs(z2)
    e_d = ra + xa * xa + ya * ya + za * za
    e_b = abs(fx * dx) + abs(fy * dy) + abs(fz * dz)
    e_ab = abs(gx * dx) + abs(gy * dy) + abs(gz * dz)
    return delta, b2, ab, e_d, e_b, e_ab


@numba.jit(**_JIT)
def _stable_kernel(P, L, C, R, out):
    for i in range(P.shape[0]):
        delta, b2, ab, _e1, _e2, _e3 = _stable_one(P, L, C, R, i)
        out[i] = (delta >= 0) and (b2 < 0) and (ab > 0)


@numba.jit(**_JIT)
def _bounds_kernel(P, L, C, R, g, vals, errs):
    for i in range(P.shape[0]):
        delta, b2, ab, e_d, e_b, e_ab = _stable_one(P, L, C, R, i)
        vals[i, 0], vals[i, 1], vals[i, 2] = delta, b2, ab
        errs[i, 0], errs[i, 1], errs[i, 2] = g * e_d + TINY_DELTA, g * e_b + TINY_DOT, g * e_ab + TINY_DOT


@numba.jit(**_JIT)
def _filter_kernel(P, L, C, R, g, hi2, tiny_delta, tiny_dot, out, flag):
    """Stage 1, branch-free so it vectorizes: the stable Delta_s with a cheap bound.

    Sum_i X_abs,i^2 <= 2 |f|^2 |d|^2, so e_d = g (r^2 a2 + 2 |f|^2 a2) bounds the
    error of Delta_s; a2 + b2 is formed as a2 + b2, bounded by g (a2 + sum|f_i d_i|).
    ``flag`` marks what this stage cannot decide (or any |f|^2, a2, r^2 above 2^500).
    """
    for i in range(P.shape[0]):
        dx, dy, dz = L[i, 0] - P[i, 0], L[i, 1] - P[i, 1], L[i, 2] - P[i, 2]
        fx, fy, fz = P[i, 0] - C[i, 0], P[i, 1] - C[i, 1], P[i, 2] - C[i, 2]
        r = R[i]
        rr = r * r
        a2 = dx * dx + dy * dy + dz * dz
        ff = fx * fx + fy * fy + fz * fz
        p0, p1, p2 = fx * dx, fy * dy, fz * dz
        b2 = p0 + p1 + p2
        babs = abs(p0) + abs(p1) + abs(p2)
        e_b = g * babs + tiny_dot
        ab = a2 + b2
        e_ab = e_b + g * a2
        cx, cy, cz = fy * dz - fz * dy, fz * dx - fx * dz, fx * dy - fy * dx
        ra = rr * a2
        delta = ra - (cx * cx + cy * cy + cz * cz)
        e_d = g * (ra + 2.0 * ff * a2) + tiny_delta
        sure_true = (delta > e_d) & (b2 < -e_b) & (ab > e_ab)
        sure_false = (delta < -e_d) | (b2 > e_b) | (ab < -e_ab)
        out[i] = sure_true
        flag[i] = (not (sure_true | sure_false)) | (max(max(ff, a2), rr) > hi2)


@numba.jit(**_JIT)
def _refine_kernel(P, L, C, R, idx, g, hi, tiny_delta, tiny_dot, out, left):
    """Stage 2 on the flagged indices: the tight bounds of the module docstring."""
    n_left = 0
    for j in range(idx.shape[0]):
        i = idx[j]
        delta, b2, ab, e_d, e_b, e_ab = _stable_one(P, L, C, R, i)
        m = max(abs(R[i]), abs(L[i, 0] - P[i, 0]), abs(L[i, 1] - P[i, 1]), abs(L[i, 2] - P[i, 2]),
                abs(P[i, 0] - C[i, 0]), abs(P[i, 1] - C[i, 1]), abs(P[i, 2] - C[i, 2]))
        e_d = g * e_d + tiny_delta
        e_b = g * e_b + tiny_dot
        e_ab = g * e_ab + tiny_dot
        sure_true = (delta > e_d) and (b2 < -e_b) and (ab > e_ab)
        sure_false = (delta < -e_d) or (b2 > e_b) or (ab < -e_ab)
        out[i] = sure_true
        if m > hi or not (sure_true or sure_false):
            left[n_left] = i
            n_left += 1
    return n_left


@numba.jit(**_JIT)
def _delta_sign_kernel(P, L, C, R, mode, g, hi, tiny, out, undecided):
    """sign(Delta_s): mode 0 naive, 1 stable, 2 certified (undecided indices returned for exact)."""
    n_undecided = 0
    for i in range(P.shape[0]):
        if mode == 0:
            dx, dy, dz = L[i, 0] - P[i, 0], L[i, 1] - P[i, 1], L[i, 2] - P[i, 2]
            fx, fy, fz = P[i, 0] - C[i, 0], P[i, 1] - C[i, 1], P[i, 2] - C[i, 2]
            a2 = dx * dx + dy * dy + dz * dz
            b2 = fx * dx + fy * dy + fz * dz
            c2 = fx * fx + fy * fy + fz * fz - R[i] * R[i]
            v = b2 * b2 - a2 * c2
            out[i] = (v > 0) - (v < 0)
            continue
        delta, _b2, _ab, e_d, _eb, _eab = _stable_one(P, L, C, R, i)
        if mode == 1:
            out[i] = (delta > 0) - (delta < 0)
            continue
        m = max(abs(R[i]), abs(L[i, 0] - P[i, 0]), abs(L[i, 1] - P[i, 1]), abs(L[i, 2] - P[i, 2]),
                abs(P[i, 0] - C[i, 0]), abs(P[i, 1] - C[i, 1]), abs(P[i, 2] - C[i, 2]))
        e_d = g * e_d + tiny
        out[i] = (delta > e_d) * 1 - (delta < -e_d) * 1
        if out[i] == 0 or m > hi:
            undecided[n_undecided] = i
            n_undecided += 1
    return n_undecided


# ---------------------------------------------------------------------------------------
# Public functions
# ---------------------------------------------------------------------------------------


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


def exact_delta_sign(p, l, c, r) -> int:
    """sign(Delta_s) in exact rational arithmetic, for one configuration."""
    P = [Fraction(float(v)) for v in p]
    L = [Fraction(float(v)) for v in l]
    C = [Fraction(float(v)) for v in c]
    R = Fraction(float(r))
    d = [L[i] - P[i] for i in range(3)]
    f = [P[i] - C[i] for i in range(3)]
    v = sum(f[i] * d[i] for i in range(3)) ** 2 - sum(x * x for x in d) * (sum(x * x for x in f) - R * R)
    return (v > 0) - (v < 0)


DELTA_MODES = {"naive": 0, "stable": 1, "certified": 2}


def delta_sign(p, l, c, r, *, method: str = "certified", stats: dict | None = None) -> np.ndarray:
    """sign(Delta_s) as int8: the tangency test alone (the camera's hit test is this with P = E).

    ``naive`` and ``stable`` compute in the inputs' precision; ``certified`` is
    exact for float64 inputs (undecided elements, a zero included, go exact).
    """
    if method not in DELTA_MODES:
        from .scene import SceneError

        raise SceneError(f"unknown discriminant method {method!r}; choose one of {', '.join(DELTA_MODES)}")
    mode = DELTA_MODES[method]
    if mode == 2:
        p, l, c, r = (np.asarray(v, dtype=np.float64) for v in (p, l, c, r))
    P, L, C, R, shape = _flat(p, l, c, r)
    out = np.empty(P.shape[0], dtype=np.int8)
    undecided = np.empty(P.shape[0] if mode == 2 else 0, dtype=np.int64)
    n = _delta_sign_kernel(P, L, C, R, mode, FILTER_GAMMA, SAFE_MAX, TINY_DELTA, out, undecided)
    for i in undecided[:n]:
        out[i] = exact_delta_sign(P[i], L[i], C[i], R[i])
    if stats is not None:
        stats["evaluated"] = stats.get("evaluated", 0) + int(P.shape[0])
        stats["exact_fallbacks"] = stats.get("exact_fallbacks", 0) + int(n)
    return out.reshape(shape)


def stable_terms(p, l, c, r) -> tuple[np.ndarray, np.ndarray]:
    """The certified filter's values (Delta_s, b2, a2 + b2) and error bounds, shape (..., 3) each."""
    P, L, C, R, shape = _flat(np.asarray(p, dtype=np.float64), l, c, r)
    vals = np.empty((P.shape[0], 3))
    errs = np.empty((P.shape[0], 3))
    _bounds_kernel(P, L, C, R, FILTER_GAMMA, vals, errs)
    return vals.reshape(shape + (3,)), errs.reshape(shape + (3,))


def certified(p, l, c, r, *, stats: dict | None = None) -> np.ndarray:
    """The filtered predicate; ``stats`` (if given) receives the exact-fallback count."""
    f64 = np.float64
    P, L, C, R, shape = _flat(np.asarray(p, dtype=f64), np.asarray(l, dtype=f64), np.asarray(c, dtype=f64),
                              np.asarray(r, dtype=f64))
    out = np.empty(P.shape[0], dtype=np.bool_)
    flag = np.empty(P.shape[0], dtype=np.bool_)
    _filter_kernel(P, L, C, R, FILTER_GAMMA, SAFE_MAX * SAFE_MAX, TINY_DELTA, TINY_DOT, out, flag)
    flagged = np.flatnonzero(flag)
    left = np.empty(flagged.shape[0], dtype=np.int64)
    n_left = _refine_kernel(P, L, C, R, flagged, FILTER_GAMMA, SAFE_MAX, TINY_DELTA, TINY_DOT, out, left) \
        if flagged.size else 0
    for i in left[:n_left]:
        out[i] = exact_blocked(P[i], L[i], C[i], R[i])
    if stats is not None:
        stats["evaluated"] = stats.get("evaluated", 0) + int(P.shape[0])
        stats["refined"] = stats.get("refined", 0) + int(flagged.size)
        stats["exact_fallbacks"] = stats.get("exact_fallbacks", 0) + int(n_left)
    return out.reshape(shape)


_KERNELS = {"roots": _roots_kernel, "naive": _naive_kernel, "stable": _stable_kernel}


def blocked(p, l, c, r, *, method: str = "certified") -> np.ndarray:
    """Is the open segment from P to L blocked by the sphere (C, r)?  See the module docstring.

    ``roots``, ``naive`` and ``stable`` compute in the inputs' precision
    (float32 inputs stay float32); ``certified`` is exact for float64 inputs.
    """
    if method == "certified":
        return certified(p, l, c, r)
    if method not in _KERNELS:
        from .scene import SceneError

        raise SceneError(f"unknown shadow method {method!r}; choose one of {', '.join(METHODS)}")
    P, L, C, R, shape = _flat(p, l, c, r)
    out = np.empty(P.shape[0], dtype=np.bool_)
    _KERNELS[method](P, L, C, R, out)
    return out.reshape(shape)


def coefficients(p, l, c, r):
    """a2, b2, c2 of the shadow quadratic with numpy (in the inputs' precision)."""
    p, l, c, r = (np.asarray(v) for v in (p, l, c, r))
    d = l - p
    f = p - c
    return (d * d).sum(-1), (f * d).sum(-1), (f * f).sum(-1) - r * r
