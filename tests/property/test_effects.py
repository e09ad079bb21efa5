"""Simulate only what a scene calls for: culling never changes a pixel, every decision is checked.

* culled and full renders are identical (chambers and image bit for bit), or
  every differing pixel is arbitrated by the exact oracle in the culled
  render's favour; on random valid scenes and on scenes built so that a
  shadow barely falls or barely cannot, and silhouettes barely overlap or miss;
* every culling decision is checked against a dense exact sampling: no
  sampled point of a receiver is shadowed by a culled blocker, no sampled
  pixel sees two spheres whose order was culled, no pixel sees a culled sphere;
* the fused backend equals the numpy path (identical chambers, |dI| <= 1e-12:
  both evaluate the same CSE'd expressions; pow and the fused multiply chain
  may differ by an ulp of a term of size <= 2).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderers import Light, Scene, pixel_grid, render, shadow, visibility
from renderers.effects import analyse, cone, cones_overlap
from renderers.exact import Oracle
from renderers.strategies import scenes
from tests._budget import examples

FUSED_TOLERANCE = 1e-12


def assert_culled_equals_full(scene, size=12):
    culled = render(scene, size, method="symbolic")
    full = render(scene, size, method="symbolic", cull=False)
    differ = (culled.chambers != full.chambers) | (culled.image != full.image).any(axis=-1)
    if differ.any():
        oracle = Oracle(scene)
        for j, i in zip(*np.nonzero(differ), strict=True):
            x, y = oracle.pixel_centre(int(i), int(j), size, size)
            assert oracle.decide(x, y).code == culled.chambers[j, i], f"culling changed pixel {(j, i)}"
    return culled.effects


def _rotate(v, axis, angle):
    axis = np.asarray(axis) / np.linalg.norm(axis)
    v = np.asarray(v)
    return v * math.cos(angle) + np.cross(axis, v) * math.sin(angle) + axis * (axis @ v) * (1 - math.cos(angle))


@st.composite
def barely_scenes(draw):
    """The chapter scene with light 2 or sphere B moved to within a hair of a culling threshold.

    Bisection on an angle finds where the cone gap is zero; the scene is then
    placed delta = +-10^(-12 .. -3) radians from it: a shadow that barely falls
    or barely cannot, silhouettes that barely overlap or barely miss.
    """
    base = Scene.default()
    a, b = base.spheres
    kind = draw(st.sampled_from(["shadow", "silhouette"]))
    delta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-12.0, -3.0))
    if kind == "shadow":
        cb = np.array(b.center)
        w0 = np.array(base.lights[1].position) - cb
        axis = np.cross(w0, -cb)

        def gap(phi):
            lp = cb + _rotate(w0, axis, phi)
            return cones_overlap(cone(lp, a.center, a.radius), cone(lp, b.center, b.radius))[1]
        lo, hi = 0.0, 1.0  # gap(0) < 0 (the chapter's overlap), gap(1 rad) > 0
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if gap(mid) < 0 else (lo, mid)
        lp = cb + _rotate(w0, axis, lo + delta)
        lights = (base.lights[0], Light(tuple(map(float, lp)), base.lights[1].color, "L2"))
        return replace(base, lights=lights)
    cb = np.array(b.center)
    eye = np.array(base.eye)

    def gap_s(s):
        c = cb + np.array([s, s, 0.0])
        return cones_overlap(cone(eye, a.center, a.radius), cone(eye, tuple(c), b.radius))[1]
    lo, hi = 0.0, 3.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap_s(mid) < 0 else (lo, mid)
    c = cb + np.array([lo, lo, 0.0]) * (1.0 + delta)
    return replace(base, spheres=(a, replace(b, center=tuple(map(float, c)))))


@settings(max_examples=examples(0.03))
@given(scenes(max_spheres=3, max_lights=2))
@example(Scene.default())
def test_the_culled_render_equals_the_full_one_on_random_valid_scenes(scene):
    assert_culled_equals_full(scene)


@settings(max_examples=examples(0.03))
@given(barely_scenes())
def test_the_culled_render_equals_the_full_one_at_the_culling_thresholds(scene):
    assert scene.violations() == []
    assert_culled_equals_full(scene, size=24)


def _sphere_points(center, radius, n=4000):
    """A dense Fibonacci sampling of a sphere's surface."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = math.pi * (1 + 5**0.5) * k
    s = np.sqrt(1 - z * z)
    return np.asarray(center) + radius * np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)


