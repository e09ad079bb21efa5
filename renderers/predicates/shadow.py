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
  numbers.  Each sign is accepted only where a forward error bound decides
  it, and only the undecided elements fall back to exact rational arithmetic
  (Shewchuk 1997's adaptive predicates, CGAL's filtered kernels).  Three
  stages: the seed's own three quantities with a bound (:func:`stage1`,
  branch-free, so it vectorizes and costs little more than ``"naive"``); the
  stable forms with a tight bound on what stage 1 leaves; exact rationals on
  what is left after that.

Error bounds (standard model, u = 2^-53, gamma(n) = n u / (1 - n u); the
inputs are exact floats, F, D, A2, ... the exact values, f, d, a2, ... the
computed ones; Bt = sum |F_i D_i|, S = |F|^2 + r^2):

Stage 1, the quantities as printed, with bounds that need no more than they do:

* each difference d_i, f_i carries relative error <= u, each product f_i d_i
  then gamma(3), a sum of three such gamma(5): |b2 - B2| <= gamma(5) Bt,
  |a2 - A2| <= gamma(5) A2, |ff - |F|^2| <= gamma(5) |F|^2, and
  |c2 - C2| <= gamma(6) S for c2 = ff - r r;
* b2^2: (1 + gamma(5))^2 (1 + u) - 1 <= gamma(11) of Bt^2; a2 c2: gamma(12)
  of A2 S; the final subtraction one more u: |Delta - Delta_s| <= gamma(13) (Bt^2 + A2 S);
* a2 + b2: |err| <= gamma(6) (A2 + Bt);
* by Cauchy-Schwarz Bt <= |F| |D| <= (|F|^2 + A2) / 2 and Bt^2 <= |F|^2 A2, so
  the errors are at most gamma(13) A2 (2 |F|^2 + r^2), gamma(5) (|F|^2 + A2) / 2
  and gamma(6) (A2 + (|F|^2 + A2) / 2): no absolute values are needed;
* one magnitude bounds all three: with s = |F|^2 + A2 + r^2,
  A2 (2 |F|^2 + r^2) <= s^2 / 2 (since s^2 / 2 - A2 (2 |F|^2 + r^2) = ((|F|^2 - A2)^2 + r^4) / 2 + |F|^2 r^2),
  (|F|^2 + A2) / 2 <= s / 2 and A2 + (|F|^2 + A2) / 2 <= 1.5 s; the errors are at most
  gamma(13) s^2 / 2, gamma(5) s / 2 and 1.5 gamma(6) s;
* so one bound serves: with e = K s^2 + ``STAGE1_TINY`` and the witness
  t = min(Delta_s, -b2 s, (a2 + b2) s), t > e makes all three signs certain
  (blocked) and t < -e makes one of them certain against "blocked" (not
  blocked); |t| <= e is undecided.  Branch-free, and the seed's three
  comparisons become one;
* the test is computed in float64 from computed terms, which undershoot:
  s (seven roundings) by gamma(7), so e by gamma(17) against K s^2, and
  e / (s (1 + u)) (the product t's dot products take with s) by gamma(11)
  against K s; so K = max(gamma(13) / (2 (1 - gamma(17))), 1.5 gamma(6) / (1 - gamma(11))),
  the dot products' 9 u (1 + O(u)) (``STAGE1_K``: exact in rationals,
  rounded up; tested against a running error analysis of the same
  operations, :class:`renderers.effects.rounding.Running`);
* no overflow while s s is finite: a2 + |c2| <= s and |b2| <= s / 2, so every
  intermediate stays below s^2 / 2; past that e is infinite and nothing is
  decided.  Infinities and NaNs fail the strict comparison: undecided too;
