"""Extreme scales are exact everywhere: the chapter scene scaled by 2^k for k across the whole double range.

A scaled scene is either refused (its lengths rounded away in the subnormal
range) or rendered by every method as its exactly normalized form is; the
exact oracle takes its pixel centres in rationals, so no path rounds them to
the subnormal grid.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from renderers import Scene, SceneError, methods, render
from renderers.predicates.exact import Oracle
from tests._budget import examples

SIZE = 6


@settings(max_examples=examples(0.01), deadline=None)
@given(st.integers(min_value=-1074, max_value=1023))
@example(-1074).via("the least subnormal")
@example(-1060).via("centres on the subnormal grid")
@example(-1023).via("the least normal power")
@example(1021).via("near the top of the range, where a light's position overflows")
def test_a_scaled_scene_is_refused_or_rendered_by_every_method_as_its_normalized_form(k):
    scene = Scene.default().scaled(2.0**k)
    problems = scene.violations()
    event("refused" if problems else "accepted")
    if problems:
        for method in methods():
            with pytest.raises(SceneError):
                render(scene, SIZE, method=method)
    else:
        reference = scene.normalized()
        oracle, normal = Oracle(scene), Oracle(reference)
        scale = Fraction(scene.e) / Fraction(reference.e)  # a power of two, exactly
        for j in range(SIZE):
            for i in range(SIZE):
                x, y = oracle.pixel_centre(i, j, SIZE, SIZE)
                nx, ny = normal.pixel_centre(i, j, SIZE, SIZE)
                assert (x, y) == (nx * scale, ny * scale), (i, j)
        for method in methods():  # the exact method decides every pixel at those centres
            a, b = render(scene, SIZE, method=method), render(reference, SIZE, method=method)
            np.testing.assert_array_equal(a.chambers, b.chambers)
            np.testing.assert_array_equal(a.image, b.image)
