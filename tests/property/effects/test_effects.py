"""Simulate only what a scene calls for: culling never changes a pixel, every decision is checked.

* culled and full renders are identical (chambers and image bit for bit), or
  every differing pixel is arbitrated by the exact oracle in the culled
  render's favour; on crowds of 1 to 40 spheres and 1 to 8 lights, and on
  scenes built so that a silhouette or a shadow barely meets or barely misses
  a tile edge or a cone threshold;
* every cull holds on exactly the points the renderer evaluates: a surface
  culled from a tile has Delta < 0 at every pixel of it, and no blocker missing
  from a (tile, surface, light) list shadows any hit point the tile shows;
* the fused backend equals the numpy reference bit for bit: both evaluate the
  same generated text (renderers/formulas/generated.py) and the same exponentiation by
  squaring, so the bound derived for their difference is 0.  For a
  non-integral shininess both call ``**``, whose rounding numpy's SIMD loop and
  libm may do apart by an ulp; the image bound is then
  ks * sum_l c_l * 2 ulp(spec) plus one rounding per addition.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import replace

import mpmath
import numpy as np
import pytest
from hypothesis import event, example, find, given, settings
from hypothesis import strategies as st

from renderers import Light, Scene, Sphere, render
from renderers.effects.analysis import analyse, describe_record
from renderers.effects.bounds import ANGLE_MARGIN, POINT_SLACK, RELATIVE_SLACK, angle_between, cones
from renderers.formulas import generated as gen
from renderers.predicates import shadow
from renderers.predicates.exact import Oracle
from renderers.scene.camera import pixel_centres
from renderers.scene.model import Effects, Shading
from renderers.symbolic.renderer import SHADOW_TESTS
from renderers.symbolic.tiles import TILE, _rect_balls, build, silhouette_boxes
from renderers.symbolic.tiles import _filter as tile_filter
from tests._budget import examples
from theorems.inputs.scenes import crowds, scenes, shadow_pixel_scenes


def assert_culled_equals_full(scene, size=24):
    culled = render(scene, size, method="symbolic")
    full = render(scene, size, method="symbolic", cull=False)
    differ = (culled.chambers != full.chambers) | (culled.image != full.image).any(axis=-1)
    if differ.any():
        oracle = Oracle(scene)
        for j, i in zip(*np.nonzero(differ), strict=True):
            x, y = oracle.pixel_centre(int(i), int(j), size, size)
            assert oracle.decide(x, y).code == culled.chambers[j, i], \
                f"culling changed pixel {(j, i)}: culled {culled.chambers[j, i]}, full {full.chambers[j, i]}"
    return culled


def assert_every_cull_holds(scene, size=32):
    """Each culled surface misses every pixel of its tile; no culled blocker shadows a point the tile shows."""
    plan = analyse(scene).plan
    tl = build(scene, plan, size, size)
    xs, ys = pixel_centres(scene, size, size)
    frame = render(scene, size, method="symbolic", backend="numpy")
    n = len(scene.spheres)
    surf_bits = max(1, n.bit_length())
    listed = {(int(r), int(l), int(b)) for r, l, b in plan.shadows}
    for t in range(tl.count):
        i0, i1, j0, j1 = tl.bounds(t)
        x, y = np.meshgrid(xs[i0:i1], ys[j0:j1])
        cands = list(tl.surfaces_of(t))
        with np.errstate(invalid="ignore"):
            for k in set(range(n)) - set(cands):
                s = scene.spheres[k]
                delta = gen.camera_hit(x, y, scene.e, *s.center, s.radius)[0]
                assert (delta < 0).all(), f"sphere {s.name} culled from tile {t} but hit at {int((delta >= 0).sum())} px"
        if not scene.effects.shadows:
            continue  # declared: every lit mask is 1, nothing is culled
        owner = (frame.chambers[j0:j1, i0:i1] & ((1 << surf_bits) - 1)) - 1
        for slot, k in enumerate(cands):
            mine = owner == k
            if not mine.any():
                continue
            s = scene.spheres[k]
            with np.errstate(invalid="ignore"):
                _d, tt, _q = gen.camera_hit(x[mine], y[mine], scene.e, *s.center, s.radius)
            p = np.stack(gen.hit_point(x[mine], y[mine], scene.e, tt), axis=-1)
            for li, l in enumerate(plan.lights):
                pair = (tl.surface_ptr[t] + slot) * len(plan.lights) + li
                kept = set(tl.blockers[tl.shadow_ptr[pair]:tl.shadow_ptr[pair + 1]].tolist())
                for b in set(range(n)) - {k} - kept:
                    bs = scene.spheres[b]
                    hit = shadow.certified(p, np.asarray(scene.lights[l].position), np.asarray(bs.center), bs.radius)
                    where = "the scene-wide analysis" if (k, l, b) not in listed else f"tile {t}"
                    assert not hit.any(), (f"{where} culled the shadow of {bs.name} on {s.name} from "
                                           f"{scene.light_name(l)}, yet it falls on {int(hit.sum())} hit points")


# ---------------------------------------------------------------------------------------
# Scenes at the thresholds
# ---------------------------------------------------------------------------------------


def _bisect(f, lo: float, hi: float, steps: int = 90) -> float:
    """The root of an increasing f between lo (f < 0) and hi (f > 0)."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return lo


