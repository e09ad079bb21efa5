"""Theorem 3.3, the constant order: one comparison per frame decides visibility order.

Statement
    For two disjoint spheres seen from a pinhole camera outside both, the
    nearer-surface relation is constant over the whole overlap of their
    silhouettes, and it is the power comparison: sphere i is nearer on every
    pixel of the overlap iff |E - C_i|^2 - r_i^2 < |E - C_j|^2 - r_j^2.

Hypotheses
    disjoint: |C_A - C_B| > r_A + r_B.

    (The camera outside both spheres is a standing assumption of every scene.)
    The chapter's proof goes through connectedness (convex silhouettes, a
    continuous nonvanishing t_A - t_B); here it follows from the constructive
    form, Theorem 3.3c (:mod:`theorems.power_order`), applied to each pixel's
    ray, which needs no topology and names the order.

Notation
    t_k = (-b_k - sqrt(Delta_k)) / A_q, the renderer's near root
    (:func:`renderers.formulas.expressions.camera_hit`).  The symbolic renderer never
    compares t's: it tries the spheres in the order of
    :func:`renderers.effects.analysis.camera_order` and the first hit owns the pixel,
    which is right exactly when this theorem holds.

Reference
    Chapter 3, §3 Theorem 3.3; §7 pitfalls 5 and 6; Cell 5(a).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from hypothesis import strategies as st

from renderers import Scene, Sphere
from renderers.effects.analysis import camera_order
from renderers.effects.rounding import SAFETY, camera_radii
from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.formulas import generated as gen
from renderers.predicates.exact import Oracle, sign_u_plus_root_minus_root
from renderers.scene.model import vec3

from . import oracles, power_order, proof
from .inputs.vectors import log_uniform
from .intervals import Interval

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def the_order_is_a_constant_of_the_frame(quantity=lambda hit: hit.c) -> proof.ProofStep:
    # the power of the camera, c = |E - C|^2 - r^2, contains no pixel coordinate
    for k in (0, 1):
        c = quantity(ex.camera_hit(ex.sphere(k)))
        proof.check(not (c.has(ex.x) or c.has(ex.y)), "a sphere's power depends on the pixel", f"sphere {k}")
    return proof.step("the camera's power |E - C|^2 - r^2 is independent of the pixel (x, y)", "sympy free symbols",
                      "so by Theorem 3.3c the order on every ray of the overlap is the same comparison")


def negative_controls() -> list[proof.Control]:
    return [*power_order.negative_controls(),
            proof.Control(the_order_is_a_constant_of_the_frame, {"quantity": lambda hit: hit.b},
                          "the camera quadratic's b = D.(E - C), which turns with the ray, is a constant of the frame")]


def prove() -> proof.ProofRecord:
    return proof.run_steps([power_order.near_and_far_roots_multiply_to_the_power,
                            power_order.disjoint_balls_share_no_point,
                            power_order.disjoint_positive_chords_order_their_products,
                            the_order_is_a_constant_of_the_frame])


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OverlapCase:
    scene: Scene
    pixels: tuple[tuple[float, float], ...]  # image-plane points (x, y) near the overlap


_COMP = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def overlapping_scenes(draw, *, n_pixels: int = 16) -> OverlapCase:
    """Two spheres on one camera ray D0 (so their silhouettes overlap), and pixels around it.

    Sphere i sits at distance d_i along D0 with a lateral offset below its
    radius.  Disjoint: d_2 - d_1 > r_1 + r_2 (then |C_1 - C_2| >= d_2 - d_1).  Both lie in
    front of the camera: D0 is within 30 degrees of -z and d_i > 3 r_i, so
    e - c_z >= 0.86 d_i - r_i > r_i.  Either sphere may be listed first.  One case in four nearly
    touches, with no lateral offsets.
    """
    e = draw(log_uniform(1e-2, 1e2))
    x0, y0 = draw(_COMP) * 0.5 * e, draw(_COMP) * 0.5 * e
    n0 = float(np.sqrt(x0 * x0 + y0 * y0 + e * e))
    d0 = (x0 / n0, y0 / n0, -e / n0)
    scale = e * draw(log_uniform(1e-3, 1e1))
    r1 = scale * draw(log_uniform(0.1, 10.0))
    dist1 = r1 * (3.0 + draw(log_uniform(1e-3, 1e2)))
    r2 = scale * draw(log_uniform(0.1, 10.0))
    # one case in four nearly touching (the hard family): both centres on D0, |C_1 - C_2| - r_1 - r_2 at most
    # 1e-7 (r_1 + r_2), so that even a run of 100 examples meets some (all but 0.75^100 ~ 3e-13 of them)
    touching = draw(st.integers(0, 3)) == 0
    if touching:
        dist1 = max(dist1, 3.03 * r2)
    gaps = log_uniform(1e-9, 1e-7) if touching else log_uniform(1e-9, 1e2)
    dist2 = max(dist1 + (r1 + r2) * (1.0 + draw(gaps)), 3.03 * r2)
    helper = (1.0, 0.0, 0.0)
    e1 = np.cross(d0, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d0, e1)
    f1, f2 = (0.0, 0.0) if touching else (draw(st.floats(0.0, 0.9)), draw(st.floats(0.0, 0.9)))
    a1, a2 = draw(st.floats(0.0, 6.283)), draw(st.floats(0.0, 6.283))
    eye = np.array([0.0, 0.0, e])
    c1 = eye + dist1 * np.array(d0) + f1 * r1 * (np.cos(a1) * e1 + np.sin(a1) * e2)
    c2 = eye + dist2 * np.array(d0) + f2 * r2 * (np.cos(a2) * e1 + np.sin(a2) * e2)
    spheres = [Sphere("A", vec3(c1), float(r1), (0.5, 0.5, 0.5)),
               Sphere("B", vec3(c2), float(r2), (0.5, 0.5, 0.5))]
    if draw(st.booleans()):
        spheres = [Sphere("A", spheres[1].center, spheres[1].radius, (0.5, 0.5, 0.5)),
                   Sphere("B", spheres[0].center, spheres[0].radius, (0.5, 0.5, 0.5))]
    # pixels: the image-plane point of D0, jittered within the smaller angular radius
    px0 = (-e * d0[0] / d0[2], -e * d0[1] / d0[2])
    ang = min(r1 * (1 - f1) / (dist1 + r1), r2 * (1 - f2) / (dist2 + r2))
    radius_px = e * ang  # a conservative image-plane radius
    pix = []
    for _ in range(n_pixels):
        u, v = draw(_COMP), draw(_COMP)
        pix.append((px0[0] + u * radius_px, px0[1] + v * radius_px))
    scene = Scene(e=e, spheres=tuple(spheres), lights=(), shading=Scene.default().shading)
    return OverlapCase(scene, tuple(pix))


@st.composite
def interpenetrating_scenes(draw, *, n_pixels: int = 16) -> OverlapCase:
    """Disjointness dropped: two spheres side by side across the view, meeting in a visible circle.

    Equal depth d along the view, radii within a factor 2, centres
    (0.5 .. 0.95)(r_1 + r_2) apart across it: they intersect and neither
    contains the other.  Pixels lie along the line joining the centres'
    projections, where each sphere's front cap is nearest on its own side.
    """
    e = draw(log_uniform(1e-1, 1e2))
    r1 = e * draw(log_uniform(1e-3, 0.1))
    r2 = r1 * draw(st.floats(0.5, 2.0))
    sep = (r1 + r2) * draw(st.floats(0.5, 0.95))
    depth = e * draw(st.floats(0.5, 3.0))
    phi = draw(st.floats(0.0, 6.283))
    ux, uy = float(np.cos(phi)), float(np.sin(phi))
    c1 = (-0.5 * sep * ux, -0.5 * sep * uy, e - depth)
    c2 = (0.5 * sep * ux, 0.5 * sep * uy, e - depth)
    scene = Scene(e=e, spheres=(Sphere("A", c1, r1, (0.5,) * 3), Sphere("B", c2, r2, (0.5,) * 3)), lights=())
    k = e / depth  # image-plane scale at the centres' depth
    pix = []
    for _ in range(n_pixels):
        w = draw(st.floats(-1.0, 1.0))
        pix.append((k * 0.5 * sep * w * ux, k * 0.5 * sep * w * uy))
    return OverlapCase(scene, tuple(pix))


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------


def order_signs(case: OverlapCase) -> tuple[set[int], int, list[int]]:
    """Exact sign(t_A - t_B) over the sampled pixels that hit both (2 where a pixel misses one), and the power
    comparison.  A filtered oracle: each pixel is decided in float64 intervals first
    (:func:`theorems.oracles.camera_intervals`), in exact rationals where an interval holds 0."""
    x = Interval.point([p[0] for p in case.pixels])
    y = Interval.point([p[1] for p in case.pixels])
    _, _, (qa, qb), (da, db) = oracles.camera_intervals(case.scene, x, y)
    s_a, s_b = da.sign(), db.sign()
    # sign(t_A - t_B) = sign((b_B - b_A) + sqrt(D_B) - sqrt(D_A))
    order = (qb.b - qa.b + db.sqrt() - da.sqrt()).sign()
    decided = np.where((s_a < 0) | (s_b < 0), 2, np.where((s_a > 0) & (s_b > 0), order, 0))
    oracle = Oracle(case.scene)
    per_pixel = []
    for (px, py), quick in zip(case.pixels, decided.tolist(), strict=True):
        if quick:
            per_pixel.append(quick)
            continue
        qa_, qb_ = oracle.camera(Fraction(px), Fraction(py))
        da_, db_ = algebra.discriminant(qa_), algebra.discriminant(qb_)
        per_pixel.append(2 if da_ < 0 or db_ < 0 else sign_u_plus_root_minus_root(qb_.b - qa_.b, db_, da_))
    left = int((decided == 0).sum())
    proof.count_decided({oracles.INTERVAL_STAGE: len(per_pixel) - left, oracles.EXACT_STAGE: left})
    signs = {s for s in per_pixel if s != 2}
    eye = algebra.eye(Fraction(case.scene.e))
    powers = [algebra.power(eye, tuple(map(Fraction, s.center)), Fraction(s.radius)) for s in case.scene.spheres]
    power_sign = (powers[0] > powers[1]) - (powers[0] < powers[1])
    return signs, power_sign, per_pixel


def check_overlap(case: OverlapCase) -> tuple[bool, bool]:
    """One sign over the overlap, equal to the power comparison; the renderer agrees off rounding."""
    signs, power_sign, per_pixel = order_signs(case)
    if not signs:
        return False, True  # the strategy promised pixels in the overlap
    ok = signs == {power_sign} and 0 not in signs
    # the symbolic renderer's own rule on the same pixels: its camera order, the first float hit owns the pixel
    order = camera_order(case.scene)
    x = np.array([p[0] for p in case.pixels])
    y = np.array([p[1] for p in case.pixels])
    spheres = case.scene.spheres
    with np.errstate(invalid="ignore"):
        deltas = [gen.camera_hit(x, y, case.scene.e, *s.center, s.radius)[0] for s in spheres]
    rad = [camera_radii(case.scene, k, x, y) for k in (0, 1)]
    a, b = spheres
    gap = float(np.linalg.norm(np.subtract(a.center, b.center))) - a.radius - b.radius
    hard = gap <= 1e-6 * (a.radius + b.radius)  # nearly touching: the chords nearly meet
    for i, sgn in enumerate(per_pixel):
        if sgn == 2:
            continue
        first = order[0]
        owner = first if deltas[first][i] >= 0 else order[1]
        nearest = 0 if sgn < 0 else 1
        within_rounding = abs(deltas[first][i]) <= SAFETY * rad[first].rho_delta[i]  # the float hit may miss
        hard = hard or bool(within_rounding)
        if owner != nearest and not within_rounding:
            ok = False
    return ok, hard


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(overlapping_scenes(), check_overlap, max_examples)
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle="sign(t_A - t_B) exactly in Q(sqrt(Delta_A), sqrt(Delta_B)) on 16 pixels per scene; "
                           "the symbolic renderer's compiled order on the same pixels",
                          precision="exact", failure_example=tally.first_failure)


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _constant(case: OverlapCase) -> bool:
    """False when some overlap pixel has A nearer and another has B nearer."""
    signs, _power, _ = order_signs(case)
    return not {-1, 1} <= signs


def describe(case: OverlapCase) -> str:
    """The spheres, and one pixel where each is nearer."""
    _signs, _p, per_pixel = order_signs(case)
    where = {}
    for (x, y), sgn in zip(case.pixels, per_pixel, strict=True):
        if sgn in (-1, 1) and sgn not in where:
            where[sgn] = (x, y)
    a, b = case.scene.spheres
    return (f"e = {case.scene.e!r}; A: C = {a.center}, r = {a.radius!r}; B: C = {b.center}, r = {b.radius!r}; "
            f"A nearer at pixel {where.get(-1)}, B nearer at pixel {where.get(1)}")


def _pinned() -> OverlapCase:
    # two unit spheres side by side, centres 1 apart: each front cap is nearest on its own side
    s = Scene(e=10.0, spheres=(Sphere("A", (-0.5, 0.0, 0.0), 1.0, (0.5,) * 3),
                               Sphere("B", (0.5, 0.0, 0.0), 1.0, (0.5,) * 3)), lights=())
    return OverlapCase(s, ((-0.3, 0.0), (0.3, 0.0)))


def necessity_cases() -> list[proof.NecessityCase]:
    return [proof.NecessityCase("disjoint", interpenetrating_scenes(), _constant, pinned=_pinned(),
                                describe=describe)]


THEOREM = proof.theorem(
    __name__, id="3.3", title="The constant order theorem",
    hypotheses=(proof.Hypothesis("disjoint", "|C_A - C_B| > r_A + r_B"),))
