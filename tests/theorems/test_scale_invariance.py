"""Theorem 3.S1's hard cases are the scalings past 2^+-HARD_EXPONENT, counted as such on both sides."""

from __future__ import annotations

import pytest

from renderers import Scene
from theorems import scale_invariance
from theorems.scale_invariance import HARD_EXPONENT


@pytest.mark.parametrize("sign", [1, -1])
def test_a_scaling_is_hard_exactly_past_the_hard_exponent(sign):
    edge = sign * HARD_EXPONENT
    assert scale_invariance.check_scaling((Scene.default(), edge)) == (True, False)
    assert scale_invariance.check_scaling((Scene.default(), edge + sign)) == (True, True)


def test_a_scaled_scene_refused_for_anything_but_float64_s_limits_fails_the_claim():
    from dataclasses import replace

    s = Scene.default()
    overlapping = replace(s, spheres=(s.spheres[0], replace(s.spheres[1], center=s.spheres[0].center)))
    assert {v.assumption for v in overlapping.scaled(2.0**3).violations()} >= {"disjoint"}
    assert scale_invariance.check_scaling((overlapping, 3)) == (False, True)
