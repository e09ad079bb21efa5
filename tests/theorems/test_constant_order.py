"""Theorem 3.3's strategies draw what its statement is about: valid scenes, and for necessity exactly one broken
hypothesis, as the renderers' own scene checks (``Scene.violations``) judge them."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from tests._budget import examples
from theorems import constant_order

#: the renderer's camera needs e > R of the first sphere (a field of view); Theorem 3.3 is about any camera outside
#: both balls, so its cases may break that renderer assumption and no other
NOT_A_HYPOTHESIS = {"field-of-view"}


@settings(max_examples=examples(0.2), suppress_health_check=[HealthCheck.too_slow])
@given(constant_order.overlapping_scenes())
def test_the_property_draws_disjoint_spheres_in_front_of_the_camera(case):
    broken = {v.assumption: v.message for v in case.scene.violations()}
    assert set(broken) <= NOT_A_HYPOTHESIS, broken


@settings(max_examples=examples(0.2), suppress_health_check=[HealthCheck.too_slow])
@given(constant_order.interpenetrating_scenes())
def test_the_necessity_strategy_breaks_disjointness_and_nothing_else(case):
    broken = {v.assumption: v.message for v in case.scene.violations()}
    assert "disjoint" in broken and set(broken) <= {"disjoint"} | NOT_A_HYPOTHESIS, broken