* underflow: each product is then off by at most 2^-1075 absolutely, which
  the products b2 b2 and a2 c2 amplify by at most s < 2^512, so Delta_s is
  off by less than 2^-560 more and each dot product by less than 2^-1072:
  STAGE1_TINY = 2^-550 covers the first, and STAGE1_TINY / s > 2^-1062 the second.

  When the test decides, its answer *is* the exact answer of the seed's
  formula (Delta_s >= 0, b2 < 0, a2 + b2 > 0); otherwise the element is
  flagged.  This costs the seed's formula plus about ten operations, with
  no branch (the stage's timing against ``"naive"`` is in the report).

Stage 2, the stable forms:

* a cross component X = f_y d_z - f_z d_y: |X~ - X| <= gamma(4) X_abs with
  X_abs = |f_y d_z| + |f_z d_y|; its square: (2 gamma(4) + gamma(4)^2 + u)
  X_abs^2 <= gamma(9) X_abs^2; the sum of three squares adds 2u: gamma(11);
* r^2 a2 = (r r)(d.d): gamma(7) r^2 a2;
* the final subtraction u: in all |Delta~ - Delta| <= gamma(12) (r^2 a2 + sum X_abs^2);
* b2 = f.d and a2 + b2 = g.d: |err| <= gamma(6) sum |F_i D_i| (resp. |G_i D_i|);
* the bounds are computed from rounded terms, and undershoot their exact
  values: sum X_abs^2 + r^2 a2 by gamma(12), then the product by the
  constant and the sum with the underflow term by two more u, so
  ``FILTER_GAMMA = gamma(16)`` >= gamma(12) / (1 - gamma(14)) covers Delta_s;
  sum |f_i d_i| by gamma(5), so ``DOT_GAMMA`` = gamma(6) / (1 - gamma(7))
  (exact, rounded up) covers the dot products.  Both are tested against a
  running error analysis of the same operations
  (``tests/property/predicates/test_shadow_methods.py``): the analysis needs more than
  half of each, so neither has room to be halved.

Tests check both stages' bounds against exact arithmetic on every hard
family (``tests/property/predicates/test_shadow_methods.py``).  Stage 2's derivation
assumes no overflow, and underflow only as an absolute error: each product
off by at most 2^-1075, amplified by factors below 2^503 while |f|^2, a2 and
r^2 stay below 2^500 (``TINY_DELTA``, ``TINY_DOT``).  Past 2^250 in any
difference stage 2 decides nothing: those elements go exact.

Every quantity is :mod:`renderers.formulas.algebra`'s one formula (the quadratic,
Lagrange's forms), compiled with numba (:mod:`renderers.machine.jit`: one pass per
element, no temporaries), the field's standard tool for such kernels; every
method uses the same machinery, so their timings compare like with like.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from ..formulas import algebra
from ..formulas.floats import gamma, gamma_exact, rounded_up
from ..machine.jit import jit

METHODS = ("roots", "naive", "stable", "certified")


FILTER_GAMMA = gamma(16)
#: stage 2's constant for the dot products' bounds (module docstring, stage 2)
DOT_GAMMA = rounded_up(gamma_exact(6) / (1 - gamma_exact(7)))
#: stage 1's e = K s^2 + STAGE1_TINY: what the dot products need (module docstring, stage 1)
STAGE1_K = rounded_up(max(gamma_exact(13) / (2 * (1 - gamma_exact(17))),
                          Fraction(3, 2) * gamma_exact(6) / (1 - gamma_exact(11))))
#: inputs whose differences exceed 2^250 skip the filter: every intermediate stays below 2^1003, no overflow
SAFE_MAX = 2.0**250
#: absolute error of gradual underflow (each product off by <= 2^-1075, amplified by factors <= 2^503)
TINY_DELTA, TINY_DOT = 2.0**-560, 2.0**-1072
#: stage 1's absolute term for gradual underflow (module docstring, stage 1)
STAGE1_TINY = 2.0**-550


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
# Kernels: every quantity is renderers.formulas.algebra's one formula, compiled
# ---------------------------------------------------------------------------------------


@jit(inline="always")
def _xyz(P, L, C):
    """Flat views of the (n, 3) arrays, read through :func:`_row`.

    Indexed as ``A[i, k]``, a row's stride is the array's run-time shape, and
    LLVM vectorizes such a loop only for a speculated stride of one element,
    which an (n, 3) array never has: the loop ran scalar.  With the stride a
    constant 3, the loads are interleaved groups and the loop vectorizes.
    """
    return P.reshape(P.size), L.reshape(L.size), C.reshape(C.size)


@jit(inline="always")
def _row(A, i):
    """Row i of a flat view from :func:`_xyz`."""
    return (A[3 * i], A[3 * i + 1], A[3 * i + 2])


