"""The standing assumptions (chapter §2), checked exactly, and the limits of what float64 can render.

The theorems are exact under the assumptions, so the check is exact too: the
float inputs are exact rationals, and every comparison below is decided for
those rationals.  Each is first tried in float64 with a forward error bound
(Shewchuk's filtered predicates, as in :mod:`renderers.predicates.shadow`), vectorized over
all pairs, and decided in exact rational arithmetic wherever the bound cannot
decide it: a tangency, a light on a skin, an overlap of one ulp, or a scale
where squares underflow or overflow.

Squared distances: for rows p, q and s = sum of +-s_k, sign(|p - q|^2 - s^2).
Each difference p_i - q_i carries u, its square gamma(3), the sum of three
gamma(5) of d2 = |p - q|^2; s carries u, its square gamma(3) of S^2 with
S = sum |s_k|; the subtraction one more u.  So |v~ - v| <= gamma(6) (d2 + S^2),
and the filter decides when |v~| > gamma(8) (d2~ + S~^2), computed in float
(which undershoots by at most gamma(2)), while d2 + S^2 lies in [2^-900, 2^900]
so that no square underflows past an absolute 2^-1074, far inside the bound,
and none overflows.

Limits: a scene is refused, with the bound named, when float64 cannot render it
right (:func:`code_size`, :func:`length_range`, :func:`angular_size`): its
chamber code needs more than 63 bits; its lengths cannot all be brought within
2^+-240 by a power of two (:meth:`renderers.scene.model.Scene.normalized`), so that
the degree-4 quantities Delta and Delta_s stay inside float64's range; or a
sphere subtends so small an angle from the camera that the float hit test's
rounding exceeds its whole discriminant.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from fractions import Fraction
from numbers import Real
from typing import Any, Protocol

import numpy as np

from ..errors import Violation, shown
from ..formulas.chambers import CODE_BITS, code_bits
from ..formulas.floats import gamma
from ..machine.memory import rows_per_block


class SceneLike(Protocol):
    """What the checks read of a scene: :class:`renderers.scene.model.Scene`, which imports this module (so this
    module names it only by the fields it reads, and the import graph has no circle)."""

    @property
    def e(self) -> float: ...

    @property
    def spheres(self) -> tuple: ...

    @property
    def lights(self) -> tuple: ...

    @property
    def shading(self) -> Any: ...

    @property
    def eye(self) -> tuple[float, float, float]: ...

SHADING_MODELS = ("blinn", "phong")
#: the largest colour component or shading coefficient accepted.  A pixel's colour is a sum over at most 64
#: lights (the chamber code's bits) of products of at most four of these (light colour, coefficient, material,
#: ambient) with geometric factors of magnitude at most 1, so below 64 * 2^256, far from overflow; a larger
#: value (a light of colour 1e308) would overflow to inf in float64 and be drawn wrong by every method
COLOUR_MAX = 2.0**64
#: a sphere whose angular radius from the camera, r / |E - C|, is below this cannot be rendered in float64
MIN_ANGULAR_RADIUS = 1e-7
#: Delta and Delta_s are of degree 4 in the lengths: within 2^+-240 every such product stays inside 2^+-960
LENGTH_RANGE = 2.0**240
_LO, _HI = 2.0**-900, 2.0**900


def _light_label(i: int, light: Any) -> str:
    """How a message names light i: by its name, shown escaped, or by its place counting from one."""
    return shown(light.name) or f"L{i + 1}"


# ---------------------------------------------------------------------------------------
# Exact signs, filtered
# ---------------------------------------------------------------------------------------


def squared_distance_sign(p: np.ndarray, q: np.ndarray, s_terms: Iterable[np.ndarray],
                          s_signs: Iterable[int]) -> np.ndarray:
    """sign(|p - q|^2 - s^2), s = sum of sign_k * s_k, exactly for the float inputs (int8, per row)."""
    signed = list(zip(s_signs, s_terms, strict=True))
    with np.errstate(all="ignore"):
        d = p - q
        d2 = np.sum(d * d, axis=-1)
        s = sum(sg * t for sg, t in signed)
        big_s = sum(np.abs(t) for _, t in signed)
        v = d2 - s * s
        scale = d2 + big_s * big_s
        decided = np.isfinite(v) & np.isfinite(scale) & (scale > _LO) & (scale < _HI) & \
            (np.abs(v) > gamma(8) * scale)
    out = np.sign(np.where(decided, v, 0.0)).astype(np.int8)
    for i in np.flatnonzero(~decided):
        pf = [Fraction(float(x)) for x in p[i]]
        qf = [Fraction(float(x)) for x in q[i]]
        sf = sum(sg * Fraction(float(t[i])) for sg, t in signed)
        exact = sum((a - b) ** 2 for a, b in zip(pf, qf, strict=True)) - sf * sf
        out[i] = (exact > 0) - (exact < 0)
    return out


def sum_less_than(a: np.ndarray, b: np.ndarray, c: float) -> np.ndarray:
    """a + b < c exactly for the finite float inputs.

    Rounding to nearest is monotone and leaves the float c fixed, so a + b < c
    gives fl(a + b) <= c and a + b >= c gives fl(a + b) >= c (an overflow to
    +-inf included): fl(a + b) decides wherever it differs from c, and only
    fl(a + b) = c is summed exactly.
    """
    with np.errstate(all="ignore"):
        s = a + b
    decided = s != c
    out = np.where(decided, s < c, False)
    for i in np.flatnonzero(~decided):
        out[i] = Fraction(float(a[i])) + Fraction(float(b[i])) < Fraction(float(c))
    return out


# ---------------------------------------------------------------------------------------
# Types and numbers
# ---------------------------------------------------------------------------------------


def real(where: str, v: Any, out: list[Violation]) -> None:
    """Appends to ``out`` why ``v`` is not a real number a float can hold, if it is not."""
    if isinstance(v, bool) or not isinstance(v, Real):
        out.append(Violation("type", f"{where} must be a number, not {shown(repr(v))}"))
        return
    try:
        float(v)
    except OverflowError:
        out.append(Violation("finite", f"{where} = {shown(v, 40)} is too large for a float"))


def vector(where: str, v: Any, out: list[Violation]) -> None:
    """Appends to ``out`` why ``v`` is not 3 real numbers, if it is not (each component's problem)."""
    if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) != 3:
        out.append(Violation("vector", f"{where} must be 3 numbers, not {shown(repr(v))}"))
        return
    for k, c in enumerate(v):
        real(f"{where}[{k}]", c, out)


