"""Theorem 3.3's strategies draw what its statement is about: valid scenes, and for necessity exactly one broken
hypothesis, as the renderers' own scene checks (``Scene.violations``) judge them."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from tests._budget import examples
from theorems import constant_order, oracles
from theorems.proof import counting_decisions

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


def test_a_pixel_exactly_on_the_front_sphere_s_silhouette_is_in_the_overlap():
    from renderers import Scene, Sphere
    from theorems.constant_order import OverlapCase, order_signs

    # A of radius 3 seen from e = 5: Delta_A(x, 0) = 225 - 16 x^2 = 0 at x = 15/4, a float; the tangent ray
    # goes on to B's centre (7.5, 0, -5).  The tangent pixel hits A (once) before B; 2^-20 further out misses A
    scene = Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 3.0, (0.5,) * 3),
                                  Sphere("B", (7.5, 0.0, -5.0), 1.0, (0.5,) * 3)), lights=())
    assert not scene.violations()
    with counting_decisions() as decided:
        signs, power_sign, per_pixel = order_signs(OverlapCase(scene, ((3.75, 0.0), (3.75 + 2.0**-20, 0.0))))
    assert per_pixel == [-1, 2] and signs == {-1} and power_sign == -1, (signs, power_sign, per_pixel)
    # Delta_A = 0 exactly: no interval decides the tangent pixel, exact arithmetic does; the other is a clear miss
    assert decided == {oracles.EXACT_STAGE: 1, oracles.INTERVAL_STAGE: 1}, decided


def test_the_pinned_counterexample_breaks_disjointness_and_nothing_else():
    (case,) = constant_order.necessity_cases()
    broken = {v.assumption for v in case.pinned.scene.violations()}
    assert broken == {"disjoint"}, broken


def test_the_frame_constant_step_names_the_first_sphere_whose_order_quantity_turns_with_the_ray():
    # mutant: the evidence of this step's check rewritten ("XXsphere 0XX") survived: the registry's
    # control test reads only the reason.  The negative control (b, which contains x and y, for the power c)
    # fails at the first sphere it looks at, and says so
    from theorems import proof

    (control,) = [c for c in constant_order.negative_controls()
                  if c.step is constant_order.the_order_is_a_constant_of_the_frame]
    assert proof.rejection(control).message == "a sphere's power depends on the pixel: sphere 0"