@jit(inline="always")
def _quadratic(P, L, C, R, i):
    return algebra.segment_quadratic(_row(P, i), _row(L, i), _row(C, i), R[i])


@jit(inline="always")
def roots_blocked(q):
    """The explicit roots s = (-b2 -+ sqrt(Delta_s)) / a2 of the segment's quadratic: blocked when one is in (0, 1)."""
    dsc = algebra.discriminant(q)
    hit = False
    if dsc >= 0:
        sq = np.sqrt(dsc)
        s1 = (-q.b - sq) / q.a
        s2 = (-q.b + sq) / q.a
        hit = (s1 > 0 and s1 < 1) or (s2 > 0 and s2 < 1)
    return hit


@jit
def _roots_kernel(P, L, C, R, out):
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        out[i] = roots_blocked(_quadratic(P, L, C, R, i))


@jit
def _naive_kernel(P, L, C, R, out):
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        q = _quadratic(P, L, C, R, i)
        out[i] = algebra.shadow_signs(algebra.discriminant(q), q.b, q.a + q.b)


@jit(inline="always")
def _stable_at(P, L, C, R, i):
    """Stable Delta_s, b2, a2 + b2 for element i (algebra.stable_terms)."""
    return algebra.stable_terms(_row(P, i), _row(L, i), _row(C, i), R[i])


@jit(inline="always")
def _stable_one(P, L, C, R, i):
    """:func:`_stable_at`'s terms and their stage-2 error bounds for element i."""
    p, l, c = _row(P, i), _row(L, i), _row(C, i)
    st = _stable_at(P, L, C, R, i)
    d = algebra.sub(l, p)
    f = algebra.sub(p, c)
    g = algebra.sub(l, c)
    xa = abs(f[1] * d[2]) + abs(f[2] * d[1])
    ya = abs(f[2] * d[0]) + abs(f[0] * d[2])
    za = abs(f[0] * d[1]) + abs(f[1] * d[0])
    e_d = R[i] * R[i] * algebra.dot(d, d) + xa * xa + ya * ya + za * za
    e_b = abs(f[0] * d[0]) + abs(f[1] * d[1]) + abs(f[2] * d[2])
    e_ab = abs(g[0] * d[0]) + abs(g[1] * d[1]) + abs(g[2] * d[2])
    return (st.delta_s, st.b2, st.ab, FILTER_GAMMA * e_d + TINY_DELTA, DOT_GAMMA * e_b + TINY_DOT,
            DOT_GAMMA * e_ab + TINY_DOT)


@jit
def _stable_kernel(P, L, C, R, out):
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):  # the terms alone: the unread bounds of _stable_one keep LLVM from vectorizing
        st = _stable_at(P, L, C, R, i)
        out[i] = algebra.shadow_signs(st.delta_s, st.b2, st.ab)


@jit
def _bounds_kernel(P, L, C, R, vals, errs):
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        delta, b2, ab, e_d, e_b, e_ab = _stable_one(P, L, C, R, i)
        vals[i, 0], vals[i, 1], vals[i, 2] = delta, b2, ab
        errs[i, 0], errs[i, 1], errs[i, 2] = e_d, e_b, e_ab


@jit(inline="always")
def _stage1_terms(px, py, pz, lx, ly, lz, cx, cy, cz, r):
    """Stage 1's values (Delta_s as printed, b2, a2 + b2), the magnitude s and the one bound e.

    Delta_s = b2^2 - a2 (|f|^2 - r^2), b2 = f.d and a2 + b2 are algebra's one
    quadratic; s = |f|^2 + a2 + r^2 and e = K s^2 + STAGE1_TINY as in the
    module docstring's stage 1.
    """
    p = (px, py, pz)
    q = algebra.segment_quadratic(p, (lx, ly, lz), (cx, cy, cz), r)
    f = algebra.sub(p, (cx, cy, cz))
    s = algebra.dot(f, f) + q.a + r * r
    return algebra.discriminant(q), q.b, q.a + q.b, s, (s * s) * STAGE1_K + STAGE1_TINY


