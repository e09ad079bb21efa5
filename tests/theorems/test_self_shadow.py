"""Theorem 3.2's cases: spheres anywhere, the light outside for the property and inside for necessity."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, Phase, find, given, settings

from tests._budget import examples
from theorems import self_shadow

#: find one example, unshrunk: the point is that one exists
QUICK = settings(database=None, max_examples=500, phases=[Phase.generate], suppress_health_check=list(HealthCheck))


def test_the_spheres_lie_on_every_side_of_the_origin():
    for k in range(3):
        for side in (-1, 1):
            case = find(self_shadow.surface_lights(), lambda c, k=k, side=side: side * c.c[k] > 0, settings=QUICK)
            assert side * case.c[k] > 0


@settings(max_examples=examples(0.5))
@given(self_shadow.surface_lights())
def test_the_property_s_light_is_outside_the_sphere(case):
    assert math.dist(case.l, case.c) > case.r, case


@settings(max_examples=examples(0.5))
@given(self_shadow.surface_lights(light="inside"))
def test_the_necessity_light_is_inside_the_sphere(case):
    assert math.dist(case.l, case.c) < case.r, case


def test_the_highlight_count_names_the_sphere_it_counts_on():
    out = self_shadow.highlights_on_self_shadowed_points(size=16)
    assert out["sphere"] == "A" and out["size"] == 16 and set(out["pixels_mu_negative_with_highlight"]) == {"L1", "L2"}


def test_the_mu_step_s_control_shows_the_multiple_it_was_fed():
    # mutant: this check's evidence rewritten survived (the registry test reads only the reason).  Fed
    # the length 2 sqrt, the step fails saying which multiple of mu it was given
    from theorems import proof, self_shadow

    (control,) = [c for c in self_shadow.negative_controls() if c.step is self_shadow.b2_is_r_times_length_times_mu]
    assert proof.rejection(control).message == "b2 is not the claimed multiple of mu: b2 != r 2*sqrt(a2) mu"