def _vector_violations(owner: str, place: tuple[str, Any], colour: tuple[str, Any]) -> list[Violation]:
    """A sphere's or a light's two vectors: both finite, and its colour within [0, 2^64] (a larger one would
    overflow the shading)."""
    out = [Violation("finite", f"{owner} {label} {list(vec)} is not finite")
           for label, vec in (place, colour) if not all(math.isfinite(c) for c in vec)]
    label, vec = colour
    if any(c < 0 for c in vec):
        out.append(Violation("colour", f"{owner} {label} {list(vec)} has a negative component"))
    elif any(c > COLOUR_MAX for c in vec):
        out.append(Violation("colour", f"{owner} {label} {list(vec)} has a component above 2^64, "
                                       "where the shading would overflow"))
    return out

def numbers(scene: SceneLike) -> list[Violation]:
    """Finite numbers, positive radii, non-negative colours, known model, unique names, at least one sphere."""
    out: list[Violation] = []
    if not math.isfinite(scene.e):
        out.append(Violation("finite", f"camera distance e = {scene.e} is not finite"))
    if len(scene.spheres) < 1:
        out.append(Violation("spheres", "the scene has no sphere; at least one is needed"))
    names = [s.name for s in scene.spheres]
    for n in sorted({n for n in names if names.count(n) > 1}):
        out.append(Violation("names", f"sphere name {shown(repr(n))} is used {names.count(n)} times"))
    lights = [li.name or f"L{i + 1}" for i, li in enumerate(scene.lights)]
    for n in sorted({n for n in lights if lights.count(n) > 1}):
        out.append(Violation("names", f"light name {shown(repr(n))} is used {lights.count(n)} times, so "
                                      "--disable-light and a derivative's parameter could not name one of them"))
    for n in sorted(set(names) & set(lights)):
        out.append(Violation("names", f"{shown(repr(n))} names both a sphere and a light"))
    for kind, n in [("sphere", n) for n in names] + [("light", n) for n in lights]:
        hidden = [c for c in n if not c.isprintable()]
        if hidden:
            out.append(Violation("names", f"{kind} name {shown(repr(n))} holds a control or invisible character "
                                          f"(U+{ord(hidden[0]):04X}); every output prints names, so each must be "
                                          "visible text"))
    for s in scene.spheres:
        nm = shown(s.name)
        out += _vector_violations(f"sphere {nm}", ("center", s.center), ("material", s.material))
        if not math.isfinite(s.radius):
            out.append(Violation("finite", f"sphere {nm} radius {s.radius} is not finite"))
        elif s.radius <= 0:
            out.append(Violation("radius", f"sphere {nm} radius {s.radius:g} is not > 0"))
    for i, li in enumerate(scene.lights):
        out += _vector_violations(f"light {_light_label(i, li)}", ("position", li.position), ("color", li.color))
    sh = scene.shading
    if not all(math.isfinite(c) and 0 <= c <= COLOUR_MAX for c in sh.ambient):
        out.append(Violation("colour", f"shading ambient {list(sh.ambient)} must be finite, >= 0 and <= 2^64"))
    for key in ("ka", "kd", "ks", "shininess"):
        val = getattr(sh, key)
        if not math.isfinite(val) or val < 0:
            out.append(Violation("shading", f"shading {key} = {val} must be finite and >= 0"))
        elif key != "shininess" and val > COLOUR_MAX:
            out.append(Violation("shading", f"shading {key} = {val:g} is above 2^64, where the shading would "
                                            f"overflow"))
    if sh.model not in SHADING_MODELS:
        out.append(Violation("model", f"shading model {shown(repr(sh.model))} is unknown; use one of "
                                      f"{list(SHADING_MODELS)}"))
    return out