@jit(inline="always")
def _stage1_witness(delta, b2, ab, s):
    """t = min(Delta_s, -b2 s, (a2 + b2) s): positive exactly when all three signs say "blocked".

    |t| > e decides the predicate: t > e makes all three signs certain, and
    t < -e makes one sign certain that says "not blocked" (module docstring).
    """
    return min(delta, min(-b2, ab) * s)


@jit(inline="always")
def stage1(px, py, pz, lx, ly, lz, cx, cy, cz, r):
    """The certified filter's first stage for one segment, branch-free: (decided, blocked).

    Where ``decided``, ``blocked`` is the exact answer; elsewhere the smallest of
    Delta_s, -b2 s and (a2 + b2) s lies within the bound e of 0 and ``blocked``
    is False.  The fused renderer's kernel calls this very function (:mod:`renderers.symbolic.fused`).
    """
    delta, b2, ab, s, e = _stage1_terms(px, py, pz, lx, ly, lz, cx, cy, cz, r)
    t = _stage1_witness(delta, b2, ab, s)
    return abs(t) > e, t > e


@jit(inline="always")
def _stage1_terms_at(P, L, C, R, i):
    (px, py, pz), (lx, ly, lz), (cx, cy, cz) = _row(P, i), _row(L, i), _row(C, i)
    return _stage1_terms(px, py, pz, lx, ly, lz, cx, cy, cz, R[i])


@jit(inline="always")
def _stage1_at(P, L, C, R, i):
    (px, py, pz), (lx, ly, lz), (cx, cy, cz) = _row(P, i), _row(L, i), _row(C, i)
    return stage1(px, py, pz, lx, ly, lz, cx, cy, cz, R[i])


@jit
def _filter_kernel(P, L, C, R, out):
    """Stage 1 over arrays (vectorizes): the answers, and how many it could not decide."""
    n = 0
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        decided, blocked = _stage1_at(P, L, C, R, i)
        out[i] = blocked
        n += not decided
    return n


@jit
def _undecided_kernel(P, L, C, R, idx):
    """The indices stage 1 could not decide (run only when there are some: usually there are none)."""
    n = 0
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        decided, _blocked = _stage1_at(P, L, C, R, i)
        if not decided:
            idx[n] = i
            n += 1
    return n


@jit
def _stage1_bounds_kernel(P, L, C, R, vals, errs, in_range):
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        delta, b2, ab, s, e = _stage1_terms_at(P, L, C, R, i)
        vals[i, 0], vals[i, 1], vals[i, 2] = delta, b2, ab
        errs[i, 0], errs[i, 1], errs[i, 2] = e, e / s, e / s
        in_range[i] = np.isfinite(e)


@jit(inline="always")
def _spread(P, L, C, R, i):
    """The largest |difference| the stable forms take, and r: past SAFE_MAX they could overflow."""
    p, l, c = _row(P, i), _row(L, i), _row(C, i)
    return max(abs(R[i]), abs(l[0] - p[0]), abs(l[1] - p[1]), abs(l[2] - p[2]),
               abs(p[0] - c[0]), abs(p[1] - c[1]), abs(p[2] - c[2]))


@jit
def _refine_kernel(P, L, C, R, idx, out, left):
    """Stage 2 on the flagged indices: the tight bounds of the module docstring."""
    n_left = 0
    P, L, C = _xyz(P, L, C)
    for j in range(idx.shape[0]):
        i = idx[j]
        delta, b2, ab, e_d, e_b, e_ab = _stable_one(P, L, C, R, i)
        sure_true = (delta > e_d) and (b2 < -e_b) and (ab > e_ab)
        sure_false = (delta < -e_d) or (b2 > e_b) or (ab < -e_ab)
        out[i] = sure_true
        if _spread(P, L, C, R, i) > SAFE_MAX or not (sure_true or sure_false):
            left[n_left] = i
            n_left += 1
    return n_left


@jit
def _delta_sign_kernel(P, L, C, R, mode, out, undecided):
    """sign(Delta_s): mode 0 naive, 1 stable, 2 certified (undecided indices returned for exact)."""
    n_undecided = 0
    P, L, C = _xyz(P, L, C)
    for i in range(R.shape[0]):
        if mode == 0:
            v = algebra.discriminant(_quadratic(P, L, C, R, i))
            out[i] = (v > 0) - (v < 0)
            continue
        delta, _b2, _ab, e_d, _eb, _eab = _stable_one(P, L, C, R, i)
        if mode == 1:
            out[i] = (delta > 0) - (delta < 0)
            continue
        out[i] = (delta > e_d) * 1 - (delta < -e_d) * 1
        if out[i] == 0 or _spread(P, L, C, R, i) > SAFE_MAX:
            undecided[n_undecided] = i
            n_undecided += 1
    return n_undecided


