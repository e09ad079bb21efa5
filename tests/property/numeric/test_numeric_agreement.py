"""The two numeric renderers are the same math: loop and vectorized agree."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings

from renderers import Scene, render
from tests._budget import examples
from tests._frames import pow_tolerance
from theorems.inputs.scenes import scenes

# Both renderers perform the same IEEE operations in the same order, so their
# visibility decisions (every comparison) are bit-identical and the chamber
# maps must be equal everywhere, boundary pixels included.  Shading differs
# only through pow() (numpy's SIMD loop against the C library's), bounded by
# tests/_frames.pow_tolerance, derived there.


@settings(max_examples=examples(0.05))
@given(scenes(max_spheres=3, max_lights=2))
@example(Scene.default())
def test_numeric_loop_and_numeric_agree_on_random_valid_scenes(scene):
    a = render(scene, 12, 10, method="numeric-loop")
    b = render(scene, 12, 10, method="numeric")
    np.testing.assert_array_equal(a.chambers, b.chambers)
    assert np.max(np.abs(a.image - b.image)) <= pow_tolerance(a.scene)


def test_numeric_loop_and_numeric_agree_on_the_default_scene_at_64():
    a = render(Scene.default(), 64, method="numeric-loop")
    b = render(Scene.default(), 64, method="numeric")
    np.testing.assert_array_equal(a.chambers, b.chambers)
    assert np.max(np.abs(a.image - b.image)) <= pow_tolerance(a.scene)
    # the chapter's picture: five chambers occur (background, A under three lightings, B fully lit)
    assert set(np.unique(a.chambers)) == {0, 1 + 4 + 8, 1 + 4, 1 + 8, 2 + 4 + 8}