# ---------------------------------------------------------------------------------------
# Geometry, exactly
# ---------------------------------------------------------------------------------------


def _arrays(scene: SceneLike):
    c = np.array([[float(v) for v in s.center] for s in scene.spheres], dtype=np.float64).reshape(-1, 3)
    r = np.array([float(s.radius) for s in scene.spheres], dtype=np.float64)
    return c, r


def disjoint(scene: SceneLike, block: int | None = None) -> list[Violation]:
    """Spheres pairwise disjoint: |C_i - C_j| > r_i + r_j, exactly (in blocks of rows, to bound memory: by
    default :func:`renderers.machine.memory.rows_per_block` of them)."""
    c, r = _arrays(scene)
    n = len(r)
    block = rows_per_block(n) if block is None else max(1, int(block))
    out: list[Violation] = []
    for i0 in range(0, n, block):
        ii, jj = np.nonzero(np.triu(np.ones((min(block, n - i0), n), dtype=bool), k=i0 + 1))
        ii = ii + i0
        if not ii.size:
            continue
        meet = squared_distance_sign(c[ii], c[jj], (r[ii], r[jj]), (1, 1)) <= 0
        for i, j in zip(ii[meet], jj[meet], strict=True):
            a, b = scene.spheres[i], scene.spheres[j]
            d = math.dist(a.center, b.center)
            inside = squared_distance_sign(c[[i]], c[[j]], (r[[i]], r[[j]]), (1, -1))[0] <= 0
            an, bn = shown(a.name), shown(b.name)
            if inside:
                big, small = (an, bn) if a.radius >= b.radius else (bn, an)
                out.append(Violation("disjoint", f"sphere {big} contains sphere {small}: |C_{an} - C_{bn}| = "
                                     f"{d:.6g} <= |r_{an} - r_{bn}| = {abs(a.radius - b.radius):.6g}"))
            else:
                touch = "touch" if squared_distance_sign(c[[i]], c[[j]], (r[[i]], r[[j]]), (1, 1))[0] == 0 \
                    else "intersect"
                out.append(Violation("disjoint", f"spheres {an} and {bn} {touch}: |C_{an} - C_{bn}| = {d:.6g} "
                                     f"{'=' if touch == 'touch' else '<='} r_{an} + r_{bn} = "
                                     f"{a.radius + b.radius:.6g}"))
    return out