# ---------------------------------------------------------------------------------------
# Public functions
# ---------------------------------------------------------------------------------------


def _common_scale(values) -> list[int]:
    """The floats, each times 2^k for the least k that makes every one of them an integer: exact, and one factor
    for all (a float is an integer over a power of two)."""
    ratios = [float(v).as_integer_ratio() for v in values]
    k = max(den.bit_length() - 1 for _, den in ratios)
    return [num << (k - (den.bit_length() - 1)) for num, den in ratios]


def _exact_quadratic(p, l, c, r) -> algebra.Quadratic:
    """(a2, b2, c2) of one configuration, exactly, times 2^(2k) for one k >= 0: the one formula run on Python
    integers (every input times 2^k, :func:`_common_scale`).  Each coefficient is homogeneous of degree 2 in the
    inputs, so the signs the predicate reads (of a2 + b2 and b2, degree 2; of Delta_s, degree 4) are those of the
    rational coefficients: the same answers as in Fraction arithmetic, without a gcd at every operation."""
    px, py, pz, lx, ly, lz, cx, cy, cz, rr = _common_scale([*np.ravel(p), *np.ravel(l), *np.ravel(c), r])
    return algebra.segment_quadratic((px, py, pz), (lx, ly, lz), (cx, cy, cz), rr)


def exact_blocked(p, l, c, r) -> bool:
    """The three signs in exact arithmetic, for one configuration."""
    q = _exact_quadratic(p, l, c, r)
    return bool(algebra.shadow_signs(algebra.discriminant(q), q.b, q.a + q.b))


def certified_one(p, l, c, r) -> bool:
    """The certified predicate for one segment, in scalars: stage 1, and exact arithmetic where it cannot decide.

    For renderers that walk one segment at a time (the numeric loop): the same answers as :func:`certified`,
    the exact ones for the float inputs, at the cost of one compiled stage-1 call where stage 1 decides.
    """
    decided, hit = stage1(p[0], p[1], p[2], l[0], l[1], l[2], c[0], c[1], c[2], r)
    return bool(hit) if decided else exact_blocked(p, l, c, r)


def exact_delta_sign(p, l, c, r) -> int:
    """sign(Delta_s) in exact arithmetic, for one configuration."""
    v = algebra.discriminant(_exact_quadratic(p, l, c, r))
    return (v > 0) - (v < 0)


DELTA_MODES = {"naive": 0, "stable": 1, "certified": 2}


def delta_sign(p, l, c, r, *, method: str = "certified", stats: dict | None = None) -> np.ndarray:
    """sign(Delta_s) as int8: the tangency test alone (the camera's hit test is this with P = E).

    ``naive`` and ``stable`` compute in the inputs' precision; ``certified`` is
    exact for float64 inputs (undecided elements, a zero included, go exact).
    """
    if method not in DELTA_MODES:
        raise InvalidArgument(f"unknown discriminant method {method!r}; choose one of {', '.join(DELTA_MODES)}")
    mode = DELTA_MODES[method]
    if mode == 2:
        p, l, c, r = (np.asarray(v, dtype=np.float64) for v in (p, l, c, r))
    P, L, C, R, shape = _flat(p, l, c, r)
    out = np.empty(P.shape[0], dtype=np.int8)
    undecided = np.empty(P.shape[0] if mode == 2 else 0, dtype=np.int64)
    n = _delta_sign_kernel(P, L, C, R, mode, out, undecided)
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
    _bounds_kernel(P, L, C, R, vals, errs)
    return vals.reshape(shape + (3,)), errs.reshape(shape + (3,))