@st.composite
def tile_edge_scenes(draw):
    """Sphere B moved until its silhouette's box reaches a tile's first pixel column (or row), +- a hair.

    B keeps |C_B| >= 1.5, r <= 0.3 and c_z <= 2.5 (e = 4): disjoint from A and in front, by construction.
    """
    base = Scene.default()
    size = draw(st.sampled_from([2 * TILE, 3 * TILE]))
    axis = draw(st.sampled_from([0, 1]))
    edge = TILE * draw(st.integers(1, size // TILE - 1))
    xs, ys = pixel_centres(base, size, size)
    delta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-14.0, -3.0))
    r = draw(st.floats(0.05, 0.3))
    cz = draw(st.floats(1.5, 2.5))
    other = draw(st.floats(-0.5, 0.5))

    def scene_at(u):
        c = (u, other, cz) if axis == 0 else (other, u, cz)
        return replace(base, spheres=(base.spheres[0], replace(base.spheres[1], center=c, radius=r)))

    def past_the_edge(u):  # increasing in u: the box's right side past the tile's first column, or its bottom
        box = silhouette_boxes(scene_at(u))[1]  # past the tile's first row (rows go down as y decreases)
        return box[1] - xs[edge] if axis == 0 else box[2] - ys[edge]

    u = _bisect(past_the_edge, -3.0, 3.0)
    return scene_at(u * (1.0 + delta) if u else delta), size


@st.composite
def cone_threshold_scenes(draw):
    """The chapter scene with light 2 turned to within a hair of where B's cone from it leaves A's."""
    base = Scene.default()
    a, b = base.spheres
    delta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-12.0, -3.0))
    cb = np.array(b.center)
    w0 = np.array(base.lights[1].position) - cb
    axis = np.cross(w0, -cb)
    axis /= np.linalg.norm(axis)

    def light_at(phi):
        v = w0 * math.cos(phi) + np.cross(axis, w0) * math.sin(phi) + axis * (axis @ w0) * (1 - math.cos(phi))
        return cb + v

    def gap(phi):
        lp = light_at(phi)
        (ua, ub), (ha, hb) = (cones(lp, np.array([a.center, b.center]), np.array([a.radius, b.radius])))
        return float(angle_between(ua[None], ub[None])[0] - ha - hb)

    phi = _bisect(gap, 0.0, 1.0)
    lights = (base.lights[0], Light(tuple(map(float, light_at(phi + delta))), base.lights[1].color, "L2"))
    return replace(base, lights=lights)


@st.composite
def tile_shadow_scenes(draw):
    """Light 1 turned until one (tile, surface, light) list gains or loses B, then placed a hair either side."""
    base = Scene.default()
    size = 3 * TILE
    cb = np.array(base.spheres[1].center)
    w0 = np.array(base.lights[0].position) - cb
    turn = np.array([0.0, 0.0, 1.0])
    delta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-12.0, -3.0))
    hi = draw(st.floats(0.6, 1.4))

    def scene_at(phi):
        v = w0 * math.cos(phi) + np.cross(turn, w0) * math.sin(phi) + turn * (turn @ w0) * (1 - math.cos(phi))
        return replace(base, lights=(Light(tuple(map(float, cb + v)), (1.0, 1.0, 1.0), "L1"),))

    def kept(phi):
        s = scene_at(phi)
        return len(build(s, analyse(s).plan, size, size).blockers)

    k0 = kept(0.0)
    phi = _bisect(lambda p: 0.5 - (kept(p) != k0), 0.0, hi, steps=60) if kept(hi) != k0 else hi
    return scene_at(phi + delta), size


# ---------------------------------------------------------------------------------------
# Properties
# ---------------------------------------------------------------------------------------


@settings(max_examples=examples(0.02))
@given(crowds(max_spheres=40, max_lights=8))
@example(Scene.default())
def test_the_culled_render_equals_the_full_one_on_crowds_of_up_to_40_spheres_and_8_lights(scene):
    assert_culled_equals_full(scene)


