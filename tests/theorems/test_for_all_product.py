"""Cell 8(a)'s finding holds as measured: linear swell, the monolith's slope far above the staged one, CSE equalizes."""

from __future__ import annotations

import numpy as np

from theorems import for_all_product


def test_the_swell_is_linear_and_cse_takes_the_monolith_back_to_the_staged_size():
    rows = for_all_product.swell(5)
    for key in ("monolithic", "staged", "monolithic_cse", "staged_cse"):
        steps = np.diff([r[key] for r in rows])
        assert steps.max() - steps.min() <= 2, f"{key} does not grow linearly in k: {steps}"
    slope = {key: rows[-1][key] - rows[-2][key] for key in ("monolithic", "staged")}
    assert slope["monolithic"] > 3 * slope["staged"], slope
    assert all(r["monolithic_cse"] == r["staged_cse"] < r["staged"] < r["monolithic"] for r in rows), rows


def test_the_pinned_configurations_are_what_their_comments_say():
    from fractions import Fraction

    from theorems import oracles

    crossing, grazing = for_all_product.EXAMPLES
    assert for_all_product.exact_product(crossing) == 0  # two blockers cross the segment: shadowed
    assert for_all_product.exact_product(grazing) == 1  # lit
    ((c, r),) = grazing.blockers
    # the segment runs along the x axis; the blocker's skin misses it by a hair: by 2^-40, exactly
    gap = Fraction(c[1]) ** 2 + Fraction(c[2]) ** 2 - Fraction(r) ** 2
    assert 0 < gap <= Fraction(2) ** -38, f"the grazing blocker is not a hair off the segment: gap {float(gap)}"
    q = oracles.exact_segment(grazing.p, grazing.l, c, r)
    assert q.b * q.b - q.a * q.c < 0  # Delta_s < 0: missed, not touched


def test_the_symbolic_product_control_names_the_assignment_it_breaks_on():
    from theorems import proof

    control = next(c for c in for_all_product.negative_controls()
                   if c.step is for_all_product.the_symbolic_product_is_the_and_for_a_few_blockers)
    assert proof.run_control(control) == "the product is not the AND: {s1: False, s2: False, s3: False, s4: False}"


def test_the_swell_s_row_for_one_blocker_counts_that_blocker_s_predicate():
    import sympy as sp

    from renderers.formulas import expressions as ex

    (row,) = for_all_product.swell(1)
    hit = ex.camera_hit(ex.sphere(0))
    b = ex.sphere(1)
    one = ex.shadow_predicate(ex.shadow_quadratic(hit.point, ex.light(0).position, b.center, b.radius))
    assert row["blockers"] == 1 and row["monolithic"] == sp.count_ops(sp.And(sp.Not(one))), row
