"""The seed's own checks, re-measured: what its Cell 2 leaves out, decided here.

Cell 2 draws 200,000 random configurations (numpy seed 7: P ~ 2 N(0, 1),
L ~ 4 N(0, 1) + (0, 0, 6), C ~ 1.5 N(0, 1), r ~ U(0.2, 1.5)), keeps those with
the receiver and light outside the blocker, then also drops |Delta_s| <= 1e-9
("degenerate") and roots within 1e-7 of 0 or 1 ("marginal").  Here the same
population is rebuilt from that description, the dropped cases are counted,
and every one of them is decided by the certified predicate and checked
against exact rationals.  (Measured: the cases it skips, about 1.7%, are all
receivers or lights inside the blocker, outside Theorem 3.1's hypotheses; its
degenerate/marginal filter removes none.)
"""

from __future__ import annotations

import numpy as np

from renderers.formulas import algebra
from renderers.predicates import shadow


def cell2_population(m: int = 200_000, seed: int = 7):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(m, 3)) * 2.0
    l = rng.normal(size=(m, 3)) * 4.0 + [0.0, 0.0, 6.0]
    c = rng.normal(size=(m, 3)) * 1.5
    r = rng.uniform(0.2, 1.5, size=m)
    return p, l, c, r


def cell2_skipped() -> dict:
    p, l, c, r = cell2_population()
    a2, b2, c2 = shadow.coefficients(p, l, c, r)
    dsc = algebra.discriminant(algebra.Quadratic(a2, b2, c2))
    outside = (c2 >= 0) & (a2 + 2 * b2 + c2 >= 0)
    with np.errstate(invalid="ignore"):
        sq = np.sqrt(np.maximum(dsc, 0))
        s1, s2 = (-b2 - sq) / a2, (-b2 + sq) / a2
    marginal = (np.abs(s1) < 1e-7) | (np.abs(s1 - 1) < 1e-7) | (np.abs(s2) < 1e-7) | (np.abs(s2 - 1) < 1e-7)
    degenerate = np.abs(dsc) <= 1e-9
    dropped = outside & (degenerate | marginal)
    idx = np.flatnonzero(dropped)
    stats: dict = {}
    got = shadow.certified(p[idx], l[idx], c[idx], r[idx], stats=stats)
    truth = np.array([shadow.exact_blocked(p[i], l[i], c[i], r[i]) for i in idx], dtype=bool)
    kept = outside & ~dropped
    return {
        "population": len(r),
        "skipped_by_the_seed": int(len(r) - kept.sum()),
        "skipped_fraction": float((len(r) - kept.sum()) / len(r)),
        "skipped_as_containment": int((~outside).sum()),
        "outside_blocker": int(outside.sum()),
        "dropped_as_degenerate_or_marginal": int(dropped.sum()),
        "dropped_fraction_of_outside": float(dropped.sum() / max(outside.sum(), 1)),
        "dropped_fraction_of_population": float(dropped.sum() / len(r)),
        "decided_here": len(idx),
        "certified_wrong_on_dropped": int((got != truth).sum()),
        "exact_fallbacks_on_dropped": int(stats.get("exact_fallbacks", 0)),
        "shadowed_among_dropped": int(truth.sum()),
    }
