"""Cell 6: derivatives of the image in the presence of visibility, the smooth part and the boundary's Dirac part.

Fix the pixel grid in normalized coordinates (u, v) = (x, y) / h, h the image
plane's half-width, and let theta be one scalar of the scene (a centre
coordinate, a radius, a light coordinate or the camera distance e).  The
image I(u, v; theta) is smooth inside each chamber and jumps across the
chamber boundaries, each the zero set of a curve function G (the silhouettes
Delta_k, the shadow boundaries' Delta_s, b2 or a2 + b2 at the hit point; see
:mod:`renderers.audit.boundaries`).  For the box-filtered image, the average of I
over a pixel p,

    d/dtheta avg_p I = avg_p dI/dtheta  +  (1/|p|) sum over curves of  integral over the curve in p of
                       (I_+ - I_-) G_theta / |grad G| ds                                      (Reynolds)

where I_+ and I_- are the image on the sides G > 0 and G < 0, and G_theta and
grad G are taken at fixed (u, v).  Equivalently it is the integral of
[I] v_n with v_n = -G_theta / |grad G| the curve's normal velocity towards
G > 0 and [I] = I_- - I_+ the jump the moving curve sweeps over.  This module
computes:

* ``smooth``: dI/dtheta of each pixel's own chamber expression at the pixel
  centre, exactly: sympy differentiates the expressions the symbolic renderer
  compiles (:func:`renderers.formulas.expressions.gradients`), printed into
  ``renderers/formulas/generated.py`` by the same code generator;
* ``boundary``: the curve integral above, on the curves traced as zero
  contours of G (contourpy) on a grid ``oversample`` times finer than the
  pixels, a shadow curve's ends carried onto the edge of where its receiver
  is seen, each curve cut where it crosses a pixel's edge and where the
  chambers on its two sides change along it; every vertex is moved onto the
  curve by Newton's method (along the edge for a vertex on one), each piece
  integrated by Simpson's rule on its ends and its midpoint with its arc
  length extrapolated from chords, G_theta / |grad G| from the same generated
  derivatives and the jump I_+ - I_- from the renderer itself on either side
  (so an occluded stretch of a curve adds 0);
* ``total``: the derivative of the box-filtered image: the pixel average of
  ``smooth`` (AVERAGE_SAMPLES^2 samples away from curves, the adaptive rule
  of :mod:`renderers.derivatives.quadrature` in the pixels a curve crosses and their
  neighbours) plus ``boundary``;
* :meth:`Derivative.swept`: the pixels whose chamber changes between theta and
  theta + h, predicted to first order: every decision quantity G replaced by
  G + h G_theta at the pixel centres.

Valid names are :func:`parameters`: ``"e"``, ``"<sphere>.center.x|y|z"``,
``"<sphere>.radius"`` and ``"<light>.position.x|y|z"``; moving e or the first
sphere's radius also moves the pixel grid (h depends on both), which the
derivatives include.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..audit import boundaries
from ..effects.analysis import analyse
from ..effects.rounding import Running, running, select, value
from ..errors import InvalidArgument
from ..formulas import algebra
from ..formulas import generated as gen
from ..formulas.chambers import light_bit, lit_of, surface_of
from ..formulas.floats import U
from ..frame import Frame
from ..machine.jit import jit
from ..scene.camera import pixel_centres
from ..scene.model import Scene, vec3
from ..symbolic.renderer import shade_points
from . import quadrature

#: sub-samples per pixel side on which the curves are traced
OVERSAMPLE = 8
#: sub-samples per pixel side of the smooth part's average away from curves (where it is smooth and bounded, the
#: midpoint rule's error is O(1 / AVERAGE_SAMPLES^2) of its second derivative); near curves: smooth_average
AVERAGE_SAMPLES = 4
#: the jump is read 1, 4 and 16 times this fraction of a pixel to either side of the curve and extrapolated to 0
#: (renderers.derivatives.image._jump: the error is O(JUMP_OFFSET^1.5), 1e-9 of the jump)
JUMP_OFFSET = 1e-6

_AXES = {"x": 0, "y": 1, "z": 2}


# ---------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameter:
    """One scalar of the scene: ``what`` is "e", "center", "radius" or "position", ``index`` the sphere or light."""

    name: str
    what: str
    index: int = -1
    axis: int = -1


def parameters(scene: Scene) -> tuple[str, ...]:
    """Every parameter name :func:`derivative` takes for this scene."""
    out = ["e"]
    for s in scene.spheres:
        out += [f"{s.name}.center.{a}" for a in _AXES] + [f"{s.name}.radius"]
    for i in range(len(scene.lights)):
        out += [f"{scene.light_name(i)}.position.{a}" for a in _AXES]
    return tuple(out)


def parse(scene: Scene, name: object) -> Parameter:
    """The parameter a name denotes; :class:`InvalidArgument` listing the valid names otherwise."""
    valid = parameters(scene)
    if not isinstance(name, str) or name not in valid:
        raise InvalidArgument(f"unknown scene parameter {name!r}; this scene has {', '.join(valid)}")
    if name == "e":
        return Parameter(name, "e")
    owner, *rest = name.split(".")
    spheres = [s.name for s in scene.spheres]
    if owner in spheres:
        k = spheres.index(owner)
        return Parameter(name, "radius", k) if rest == ["radius"] else Parameter(name, "center", k, _AXES[rest[1]])
    lights = [scene.light_name(i) for i in range(len(scene.lights))]
    return Parameter(name, "position", lights.index(owner), _AXES[rest[1]])


def _grid_rate(scene: Scene, p: Parameter) -> float:
    """(dh/dtheta) / h: how fast the pixel grid scales, h = algebra.half_width(e, R_first)."""
    if not (p.what == "e" or (p.what == "radius" and p.index == 0)):
        return 0.0
    e, r = sp.symbols("e r", positive=True)
    h = algebra.half_width(e, r, sp.sqrt)
    rate = sp.diff(h, e if p.what == "e" else r) / h
    return float(rate.subs({e: scene.e, r: scene.spheres[0].radius}))


def _weights(p: Parameter, receiver: int, light: int | None, blocker: int | None, grid: float, x, y) -> list:
    """d(argument)/dtheta for each argument of a gradient function (SHADOW_GRADIENT_ARGS' order; shorter
    argument lists use its first entries): x, y, e, the receiver (c, r), the light (l), the blocker (b, b_r)."""
    w = ([grid * x, grid * y] if grid else [0.0, 0.0]) + [1.0 if p.what == "e" else 0.0] + [0.0] * 11
    if p.what == "center" and p.index == receiver:
        w[3 + p.axis] = 1.0
    if p.what == "radius" and p.index == receiver:
        w[6] = 1.0
    if p.what == "position" and p.index == light:
        w[7 + p.axis] = 1.0
    if blocker is not None and p.index == blocker and p.what in ("center", "radius"):
        w[10 + (p.axis if p.what == "center" else 3)] = 1.0
    return w


def _directional(grads, w):
    """sum_a dG/da * da/dtheta, in the arithmetic of ``grads`` (float64 arrays, :class:`rounding.Running`, or
    object arrays of mpmath numbers)."""
    out = 0.0
    for g, wa in zip(grads, w, strict=False):
        if not (isinstance(wa, float) and wa == 0.0):
            if isinstance(g, Running) and not isinstance(wa, float):
                # the grid's weights grid * x, grid * y: float(rate) from sympy and the product, each within u
                # (counted 3u); the constant weights 1.0 are exact
                wa = Running(wa, 3.0 * U * np.abs(wa))
            out = out + (g if isinstance(g, Running) else np.asarray(g)) * wa
    return out if isinstance(out, Running) else np.asarray(out)


# ---------------------------------------------------------------------------------------
# The smooth part
# ---------------------------------------------------------------------------------------


def _sphere_args(scene: Scene, k: int) -> tuple[float, float, float, float]:
    s = scene.spheres[k]
    return (*s.center, s.radius)


def _light_terms(scene: Scene, p: Parameter, x: np.ndarray, y: np.ndarray, code: np.ndarray, evaluate):
    """For each (receiver, shaded light) with a lit point: the points (indices), the light, which points it lights,
    mu, the specular cosine and dI/dtheta's term of that light there, (n, 3).  The arithmetic is the one
    ``evaluate(fn, *args)`` runs the generated gradient in: float64 (:func:`smooth_pieces`), running error
    bounds (:func:`smooth_radius`), or a test's 40-digit mpmath; the terms are formed once, here, for all three."""
    plan = analyse(scene, cull=False).plan
    sh = scene.shading
    n = len(scene.spheres)
    grid = _grid_rate(scene, p)
    surf = surface_of(code, n)
    fn = gen.light_gradient_blinn if sh.model == "blinn" else gen.light_gradient_phong
    m = 10  # the arguments of light_gradient_*: x, y, e, the receiver, the light
    for k in range(n):
        on = np.flatnonzero(surf == k + 1)
        if not on.size:
            continue
        xk, yk = x[on], y[on]
        for l in plan.lights:
            if l not in plan.shaded:
                continue
            lit = lit_of(code[on], n, l).astype(bool)
            if not lit.any():
                continue
            with np.errstate(invalid="ignore", divide="ignore"):  # Delta_k < 0 by rounding at a silhouette
                vals = evaluate(fn, xk, yk, scene.e, *_sphere_args(scene, k), *scene.lights[l].position)
            mu, cos = vals[0], vals[1]
            w = _weights(p, k, l, None, grid, xk, yk)[:m]
            with np.errstate(invalid="ignore", divide="ignore"):
                d_mu = _directional(vals[2:2 + m], w)
                d_cos = _directional(vals[2 + m:2 + 2 * m], w)
                dif = select(value(mu) > 0, d_mu)
                light_colour = np.asarray(scene.lights[l].color)
                mat = np.asarray(scene.spheres[k].material)
                term = sh.kd * mat[None, :] * dif[:, None]
                if plan.specular:
                    ns = sh.shininess
                    slope = select(value(cos) > 0, ns * np.maximum(cos, 0.0) ** (ns - 1.0))
                    term = term + sh.ks * (slope * d_cos)[..., None]
                term = light_colour[None, :] * term
            yield on, l, lit, value(mu), value(cos), term