def assert_culling_decisions_hold(scene):
    eff = analyse(scene)
    names = [s.name for s in scene.spheres]
    for rec in eff.culled:
        if rec.kind == "shadow" and rec.receiver is not None:
            r, b = names.index(rec.receiver), names.index(rec.blocker)
            l = [scene.light_name(i) for i in range(len(scene.lights))].index(rec.light)
            rs, bs = scene.spheres[r], scene.spheres[b]
            pts = _sphere_points(rs.center, rs.radius)
            hit = shadow.blocked(pts, np.asarray(scene.lights[l].position), np.asarray(bs.center), bs.radius,
                                 method="certified")
            assert not hit.any(), f"culled shadow {rec} falls on {int(hit.sum())} sampled points"
        if rec.kind in ("order", "sphere") and rec.receiver is not None:
            x, y = pixel_grid(scene, 96, 96)
            s1 = scene.spheres[names.index(rec.receiver)]
            h1 = visibility.hit_sign(scene.e, x, y, s1.center, s1.radius) >= 0
            if rec.kind == "sphere":
                assert not h1.any(), f"culled sphere {rec.receiver} is seen"
            else:
                s2 = scene.spheres[names.index(rec.blocker)]
                h2 = visibility.hit_sign(scene.e, x, y, s2.center, s2.radius) >= 0
                assert not (h1 & h2).any(), f"culled order {rec}: a pixel sees both"


@settings(max_examples=examples(0.03))
@given(scenes(max_spheres=3, max_lights=2))
@example(Scene.default())
def test_every_culling_decision_holds_on_a_dense_exact_sampling(scene):
    assert_culling_decisions_hold(scene)


def test_the_chapter_scene_culls_exactly_the_two_shadows_a_never_casts_on_b():
    eff = analyse(Scene.default())
    culled = {(r.receiver, r.blocker, r.light) for r in eff.culled if r.kind == "shadow"}
    assert culled == {("B", "A", "L1"), ("B", "A", "L2")}
    kept = {(r.receiver, r.blocker, r.light) for r in eff.simulated if r.kind == "shadow"}
    assert kept == {("A", "B", "L1"), ("A", "B", "L2")}
    light2 = next(r for r in eff.simulated if r.kind == "shadow" and r.light == "L2")
    assert "0.095" in light2.reason  # the cones overlap by about 0.1 degree: a distance test would miss it
    assert eff.plan.order == (1, 0)


def test_declared_effects_are_culled():
    s = Scene.default()
    off = replace(s, shading=replace(s.shading, ks=0.0, ka=0.0),
                  lights=(s.lights[0], replace(s.lights[1], color=(0.0, 0.0, 0.0))))
    eff = analyse(off)
    kinds = {(r.kind, r.light) for r in eff.culled}
    assert ("specular", None) in kinds and ("ambient", None) in kinds and ("light", "L2") in kinds
    assert not eff.plan.specular and eff.plan.shaded == frozenset({0})
    assert_culled_equals_full(off, size=32)


def assert_fused_equals_numpy(scene, size, cull=True):
    a = render(scene, size, method="symbolic", backend="fused", cull=cull)
    b = render(scene, size, method="symbolic", cull=cull)
    np.testing.assert_array_equal(a.chambers, b.chambers)
    assert np.max(np.abs(a.image - b.image)) <= FUSED_TOLERANCE


def test_the_fused_backend_equals_the_numpy_path_on_the_shipped_scenes():
    from reports.accuracy import default_scenes

    for _label, scene in default_scenes():
        assert_fused_equals_numpy(scene, 48)
    # and without the analysis: the nearest hit decided per pixel, every shadow test compiled
    assert_fused_equals_numpy(Scene.default(), 48, cull=False)


# every example is a kernel structure of its own to compile (a few seconds each): few, but varied
@settings(max_examples=examples(0.006, 3), deadline=None)
@given(scenes(min_spheres=1, max_spheres=3, max_lights=2), st.booleans())
def test_the_fused_backend_equals_the_numpy_path_on_random_scenes(scene, cull):
    assert_fused_equals_numpy(scene, 16, cull)