@settings(max_examples=examples(0.02))
@given(scenes(max_spheres=3, max_lights=2))
def test_the_culled_render_equals_the_full_one_on_random_valid_scenes(scene):
    assert_culled_equals_full(scene)


@settings(max_examples=examples(0.02))
@given(st.one_of(tile_edge_scenes(), tile_shadow_scenes()))
def test_the_culled_render_equals_the_full_one_at_tile_edges(case):
    scene, size = case
    assert scene.violations() == []
    assert_culled_equals_full(scene, size)
    assert_every_cull_holds(scene, size)


@settings(max_examples=examples(0.02))
@given(cone_threshold_scenes())
def test_the_culled_render_equals_the_full_one_at_the_cone_thresholds(scene):
    assert scene.violations() == []
    assert_culled_equals_full(scene, size=32)
    assert_every_cull_holds(scene)


@settings(max_examples=examples(0.02))
@given(crowds(max_spheres=40, max_lights=8))
@example(Scene.default())
def test_every_cull_holds_on_the_points_the_renderer_evaluates(scene):
    assert_every_cull_holds(scene)


def _exact_near_hit(scene, x: float, y: float, sphere):
    """The exact near hit point of the camera ray through (x, y) on ``sphere``, in 50-digit mpmath (None: a miss)."""
    e = mpmath.mpf(float(scene.e))
    d = (mpmath.mpf(x), mpmath.mpf(y), -e)
    f = tuple(mpmath.mpf(v) for v in (-sphere.center[0], -sphere.center[1], float(scene.e) - sphere.center[2]))
    a, b = sum(v * v for v in d), sum(p * q for p, q in zip(d, f, strict=True))
    delta = b * b - a * (sum(v * v for v in f) - mpmath.mpf(sphere.radius) ** 2)
    if delta < 0:
        return None
    t = (-b - mpmath.sqrt(delta)) / a
    return (t * d[0], t * d[1], e + t * d[2])


