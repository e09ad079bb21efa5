"""Cells 5(b) and 5(c): the boundary curves are the zero sets of what the renderers compute.

The shadow curve's function g is positive exactly where the certified
predicate says "blocked" (up to the stable terms' own error bound: g's sign
may differ from the exact one only where some quantity lies within its bound
of 0); every silhouette's sign is the camera hit test; the penumbra census adds
up to each surface's pixels.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

from renderers import Scene, render
from renderers.audit import boundaries
from renderers.formulas.chambers import lit_of, surface_of
from renderers.predicates import shadow
from renderers.scene.camera import pixel_grid
from tests._budget import examples
from theorems.inputs.scenes import scenes


def _near_zero(scene, receiver, light, blocker, x, y):
    """Where the stable terms' bound does not decide a sign: the only pixels g may disagree at."""
    from renderers.formulas import algebra
    from renderers.predicates import visibility

    s = scene.spheres[receiver]
    t = visibility.near_root(scene.e, x, y, np.asarray(s.center, dtype=float), s.radius)
    p = np.nan_to_num(np.stack(algebra.hit_point(scene.e, x, y, t), axis=-1))
    b = scene.spheres[blocker]
    vals, errs = shadow.stable_terms(p, np.asarray(scene.lights[light].position, dtype=float),
                                     np.asarray(b.center, dtype=float), b.radius)
    return (np.abs(vals) <= errs).any(axis=-1)


def assert_shadow_curves_bound_the_lit_masks(frame) -> int:
    """On each receiver and light: shadowed (lit bit 0) exactly where some blocker's g is positive."""
    scene = frame.scene
    n = len(scene.spheres)
    x, y = pixel_grid(scene, frame.width, frame.height)
    surf = surface_of(frame.chambers, n)
    groups: dict[tuple[int, int], list] = {}
    for curve in boundaries.curves(frame):
        if curve.kind == "shadow":
            groups.setdefault((curve.spheres[0], curve.light), []).append(curve)
    checked = 0
    for (k, light), group in groups.items():
        on = surf == k + 1
        blocked = np.zeros(on.shape, dtype=bool)
        unsure = np.zeros(on.shape, dtype=bool)
        for curve in group:
            blocked |= np.nan_to_num(curve.values, nan=-1.0) > 0
            unsure |= _near_zero(scene, k, light, curve.spheres[1], x, y)
        shadowed = ~lit_of(frame.chambers, n, light).astype(bool)
        wrong = on & (blocked != shadowed) & ~unsure
        assert not wrong.any(), f"receiver {k}, light {light}: g's sign disagrees with the lit mask at " \
                                f"{np.argwhere(wrong)[:5].tolist()}"
        checked += int(on.sum())
    return checked


def test_the_chapter_scene_s_shadow_boundary_is_the_zero_contour_of_g():
    frame = render(Scene.default(), 96, method="symbolic")
    assert assert_shadow_curves_bound_the_lit_masks(frame) > 0
    crossing = {c.label for c in boundaries.curves(frame) if boundaries.crosses(c.values)}
    # Cell 5(c)'s curves on the chapter scene: both silhouettes, and B's shadow on A from each light
    assert crossing == {"Delta_A = 0", "Delta_B = 0", "L1: B on A", "L2: B on A"}


@settings(max_examples=examples(0.02))
@given(scene=scenes(max_spheres=3, max_lights=2))
def test_on_any_scene_g_is_positive_only_where_the_renderer_shadows(scene):
    frame = render(scene, 24, method="symbolic")
    assert_shadow_curves_bound_the_lit_masks(frame)
    n = len(scene.spheres)
    x, y = pixel_grid(scene, 24, 24)
    surf = surface_of(frame.chambers, n)
    for k in range(n):
        delta = boundaries.silhouette(scene, k, x, y)
        assert not ((surf == k + 1) & (delta < 0)).any(), "a pixel on sphere k outside its silhouette conic"


def test_the_penumbra_census_partitions_each_surface_and_the_xor_is_the_penumbra():
    frame = render(Scene.default(), 96, method="symbolic")
    rows = boundaries.penumbra_census(frame)
    n = 2
    surf = surface_of(frame.chambers, n)
    l1, l2 = (lit_of(frame.chambers, n, l).astype(bool) for l in (0, 1))
    for k, row in enumerate(rows):
        on = surf == k + 1
        assert row["pixels"] == int(on.sum()) == row["lit_by_all"] + row["penumbra"] + row["umbra"]
        assert row["penumbra"] == int((on & (l1 ^ l2)).sum())
    assert rows[0]["penumbra"] > 0, "the chapter scene's penumbra on A vanished"