def camera_outside(scene: SceneLike) -> list[Violation]:
    """The camera strictly outside every sphere: |E - C| > r, exactly."""
    c, r = _arrays(scene)
    eye = np.tile([0.0, 0.0, float(scene.e)], (len(r), 1))
    bad = squared_distance_sign(eye, c, (r,), (1,)) <= 0
    return [Violation("camera-outside", f"the camera E = (0, 0, {scene.e:g}) is not outside sphere "
                      f"{shown(s.name)}: |E - C| = {math.dist(scene.eye, s.center):.6g} <= r = {s.radius:.6g}")
            for s, b in zip(scene.spheres, bad, strict=True) if b]


def lights_outside(scene: SceneLike) -> list[Violation]:
    """Every light strictly outside every sphere: |L - C| > r, exactly (on the skin is refused too)."""
    c, r = _arrays(scene)
    out = []
    for i, li in enumerate(scene.lights):
        p = np.tile([float(v) for v in li.position], (len(r), 1))
        sign = squared_distance_sign(p, c, (r,), (1,))
        for s, sg in zip(scene.spheres, sign, strict=True):
            if sg <= 0:
                where = "on" if sg == 0 else "inside"
                out.append(Violation("light-outside", f"light {_light_label(i, li)} at "
                                     f"{list(li.position)} is {where} sphere {shown(s.name)}: |L - C| = "
                                     f"{math.dist(li.position, s.center):.6g} {'=' if sg == 0 else '<'} "
                                     f"r = {s.radius:.6g}"))
    return out


def in_front(scene: SceneLike) -> list[Violation]:
    """Every sphere fully in front of the camera: c_z + r < e, exactly."""
    c, r = _arrays(scene)
    ok = sum_less_than(c[:, 2], r, float(scene.e))
    return [Violation("in-front", f"sphere {shown(s.name)} is not fully in front of the camera: "
                      f"c_z + r = {s.center[2] + s.radius:.6g} >= e = {scene.e:.6g}")
            for s, good in zip(scene.spheres, ok, strict=True) if not good]


def field_of_view(scene: SceneLike) -> list[Violation]:
    """e > R of the first sphere (a float comparison is exact)."""
    a = scene.spheres[0]
    if scene.e > a.radius:
        return []
    return [Violation("field-of-view", f"e = {scene.e:.6g} is not > R = {a.radius:.6g} of the first sphere "
                      f"{shown(a.name)}, which defines the field of view")]


def code_size(scene: SceneLike) -> list[Violation]:
    """The chamber code is int64: surface_bits(N) + K <= 63."""
    bits = code_bits(len(scene.spheres), len(scene.lights))
    if bits <= CODE_BITS:
        return []
    return [Violation("limits", f"{len(scene.spheres)} spheres and {len(scene.lights)} lights need {bits} bits of "
                      f"chamber code, more than the {CODE_BITS} an int64 code holds (the surface index takes "
                      f"{bits - len(scene.lights)}, each light one)")]


def _lengths(scene: SceneLike) -> tuple[list[float], list[float]]:
    radii = [abs(float(s.radius)) for s in scene.spheres]
    coords = [abs(float(v)) for s in scene.spheres for v in s.center]
    coords += [abs(float(v)) for li in scene.lights for v in li.position] + [abs(float(scene.e))]
    return radii, coords