@settings(max_examples=examples(0.1), deadline=None)
@given(scenes(max_spheres=3, max_lights=1), st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
@example(Scene.default(), [0.30, 0.45, 0.40, 0.62])
def test_a_tile_s_bounding_ball_holds_the_exact_hit_point_of_every_ray_through_its_rectangle(scene, corners):
    # the ball that the blocker cull of renderers.symbolic.tiles tests (its margins: RELATIVE_SLACK, ANGLE_SLACK,
    # ANGLE_MARGIN, POINT_SLACK), against the exact hit points of rays through the corners and inside the rectangle
    scene = scene.normalized()
    h = scene.half_width
    (x0, x1), (y0, y1) = sorted(h * (2 * v - 1) for v in corners[:2]), sorted(h * (2 * v - 1) for v in corners[2:])
    n = len(scene.spheres)
    rects = tuple(np.full(n, v) for v in (x0, x1, y0, y1))
    centre, rad = _rect_balls(scene, rects, np.arange(n))
    checked = 0
    with mpmath.workdps(50):
        for k, s in enumerate(scene.spheres):
            for x in np.linspace(x0, x1, 5):
                for y in np.linspace(y0, y1, 5):
                    p = _exact_near_hit(scene, float(x), float(y), s)
                    if p is None:
                        continue
                    checked += 1
                    gap = mpmath.sqrt(sum((a - mpmath.mpf(float(c))) ** 2 for a, c in zip(p, centre[k], strict=True)))
                    assert gap <= mpmath.mpf(float(rad[k])), (s.name, x, y, float(gap), float(rad[k]))
    event("rays that hit: " + ("none" if not checked else "some"))


def test_the_chapter_scene_culls_exactly_the_two_shadows_a_never_casts_on_b():
    eff = analyse(Scene.default())
    culled = {(r.receiver, r.blocker, r.light) for r in eff.culled if r.kind == "shadow"}
    assert culled == {("B", "A", "L1"), ("B", "A", "L2")}
    kept = {(r.receiver, r.blocker, r.light) for r in eff.simulated if r.kind == "shadow"}
    assert kept == {("A", "B", "L1"), ("A", "B", "L2")}
    light2 = next(r for r in eff.simulated if r.kind == "shadow" and r.light == "L2")
    assert "0.095" in light2.reason  # the cones overlap by about 0.1 degree: a distance test would miss it
    assert eff.plan.order == (1, 0)  # B has the smaller camera power: it is tried first (Thm 3.3c)


def test_declared_effects_are_culled():
    s = Scene.default()
    off = replace(s, shading=replace(s.shading, ks=0.0, ka=0.0),
                  lights=(s.lights[0], replace(s.lights[1], color=(0.0, 0.0, 0.0))))
    eff = analyse(off)
    kinds = {(r.kind, r.light) for r in eff.culled}
    assert ("specular", None) in kinds and ("ambient", None) in kinds and ("light", "L2") in kinds
    assert not eff.plan.specular and eff.plan.shaded == (0,) and eff.plan.lights == (0, 1)
    assert_culled_equals_full(off, size=32)


def test_tiles_try_few_surfaces_on_a_crowd():
    """The effects a pixel calls for: on a 40-sphere crowd a pixel tries a few surfaces, not 40."""
    scene = _forty()
    culled = render(scene, 64, method="symbolic")
    full = render(scene, 64, method="symbolic", cull=False)
    assert culled.stats["surface_tests"] < full.stats["surface_tests"] / 4
    assert culled.stats["shadow_tests"] < full.stats["shadow_tests"] / 4


def _forty() -> Scene:
    """40 small spheres on a ring in front of A, two lights: a fixed, readable crowd."""
    a = Scene.default().spheres[0]
    ring = tuple(Sphere(f"R{k}", (1.6 * math.cos(2 * math.pi * k / 39), 1.6 * math.sin(2 * math.pi * k / 39), 1.2),
                        0.1, (0.3, 0.5, 0.7)) for k in range(39))
    return Scene(e=4.0, spheres=(a, *ring), lights=Scene.default().lights)


def assert_fused_equals_numpy(scene, size, cull=True, predicate="certified"):
    a = render(scene, size, method="symbolic", backend="fused", cull=cull, shadow=predicate)
    b = render(scene, size, method="symbolic", backend="numpy", cull=cull, shadow=predicate)
    np.testing.assert_array_equal(a.chambers, b.chambers)
    if float(scene.shading.shininess).is_integer():
        np.testing.assert_array_equal(a.image, b.image)  # the same operations: the derived bound is 0
    else:
        ulp = np.spacing(1.0)
        bound = scene.shading.ks * sum(max(li.color) for li in scene.lights) * 2 * ulp + 8 * ulp
        assert np.max(np.abs(a.image - b.image)) <= bound


SHININESS_100 = Scene(
    e=1.0,
    spheres=(Sphere("A", (0.042573833108609814, -0.05676511081147975, 0.23580872229713007), 0.05676511081147975,
                    (0.0, 0.0, 0.0)),
             Sphere("B", (0.0, 0.0, -0.8252435261354183), 1.0, (0.0, 0.0, 0.0))),
    lights=(Light((0.14497707830519888, 0.14497707830519888, 1.290244110767008), (0.0, 0.0, 1.0), "L1"),),
    shading=Shading((0.0, 0.0, 0.0), 0.0, 0.0, 1.0, 100.0, "blinn"), effects=Effects(True))


def test_the_fused_backend_equals_the_numpy_path_on_the_shipped_scenes():
    from reports.accuracy import default_scenes

    for _label, scene in default_scenes():
        for predicate in SHADOW_TESTS:
            assert_fused_equals_numpy(scene, 48, predicate=predicate)
    assert_fused_equals_numpy(Scene.default(), 48, cull=False)


@settings(max_examples=examples(0.05))
@given(st.one_of(scenes(min_spheres=1, max_spheres=3, max_lights=2), crowds(max_spheres=12, max_lights=4)),
       st.booleans(), st.sampled_from(SHADOW_TESTS))
@example(SHININESS_100, False, "certified")  # shininess 100 amplified a different evaluation order to 1.3e-12
@example(Scene(e=1.0, spheres=(Sphere("A", (0.03, 0.03, 0.84875), 0.03, (0.0, 0.0, 0.0)),), lights=(),
               shading=Shading((0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 32.0, "blinn"), effects=Effects(True)),
         True, "roots")  # a frame in which no tile lists a surface: the reference indexed an empty list
def test_the_fused_backend_equals_the_numpy_path_on_random_scenes_with_every_shadow_test(scene, cull, predicate):
    assert_fused_equals_numpy(scene, 16, cull, predicate)


@settings(max_examples=examples(0.05))
@given(shadow_pixel_scenes(), st.booleans())
def test_the_fused_backend_equals_the_numpy_path_where_a_shadow_segment_grazes_its_blocker(bp, cull):
    frame = render(bp.scene, bp.width, bp.height, method="symbolic", backend="fused", cull=cull)
    event(f"pixels the tile kernel's first stage left to the reference: {frame.stats['reference_pixels']}")
    assert_fused_equals_numpy(bp.scene, bp.width, cull)


def test_a_pixel_the_tile_kernel_cannot_decide_is_flagged_and_decided_by_the_reference():
    # the flagged path must really run (a seeded search for a frame with a pixel the first stage leaves open),
    # and the frame it gives is the reference's
    bp = find(shadow_pixel_scenes(), lambda c: render(c.scene, c.width, c.height).stats["reference_pixels"] > 0,
              settings=settings(database=None, derandomize=True, max_examples=100))
    frame = render(bp.scene, bp.width, bp.height, method="symbolic", backend="fused")
    open_ = frame.stats["reference_pixels"]
    assert 0 < open_ < bp.width * bp.height
    assert_fused_equals_numpy(bp.scene, bp.width)


def _cone_gap_scene(gap: float) -> tuple[Scene, float]:
    """The receiver A (radius 1 at the origin) and a blocker B (radius 0.5, 3 from the light, between it and A)
    whose cones from the light L = (0, 6, 0) are ``gap`` radians apart (negative: overlapping), and the gap
    the float scene has, in 50-digit mpmath (the cone of A widened by POINT_SLACK |A - E|, as the cull widens it)."""
    e, r_a, r_b, d_a, d_b = 10.0, 1.0, 0.5, 6.0, 3.0
    light = (0.0, d_a, 0.0)
    widened = r_a + POINT_SLACK * math.hypot(0.0, e)
    with mpmath.workdps(50):
        theta = mpmath.asin(mpmath.mpf(widened) / d_a) + mpmath.asin(mpmath.mpf(r_b) / d_b) + gap
        centre = (float(d_b * mpmath.sin(theta)), float(d_a - d_b * mpmath.cos(theta)), 0.0)
        scene = Scene(e=e, spheres=(Sphere("A", (0.0, 0.0, 0.0), r_a, (0.8, 0.8, 0.8)),
                                    Sphere("B", centre, r_b, (0.8, 0.8, 0.8))),
                      lights=(Light(light, (1.0, 1.0, 1.0), "L1"),))
        u = [mpmath.mpf(c) - mpmath.mpf(li) for c, li in zip(centre, light, strict=True)]
        angle = mpmath.acos(-u[1] / mpmath.sqrt(sum(v * v for v in u)))  # from the light's direction to A, (0, -1, 0)
        true_gap = angle - mpmath.asin(mpmath.mpf(widened) / d_a) - mpmath.asin(mpmath.mpf(r_b) / mpmath.sqrt(
            sum(v * v for v in u)))
    return scene, float(true_gap)


@pytest.mark.parametrize("multiple", [-2.0, -0.5, 0.0, 0.5, 0.9, 1.1, 2.0, 100.0])
def test_a_shadow_test_is_kept_while_its_cones_are_within_the_angle_margin_and_culled_past_it(multiple):
    # a margin of the wrong sign (half_b - ANGLE_MARGIN) culled a shadow test whose cones overlap by
    # less than the margin, and no render could tell (no pixel centre falls in a 1e-10 rad sliver of shadow).
    # The decision itself, at gaps of +-the margin and closer: kept up to ANGLE_MARGIN, culled past it
    scene, gap = _cone_gap_scene(multiple * ANGLE_MARGIN)
    assert scene.violations() == []
    assert abs(gap - multiple * ANGLE_MARGIN) < 1e-14  # the float scene has the gap asked for
    plan = analyse(scene).plan
    kept = {tuple(row) for row in plan.shadows.tolist()}
    assert ((0, 0, 1) in kept) == (gap <= ANGLE_MARGIN), (
        f"cones {gap:.3e} rad apart (ANGLE_MARGIN {ANGLE_MARGIN:.0e}): the shadow of B on A from L1 was "
        f"{'kept' if (0, 0, 1) in kept else 'culled'}")
    # the per-tile cull makes the same decision for a region ball: here A's own (widened) ball
    widened = 1.0 + POINT_SLACK * scene.e
    pair, _blocker = tile_filter(scene, replace(plan, shadows=np.array([[0, 0, 1]], dtype=np.int32)),
                                 np.array([[0.0, 0.0, 0.0]]), np.array([widened]), np.array([0]), np.array([1]))
    assert (pair.size == 1) == (gap <= ANGLE_MARGIN), (
        f"cones {gap:.3e} rad apart: the tile cull {'kept' if pair.size else 'culled'} B for the region")


@pytest.mark.parametrize("below", [1e-16, 3e-16, 1e-15, 2e-15])
def test_a_shadow_test_whose_cones_are_a_few_ulps_inside_the_angle_margin_is_kept_despite_rounding(below):
    # the dot-product test keeps a pair when u . w >= cos(a + b + ANGLE_MARGIN) - DOT_SLACK: the slack is
    # subtracted so that the rounding of u, w and the cosines (a few ulps) can only keep more.  A gap within
    # ANGLE_MARGIN by less than the slack (here 1e-16 to 2e-15 rad, the slack being about 3e-15 rad at these
    # cones) is where a slack of the wrong sign culls what the margin promises to keep
    scene, gap = _cone_gap_scene(ANGLE_MARGIN - below)
    assert gap <= ANGLE_MARGIN and abs(gap - (ANGLE_MARGIN - below)) < 1e-16, gap  # the float scene's true gap
    plan = analyse(scene).plan
    assert (0, 0, 1) in {tuple(row) for row in plan.shadows.tolist()}, (
        f"cones {ANGLE_MARGIN - gap:.2e} rad inside ANGLE_MARGIN: the shadow of B on A from L1 was culled")
    widened = 1.0 + POINT_SLACK * scene.e
    pair, _blocker = tile_filter(scene, replace(plan, shadows=np.array([[0, 0, 1]], dtype=np.int32)),
                                 np.array([[0.0, 0.0, 0.0]]), np.array([widened]), np.array([0]), np.array([1]))
    assert pair.size == 1, f"cones {ANGLE_MARGIN - gap:.2e} rad inside ANGLE_MARGIN: the tile cull culled B"


def _edge_scene(side: float, over: float) -> Scene:
    """The chapter's second sphere with a sphere of radius 0.5 beside it, moved along x (by bisection on the float
    box) until its silhouette box's inner edge lies at ``side`` h (1 + over): ``over`` < 0 inside the image."""
    s = Scene.default()

    def at(cx: float) -> Scene:
        return replace(s, spheres=(s.spheres[1], replace(s.spheres[0], center=(side * cx, 0.0, -4.0), radius=0.5)))

    def inner_edge(scene: Scene) -> float:
        box = silhouette_boxes(scene)[1]
        return float(box[0] if side > 0 else -box[1])

    lo, hi = 0.0, 100.0
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if inner_edge(at(mid)) < at(mid).half_width * (1 + over) else (lo, mid)
    return at(lo)


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("over", [-5e-10, -1e-12, 0.0, 2e-9, 1e-6])
def test_a_sphere_whose_silhouette_box_touches_the_image_square_is_in_view_and_one_just_past_the_margin_is_not(
        side, over):
    # the view test widens the closed square [-h, h]^2 by a relative 1e-9 (the box's own rounding is a few ulps);
    # a margin of the wrong sign (h (1 - 1e-9)) drops a sphere whose box reaches the square by less than that
    scene = _edge_scene(side, over)
    box, h = silhouette_boxes(scene)[1], scene.half_width
    edge = box[0] if side > 0 else -box[1]
    assert scene.violations() == [] and abs(edge / h - 1 - over) < 1e-12, (edge / h - 1, over)
    in_view = bool(analyse(scene).counts["sphere"]["simulated"] == 2)
    assert in_view == (over <= 0.0), (
        f"a silhouette box whose edge is at {edge / h - 1:+.2e} h past the image's edge was "
        f"{'in' if in_view else 'out of'} view (the square's margin is a relative 1e-9)")


@pytest.mark.parametrize("side", range(4))
def test_a_silhouette_box_whose_edge_lies_exactly_on_the_widened_image_square_is_in_view(monkeypatch, side):
    # the square is closed on all four sides: a box edge at exactly h (1 + RELATIVE_SLACK) still meets it, and one
    # float past it does not
    from renderers.effects import analysis

    scene = Scene.default()
    h = scene.half_width * (1.0 + RELATIVE_SLACK)
    inside = np.array([-0.5 * h, 0.5 * h, -0.5 * h, 0.5 * h])
    for edge, want in ((h, True), (math.nextafter(h, math.inf), False)):
        box = inside.copy()
        box[side] = edge if side in (0, 2) else -edge  # xmin, xmax, ymin, ymax: the box beyond one side
        box[side ^ 1] = box[side] + (h if side in (0, 2) else -h)
        monkeypatch.setattr(analysis, "silhouette_boxes", lambda _scene, box=box: np.array([box]))
        assert bool(analysis.silhouette_in_view(scene)[0]) is want, (side, box, h)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_shadows_off_culls_exactly_the_triples_that_cull_false_would_test(n):
    # n (n - 1) |lights| (receiver, light, blocker) triples: none for one sphere, which has no other to block it
    s = Scene.default()
    spheres = tuple(replace(s.spheres[0], name=f"S{k}", center=(3.0 * k, 0.0, -4.0 - 3.0 * k), radius=0.5)
                    for k in range(n))
    scene = replace(s, spheres=spheres)
    every = analyse(scene, cull=False).counts["shadow"]["simulated"]
    off = analyse(scene.toggled(shadows=False)).counts["shadow"]
    assert every == n * (n - 1) * len(scene.lights) and off == {"simulated": 0, "culled": every}, (every, off)
    # and the plans say it: every triple, or none (an int32 (m, 3) array either way)
    plans = analyse(scene, cull=False).plan.shadows, analyse(scene.toggled(shadows=False)).plan.shadows
    assert [(p.shape, p.dtype) for p in plans] == [((every, 3), np.int32), ((0, 3), np.int32)], plans


def test_the_chapter_scene_s_effects_read_as_the_report_prints_them():
    eff = analyse(Scene.default())
    lines = eff.describe().splitlines()
    assert lines[0] == "simulated:" and lines.count("culled:") == 1, lines
    shown = lines[1:lines.index("culled:")], lines[lines.index("culled:") + 1:]
    assert shown == ([f"  {describe_record(r)}" for r in eff.simulated], [f"  {describe_record(r)}" for r in eff.culled])
    assert ("  shadow (receiver B, blocker A, light L2): cones overlap by 0.0953 deg but the receiver comes first "
            "from the light (power 89.2876 < 103, Thm 3.3c)") in lines, lines
    assert "  order: nearest-first by the camera's power, compared exactly (Thm 3.3c): B, A" in lines, lines
    assert eff.counts["shadow"] == {"simulated": 2, "culled": 2}, eff.counts


@pytest.mark.parametrize("name", ["chapter", "forty"])
def test_every_shadow_triple_of_the_spheres_in_view_is_simulated_or_culled_once(name):
    scene = Scene.default() if name == "chapter" else _forty()
    n, lights = len(scene.spheres), len(scene.lights)
    view = analyse(scene).counts["sphere"]["simulated"]  # receivers whose silhouette meets the view
    c = analyse(scene).counts["shadow"]
    assert c["simulated"] + c["culled"] == view * (n - 1) * lights, (
        f"{c['simulated']} simulated + {c['culled']} culled shadow triples, but {view} receivers in view, "
        f"{n - 1} blockers each and {lights} lights make {view * (n - 1) * lights}")


def test_a_crowd_lists_a_few_effects_of_each_kind_and_counts_the_rest():
    from renderers.effects.analysis import DETAIL

    eff = analyse(_forty())
    text = eff.describe()
    for side, records in (("simulated", eff.simulated), ("culled", eff.culled)):
        for kind, c in eff.counts.items():
            listed = sum(r.kind == kind for r in records)
            assert listed == min(c[side], DETAIL), (side, kind, listed, c)
            if c[side] > listed:
                assert f"... and {c[side] - listed:,} more {kind} effects {side} (in all {c[side]:,})" in text, text
    assert eff.counts["sphere"]["culled"] > DETAIL  # the crowd has more spheres out of view than are listed


def test_the_chapter_scene_moved_off_the_origin_culls_the_same_shadows():
    # the culls depend on the spheres' and lights' relative positions only; in the chapter scene A sits at the
    # origin, where |C_A|^2 + |C_B|^2 - 2 C_A.C_B = |C_B|^2 whatever the factor of C_A.C_B (the mutant 2 -> 3
    # survived); moved, every term counts
    s = Scene.default()
    v = np.array([0.75, -0.5, -1.25])
    moved = replace(s, spheres=tuple(replace(b, center=tuple(np.add(b.center, v).tolist())) for b in s.spheres),
                    lights=tuple(replace(li, position=tuple(np.add(li.position, v).tolist())) for li in s.lights))
    assert not moved.violations()
    culled = {(r.receiver, r.blocker, r.light) for r in analyse(moved).culled if r.kind == "shadow"}
    assert culled == {("B", "A", "L1"), ("B", "A", "L2")}, culled
    assert analyse(moved).counts["shadow"] == {"simulated": 2, "culled": 2}


#: the chapter scene's effects, as `symrender report` prints them: light 2's cones overlap by under a tenth of a
#: degree, and of each pair of overlapping cones the one whose sphere is nearer the light is the blocker (Thm 3.3c)
CHAPTER_EFFECTS = """simulated:
  light (light L1): enabled, colour [1.0, 1.0, 1.0]
  light (light L2): enabled, colour [0.9, 0.65, 0.25]
  specular: ks = 0.5
  ambient: ka = 0.1, ambient = [0.15, 0.15, 0.16]
  sphere (receiver A): its silhouette meets the view
  sphere (receiver B): its silhouette meets the view
  order: nearest-first by the camera's power, compared exactly (Thm 3.3c): B, A
  shadow (receiver A, blocker B, light L1): cones from the light overlap by 5.46 deg and the blocker comes first (Thm 3.3c)
  shadow (receiver A, blocker B, light L2): cones from the light overlap by 0.0953 deg and the blocker comes first (Thm 3.3c)
culled:
  shadow (receiver B, blocker A, light L1): cones overlap by 5.46 deg but the receiver comes first from the light (power 116.088 < 149, Thm 3.3c)
  shadow (receiver B, blocker A, light L2): cones overlap by 0.0953 deg but the receiver comes first from the light (power 89.2876 < 103, Thm 3.3c)"""

#: every kind of cull at once: L1 disabled, L2 black, no specular or ambient term, a sphere C far out of view, and
#: a light "key" below whose cones all fall apart
EVERY_CULL = """simulated:
  light (light key): enabled, colour [1.0, 1.0, 1.0]
  sphere (receiver A): its silhouette meets the view
  sphere (receiver B): its silhouette meets the view
  order: nearest-first by the camera's power, compared exactly (Thm 3.3c): B, A, C
  shadow (receiver A, blocker B, light L2): cones from the light overlap by 0.0953 deg and the blocker comes first (Thm 3.3c)
culled:
  light (light L1): disabled in the scene file
  light (light L2): colour (0, 0, 0): its terms are 0 (its lit bit is kept)
  specular: ks = 0.0
  ambient: ka = 0.0, ambient = [0.15, 0.15, 0.16]
  sphere (receiver C): its silhouette ellipse (Thm 3.4) misses the view (it still casts shadows)
  shadow (receiver A, blocker C, light L2): cones from the light apart by 31.9 deg
  shadow (receiver B, blocker A, light L2): cones overlap by 0.0953 deg but the receiver comes first from the light (power 89.2876 < 103, Thm 3.3c)
  shadow (receiver B, blocker C, light L2): cones from the light apart by 28.1 deg
  shadow (receiver A, blocker B, light key): cones from the light apart by 0.852 deg
  shadow (receiver A, blocker C, light key): cones from the light apart by 67.9 deg
  shadow (receiver B, blocker A, light key): cones from the light apart by 0.852 deg
  shadow (receiver B, blocker C, light key): cones from the light apart by 70.3 deg"""


#: one sphere under one light: nothing to cull
NOTHING_CULLED = """simulated:
  light (light L1): enabled, colour [1.0, 1.0, 1.0]
  specular: ks = 0.5
  ambient: ka = 0.1, ambient = [0.15, 0.15, 0.16]
  sphere (receiver A): its silhouette meets the view
  order: nearest-first by the camera's power, compared exactly (Thm 3.3c): A
culled:
  nothing"""


def test_every_kind_of_effect_simulated_or_culled_reads_in_full_as_the_report_prints_it():
    s = Scene.default()
    every = replace(s, lights=(replace(s.lights[0], enabled=False), replace(s.lights[1], color=(0.0, 0.0, 0.0)),
                               Light((0.0, -9.0, 3.0), (1.0, 1.0, 1.0), "key")),
                    shading=replace(s.shading, ks=0.0, ka=0.0),
                    spheres=(*s.spheres, Sphere("C", (40.0, 0.0, -5.0), 0.5, (0.5, 0.5, 0.5))))
    assert not every.violations(), every.violations()
    alone = replace(s, spheres=s.spheres[:1], lights=s.lights[:1])
    for scene, text in ((s, CHAPTER_EFFECTS), (every, EVERY_CULL), (alone, NOTHING_CULLED)):
        got = analyse(scene).describe()
        assert got == text, "\n".join(difflib.unified_diff(text.splitlines(), got.splitlines(), "expected", "now",
                                                           lineterm=""))


def test_an_effect_record_reads_as_the_dict_of_its_fields_which_the_report_writes():
    eff = analyse(Scene.default().toggled(disabled=["L1"]))
    record = next(r for r in eff.culled if r.kind == "light")
    assert record.as_dict() == {"kind": "light", "reason": "disabled in the scene file", "receiver": None,
                                "blocker": None, "light": "L1"}, record.as_dict()


@pytest.mark.parametrize("cull", [True, False])
def test_a_scene_built_from_lists_is_analysed_as_the_same_scene_built_from_tuples(cull):
    # a scene holding lists is unhashable, so its analysis is not cached: it must give the same effects and plan
    s = Scene.default()
    listed = replace(s, spheres=tuple(replace(sp, center=list(sp.center)) for sp in s.spheres))
    with pytest.raises(TypeError):
        hash(listed)
    a, b = analyse(listed, cull=cull), analyse(s, cull=cull)
    assert (a.simulated, a.culled, a.counts) == (b.simulated, b.culled, b.counts), a.describe()
    def fields(p):
        return p.order, p.lights, p.shaded, p.specular, p.shadows.tolist(), p.cull

    assert fields(a.plan) == fields(b.plan), (a.plan, b.plan)
