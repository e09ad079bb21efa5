"""Numeric and symbolic agree inside chambers; every flip is a boundary pixel.

The interior tolerance is the rounding radius of renderers.effects.rounding, per
pixel (about 4.5e-13 on a typical pixel of the chapter scene, larger where a
camera ray grazes a silhouette).  A flip is legitimate only when the exact
oracle puts a deciding quantity within its rounding radius of zero, or finds
an exact tie.
"""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderers import Scene, census, render
from renderers.audit.census import flip_is_within_rounding
from tests._budget import examples
from tests._frames import assert_interior_agreement
from theorems.inputs.scenes import BoundaryPixel, crowds, scenes, shadow_pixel_scenes, silhouette_pixel_scenes


def assert_every_flip_is_a_boundary_pixel(a, b) -> int:
    c = census(a, b, arbiter="exact")
    for j, i in zip(*np.nonzero(c.flip_mask), strict=True):
        ca, cb = int(a.chambers[j, i]), int(b.chambers[j, i])
        assert flip_is_within_rounding(a.scene, a.width, a.height, int(j), int(i), ca, cb) \
            or (j, i) in c.flip_verdicts.get("tie", []), f"flip at {(j, i)}: {ca} vs {cb} is not a boundary pixel"
    assert sum(c.arbitration.values()) == c.flips
    return c.flips


def assert_numeric_and_symbolic_agree_off_boundaries(scene, width: int, height: int) -> float:
    """Both renders of ``scene``: every flip a boundary pixel, the interior within rounding; the worst interior gap."""
    a = render(scene, width, height, method="numeric")
    b = render(scene, width, height, method="symbolic")
    assert_every_flip_is_a_boundary_pixel(a, b)
    return assert_interior_agreement(a, b)


def test_symbolic_and_numeric_agree_off_boundaries_on_the_default_scene():
    worst = assert_numeric_and_symbolic_agree_off_boundaries(Scene.default(), 128, 128)
    assert 0.0 < worst < 1.0  # within the rounding radius, and not vacuously: the renderers do differ


@settings(max_examples=examples(0.05))
@given(scenes(max_spheres=3, max_lights=2))
@example(Scene.default())
def test_symbolic_and_numeric_agree_off_boundaries_on_random_valid_scenes(scene):
    assert_numeric_and_symbolic_agree_off_boundaries(scene, 12, 10)


@settings(max_examples=examples(0.02))
@given(crowds(max_spheres=40, max_lights=8))
def test_symbolic_and_numeric_agree_off_boundaries_on_crowds_of_up_to_40_spheres(scene):
    assert_numeric_and_symbolic_agree_off_boundaries(scene, 20, 18)


@settings(max_examples=examples(0.1))
@given(st.one_of(silhouette_pixel_scenes(), shadow_pixel_scenes()))
def test_flips_on_pixels_a_boundary_passes_through_are_within_rounding(bp: BoundaryPixel):
    assert_numeric_and_symbolic_agree_off_boundaries(bp.scene, bp.width, bp.height)


def test_the_boundary_families_really_produce_flips():
    """Keeps the flip property honest: some generated boundary pixels do flip."""
    flips = 0

    @settings(max_examples=150, derandomize=True, database=None)
    @given(shadow_pixel_scenes())
    def count(bp):
        nonlocal flips
        a = render(bp.scene, bp.width, bp.height, method="numeric")
        b = render(bp.scene, bp.width, bp.height, method="symbolic")
        flips += int((a.chambers != b.chambers).sum())

    count()
    assert flips > 0


def _boundary_points(scene: Scene, lines: int = 6, scan: int = 48, halvings: int = 60) -> tuple[np.ndarray, ...]:
    """Points on both sides of each chamber change along a few lines, to the last bit: every change the
    reference backend's codes show between scanned points, halved ``halvings`` times, all at once (there the
    first stage of the certified predicate cannot decide a shadow boundary)."""
    from renderers.symbolic.renderer import shade_points

    def codes(x, y):
        return shade_points(scene, x, y, backend="numpy")[1]

    h = scene.half_width
    x = np.tile(np.linspace(-h, h, scan), lines)
    y = np.repeat(np.linspace(-0.9 * h, 0.9 * h, lines), scan)
    code = codes(x, y).reshape(lines, scan)
    row, k = np.nonzero(code[:, 1:] != code[:, :-1])
    a, b = x.reshape(lines, scan)[row, k], x.reshape(lines, scan)[row, k + 1]
    ys, inside = y.reshape(lines, scan)[row, k], code[row, k]
    for _ in range(halvings):
        m = 0.5 * (a + b)
        same = codes(m, ys) == inside
        a, b = np.where(same, m, a), np.where(same, b, m)
    return np.concatenate([a, b]), np.concatenate([ys, ys])


def _assert_points_agree(scene: Scene, x: np.ndarray, y: np.ndarray) -> None:
    from renderers.symbolic.renderer import shade_points

    fused, reference = shade_points(scene, x, y), shade_points(scene, x, y, backend="numpy")
    np.testing.assert_array_equal(fused[1], reference[1])
    np.testing.assert_array_equal(fused[0], reference[0])


@settings(max_examples=examples(0.1))
@given(scenes(max_spheres=3, max_lights=2), st.integers(0, 2**32 - 1))
@example(Scene.default(), 0)
def test_the_fused_point_kernel_shades_any_points_as_the_reference_does_bit_for_bit(scene, seed):
    norm = scene.normalized()
    rng = np.random.default_rng(seed)
    h = norm.half_width
    x, y = rng.uniform(-h, h, 400), rng.uniform(-h, h, 400)
    bx, by = _boundary_points(norm, lines=3, scan=24, halvings=55)
    _assert_points_agree(norm, np.concatenate([x, bx]), np.concatenate([y, by]))


@settings(max_examples=examples(0.1))
@given(shadow_pixel_scenes())
def test_the_fused_point_kernel_agrees_with_the_reference_on_shadow_boundaries_to_the_last_bit(bp: BoundaryPixel):
    norm = bp.scene.normalized()
    _assert_points_agree(norm, *_boundary_points(norm, lines=4, scan=32))


def test_points_on_a_shadow_boundary_are_left_open_by_stage_one_and_decided_exactly():
    """Keeps the agreement honest: on the chapter scene's boundaries to the last bit, the kernel's first stage
    really leaves (point, light) pairs open, and the exact decisions change some of its guesses."""
    from renderers.effects.analysis import analyse
    from renderers.symbolic import fused
    from renderers.symbolic.renderer import SceneArrays, _tiles, shade_points

    norm = Scene.default().normalized()
    x, y = _boundary_points(norm)
    raw = fused.points(SceneArrays.of(norm), analyse(norm, cull=False).plan, _tiles(norm, False, 1, 1), x, y)
    assert raw["pending"].sum() >= 4
    assert np.array_equal(raw["unsure"], raw["pending"].any(axis=1)), "a point is unsure where some light is pending"
    reference = shade_points(norm, x, y, backend="numpy")[1]
    assert (raw["code"] != reference).any()  # stage 1's guess is wrong somewhere: the exact step is needed
    _assert_points_agree(norm, x, y)
