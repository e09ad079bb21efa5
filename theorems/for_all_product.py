"""Cell 8(a), the for-all is a product: a point is lit iff the product of its per-blocker lit masks is 1.

Statement
    For a receiver point P, a light L and blocker spheres (C_1, r_1) .. (C_k, r_k),
    P is lit by L (no blocker meets the open segment from P to L) iff

        prod_j lambda_j = 1,   lambda_j = 1 - shadowed_j,

    where shadowed_j is Theorem 3.1's predicate for blocker j.  The universal
    quantifier over a finite set of blockers is a multiplication of 0/1 masks;
    the blockers need not be disjoint.

Hypotheses
    receiver-outside: |P - C_j| >= r_j for every blocker (Theorem 3.1's hypothesis, per blocker);
    light-outside: |L - C_j| > r_j for every blocker.

Notation
    shadowed_j is :func:`renderers.formulas.expressions.shadow_predicate` of
    :func:`renderers.formulas.algebra.segment_quadratic`; the renderers' lit mask is
    :func:`renderers.predicates.shadow.lit`, the running AND over the blockers that the
    symbolic renderer's backends evaluate (the reference backend calls it, the
    fused kernel runs the same product per pixel and equals it bit for bit).

Reference
    Chapter 3, §5 Cell 8(a); §6, the ledger's row "Quantifiers".
"""

from __future__ import annotations

import numpy as np
import sympy as sp
import z3

from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.predicates import shadow

from . import oracles, proof, shadow_predicate
from .inputs.segments import Configuration, receivers_with_blockers

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def missing_the_union_is_missing_every_ball(combine=z3.Or) -> proof.ProofStep:
    # the logical step: an s in (0, 1) on blocker 1's or blocker 2's sphere exists iff one exists for blocker 1
    # or one for blocker 2.  It needs no arithmetic, so 'the point s of the segment is on blocker j' is an
    # uninterpreted predicate on the reals, and the induction step from k to k + 1 is the same statement
    s = z3.Real("s")
    on1, on2 = (z3.Function(f"on_{j}", z3.RealSort(), z3.BoolSort()) for j in (1, 2))
    meets_union = z3.Exists([s], z3.And(s > 0, s < 1, z3.Or(on1(s), on2(s))))
    meets_each = combine(z3.Exists([s], z3.And(s > 0, s < 1, on1(s))), z3.Exists([s], z3.And(s > 0, s < 1, on2(s))))
    solver = z3.Solver()
    solver.add(z3.Not(meets_union == meets_each))
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds the union and the blockers disagree", res)
    return proof.step(
        "the segment meets the union of the blockers iff it meets one of them", "decision procedure (z3)",
        "exists s distributes over or, for any predicates; with k blockers by induction on k", asked=solver)


def each_factor_is_the_shadow_predicate(strict_light: bool = True) -> proof.ProofStep:
    # Theorem 3.1, decided again here: each 'meets blocker j' is the three signs under the per-blocker hypotheses
    rec = shadow_predicate.z3_decides_the_corrected_statement(strict_light=strict_light)
    return proof.step("under receiver-outside and light-outside for blocker j, 'meets blocker j' is Theorem 3.1's "
                      "three signs", rec.method, "Theorem 3.1's decision, rerun")


def a_product_of_zero_one_masks_is_their_and(values: tuple[int, int] = (0, 1)) -> proof.ProofStep:
    # the integer step, by induction: the empty product is 1, and for P, lambda in {0, 1}, P lambda = 1 iff both are 1
    p, lam = z3.Ints("P lam")
    lo, hi = values
    solver = z3.Solver()
    solver.add(z3.Or(p == lo, p == hi), z3.Or(lam == lo, lam == hi),
               z3.Not((p * lam == 1) == z3.And(p == 1, lam == 1)))
    proof.check(solver.check() == z3.unsat, "the product of 0/1 masks is not their AND")
    closure = z3.Solver()
    closure.add(z3.Or(p == lo, p == hi), z3.Or(lam == lo, lam == hi), z3.Not(z3.Or(p * lam == 0, p * lam == 1)))
    proof.check(closure.check() == z3.unsat, "a product of 0/1 masks left {0, 1}")
    return proof.step(
        "for lambda_j in {0, 1}: prod_j lambda_j = 1 iff every lambda_j = 1, and the product stays in {0, 1}",
        "decision procedure (z3, integers) and induction on k", "the proof's last step", asked=(solver, closure))