@jit
def _gradient_points(model, x, y, e, cx, cy, cz, r, lx, ly, lz, out):
    for a in range(x.shape[0]):
        if model == 0:
            v = gen.light_gradient_blinn(x[a], y[a], e, cx, cy, cz, r, lx, ly, lz)
        else:
            v = gen.light_gradient_phong(x[a], y[a], e, cx, cy, cz, r, lx, ly, lz)
        for m in range(len(v)):
            out[m, a] = v[m]


_GRADIENT_MODELS = {gen.light_gradient_blinn: 0, gen.light_gradient_phong: 1}


def _compiled(fn, x, y, *scalars) -> tuple[np.ndarray, ...]:
    """``fn(x, y, *scalars)`` for a generated light gradient, point by point in numba: the same operations as on
    numpy arrays (only + - * / and sqrt, no contraction), so the same values bit for bit, without numpy's
    temporaries."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    out = np.empty((2 + 2 * 10, x.shape[0]))
    _gradient_points(np.int64(_GRADIENT_MODELS[fn]), x, y, *(float(v) for v in scalars), out)
    return tuple(out)


def smooth_pieces(scene: Scene, p: Parameter, x: np.ndarray, y: np.ndarray, code: np.ndarray,
                  colour: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dI/dtheta of each point's chamber expression (fixed (u, v)), (n, 3), 0 on the background, and the piece
    of the plane each point is in (n,), int64.

    ``code`` and ``colour`` are the chamber and the unclipped colour there
    (:func:`shade`): a channel clipped to 0 or 1 has derivative 0, as the
    rendered image has.  The derivative is smooth inside a chamber except
    where it jumps without the chamber changing: at a light's terminator
    (n . l = 0, the diffuse term's max), the specular term's (its cosine = 0)
    and where a channel starts to clip.  The piece code is the chamber code
    with a bit for each of those signs, so that an integrator splitting where
    the piece changes integrates only smooth functions.
    """
    out = np.zeros(x.shape + (3,))
    sides = np.zeros(x.shape, dtype=np.int64)
    for on, l, lit, mu, cos, term in _light_terms(scene, p, x, y, code, _compiled):
        sides[on] |= _sides(l, lit, mu, cos)
        out[on] += np.where(lit[:, None], term, 0.0)
    # a point within rounding of a silhouette (Delta_k computed < 0 where the renderer's decision hit) has no
    # finite derivative; it is a set of measure zero, counted 0
    unclipped = (colour > 0.0) & (colour < 1.0)
    return np.where(unclipped & np.isfinite(out), out, 0.0), _piece(scene, code, sides, unclipped)


def smooth_radius(scene: Scene, p: Parameter, x: np.ndarray, y: np.ndarray, code: np.ndarray,
                  colour: np.ndarray) -> np.ndarray:
    """(n, 3): a rigorous bound on |smooth - exact| for :func:`smooth_pieces`' float64 smooth part: the same
    terms, summed in the same order, in :class:`rounding.Running` arithmetic (0 where that part is 0)."""
    total = np.zeros(x.shape + (3,))
    bound = np.zeros(x.shape + (3,))
    for on, _l, lit, _mu, _cos, term in _light_terms(scene, p, x, y, code, running):
        acc = Running(total[on], bound[on]) + select(lit[:, None], term)
        total[on], bound[on] = acc.value, acc.bound
    unclipped = (colour > 0.0) & (colour < 1.0)
    return np.where(unclipped & np.isfinite(total), bound, 0.0)


def _sides(l: int, lit: np.ndarray, mu: np.ndarray, cos: np.ndarray) -> np.ndarray:
    """Light l's two bits of the piece code, (mu > 0) and (cos > 0), where it lights the point (0 elsewhere, so
    that a point's code does not depend on which other points share the call)."""
    return ((((mu > 0) & lit).astype(np.int64) << (2 * l))
            | (((cos > 0) & lit).astype(np.int64) << (2 * l + 1)))


def _piece(scene: Scene, code: np.ndarray, sides: np.ndarray, unclipped: np.ndarray) -> np.ndarray:
    """The piece code: the chamber, each shaded light's (mu > 0, cos > 0) bits, and each channel's unclipped bit."""
    bits = unclipped.astype(np.int64)  # a channel a bit, without a reduction over an axis of 3
    clip_bits = (bits[..., 0] | (bits[..., 1] << 1) | (bits[..., 2] << 2)) << (2 * len(scene.lights))
    return code * (np.int64(8) << (2 * len(scene.lights))) + (sides | clip_bits)  # wraps on overflow: a rare
    # collision only merges two pieces (slower quadrature, never a wrong value)


