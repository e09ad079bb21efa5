"""Numeric and symbolic agree inside chambers; every flip is a boundary pixel.

The interior tolerance is the rounding radius of renderers.rounding, per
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
from renderers.census import flip_is_within_rounding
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


def test_symbolic_and_numeric_agree_off_boundaries_on_the_default_scene():
    a = render(Scene.default(), 128, method="numeric")
    b = render(Scene.default(), 128, method="symbolic")
    assert_every_flip_is_a_boundary_pixel(a, b)
    worst = assert_interior_agreement(a, b)
    assert 0.0 < worst < 1.0  # within the rounding radius, and not vacuously: the renderers do differ


@settings(max_examples=examples(0.05))
@given(scenes(max_spheres=3, max_lights=2))
@example(Scene.default())
def test_symbolic_and_numeric_agree_off_boundaries_on_random_valid_scenes(scene):
    a = render(scene, 12, 10, method="numeric")
    b = render(scene, 12, 10, method="symbolic")
    assert_every_flip_is_a_boundary_pixel(a, b)
    assert_interior_agreement(a, b)


@settings(max_examples=examples(0.02))
@given(crowds(max_spheres=40, max_lights=8))
def test_symbolic_and_numeric_agree_off_boundaries_on_crowds_of_up_to_40_spheres(scene):
    a = render(scene, 20, 18, method="numeric")
    b = render(scene, 20, 18, method="symbolic")
    assert_every_flip_is_a_boundary_pixel(a, b)
    assert_interior_agreement(a, b)


@settings(max_examples=examples(0.1))
@given(st.one_of(silhouette_pixel_scenes(), shadow_pixel_scenes()))
def test_flips_on_pixels_a_boundary_passes_through_are_within_rounding(bp: BoundaryPixel):
    a = render(bp.scene, bp.width, bp.height, method="numeric")
    b = render(bp.scene, bp.width, bp.height, method="symbolic")
    assert_every_flip_is_a_boundary_pixel(a, b)
    assert_interior_agreement(a, b)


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
