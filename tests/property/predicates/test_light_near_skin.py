"""A light a hair outside a sphere's skin: every method, with its default options, renders the exact chambers.

The shadow rays from the lit surfaces end just short of the sphere the light
nearly touches, which is where the explicit roots of the chapter's numeric
baseline round the wrong way.  The default shadow test of every method is the
certified predicate, so each renders the exact oracle's chambers, pixel for
pixel; the roots test stays selectable, and the pinned scene shows that it is
wrong there (so this family is really hard, and the default is what saves it).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from renderers import Scene, methods, render
from tests._budget import examples
from theorems.inputs.scenes import scenes

ROOT = Path(__file__).resolve().parents[3]
PINNED = ROOT / "scenes" / "light_near_skin.toml"
SIZE = 10


@st.composite
def lights_near_a_skin(draw) -> Scene:
    """A valid scene whose first light sits a relative 1e-15 to 1e-9 outside its smallest sphere's skin, on the
    side that faces another sphere, so that sphere's shadow rays end a hair from the skin (a quarter of these
    scenes fool the explicit roots at 10 x 10)."""
    scene = draw(scenes(min_spheres=2, max_spheres=4, min_lights=1, max_lights=2))
    n = len(scene.spheres)
    k = min(range(n), key=lambda i: scene.spheres[i].radius)
    near, other = scene.spheres[k], scene.spheres[(k + 1 + draw(st.integers(0, n - 2))) % n]
    jitter = draw(st.tuples(*[st.floats(-0.5, 0.5)] * 3))
    toward = np.asarray(other.center) - np.asarray(near.center)
    u = toward / np.linalg.norm(toward) + np.asarray(jitter)
    u = u / np.linalg.norm(u)
    gap = 10.0 ** draw(st.floats(-15.0, -9.0))
    position = tuple(float(c + near.radius * (1.0 + gap) * ui) for c, ui in zip(near.center, u, strict=True))
    moved = replace(scene, lights=(replace(scene.lights[0], position=position),) + scene.lights[1:])
    return draw(st.just(moved).filter(lambda s: not s.violations()))


def test_the_pinned_scene_is_hard_the_explicit_roots_darken_lit_pixels_there():
    scene = Scene.from_toml(PINNED)
    exact = render(scene, SIZE, method="exact", progress=False)
    roots = render(scene, SIZE, method="numeric", shadow="roots")
    wrong = roots.chambers != exact.chambers
    assert wrong.sum() >= SIZE * SIZE // 10, f"only {wrong.sum()} pixels wrong: the scene no longer tests anything"
    assert np.all(roots.chambers[wrong] & exact.chambers[wrong] == roots.chambers[wrong]), \
        "the roots test's errors are lit bits cleared, not set"


@settings(max_examples=examples(0.015), deadline=None)
@given(lights_near_a_skin())
@example(Scene.from_toml(PINNED)).via("the scene a random search found: explicit roots wrong on 41% of its pixels")
def test_every_method_renders_the_exact_chambers_with_a_light_a_hair_outside_a_skin(scene):
    exact = render(scene, SIZE, method="exact", progress=False)
    fooled = render(scene, SIZE, method="numeric", shadow="roots").chambers != exact.chambers
    event("the explicit roots are wrong here" if fooled.any() else "the explicit roots are right here")
    for method in methods():
        frame = render(scene, SIZE, method=method)
        np.testing.assert_array_equal(frame.chambers, exact.chambers, err_msg=method)