def _unshadowed(flag):
    return 1 - sp.Piecewise((1, flag), (0, True))


def the_symbolic_product_is_the_and_for_a_few_blockers(factor=_unshadowed) -> proof.ProofStep:
    # a cross-check in sympy: the product of (1 - [shadowed_j]) as Piecewise is the 0/1 AND of "not shadowed_j":
    # 1 when no shadowed_j holds, 0 otherwise (a product that is 1 exactly then but 2 elsewhere is no mask)
    flags = sp.symbols("s1:5")
    product = sp.Mul(*[factor(f) for f in flags])
    for values in np.ndindex(*(2,) * len(flags)):
        sub = {f: bool(v) for f, v in zip(flags, values, strict=True)}
        proof.check(product.subs(sub) == (0 if any(sub.values()) else 1), "the product is not the AND", sub)
    return proof.step(
        "for 4 blockers, prod (1 - [shadowed_j]) is 1 when no shadowed_j holds and 0 otherwise (all 16 cases)",
        "sympy substitution", "a cross-check of the induction")


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(missing_the_union_is_missing_every_ball, {"combine": z3.And},
                      "the segment meets the union of the blockers iff it meets every one of them"),
        proof.Control(each_factor_is_the_shadow_predicate, {"strict_light": False},
                      "each factor is the three signs under the chapter's printed hypotheses (f(1) >= 0)"),
        proof.Control(a_product_of_zero_one_masks_is_their_and, {"values": (-1, 1)},
                      "a product of +-1 masks is their AND ((-1)(-1) = 1)"),
        proof.Control(a_product_of_zero_one_masks_is_their_and, {"values": (1, 2)},
                      "a product of masks valued 1 and 2 stays in {0, 1} (it is their AND, but 2 * 2 = 4)"),
        proof.Control(
            the_symbolic_product_is_the_and_for_a_few_blockers, {"factor": lambda f: sp.Piecewise((1, f), (0, True))},
            "prod [shadowed_j] is 1 exactly when no blocker shadows (the factors not complemented)"),
        proof.Control(
            the_symbolic_product_is_the_and_for_a_few_blockers,
            {"factor": lambda f: 1 + sp.Piecewise((1, f), (0, True))},
            "prod (1 + [shadowed_j]) is the AND (it is 1 exactly when no blocker shadows, but 2 where one does)"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([missing_the_union_is_missing_every_ball, each_factor_is_the_shadow_predicate,
                            a_product_of_zero_one_masks_is_their_and,
                            the_symbolic_product_is_the_and_for_a_few_blockers])


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------


def truth(case: Configuration) -> tuple[bool, bool]:
    """Lit, from each blocker's explicit roots decided with certainty; and whether a decision was hard."""
    hard = False
    for c, r in case.blockers:
        meets, digits = oracles.root_in_open_interval(*oracles.exact_segment(case.p, case.l, c, r))
        hard = hard or digits != oracles.START_DIGITS
        if meets:
            return False, hard
    return True, hard


def exact_product(case: Configuration) -> int:
    """prod_j (1 - shadowed_j) with each shadowed_j Theorem 3.1's three signs in exact rationals."""
    out = 1
    for c, r in case.blockers:
        q = oracles.exact_segment(case.p, case.l, c, r)
        shadowed = bool(algebra.shadow_signs(algebra.discriminant(q), q.b, q.a + q.b))
        out *= 1 - int(shadowed)
    return out


def check_case(case: Configuration) -> tuple[bool, bool]:
    lit, hard = truth(case)
    ok = (exact_product(case) == 1) == lit
    centers = np.array([c for c, _ in case.blockers]).reshape(-1, 3)
    radii = np.array([r for _, r in case.blockers])
    renderer = bool(shadow.lit(np.array([case.p]), np.array(case.l), centers, radii)[0])
    return ok and renderer == lit, hard or "grazing" in case.kinds


def _cse_ops(outputs: list) -> int:
    repl, reduced = sp.cse(outputs)
    return int(sum(sp.count_ops(e) for _, e in repl) + sum(sp.count_ops(e) for e in reduced))


def swell(k_max: int = 6) -> list[dict]:
    """Cell 8(a)'s swell, measured: sympy count_ops of the lit mask for k blockers, three ways.

    * monolithic: the product with the hit point P = E + t(x, y) D substituted,
      t written out with its square root (one expression in the pixel);
    * staged: the hit stage once (Delta, t, sqrt(Delta)) plus k predicates on the
      staged point, as the renderers evaluate them;
    * each again after sympy's common-subexpression elimination (the operations
      in the replacements and the reduced expressions, each counted once).
    """
    sphere = ex.sphere(0)
    hit = ex.camera_hit(sphere)
    staged_point = ex.staged_hit(sphere).point
    hit_ops = sum(sp.count_ops(v) for v in (hit.delta, hit.t, hit.q))
    rows = []
    for k in range(1, k_max + 1):
        preds_mono, preds_staged = [], []
        for j in range(1, k + 1):
            b = ex.sphere(j)
            light = ex.light(0).position
            preds_mono.append(ex.shadow_predicate(ex.shadow_quadratic(hit.point, light, b.center, b.radius)))
            preds_staged.append(ex.shadow_predicate(ex.shadow_quadratic(staged_point, light, b.center, b.radius)))
        mono = sp.And(*[sp.Not(p) for p in preds_mono])
        staged = [hit.delta, hit.t, hit.q, sp.And(*[sp.Not(p) for p in preds_staged])]
        rows.append({"blockers": k, "monolithic": int(sp.count_ops(mono)), "monolithic_cse": _cse_ops([mono]),
                     "staged": int(hit_ops + sp.count_ops(staged[-1])), "staged_cse": _cse_ops(staged)})
    return rows


EXAMPLES = (
    # two crossing blockers and one that misses: shadowed
    Configuration((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (((3.0, 0.0, 0.0), 1.0), ((6.0, 0.5, 0.0), 1.0),
                                                      ((8.0, 3.0, 0.0), 1.0)), ("crossing", "crossing", "missing")),
    # every blocker misses, one by a hair: lit
    Configuration((0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (((5.0, 1.0 + 2.0**-40, 0.0), 1.0),), ("grazing",)),
)


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(receivers_with_blockers(), check_case, max_examples, explicit=EXAMPLES)
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle="each blocker's explicit roots, in mpmath intervals at rising precision and exactly "
                           "past them; the product exactly in rationals; the renderers' shadow.lit",
                          precision=">= 50 digits, then exact", failure_example=tally.first_failure,
                          notes={"swell": swell()})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _claim(case: Configuration) -> bool:
    return (exact_product(case) == 1) == truth(case)[0]


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase("receiver-outside", receivers_with_blockers(receiver="inside", max_blockers=2), _claim,
                            # P at a blocker's centre, L outside: the segment leaves the ball at s = 0.2, but b2 = 0, so
                            # the signs say lit
                            pinned=Configuration((0.0, 0.0, 0.0), (5.0, 0.0, 0.0), (((0.0, 0.0, 0.0), 1.0),), ("inside",))),
        proof.NecessityCase("light-outside", receivers_with_blockers(light="inside", max_blockers=2), _claim,
                            pinned=Configuration((5.0, 0.0, 0.0), (-5.0, 0.0, 0.0), (((0.0, 0.0, 0.0), 5.0),),
                                                 ("light on the skin",))),
    ]


THEOREM = proof.theorem(
    __name__, id="3.C8a", title="The for-all is a product (Cell 8a)",
    hypotheses=(proof.Hypothesis("receiver-outside", "|P - C_j| >= r_j for every blocker j"),
                proof.Hypothesis("light-outside", "|L - C_j| > r_j for every blocker j")),
    findings=("The chapter's 'linear growth in k', measured (evidence notes, 'swell'): every form grows linearly; "
              "written as one expression in the pixel each blocker repeats the hit point's square root and costs "
              "several times what the staged form's does, and common-subexpression elimination takes the monolith "
              "back to the staged size: compiling the stages is CSE by hand.",))