def normalizing_exponent(scene: SceneLike) -> int:
    """k with e / 2^k in [1, 2): the exact scaling of :meth:`Scene.normalized`; 0 if it would round a number.

    Dividing by a power of two is exact unless a number falls into the
    subnormal range: a scene holding such a tiny number next to a large e is
    left at its own scale (then :func:`length_range` checks that float64 carries it).
    """
    k = math.frexp(float(scene.e))[1] - 1
    if k <= 0:
        return k  # scaling up is exact: nothing becomes subnormal
    radii, coords = _lengths(scene)
    if all(v == 0.0 or math.ldexp(math.ldexp(v, -k), k) == v for v in radii + coords):
        return k
    return 0


def length_range(scene: SceneLike) -> list[Violation]:
    """What float64 can carry: after the exact normalization, every length within 2^+-240 of 1.

    * every coordinate and radius at most 2^240: degree-4 products stay below 2^960;
    * every radius at least 2^-240: its fourth power does not underflow;
    (the normalization never rounds: :func:`normalizing_exponent` leaves a scene
    at its own scale rather than round a tiny number).  Tiny coordinates are
    otherwise harmless: their errors are absolute and far below the scene's rounding.
    """
    k = normalizing_exponent(scene)
    radii, coords = _lengths(scene)
    out = []
    big, small = max(radii + coords), min(radii)
    unit = Fraction(2) ** k  # compared exactly: e near 2^-1074 scales a length of 10 past float64's range
    if Fraction(big) > LENGTH_RANGE * unit:
        out.append(f"lengths from {small:.3g} to {big:.3g}: no scaling brings {big:.3g} below 2^240 times the "
                   f"rest")
    if Fraction(small) * LENGTH_RANGE < unit:
        out.append(f"lengths from {small:.3g} to {big:.3g}: no scaling brings the radius {small:.3g} above 2^-240 "
                   f"times the rest")
    return [Violation("limits", f"float64 cannot carry {m} (the suite renders lengths within 2^+-240, about "
                      f"{LENGTH_RANGE:.1g}, after scaling the scene by a power of two)") for m in out]


def angular_size(scene: SceneLike) -> list[Violation]:
    """Every sphere subtends r / |E - C| >= ``MIN_ANGULAR_RADIUS`` from the camera.

    The float hit test rounds Delta within about 3 gamma(16) A_q |E - C|^2
    (renderers.effects.rounding), while Delta is at most A_q r^2 (on the silhouette's
    central ray): below r / |E - C| = sqrt(3 gamma(16)) ~ 7.3e-8 not one pixel's
    hit is decided by float64.  The bound 1e-7 keeps a margin.  Computed on the
    normalized scene, so nothing overflows.
    """
    k = normalizing_exponent(scene)
    c, r = _arrays(scene)
    with np.errstate(all="ignore"):  # a centre at the camera is the camera-outside check's to report
        # scaled by ldexp, exact here, where the factor 2^-k itself may lie past float64's range (k = -1074)
        dist = np.linalg.norm(np.ldexp(c - np.array([0.0, 0.0, float(scene.e)]), -k), axis=-1)
        ratios = np.where(dist > 0, np.ldexp(r, -k) / np.where(dist > 0, dist, 1.0), np.inf)
    out = []
    for s, ratio in zip(scene.spheres, ratios, strict=True):
        if ratio < MIN_ANGULAR_RADIUS:
            out.append(Violation("limits", f"sphere {shown(s.name)} subtends r / |E - C| = {ratio:.3g} from the "
                                 f"camera, below {MIN_ANGULAR_RADIUS:g}: float64's hit test cannot resolve it (its "
                                 "rounding, about 5e-15 |E - C|^2, exceeds r^2 even on the silhouette's central ray)"))
    return out


def violations(scene: SceneLike) -> list[Violation]:
    """Every standing assumption a well-typed scene breaks, and every limit, in a stable order."""
    found = numbers(scene)
    if found:
        return found  # the geometry below needs sound numbers
    span = length_range(scene)
    return [*disjoint(scene), *camera_outside(scene), *lights_outside(scene), *in_front(scene),
            *field_of_view(scene), *code_size(scene), *span, *([] if span else angular_size(scene))]
