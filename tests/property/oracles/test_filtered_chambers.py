"""The filtered chamber oracle gives the exact oracle's chambers and ties, pixel for pixel.

:func:`theorems.oracles.chambers` decides a frame in float64 intervals and
leaves to :class:`renderers.predicates.exact.Oracle` only the pixels where some sign it
reads is within rounding of 0.  Its claim is that every pixel the intervals
decided has the exact code and no tie; these tests compare every pixel with
the exact oracle's own decision, on random scenes and on the hard families
whose silhouettes and shadow boundaries pass through a pixel centre.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import find, given, settings
from hypothesis import strategies as st

from renderers import Light, Scene, Sphere
from renderers.formulas.chambers import surface_of
from renderers.predicates.exact import Oracle
from renderers.symbolic.renderer import shade_points
from tests._budget import examples
from theorems import oracles
from theorems.inputs.scenes import BoundaryPixel, scenes, shadow_pixel_scenes, silhouette_pixel_scenes
from theorems.proof import counting_decisions


def exact_frame(scene: Scene, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    oracle = Oracle(scene)
    decisions = [[oracle.decide(*oracle.pixel_centre(i, j, width, height)) for i in range(width)]
                 for j in range(height)]
    return (np.array([[d.code for d in row] for row in decisions]),
            np.array([[d.tie for d in row] for row in decisions]))


def assert_same_as_exact(scene: Scene, width: int, height: int) -> oracles.Chambers:
    got = oracles.chambers(scene, width, height)
    codes, ties = exact_frame(scene, width, height)
    np.testing.assert_array_equal(got.codes, codes)
    np.testing.assert_array_equal(got.ties, ties)
    assert not (ties & ~got.exact).any(), "a tie was decided by the intervals"
    return got


@settings(max_examples=examples(0.03))
@given(scenes(max_spheres=3, max_lights=2), st.integers(1, 9), st.integers(1, 9))
def test_every_pixel_of_a_random_scene_gets_the_exact_oracle_s_code_and_tie(scene, width, height):
    assert_same_as_exact(scene, width, height)


@settings(max_examples=examples(0.02))
@given(st.one_of(silhouette_pixel_scenes(), shadow_pixel_scenes()))
def test_the_pixel_a_boundary_passes_through_and_its_neighbours_get_the_exact_code(case: BoundaryPixel):
    got = oracles.chambers(case.scene, case.width, case.height)
    oracle = Oracle(case.scene)
    j0, i0 = case.pixel
    for j in range(max(0, j0 - 1), min(case.height, j0 + 2)):
        for i in range(max(0, i0 - 1), min(case.width, i0 + 2)):
            dec = oracle.decide(*oracle.pixel_centre(i, j, case.width, case.height))
            assert (got.codes[j, i], got.ties[j, i]) == (dec.code, dec.tie), (j, i)


@pytest.mark.parametrize("family", [silhouette_pixel_scenes, shadow_pixel_scenes])
def test_the_boundary_families_reach_the_exact_stage_and_it_decides_them(family):
    # the exact stage must really run on the hard families (a seeded search for a frame that needs it), and agree
    case = find(family(), lambda c: bool(oracles.chambers(c.scene, c.width, c.height).exact.any()),
                settings=settings(database=None, derandomize=True, max_examples=300))
    got = assert_same_as_exact(case.scene, case.width, case.height)
    assert got.exact.any()


def test_a_silhouette_exactly_through_the_central_pixel_is_left_to_exact_arithmetic_and_is_a_tie():
    # B's centre is 0.5 off the axis and its radius 0.5: the central camera ray (x = y = 0 exactly, an odd
    # frame) is tangent to it, Delta_B = 0
    scene = Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 1.0, (1, 0, 0)),
                                  Sphere("B", (0.5, 0.0, 2.0), 0.5, (0, 1, 0))),
                  lights=(Light((3.0, 4.0, 5.0), (1, 1, 1), "L1"),))
    got = assert_same_as_exact(scene, 9, 9)
    assert got.exact[4, 4] and got.ties[4, 4]
    assert got.exact.sum() < 81  # the rest of the frame decided in intervals


def test_two_near_hits_coinciding_at_the_central_pixel_are_a_tie_kept_by_the_first_listed_sphere():
    # as the exact oracle's own test: spheres at (-+3, 0, -10) of radius 5 enter the central ray at one point
    scene = Scene(e=20.0, spheres=(Sphere("A", (-3.0, 0.0, -10.0), 5.0, (1, 0, 0)),
                                   Sphere("B", (3.0, 0.0, -10.0), 5.0, (0, 1, 0))))
    got = assert_same_as_exact(scene, 7, 7)
    assert got.exact[3, 3] and got.ties[3, 3] and surface_of(got.codes[3, 3], 2) == 1


def test_the_stages_are_counted_per_pixel_inside_a_counting_block_and_nowhere_else():
    scene = Scene.default()
    with counting_decisions() as decided:
        got = oracles.chambers(scene, 12, 10)
        with counting_decisions() as inner:
            oracles.chambers(scene, 3, 3)
    assert sum(decided.values()) == 120 and sum(inner.values()) == 9
    assert decided[oracles.EXACT_STAGE] == int(got.exact.sum())
    oracles.chambers(scene, 3, 3)  # outside any block: counted nowhere, and no error


@settings(max_examples=examples(0.02))
@given(st.one_of(silhouette_pixel_scenes(), shadow_pixel_scenes()), st.floats(2.0 ** -40, 0.5), st.booleans())
def test_a_segment_the_pixel_averages_certify_lies_in_one_exact_chamber(case: BoundaryPixel, half: float,
                                                                       through: bool):
    # the segment [xc - d, xc + d] on the row of a pixel a boundary passes through (its centre, or a quarter pixel
    # off it), and a point: where the box rule's rounding bound calls one certain, the exact chamber is the one
    # the float code names at every point of it
    norm = case.scene.normalized()
    xs, ys = oracles.pixel_centres(norm, case.width, case.height)
    j, i = case.pixel
    step = xs[1] - xs[0]
    xc, y = xs[i] + (0.0 if through else 0.25 * step), np.array([ys[j]])
    x0, x1 = np.array([xc - half * step]), np.array([xc + half * step])
    code = shade_points(norm, np.array([xc]), y)[1]
    certain = oracles._clipped_rounding(norm).certain
    oracle = Oracle(norm)
    points = np.clip(x0 + (x1 - x0) * np.linspace(0.0, 1.0, 9), x0, x1)
    if certain(x0, x1, y, code)[0]:
        assert all(oracle.decide(float(x), float(y[0])).code == code[0] for x in points)
    if certain(np.array([xc]), np.array([xc]), y, code)[0]:
        assert oracle.decide(float(xc), float(y[0])).code == code[0]