def piece_codes(scene: Scene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """:func:`smooth_pieces`'s piece codes alone, from the light terms the renderer shades with (mu and the
    specular cosine, the fused point kernel's: :func:`renderers.symbolic.renderer.shade_points`), without the
    derivatives: what the quadrature's breakpoint searches read.

    Each point's code is a function of that point alone (a light's sides are read only where it is lit), as the
    quadrature's searches require: they compare codes computed in different calls."""
    plan = analyse(scene, cull=False).plan
    xf, yf = np.ravel(x), np.ravel(y)
    sides = np.zeros(xf.shape, dtype=np.int64)
    colour = np.empty(xf.shape + (3,))
    code = np.empty(xf.shape, dtype=np.int64)
    for a in range(0, xf.size, CHUNK):
        colour[a:a + CHUNK], code[a:a + CHUNK], terms = shade_points(scene, xf[a:a + CHUNK], yf[a:a + CHUNK],
                                                                     cosines=True)
        for li, l in enumerate(plan.lights):
            if l in plan.shaded:
                sides[a:a + CHUNK] |= _sides(l, lit_of(code[a:a + CHUNK], len(scene.spheres), l).astype(bool),
                                             terms[:, li, 1], terms[:, li, 0])
    return _piece(scene, code, sides, (colour > 0.0) & (colour < 1.0))


def smooth_at(scene: Scene, p: Parameter, x: np.ndarray, y: np.ndarray, code: np.ndarray,
              colour: np.ndarray) -> np.ndarray:
    """dI/dtheta of each point's chamber expression, (n, 3): :func:`smooth_pieces` without the pieces."""
    return smooth_pieces(scene, p, x, y, code, colour)[0]


# ---------------------------------------------------------------------------------------
# The curves and the boundary part
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Curve:
    """One traced boundary curve, as pieces that each lie in one pixel: its kind and label, each piece's
    midpoint on the curve (pixel coordinates, column and row), the jump I_+ - I_- (n, 3) and the rate
    G_theta / |grad G| in pixels per unit theta there, its length in pixels, its pixel (column, row), and the
    integral of (I_+ - I_-) G_theta / |grad G| over it (Simpson's rule on its ends and midpoint), (n, 3)."""

    kind: str
    label: str
    points: np.ndarray
    jump: np.ndarray
    rate: np.ndarray
    lengths: np.ndarray
    pixel: np.ndarray
    integral: np.ndarray

    @property
    def weight(self) -> np.ndarray:
        """(I_+ - I_-) G_theta / |grad G| at each point: the boundary part's integrand."""
        return self.jump * self.rate[:, None]


class _CurveFunction:
    """A curve function G on the image plane with its gradient and theta-derivative (at fixed (u, v));
    ``receiver``, for a shadow curve, is the sphere it lies on (traced only where that sphere is seen)."""

    def __init__(self, kind, label, values, gradient, receiver: int | None = None):
        self.kind, self.label, self.values, self.gradient = kind, label, values, gradient
        self.receiver = receiver


def _curve_functions(scene: Scene, p: Parameter, grid: float, visible) -> list[_CurveFunction]:
    n = len(scene.spheres)
    out = []

    def silhouette(k):
        def values(x, y):
            return boundaries.silhouette(scene, k, x, y)

        def gradient(x, y):
            v = gen.silhouette_gradient(x, y, scene.e, *_sphere_args(scene, k))
            g_theta = _directional(v[1:], _weights(p, k, None, None, grid, x, y)[:7])
            return np.asarray(v[0]), np.asarray(v[1]), np.asarray(v[2]), g_theta
        return values, gradient

    for k in range(n):
        values, gradient = silhouette(k)
        out.append(_CurveFunction("silhouette", f"Delta_{scene.spheres[k].name} = 0", values, gradient))
    if not scene.effects.shadows:
        return out
    for l, li in enumerate(scene.lights):
        if not li.enabled:
            continue
        for k in range(n):
            for j in range(n):
                if j == k:
                    continue
                out.append(_shadow_function(scene, p, grid, k, l, j, visible))
    return out


def _shadow_terms(scene, k, l, j, x, y):
    return gen.shadow_gradient(x, y, scene.e, *_sphere_args(scene, k), *scene.lights[l].position,
                               *_sphere_args(scene, j))


def _shadow_function(scene, p, grid, k, l, j, visible) -> _CurveFunction:
    m = 14

    def normalized(v, x, y):
        t = np.asarray(gen.camera_hit(x, y, scene.e, *_sphere_args(scene, k))[1])
        px, py, pz = algebra.hit_point(scene.e, x, y, t)
        b = scene.spheres[j]
        lp = scene.lights[l].position
        f = (px - b.center[0], py - b.center[1], pz - b.center[2])
        d = (lp[0] - px, lp[1] - py, lp[2] - pz)
        s = algebra.dot(f, f) + algebra.dot(d, d) + b.radius * b.radius
        return [np.asarray(v[0]) / (s * s), -np.asarray(v[1]) / s, np.asarray(v[2]) / s], s

    def values(x, y):  # renderers.audit.boundaries' g, from the stable terms the certified predicate computes
        return boundaries.shadow_field(scene, k, l, j, x, y, visible=visible(x, y, k))

    def gradient(x, y):
        v = _shadow_terms(scene, k, l, j, x, y)
        with np.errstate(invalid="ignore"):
            terms, _s = normalized(v, x, y)
        active = np.argmin(np.abs(np.stack(terms)), axis=0)  # the term whose zero set the point is on
        w = _weights(p, k, l, j, grid, x, y)
        sign = np.array([1.0, -1.0, 1.0])[active]   # G > 0 on the blocked side for each term
        pick = [np.choose(active, [np.asarray(v[3 + i * m + a]) for i in range(3)]) for a in range(m)]
        value = np.choose(active, [np.asarray(v[i]) for i in range(3)])
        g_theta = _directional(pick, w)
        return sign * value, sign * pick[0], sign * pick[1], sign * g_theta

    return _CurveFunction("shadow", f"{scene.light_name(l)}: {scene.spheres[j].name} on {scene.spheres[k].name}",
                          values, gradient, receiver=k)


#: the largest frame :func:`derivative` takes (512 x 512: the curves are traced on OVERSAMPLE^2 sub-samples per
#: pixel, 16.8 million at that size)
MAX_PIXELS = 512 * 512

#: points per call of the reference backend (bounds its temporaries, as the renderers' tiles do)
CHUNK = 1 << 17


def shade(scene: Scene, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unclipped colour (n, 3) and chamber code (n,) at image-plane points, in chunks of CHUNK points."""
    xf, yf = np.ravel(x), np.ravel(y)
    colour = np.empty(xf.shape + (3,))
    code = np.empty(xf.shape, dtype=np.int64)
    for a in range(0, xf.size, CHUNK):
        colour[a:a + CHUNK], code[a:a + CHUNK] = shade_points(scene, xf[a:a + CHUNK], yf[a:a + CHUNK])
    return colour, code


def _trace(values: np.ndarray):
    """Polylines of the zero contour of a sampled function (rows, columns), NaN masked: contourpy's lines."""
    import contourpy

    z = np.ma.masked_invalid(values)
    gen_ = contourpy.contour_generator(z=z, line_type=contourpy.LineType.Separate)
    return [line for line in gen_.lines(0.0) if len(line) >= 2]


def trace_curves(scene: Scene, p: Parameter, width: int, height: int, oversample: int = OVERSAMPLE) -> list[Curve]:
    """Every boundary curve that crosses the frame, traced and weighted (see the module docstring)."""
    xs, ys = pixel_centres(scene, width, height)
    hx = xs[1] - xs[0] if width > 1 else 2 * scene.half_width
    hy = ys[0] - ys[1] if height > 1 else 2 * scene.half_width
    # sub-sample centres: column c in [-1, width * S], at pixel coordinate (c + 0.5) / S - 0.5; one sub-sample
    # beyond the frame on every side, so that a curve is traced up to the frame's edge (and cut there)
    cs = (np.arange(-1, width * oversample + 1) + 0.5) / oversample - 0.5
    rs = (np.arange(-1, height * oversample + 1) + 0.5) / oversample - 0.5
    sx = xs[0] + cs * hx
    sy = ys[0] - rs * hy
    gx, gy = np.meshgrid(sx, sy)
    sub_surface = surface_of(shade(scene, gx, gy)[1].reshape(gx.shape), len(scene.spheres))

    def visible(_x, _y, k):  # on the sub-sample grid: where sphere k owns the sub-sample
        return sub_surface == k + 1

    grid = _grid_rate(scene, p)
    curves = []
    for fn in _curve_functions(scene, p, grid, visible):
        with np.errstate(invalid="ignore"):
            sampled = fn.values(gx, gy)
        lines = [(line - 1.0 + 0.5) / oversample - 0.5 for line in _trace(sampled)]  # contourpy's (column, row)
        # from the grid's corner, in pixels
        ends = [(False, False)] * len(lines)
        if fn.receiver is not None:
            lines, ends = _to_the_edge(scene, fn, fn.receiver, lines, xs[0], ys[0], hx, hy, width, height, oversample)
        for line, end in zip(lines, ends, strict=True):
            curves.append(_weigh(scene, fn, line, xs[0], ys[0], hx, hy, width, height, oversample, end))
    return [c for c in curves if c.points.size]


#: A shadow curve is traced on the sub-samples where its receiver is seen, and its contour stops up to about a
#: sub-sample short of where the receiver stops being seen (an occluding sphere's silhouette, or the receiver's
#: own limb): that much of its length, and of the boundary part, would be lost at any oversampling (2e-2 of a
#: pixel's total, where a small sphere's shadow on B meets its silhouette).  Each such end is carried along the
#: curve onto that edge: the edge is searched EDGE_REACH sub-samples ahead, EDGE_SPLIT points a round for
#: EDGE_ROUNDS rounds (to 16^-6 of the reach, 2.3e-8 of a pixel at 8 sub-samples).  The jump and the rate at a
#: carried end are read EDGE_NUDGE of a pixel back along the curve, where the readings on either side of it
#: (JUMP_OFFSET, 16 times over) no longer straddle the edge.
EDGE_REACH, EDGE_SPLIT, EDGE_ROUNDS, EDGE_NUDGE = 3.0, 16, 6, 1e-4


def _seen(scene: Scene, fn: _CurveFunction, receiver: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Whether points are on a shadow curve's domain: its receiver is the surface seen there, and G is defined."""
    with np.errstate(invalid="ignore", divide="ignore"):
        g = fn.gradient(x, y)[0]
    return np.isfinite(g) & (surface_of(shade(scene, x, y)[1], len(scene.spheres)) == receiver + 1)


def _to_the_edge(scene: Scene, fn: _CurveFunction, receiver: int, lines: list[np.ndarray], x0, y0, hx, hy, width,
                 height, oversample) -> tuple[list[np.ndarray], list[tuple[bool, bool]]]:
    """The polylines (pixel coordinates) with each open end inside the frame carried along the curve onto the
    edge of its domain (see EDGE_REACH), and for each line whether its first and last vertex were."""
    starts = []  # (line, side, end, direction away from the line)
    for n, line in enumerate(lines):
        if len(line) < 2 or np.array_equal(line[0], line[-1]):  # a closed curve has no end
            continue
        for side, (p, q) in enumerate(((line[0], line[1]), (line[-1], line[-2]))):
            inside = -0.5 <= p[0] <= width - 0.5 and -0.5 <= p[1] <= height - 0.5  # outside: cut at the frame
            if inside and np.hypot(*(p - q)) > 0:
                starts.append((n, side, p, (p - q) / np.hypot(*(p - q))))
    flags = [[False, False] for _ in lines]
    if not starts:
        return lines, [(f[0], f[1]) for f in flags]
    ends = np.array([s[2] for s in starts])
    away = np.array([s[3] for s in starts])
    reach = hx / oversample

    def on_curve(s):  # the points s pixels ahead of each end, moved onto the curve: (x, y) in the image plane
        pts = ends[:, None, :] + s[..., None] * away[:, None, :]
        flat = pts.reshape(-1, 2)
        return _onto(fn, x0 + flat[:, 0] * hx, y0 - flat[:, 1] * hy, np.full(len(flat), -1), reach)

    lo = np.zeros(len(starts))
    found = np.zeros(len(starts), dtype=bool)
    step = EDGE_REACH / oversample
    k = np.arange(1, EDGE_SPLIT + 1)
    for r in range(EDGE_ROUNDS):
        s = lo[:, None] + step * k / EDGE_SPLIT
        seen = _seen(scene, fn, receiver, *on_curve(s)).reshape(s.shape)
        first_out = np.where(seen.all(axis=1), EDGE_SPLIT, np.argmin(seen, axis=1))
        if r == 0:  # the edge within reach: the contour stopped at it (elsewhere it stopped for its own reasons)
            found = first_out < EDGE_SPLIT
        lo = lo + step * first_out / EDGE_SPLIT
        step /= EDGE_SPLIT
    ex, ey = on_curve(lo[:, None])
    out = list(lines)
    for m, (n, side, _p, _d) in enumerate(starts):
        if not (found[m] and lo[m] > 0):
            continue
        vertex = np.array([[(ex[m] - x0) / hx, (y0 - ey[m]) / hy]])
        out[n] = np.concatenate([vertex, out[n]]) if side == 0 else np.concatenate([out[n], vertex])
        flags[n][side] = True
    return out, [(f[0], f[1]) for f in flags]


#: Newton steps onto G = 0 (quadratic convergence: from 1e-3 of a pixel to below 1e-12 in 3)
NEWTON = 3


def _newton(fn: _CurveFunction, x: np.ndarray, y: np.ndarray, fixed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(NEWTON):
            g, gxv, gyv, _gt = fn.gradient(x, y)
            n2 = gxv * gxv + gyv * gyv
            dx = np.where(fixed == 1, g / gxv, np.where(fixed == 0, 0.0, g * gxv / n2))  # fixed 1: y stays
            dy = np.where(fixed == 0, g / gyv, np.where(fixed == 1, 0.0, g * gyv / n2))
            x, y = x - dx, y - dy
    return x, y


def _onto(fn: _CurveFunction, x: np.ndarray, y: np.ndarray, fixed: np.ndarray,
          reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Points moved onto G = 0 by Newton's method: along grad G where ``fixed`` is -1, along the line of
    constant x (``fixed`` 0) or constant y (1) otherwise, so that a vertex on a pixel's edge stays on it.
    Where that fails (G's derivative along the edge vanishes: the curve is tangent to it) or moves the point
    farther than ``reach``, the point is moved along grad G instead."""
    free = np.full(x.shape, -1)
    gx_, gy_ = _newton(fn, x, y, free)
    if np.array_equal(fixed, free):  # every point moves along grad G already
        return gx_, gy_
    ex, ey = _newton(fn, x, y, fixed)
    bad = ~(np.hypot(ex - x, ey - y) <= reach)
    return np.where(bad, gx_, ex), np.where(bad, gy_, ey)


def _weigh(scene: Scene, fn: _CurveFunction, pix: np.ndarray, x0, y0, hx, hy, width, height,
          oversample, edges: tuple[bool, bool] = (False, False)) -> Curve:
    """The curve cut into pieces between consecutive vertices on it (pixel edges and junctions included): each
    piece's length in pixels, its pixel, the jump and the rate at its midpoint, and its integral.  ``edges``:
    whether the first and the last vertex lie on the edge of the curve's domain (:func:`_to_the_edge`).

    Every vertex of contourpy's polyline is moved onto the curve, those where
    it crosses a pixel's edge along that edge (so a pixel receives exactly its
    own stretch of the curve); the curve is also cut where the chambers on its
    two sides change along it (:func:`_split_at_junctions`), so that the jump
    is smooth along every piece; each piece's length is the Richardson
    extrapolation of its chord and its two half-chords through the midpoint
    (also on the curve), which leaves O(kappa^4 L^5) of an arc of curvature
    kappa and length L.
    """
    pts, fixed = _split_at_pixel_edges(pix)
    keep = (pts[:, 0] >= -0.5) & (pts[:, 0] <= width - 0.5) & (pts[:, 1] >= -0.5) & (pts[:, 1] <= height - 0.5)
    reach = hx / oversample  # a vertex is within a fraction of a sub-sample of the curve
    vx, vy = _onto(fn, x0 + pts[:, 0] * hx, y0 - pts[:, 1] * hy, fixed, reach)
    toward = np.zeros(len(vx), dtype=np.int64)  # where the integrand is read at a vertex: 0 there; -1 or 1 a
    if len(vx) > 1:  # little way towards the previous or the next vertex (a vertex on an edge of its domain)
        toward[0], toward[-1] = (1 if edges[0] else 0), (-1 if edges[1] else 0)
    pts, keep, vx, vy, toward = _split_at_junctions(scene, fn, pts, keep, vx, vy, toward, x0, y0, hx, hy, reach)
    centre = 0.5 * (pts[1:] + pts[:-1])  # on the polyline, inside the piece's pixel
    # the midpoint of the arc between the vertices on the curve: their chord's midpoint moved along the normal
    mx, my = _onto(fn, 0.5 * (vx[1:] + vx[:-1]), 0.5 * (vy[1:] + vy[:-1]), np.full(len(centre), -1), reach)
    chord = np.hypot((vx[1:] - vx[:-1]) / hx, (vy[1:] - vy[:-1]) / hy)
    halves = np.hypot((mx - vx[:-1]) / hx, (my - vy[:-1]) / hy) + np.hypot((vx[1:] - mx) / hx, (vy[1:] - my) / hy)
    length = halves + (halves - chord) / 3.0
    ax, ay = _read_at(fn, vx, vy, toward, chord, reach)
    jump, rate = _integrand(scene, fn, np.concatenate([mx, ax]), np.concatenate([my, ay]), hx)
    n = len(mx)
    w = jump * rate[:, None]  # (I_+ - I_-) G_theta / |grad G| at the midpoints, then at the vertices
    # Simpson's rule along each piece (its error O(L^5), where the midpoint rule's O(L^3) summed to 1e-4 of a
    # boundary pixel's value at 8 sub-samples per pixel)
    integral = (w[n:-1] + 4.0 * w[:n] + w[n + 1:]) / 6.0 * length[:, None]
    jump, rate = jump[:n], rate[:n]
    col, row = (mx - x0) / hx, (y0 - my) / hy
    # a piece inside the frame (both its ends are), whose points all reached the curve, and not the sliver
    # between the two sides of a junction
    gap = (toward[:-1] == -1) & (toward[1:] == 1)
    ok = keep[1:] & keep[:-1] & np.isfinite(integral).all(axis=1) & ~gap
    pixel = np.clip(np.floor(centre + 0.5).astype(np.int64), 0, [width - 1, height - 1])  # a piece along the
    # frame's last edge belongs to the last pixel
    return Curve(fn.kind, fn.label, np.stack([col, row], axis=1)[ok], jump[ok], rate[ok], length[ok], pixel[ok],
                 integral[ok])


def _read_at(fn: _CurveFunction, vx, vy, toward, chord, reach) -> tuple[np.ndarray, np.ndarray]:
    """Where the integrand is read at each vertex: the vertex, or where ``toward`` says, EDGE_NUDGE of a pixel
    (at most half the piece) along the curve towards the previous (-1) or the next (1) vertex."""
    ax, ay = vx.copy(), vy.copy()
    at = np.flatnonzero(toward)
    if at.size:
        other = at + toward[at]
        piece = np.minimum(at, other)
        f = np.minimum(EDGE_NUDGE, 0.5 * chord[piece]) / np.maximum(chord[piece], np.finfo(float).tiny)
        ax[at], ay[at] = _onto(fn, vx[at] + f * (vx[other] - vx[at]), vy[at] + f * (vy[other] - vy[at]),
                               np.full(at.size, -1), reach)
    return ax, ay


def _beside(scene: Scene, fn: _CurveFunction, x: np.ndarray, y: np.ndarray, hx: float) -> np.ndarray:
    """The chamber codes on the two sides of the curve at points on it, where the jump is read first
    (JUMP_OFFSET of a pixel along the normal), (n, 2)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        _g, gxv, gyv, _gt = fn.gradient(x, y)
        norm = np.hypot(gxv, gyv)
        nx, ny = np.nan_to_num(gxv / norm), np.nan_to_num(gyv / norm)
    d = JUMP_OFFSET * hx
    return np.stack([shade_points(scene, x + d * nx, y + d * ny)[1], shade_points(scene, x - d * nx, y - d * ny)[1]],
                    axis=1)


#: the search of a piece whose two ends see other chambers on its sides, in rounds of EDGE_SPLIT points: to
#: 16^-6 of the piece (a piece is at most about a sub-sample long: 1e-8 of a pixel at 8 sub-samples)
JUNCTION_ROUNDS = 6


def _split_at_junctions(scene: Scene, fn: _CurveFunction, pts, keep, vx, vy, toward, x0, y0, hx, hy, reach):
    """The vertices with a junction added inside each piece whose ends see different chambers on its sides (a
    silhouette passing behind another sphere, or where a shadow curve meets it; two shadow curves crossing):
    there the jump changes along the curve, and Simpson's rule across the change would be off by a part of the
    piece's length.  Each junction is found by searching the piece, on the curve, for where the chambers beside
    it change (JUNCTION_ROUNDS), and becomes two vertices: one on either side of the change, each read a little
    way into its own piece (``toward``), with a sliver between them (about 1e-8 of a pixel) that is dropped."""
    if len(vx) < 2:
        return pts, keep, vx, vy, toward
    chord = np.hypot((vx[1:] - vx[:-1]) / hx, (vy[1:] - vy[:-1]) / hy)
    sides = _beside(scene, fn, *_read_at(fn, vx, vy, toward, chord, reach), hx)  # where the integrand is read
    finite = np.isfinite(vx) & np.isfinite(vy)
    cut = np.flatnonzero((sides[:-1] != sides[1:]).any(axis=1) & keep[:-1] & keep[1:] & finite[:-1] & finite[1:])
    if not cut.size:
        return pts, keep, vx, vy, toward
    ax, ay, bx, by = vx[cut], vy[cut], vx[cut + 1], vy[cut + 1]

    def on_curve(lam):  # (m, K) fractions of each piece's chord, moved onto the curve
        px = (ax[:, None] + lam * (bx - ax)[:, None]).ravel()
        py = (ay[:, None] + lam * (by - ay)[:, None]).ravel()
        return _onto(fn, px, py, np.full(px.size, -1), reach)

    lo, hi = np.zeros(cut.size), np.ones(cut.size)
    k = np.arange(1, EDGE_SPLIT) / EDGE_SPLIT
    for _ in range(JUNCTION_ROUNDS):
        lam = lo[:, None] + (hi - lo)[:, None] * k
        px, py = on_curve(lam)
        same = (_beside(scene, fn, px, py, hx).reshape(cut.size, -1, 2) == sides[cut][:, None, :]).all(axis=2)
        first = np.where(same.all(axis=1), k.size, np.argmin(same, axis=1))  # the first point past the change
        lo, hi = (lo + (hi - lo) * first / EDGE_SPLIT, lo + (hi - lo) * (first + 1) / EDGE_SPLIT)
    sx, sy = on_curve(np.stack([lo, hi], axis=1))
    sx, sy = sx.reshape(-1, 2), sy.reshape(-1, 2)
    at = np.repeat(cut + 1, 2)  # both new vertices go between the piece's two ends
    new_pts = np.stack([(sx.ravel() - x0) / hx, (y0 - sy.ravel()) / hy], axis=1)
    return (np.insert(pts, at, new_pts, axis=0), np.insert(keep, at, True), np.insert(vx, at, sx.ravel()),
            np.insert(vy, at, sy.ravel()), np.insert(toward, at, np.tile([-1, 1], cut.size)))


def _integrand(scene: Scene, fn: _CurveFunction, x, y, hx) -> tuple[np.ndarray, np.ndarray]:
    """The jump I_+ - I_- (n, 3) and the rate G_theta / |grad G| in pixels per unit theta at points on a curve."""
    with np.errstate(invalid="ignore", divide="ignore"):
        _g, gxv, gyv, g_theta = fn.gradient(x, y)
        norm = np.hypot(gxv, gyv)
        jump = _jump(scene, x, y, gxv / norm, gyv / norm, JUMP_OFFSET * hx)
        # G_theta / |grad_xy G| is image-plane length per unit theta; one pixel is hx of it
        return jump, g_theta / norm / hx


def _jump(scene: Scene, x, y, nx, ny, step: float) -> np.ndarray:
    """I_+ - I_- of the rendered (clipped) image across the curve at (x, y), normal (nx, ny): (n, 3).

    The difference J(d) of the image read at distance d on either side is
    J_0 + a sqrt(d) + b d + O(d^1.5): a silhouette's side goes like the square
    root of the distance (the normal turns like sqrt(Delta)), every other side
    linearly.  Read at d, 4d and 16d, the two leading terms are eliminated
    (Richardson), leaving O(d^1.5).
    """
    def across(d):
        plus = np.clip(np.nan_to_num(shade_points(scene, x + d * nx, y + d * ny)[0]), 0.0, 1.0)
        minus = np.clip(np.nan_to_num(shade_points(scene, x - d * nx, y - d * ny)[0]), 0.0, 1.0)
        return plus - minus

    j1, j4, j16 = across(step), across(4.0 * step), across(16.0 * step)
    linear = (j16 - 3.0 * j4 + 2.0 * j1) / 6.0
    root = j4 - j1 - 3.0 * linear
    return j1 - root - linear


#: the smooth part's average near curves: the adaptive rule's tolerance, a fraction of the frame's largest |smooth|
#: at pixel centres, and its deepest halvings in x and y.  The smooth part is unbounded like 1 / sqrt(distance) at
#: a silhouette, and the breakpoint is known only to 2^-35 of a pixel, so near it the rule converges slowly: the
#: depths bound the work, and Derivative.quadrature_error carries the rule's own estimate of what is left
AVERAGE_TOL, AVERAGE_DEPTH_X, AVERAGE_DEPTH_Y = 1e-5, 6, 4


def _near_curves(curves: list[Curve], width: int, height: int) -> np.ndarray:
    """(H, W) bool: pixels a curve passes through, and their neighbours."""
    hit = np.zeros((height, width), dtype=bool)
    for c in curves:
        hit[c.pixel[:, 1], c.pixel[:, 0]] = True
    out = hit.copy()
    out[1:] |= hit[:-1]
    out[:-1] |= hit[1:]
    out[:, 1:] |= out[:, :-1].copy()
    out[:, :-1] |= out[:, 1:].copy()
    return out


def smooth_average(scene: Scene, p: Parameter, xs, ys, hx, hy, pixels: np.ndarray,
                   atol: float) -> tuple[np.ndarray, np.ndarray]:
    """The pixel average of the smooth part at the given pixels (j, i), (len(pixels), 3), and its estimated
    error, by :func:`renderers.derivatives.quadrature.box_averages` (breakpoints where the piece changes, adaptive in x, y)."""
    def integrand(x, y):
        colour, code = shade(scene, x, y)
        return smooth_pieces(scene, p, x, y, code, colour)

    def pieces(x, y):
        return piece_codes(scene, x, y)

    j, i = pixels[:, 0], pixels[:, 1]
    return quadrature.box_averages(integrand, xs[i] - hx / 2, xs[i] + hx / 2, ys[j] - hy / 2, ys[j] + hy / 2, atol,
                                   AVERAGE_DEPTH_X, AVERAGE_DEPTH_Y, pieces)


def _split_at_pixel_edges(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The polyline with a vertex added wherever a segment crosses a pixel edge (half-integer coordinates), and
    for each vertex the coordinate an edge fixes: 0 (a column edge), 1 (a row edge) or -1 (none).

    Each segment's crossings come in order along it (by their parameter t, then column edges first, then by the
    edge), each the point a + t (b - a) with its fixed coordinate set exactly on the edge."""
    a, b = pts[:-1], pts[1:]
    segs, ts, axes, edges = [], [], [], []
    for axis in (0, 1):
        lo, hi = np.minimum(a[:, axis], b[:, axis]), np.maximum(a[:, axis], b[:, axis])
        first = np.ceil(lo - 0.5)
        count = np.maximum(np.floor(hi - 0.5) + 1 - first, 0).astype(np.int64)  # the candidate edges k + 0.5
        seg = np.repeat(np.arange(a.shape[0]), count)
        k = first[seg] + (np.arange(seg.size) - np.repeat(np.cumsum(count) - count, count))
        edge = k + 0.5
        strict = (lo[seg] < edge) & (edge < hi[seg])
        seg, edge = seg[strict], edge[strict]
        segs.append(seg)
        ts.append((edge - a[seg, axis]) / (b[seg, axis] - a[seg, axis]))
        axes.append(np.full(seg.size, axis))
        edges.append(edge)
    seg, t, axis_of, edge = (np.concatenate(v) for v in (segs, ts, axes, edges))
    order = np.lexsort((edge, axis_of, t, seg))
    seg, t, axis_of, edge = seg[order], t[order], axis_of[order], edge[order]
    cross = a[seg] + t[:, None] * (b[seg] - a[seg])
    cross[np.arange(seg.size), axis_of] = edge  # exactly on the edge
    # after the first point, each segment's crossings and then its end (a stable sort keeps the crossings' order)
    place = np.lexsort((np.r_[np.zeros(seg.size), np.ones(b.shape[0])], np.r_[seg, np.arange(b.shape[0])]))
    out = np.concatenate([pts[:1], np.concatenate([cross, b])[place]])
    fixed = np.concatenate([[-1], np.r_[axis_of, np.full(b.shape[0], -1)][place]])
    return out, fixed


def boundary_image(curves: list[Curve], width: int, height: int) -> np.ndarray:
    """(1/|p|) sum of (I_+ - I_-) G_theta / |grad G| ds over the curve inside each pixel, in pixel units."""
    out = np.zeros((height, width, 3))
    for c in curves:
        np.add.at(out, (c.pixel[:, 1], c.pixel[:, 0]), c.integral)
    return out


# ---------------------------------------------------------------------------------------
# The derivative
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Derivative:
    """The derivative of a render with respect to one scene parameter (see the module docstring).

    ``smooth``, ``boundary`` and ``total`` are (H, W, 3) in intensity per unit
    of the parameter; ``curves`` the traced boundary curves with their
    weights; ``frame`` the symbolic render at the parameter's value;
    ``quadrature_error`` the adaptive rule's estimate of the error in the
    smooth part's pixel averages near curves (0 elsewhere, where the midpoint
    rule of AVERAGE_SAMPLES^2 points averages a bounded smooth function).
    Differentiated with a window (``derivative(..., pixels=...)``), ``total``
    and ``quadrature_error`` are NaN at the pixels near curves outside it.
    """

    parameter: str
    scene: Scene
    frame: Frame
    smooth: np.ndarray
    boundary: np.ndarray
    total: np.ndarray
    curves: tuple[Curve, ...]
    oversample: int
    quadrature_error: np.ndarray

    def swept(self, h: float) -> np.ndarray:
        """(H, W) bool: the pixels whose chamber changes between theta and theta + h, to first order in h."""
        return first_order_chambers(self.scene, self.parameter, self.frame.width, self.frame.height,
                                    h) != self.frame.chambers


def validate(scene: Scene, parameter: str, width: int, height: int | None = None,
             oversample: int = OVERSAMPLE) -> tuple[Parameter, int, int]:
    """The parameter and the frame's size :func:`derivative` would use, or :class:`InvalidArgument` naming what
    is wrong (before any work)."""
    from ..scene.camera import check_size

    if not isinstance(scene, Scene):
        raise InvalidArgument(f"derivative needs a renderers.Scene, not {type(scene).__name__}")
    p = parse(scene, parameter)
    if not isinstance(oversample, int) or isinstance(oversample, bool) or not 1 <= oversample <= 64:
        raise InvalidArgument(f"oversample must be a whole number from 1 to 64, not {oversample!r}")
    w, h = check_size(width, width if height is None else height)
    if w * h > MAX_PIXELS:
        raise InvalidArgument(f"a derivative of {w}x{h} pixels is more than this module differentiates "
                              f"({MAX_PIXELS} pixels, 512x512: it traces the curves on {oversample}^2 sub-samples "
                              "per pixel and integrates every pixel near a curve adaptively); choose a smaller size")
    return p, w, h


def _window(pixels, width: int, height: int) -> np.ndarray | None:
    """(H, W) bool: the pixels (j, i) a window names, or None for the whole frame; InvalidArgument naming what
    is wrong with them."""
    if pixels is None:
        return None
    try:
        rows = np.asarray(pixels)
    except (TypeError, ValueError) as why:  # ragged rows
        raise InvalidArgument(f"pixels must be (row, column) pairs of whole numbers ({why})") from None
    if rows.size == 0:
        return np.zeros((height, width), dtype=bool)
    if rows.ndim != 2 or rows.shape[1] != 2 or rows.dtype.kind not in "iu":
        raise InvalidArgument(f"pixels must be (row, column) pairs of whole numbers, not an array of shape "
                              f"{rows.shape} and type {rows.dtype}")
    outside = (rows[:, 0] < 0) | (rows[:, 0] >= height) | (rows[:, 1] < 0) | (rows[:, 1] >= width)
    if outside.any():
        raise InvalidArgument(f"pixel {tuple(int(v) for v in rows[np.argmax(outside)])} is outside the "
                              f"{width}x{height} frame (pixels are (row, column) from (0, 0))")
    out = np.zeros((height, width), dtype=bool)
    out[rows[:, 0], rows[:, 1]] = True
    return out


def derivative(scene: Scene, parameter: str, width: int, height: int | None = None, *,
               oversample: int = OVERSAMPLE, pixels=None) -> Derivative:
    """dI/dtheta of ``render(scene, width, height, method="symbolic")``: smooth, boundary and total parts.

    ``parameter`` is one of :func:`parameters`; unknown names raise
    :class:`InvalidArgument` listing the valid ones.  ``pixels``, (row,
    column) pairs, is a window: the smooth part's adaptive pixel averages near
    curves, most of the cost, are integrated only there, and ``total`` and
    ``quadrature_error`` are NaN at the pixels near curves outside it.  A
    pixel's average is the same with any window as without one (each box is
    integrated on its own), unless the integrator's piece budget is reached,
    which its ``quadrature_error`` then shows.
    """
    from .._render import render

    p, w, h = validate(scene, parameter, width, height, oversample)
    window = _window(pixels, w, h)
    frame = render(scene, w, h, method="symbolic")
    norm = scene.normalized()
    scale = scene.e / norm.e  # every parameter is a length: d/dtheta = (d/dtheta_normalized) / scale
    xs, ys = pixel_centres(norm, w, h)
    gx, gy = (v.ravel() for v in np.meshgrid(xs, ys))
    smooth = smooth_at(norm, p, gx, gy, *reversed(shade(norm, gx, gy))).reshape(h, w, 3) / scale
    # the pixel average of the smooth part: AVERAGE_SAMPLES^2 sub-samples per pixel, each with its own chamber
    n_sub = AVERAGE_SAMPLES
    cs = (np.arange(w * n_sub) + 0.5) / n_sub - 0.5
    rs = (np.arange(h * n_sub) + 0.5) / n_sub - 0.5
    hx = xs[1] - xs[0] if w > 1 else 2 * norm.half_width
    hy = ys[0] - ys[1] if h > 1 else 2 * norm.half_width
    average = np.zeros((h, w, 3))
    error = np.zeros((h, w, 3))
    sx = xs[0] + cs * hx
    rows_per = max(1, CHUNK // (n_sub * n_sub * w))
    for j0 in range(0, h, rows_per):  # a band of pixel rows at a time
        j1 = min(h, j0 + rows_per)
        rows = ys[0] - rs[j0 * n_sub:j1 * n_sub] * hy
        px, py = (v.ravel() for v in np.meshgrid(sx, rows))
        colour, code = shade(norm, px, py)
        sub = smooth_at(norm, p, px, py, code, colour)
        average[j0:j1] = sub.reshape(j1 - j0, n_sub, w, n_sub, 3).mean(axis=(1, 3)) / scale
    curves, boundary = _boundary(norm, p, w, h, oversample, scale)
    near = _near_curves(list(curves), w, h)
    if window is not None:  # the pixels near curves outside the window are not integrated
        average[near & ~window] = np.nan
        error[near & ~window] = np.nan
        near &= window
    if near.any():  # where a curve is near, the smooth part may be singular (1/sqrt at a silhouette)
        atol = AVERAGE_TOL * max(1.0, float(np.abs(smooth).max()) * scale)
        near_average, near_error = smooth_average(norm, p, xs, ys, hx, hy, np.argwhere(near), atol)
        average[near] = near_average / scale
        error[near] = near_error / scale
    return Derivative(parameter, scene, frame, smooth, boundary, average + boundary, curves, oversample, error)


def _boundary(norm: Scene, p: Parameter, w: int, h: int, oversample: int,
              scale: float) -> tuple[tuple[Curve, ...], np.ndarray]:
    """The traced curves of the normalized scene and the boundary part they give, in the scene's own units."""
    curves = tuple(trace_curves(norm, p, w, h, oversample))
    return curves, boundary_image(list(curves), w, h) / scale


def boundary_part(scene: Scene, parameter: str, width: int, height: int | None = None, *,
                  oversample: int = OVERSAMPLE) -> np.ndarray:
    """(H, W, 3): :func:`derivative`'s ``boundary`` alone, the curves traced on ``oversample``^2 sub-samples per
    pixel (the one part of the derivative the oversampling changes: a check of the tracing's convergence)."""
    p, w, h = validate(scene, parameter, width, height, oversample)
    norm = scene.normalized()
    return _boundary(norm, p, w, h, oversample, scene.e / norm.e)[1]


# ---------------------------------------------------------------------------------------
# Swept pixels: every decision to first order
# ---------------------------------------------------------------------------------------


def _decisions(scene: Scene, p: Parameter, x: np.ndarray, y: np.ndarray):
    """Every decision quantity at the points with its theta-derivative: ``hit`` [(Delta_k, dDelta_k)] per sphere,
    ``shadow`` {(k, l, j): [(Delta_s, d), (b2, d), (a2 + b2, d)]} per receiver, plan light and blocker."""
    grid = _grid_rate(scene, p)
    n = len(scene.spheres)
    hit = []
    with np.errstate(invalid="ignore", divide="ignore"):
        for k in range(n):
            v = gen.silhouette_gradient(x, y, scene.e, *_sphere_args(scene, k))
            hit.append((np.asarray(v[0]), _directional(v[1:], _weights(p, k, None, None, grid, x, y)[:7])))
        shadow = {}
        if scene.effects.shadows:
            for l in analyse(scene, cull=False).plan.lights:
                for k in range(n):
                    for j in range(n):
                        if j != k:
                            v = _shadow_terms(scene, k, l, j, x, y)
                            w = _weights(p, k, l, j, grid, x, y)
                            shadow[(k, l, j)] = [(np.asarray(v[i]), _directional(v[3 + i * 14:3 + (i + 1) * 14], w))
                                                 for i in range(3)]
    return hit, shadow


def _centres(scene: Scene, width: int, height: int):
    norm = scene.normalized()
    xs, ys = pixel_centres(norm, width, height)
    x, y = (v.ravel() for v in np.meshgrid(xs, ys))
    return norm, scene.e / norm.e, x, y


def first_order_chambers(scene: Scene, parameter: str, width: int, height: int, h: float) -> np.ndarray:
    """The chamber map at theta + h with every decision quantity G replaced by G + h G_theta (pixel centres)."""
    p = parse(scene, parameter)
    norm, scale, x, y = _centres(scene, width, height)
    step = h / scale
    hit, shadow = _decisions(norm, p, x, y)
    n = len(norm.spheres)
    ts = []
    with np.errstate(invalid="ignore"):
        for k in range(n):
            ts.append(np.asarray(gen.camera_hit_regularized(x, y, norm.e, *_sphere_args(norm, k))[1]))
    t = np.where(np.stack([g + step * dg >= 0 for g, dg in hit]), np.stack(ts), np.inf)
    owner = np.where(np.isfinite(t).any(axis=0), np.argmin(t, axis=0), -1)
    code = np.where(owner >= 0, owner + 1, 0).astype(np.int64)
    for l in analyse(norm, cull=False).plan.lights:
        lit = np.ones(x.shape, dtype=bool)
        for (k, li, _j), terms in shadow.items():
            if li != l:
                continue
            d_s, b2, ab = (g + step * dg for g, dg in terms)
            lit &= ~((owner == k) & (d_s >= 0) & (b2 < 0) & (ab > 0))
        code[(owner >= 0) & lit] |= np.int64(light_bit(n, l))
    return code.reshape(height, width)


def ambiguous(scene: Scene, parameter: str, width: int, height: int, h: float) -> np.ndarray:
    """(H, W) bool: pixels where the first-order prediction of :meth:`Derivative.swept` is not guaranteed.

    A chamber is a function of the signs of the decision quantities, so the
    prediction at theta + h is right wherever no quantity G's linearized sign
    can differ from its sign at theta + h: wherever |G + h G_theta| exceeds
    the remainder |G(theta + h) - G - h G_theta| (evaluated here).  The other
    pixels are within O(h^2) of the band's edge.
    """
    p = parse(scene, parameter)
    norm, scale, x, y = _centres(scene, width, height)
    later = moved(scene, parameter, value_of(scene, parameter) + h).scaled(1.0 / scale)  # a power of two: exact
    xs2, ys2 = pixel_centres(later, width, height)
    x2, y2 = (v.ravel() for v in np.meshgrid(xs2, ys2))
    hit, shadow = _decisions(norm, p, x, y)
    hit2, shadow2 = _decisions(later, parse(later, parameter), x2, y2)
    step = h / scale
    n = len(scene.spheres)
    now = surface_of(first_order_chambers(scene, parameter, width, height, 0.0).ravel(), n) - 1
    then = surface_of(first_order_chambers(scene, parameter, width, height, h).ravel(), n) - 1
    out = np.zeros(x.shape, dtype=bool)

    def unsure(g, dg, g2):
        linear = g + step * dg
        with np.errstate(invalid="ignore"):
            return np.isfinite(linear) & np.isfinite(g2) & ~(np.abs(linear) > np.abs(g2 - linear))

    for (g, dg), (g2, _dg2) in zip(hit, hit2, strict=True):
        out |= unsure(g, dg, g2)
    for key, terms in shadow.items():  # a receiver's shadow signs matter only where it owns the pixel
        mine = (now == key[0]) | (then == key[0])
        for (g, dg), (g2, _dg2) in zip(terms, shadow2[key], strict=True):
            out |= mine & unsure(g, dg, g2)
    return out.reshape(height, width)


def moved(scene: Scene, parameter: str, value: float) -> Scene:
    """The scene with the parameter set to ``value`` (for finite differences and sweeps)."""
    from dataclasses import replace

    p = parse(scene, parameter)
    if not math.isfinite(value):
        raise InvalidArgument(f"a parameter value must be finite, not {value!r}")
    if p.what == "e":
        return replace(scene, e=value)
    if p.what in ("center", "radius"):
        s = scene.spheres[p.index]
        if p.what == "radius":
            s = replace(s, radius=value)
        else:
            c = list(s.center)
            c[p.axis] = value
            s = replace(s, center=vec3(c))
        return replace(scene, spheres=scene.spheres[:p.index] + (s,) + scene.spheres[p.index + 1:])
    li = scene.lights[p.index]
    pos = list(li.position)
    pos[p.axis] = value
    return replace(scene, lights=scene.lights[:p.index] + (replace(li, position=vec3(pos)),)
                   + scene.lights[p.index + 1:])


def value_of(scene: Scene, parameter: str) -> float:
    """The parameter's current value in the scene."""
    p = parse(scene, parameter)
    if p.what == "e":
        return scene.e
    if p.what == "radius":
        return scene.spheres[p.index].radius
    if p.what == "center":
        return scene.spheres[p.index].center[p.axis]
    return scene.lights[p.index].position[p.axis]