def stage1_terms(p, l, c, r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stage 1's values (Delta_s as printed, b2, a2 + b2), the bounds it holds them to, and where it may decide.

    The bounds are e, e / s, e / s (the kernel compares min(|b2|, |a2 + b2|) s
    with e, which is the same test without a division); where e is not finite
    (s s overflows) stage 1 decides nothing.
    """
    P, L, C, R, shape = _flat(np.asarray(p, dtype=np.float64), l, c, r)
    vals = np.empty((P.shape[0], 3))
    errs = np.empty((P.shape[0], 3))
    in_range = np.empty(P.shape[0], dtype=np.bool_)
    _stage1_bounds_kernel(P, L, C, R, vals, errs, in_range)
    return vals.reshape(shape + (3,)), errs.reshape(shape + (3,)), in_range.reshape(shape)


def certified(p, l, c, r, *, stats: dict | None = None) -> np.ndarray:
    """The filtered predicate; ``stats`` (if given) receives the exact-fallback count."""
    f64 = np.float64
    P, L, C, R, shape = _flat(np.asarray(p, dtype=f64), np.asarray(l, dtype=f64), np.asarray(c, dtype=f64),
                              np.asarray(r, dtype=f64))
    out = np.empty(P.shape[0], dtype=np.bool_)
    n_flagged = _filter_kernel(P, L, C, R, out)
    flagged = np.empty(n_flagged, dtype=np.int64)
    if n_flagged:
        _undecided_kernel(P, L, C, R, flagged)
    left = np.empty(flagged.shape[0], dtype=np.int64)
    n_left = _refine_kernel(P, L, C, R, flagged, out, left) \
        if flagged.size else 0
    for i in left[:n_left]:
        out[i] = exact_blocked(P[i], L[i], C[i], R[i])
    if stats is not None:
        stats["evaluated"] = stats.get("evaluated", 0) + int(P.shape[0])
        stats["refined"] = stats.get("refined", 0) + int(flagged.size)
        stats["exact_fallbacks"] = stats.get("exact_fallbacks", 0) + int(n_left)
    return out.reshape(shape)


_KERNELS = {"roots": _roots_kernel, "naive": _naive_kernel, "stable": _stable_kernel}


def lit(p, l, centers, radii, *, method: str = "certified", stats: dict | None = None) -> np.ndarray:
    """Cell 8(a), the for-all is a product: is each point lit by L past every blocker?

    lit = prod_j (1 - shadowed_j) over the blockers (C_j, r_j), each factor
    Theorem 3.1's predicate (:func:`blocked` in the chosen formulation), the
    product taken as the running AND the renderers use (0/1 masks multiply as
    they AND).  ``p`` is (n, 3), ``l`` (3,), ``centers`` (k, 3), ``radii`` (k,);
    with no blocker every point is lit.  Proved in :mod:`theorems.for_all_product`.
    """
    p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
    out = np.ones(p.shape[0], dtype=bool)
    for c, r in zip(np.asarray(centers, dtype=np.float64).reshape(-1, 3), np.asarray(radii, dtype=np.float64).ravel(),
                    strict=True):
        shadowed = certified(p, l, c, r, stats=stats) if method == "certified" else blocked(p, l, c, r, method=method)
        out &= ~shadowed
    return out


def blocked(p, l, c, r, *, method: str = "certified") -> np.ndarray:
    """Is the open segment from P to L blocked by the sphere (C, r)?  See the module docstring.

    ``roots``, ``naive`` and ``stable`` compute in the inputs' precision
    (float32 inputs stay float32); ``certified`` is exact for float64 inputs.
    """
    if method == "certified":
        return certified(p, l, c, r)
    if method not in _KERNELS:
        raise InvalidArgument(f"unknown shadow method {method!r}; choose one of {', '.join(METHODS)}")
    P, L, C, R, shape = _flat(p, l, c, r)
    out = np.empty(P.shape[0], dtype=np.bool_)
    _KERNELS[method](P, L, C, R, out)
    return out.reshape(shape)


def coefficients(p, l, c, r) -> algebra.Quadratic:
    """a2, b2, c2 of the shadow quadratic with numpy (in the inputs' precision); arrays of shape (..., 3)."""
    p, l, c, r = (np.asarray(v) for v in (p, l, c, r))

    def comps(v):
        return tuple(v[..., k] for k in range(3))

    return algebra.segment_quadratic(comps(p), comps(l), comps(c), r)
