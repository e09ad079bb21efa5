"""The scene strategies build valid scenes directly."""

from __future__ import annotations

from hypothesis import given

from theorems.inputs.scenes import scenes


@given(scenes(max_spheres=4, max_lights=3))
def test_every_generated_scene_satisfies_the_standing_assumptions(scene):
    assert scene.violations() == []
