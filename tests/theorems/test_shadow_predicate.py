"""Theorem 3.1's own machinery: the exact skin points, the grazing family, the hard-case count and the float
formulations' tally, each pinned where it can go wrong without the theorem's check failing."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, Phase, find, given, settings

from tests._budget import examples
from theorems import proof, shadow_predicate
from theorems.inputs.segments import Segment
from theorems.shadow_predicate import EXAMPLES, QUADRUPLES

#: found by hypothesis.find over segments(receiver="any-outside"): a grazing segment (the tangent tilted by a relative
#: 1e-16 or so) that the naive and the roots formulations decide wrong, and the stable and certified ones right
GRAZING_WRONG = Segment((5.827912810110696, 0.0, 31.113283855577635),
                        (-5.8279069938348, -0.06324555320273512, -31.11325280441939),
                        (0.0, 0.0, 0.0), 0.03162277660168379, "grazing")


def test_the_skin_points_come_from_pythagorean_quadruples():
    for x, y, z, n in QUADRUPLES:
        assert x * x + y * y + z * z == n * n, f"({x}, {y}, {z}, {n}) is not a Pythagorean quadruple"


@pytest.mark.parametrize("kind", ["generic", "grazing", "behind"])
def test_the_segments_include_each_family_by_its_name(kind):
    seg = find(shadow_predicate.segments(receiver="any-outside"), lambda s: s.kind == kind,
               settings=settings(database=None, max_examples=500, phases=[Phase.generate],
                                 suppress_health_check=list(HealthCheck)))
    assert seg.kind == kind


def test_the_pinned_segments_are_the_cases_their_comments_name():
    from fractions import Fraction

    from theorems import oracles

    behind, on_skin, both = EXAMPLES
    assert behind.c == (0.0, 0.0, 0.0) and behind.p[:2] == behind.l[:2] == (0.0, 0.0)  # on the z axis, through C
    assert behind.p[2] > behind.r and behind.l[2] < -behind.r  # from outside, out the far side
    q = oracles.exact_segment(on_skin.p, on_skin.l, on_skin.c, on_skin.r)
    assert q.c == 0 and q.a + 2 * q.b + q.c > 0, q  # c2 = 0 exactly, the light outside
    q = oracles.exact_segment(both.p, both.l, both.c, both.r)
    assert q.c == 0 and q.a + 2 * q.b + q.c == Fraction(0), q  # f(0) = f(1) = 0: the printed 3.1's counterexample


def test_a_grazing_segment_is_hard_and_its_float_misses_are_tallied():
    tally: dict[str, int] = {}
    ok, hard = shadow_predicate.check_segment(GRAZING_WRONG, tally)
    assert ok and hard, (ok, hard)
    assert tally == {"naive": 1, "stable": 0, "roots": 1}, tally
    ok, hard = shadow_predicate.check_segment(GRAZING_WRONG, tally)
    assert tally == {"naive": 2, "stable": 0, "roots": 2}, f"a second miss is not added: {tally}"


def test_a_generic_segment_decided_at_the_starting_precision_is_not_hard():
    behind = EXAMPLES[0]
    assert behind.kind == "behind"
    assert shadow_predicate.check_segment(behind) == (True, False)


def test_the_sign_count_control_names_the_sign_pattern_it_breaks_on():
    control = next(c for c in shadow_predicate.negative_controls()
                   if c.step is shadow_predicate.sign_variation_count_matches_predicate)
    # with a2 + b2 > 0 dropped, b2 < 0 and a2 + b2 < 0 (the roots lie past s = 1) is called shadowed
    assert proof.run_control(control) == ("Sturm's count and the predicate disagree: signs (-1, -1, 0): Sturm count 0, "
                                             "predicate True")


@settings(max_examples=examples(0.2))
@given(shadow_predicate.segments(receiver="skin"))
def test_a_receiver_drawn_on_the_skin_is_on_it_exactly(seg):
    from theorems import oracles

    q = oracles.exact_segment(seg.p, seg.l, seg.c, seg.r)
    assert q.c == 0, f"c2 = |P - C|^2 - r^2 = {float(q.c)} for {seg}"


@pytest.mark.parametrize(("claimed", "shown"), [(("-c2", "a2 + 2*b2 + c2"), "f(0) is not the claimed value: c_2 != -c_2"),
                                                (("c2", "a2 + b2 + c2"),
                                                 "f(1) is not the claimed value: a_2 + 2*b_2 + c_2 != a_2 + b_2 + c_2")])
def test_a_wrong_endpoint_value_is_rejected_showing_the_value_found_and_the_value_claimed(claimed, shown):
    # mutant: the f(0) check's evidence made to show the other endpoint's claim survived; the document
    # records reasons only, so the evidence is pinned here
    import sympy as sp

    from theorems.proof import CheckFailed

    with pytest.raises(CheckFailed) as failed:
        shadow_predicate.endpoint_values(claimed=tuple(sp.sympify(c, locals=vars(shadow_predicate)) for c in claimed))
    assert str(failed.value) == shown
