"""Theorem 3.1, the Shadow Predicate: quantifier elimination for a quadratic.

Statement
    For a receiver point P, a light L and a blocker sphere (C, r), let
    f(s) = a2 s^2 + 2 b2 s + c2 be |P + s (L - P) - C|^2 - r^2.  Then

        exists s in (0, 1) with f(s) = 0   <=>   Delta_s >= 0  and  b2 < 0  and  a2 + b2 > 0,

    with Delta_s = b2^2 - a2 c2: three signs, no square root.

Hypotheses
    receiver-outside: c2 >= 0 (P outside or on the blocker);
    light-outside: f(1) = a2 + 2 b2 + c2 > 0 (L strictly outside the blocker).

    Correction to the seed.  The seed assumes f(1) >= 0 (the light outside *or
    on* the blocker) together with a2 > 0.  As printed the statement is false:
    z3 finds a2 = 2, b2 = -1, c2 = 0, i.e. P and L both on the blocker's skin,
    f(s) = 2 s (s - 1) with roots exactly 0 and 1 and none in the open
    interval, while the three signs say "shadowed" (the open segment is a
    chord, inside the ball).  With the light strictly outside the equivalence
    holds, and then a2 > 0 is not needed: for points, a2 = |L - P|^2 = 0
    forces b2 = 0, so f is the constant c2 = f(1) > 0 and both sides are false.
    Alternatively, keeping the seed's hypotheses, the three signs decide
    "exists s in (0, 1) with f(s) <= 0", the open segment meeting the closed
    ball, which is what a shadow is (also decided below).

Notation
    a2 = (L - P).(L - P),  b2 = (P - C).(L - P),  c2 = |P - C|^2 - r^2 (seed §3),
    built by :func:`renderers.formulas.expressions.shadow_quadratic`; the predicate is
    :func:`renderers.formulas.expressions.shadow_predicate`, the object the symbolic
    renderer compiles, and the float formulations are
    :func:`renderers.predicates.shadow.blocked`.

Reference
    Chapter 3, §3 "The shadow quadratic" and Theorem 3.1; Cell 2.
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from functools import cache

import numpy as np
import sympy as sp
import z3
from hypothesis import strategies as st

from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.predicates import shadow
from renderers.scene.model import vec3

from . import oracles, proof
from .inputs.segments import Segment
from .inputs.vectors import log_uniform, orthonormal, unit_vectors
from .inputs.vectors import unit as unit_vector

s, a2, b2, c2 = sp.symbols("s a_2 b_2 c_2", real=True)
F_OF_S = a2 * s**2 + 2 * b2 * s + c2
DELTA = b2**2 - a2 * c2

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def segment_gives_the_shadow_quadratic(quadratic=ex.shadow_quadratic) -> proof.ProofStep:
    # |P + s(L - P) - C|^2 - r^2 expands to a2 s^2 + 2 b2 s + c2 with the renderer's a2, b2, c2
    p, lv, c, r = ex.POINT, ex.LIGHT.position, ex.BLOCKER.center, ex.BLOCKER.radius
    q = quadratic(p, lv, c, r)
    point = p + s * (lv - p) - c
    proof.check(sp.expand(point.dot(point) - r**2 - algebra.value(q, s)) == 0, "segment substitution differs from f(s)")
    return proof.step("the segment P + s(L - P) meets the sphere where f(s) = a2 s^2 + 2 b2 s + c2 = 0",
                      "sympy identity", "expand(|P + s(L-P) - C|^2 - r^2 - f(s)) == 0, every quantity a symbol")


def vertex_value_is_minus_delta_over_a(delta=DELTA) -> proof.ProofStep:
    s_v = -b2 / a2
    proof.check(sp.simplify(F_OF_S.subs(s, s_v) + delta / a2) == 0, "f(s_v) != -Delta_s/a2")
    return proof.step("f(s_v) = -Delta_s / a2 at the vertex s_v = -b2/a2", "sympy identity",
                      "simplify(f(-b2/a2) + (b2^2 - a2 c2)/a2) == 0")


def endpoint_values(claimed=(c2, a2 + 2 * b2 + c2)) -> proof.ProofStep:
    proof.check(F_OF_S.subs(s, 0) == claimed[0], "f(0) is not the claimed value",
                f"{F_OF_S.subs(s, 0)} != {claimed[0]}")
    proof.check(sp.expand(F_OF_S.subs(s, 1) - claimed[1]) == 0, "f(1) is not the claimed value",
                f"{sp.expand(F_OF_S.subs(s, 1))} != {claimed[1]}")
    return proof.step("f(0) = c2 and f(1) = a2 + 2 b2 + c2", "sympy identity")


def sturm_sequence_is_f_fprime_delta(delta=DELTA, f=F_OF_S) -> proof.ProofStep:
    seq = sp.sturm(sp.Poly(f, s))
    proof.check(len(seq) == 3, "the Sturm sequence does not have three terms", len(seq))
    # sympy returns multiples by the positive factors 1/a2 and 1/a2^2 (a2 > 0)
    expected = [f / a2, sp.diff(f, s) / a2, delta / a2**2]
    for got, want in zip(seq, expected, strict=True):
        proof.check(sp.simplify(got.as_expr() - want) == 0, "a Sturm term is not the claimed one", f"{got} != {want}")
    return proof.step("the Sturm sequence of f is (f, f', Delta_s / a2) up to positive factors", "sympy sturm",
                      "sturm(f) == [f/a2, f'/a2, Delta_s/a2^2]")


def _variations(values: list[int]) -> int:
    signs = [v for v in values if v != 0]
    return sum(1 for u, v in itertools.pairwise(signs) if u != v)


def _predicate(sb: int, sab: int, sd: int) -> bool:
    return sd >= 0 and sb < 0 and sab > 0


def sign_variation_count_matches_predicate(predicate_of=_predicate) -> proof.ProofStep:
    # With c2 > 0 and f(1) > 0, V(0) - V(1) counts the distinct roots in (0, 1].
    # Enumerate every sign pattern of (b2, a2 + b2, Delta_s) that real a2 > 0 admits.
    checked = 0
    A, B, C = z3.Reals("a2 b2 c2")
    given = z3.Solver()  # the hypotheses each sign pattern is realized under
    given.add(A > 0, C > 0, A + 2 * B + C > 0)
    for sb, sab, sd in itertools.product((-1, 0, 1), repeat=3):
        solver = z3.Solver()
        solver.add(*given.assertions())
        for expr, sign in ((B, sb), (A + B, sab), (B * B - A * C, sd)):
            solver.add(expr > 0 if sign > 0 else (expr < 0 if sign < 0 else expr == 0))
        if solver.check() != z3.sat:
            continue  # pattern not realizable
        checked += 1
        seq0 = [1, sb] + ([sd] if sd != 0 else [])
        seq1 = [1, sab] + ([sd] if sd != 0 else [])
        count = _variations(seq0) - _variations(seq1)
        predicate = predicate_of(sb, sab, sd)
        proof.check((count > 0) == predicate, "Sturm's count and the predicate disagree",
                    f"signs {(sb, sab, sd)}: Sturm count {count}, predicate {predicate}")
    return proof.step("Sturm's count of roots in (0, 1) is positive exactly when Delta_s >= 0, b2 < 0, a2 + b2 > 0",
                      "Sturm sign count", f"{checked} realizable sign patterns of (b2, a2+b2, Delta_s), each checked",
                      asked=given)


def receiver_on_the_skin_roots_are_zero_and_minus_two_b_over_a(claimed=(0, -2 * b2 / a2)) -> proof.ProofStep:
    roots = sp.solve(sp.Eq(F_OF_S.subs(c2, 0), 0), s)
    proof.check(set(roots) == set(claimed), "the roots are not the claimed ones", roots)
    return proof.step("with c2 = 0 the roots are 0 and -2 b2 / a2 (the boundary case Sturm's count excludes)",
                      "sympy solve")


def _z3_statement(strict_light: bool, closed: bool):
    A, B, C, S = z3.Reals("a2 b2 c2 s")
    f = algebra.value(algebra.Quadratic(A, B, C), S)  # the renderers' f(s), in z3's reals
    exists = z3.Exists([S], z3.And(S > 0, S < 1, f <= 0 if closed else f == 0))
    pred = z3.And(B * B - A * C >= 0, B < 0, A + B > 0)
    light = A + 2 * B + C > 0 if strict_light else A + 2 * B + C >= 0
    solver = z3.Solver()
    solver.add(A > 0, C >= 0, light, z3.Not(exists == pred))
    return solver, (A, B, C)


def z3_decides_the_corrected_statement(strict_light: bool = True) -> proof.ProofStep:
    solver, _ = _z3_statement(strict_light=strict_light, closed=False)
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds the statement false", f"{res}: {solver.model() if res == z3.sat else ''}")
    return proof.step("for all real a2 > 0, b2, c2 >= 0 with f(1) > 0: (exists s in (0,1), f(s) = 0) <=> predicate",
                      "decision procedure (z3 nonlinear real arithmetic)", "negation unsat", asked=solver)


def z3_decides_the_degenerate_segment(light_outside=lambda c: c > 0) -> proof.ProofStep:
    # a2 = 0 only when P = L, and then b2 = 0 and f is the constant c2 = f(1) > 0
    A, B, C, S = z3.Reals("a2 b2 c2 s")
    solver = z3.Solver()
    f = algebra.value(algebra.Quadratic(A, B, C), S)
    solver.add(A == 0, B == 0, light_outside(C),
               z3.Not(z3.Exists([S], z3.And(S > 0, S < 1, f == 0)) == z3.And(B * B - A * C >= 0, B < 0, A + B > 0)))
    proof.check(solver.check() == z3.unsat, "degenerate segment not decided")
    return proof.step("P = L (a2 = b2 = 0) with the light strictly outside: both sides are false",
                      "decision procedure (z3)", "so a2 > 0 is not a hypothesis", asked=solver)


def z3_decides_the_closed_ball_reading_under_the_seed_hypotheses(closed: bool = True) -> proof.ProofStep:
    solver, _ = _z3_statement(strict_light=False, closed=closed)
    proof.check(solver.check() == z3.unsat, "closed-ball reading not proved")
    return proof.step("under the seed's own hypotheses (f(1) >= 0) the predicate decides "
                      "exists s in (0,1) with f(s) <= 0: the open segment meets the closed ball",
                      "decision procedure (z3)", "negation unsat", asked=solver)


def stable_forms_are_lagrange_identities(forms=algebra.stable_terms) -> proof.ProofStep:
    # the reformulation renderers.predicates.shadow uses: Delta_s = r^2 a2 - |f x d|^2 and a2 + b2 = g.d
    p, lv, c, r = ex.POINT, ex.LIGHT.position, ex.BLOCKER.center, ex.BLOCKER.radius
    q = ex.shadow_quadratic(p, lv, c, r)
    stable = forms(p, lv, c, r)
    proof.check(sp.expand(algebra.discriminant(q) - stable.delta_s) == 0, "Lagrange form of Delta_s fails")
    proof.check(sp.expand(q.a + q.b - stable.ab) == 0, "a2 + b2 != (L - C).(L - P)")
    return proof.step("Delta_s = r^2 a2 - |(P-C) x (L-P)|^2 and a2 + b2 = (L-C).(L-P)", "sympy identity",
                      "Lagrange's identity; the forms of renderers.predicates.shadow 'stable' and 'certified'")


def negative_controls() -> list[proof.Control]:
    def b2_reversed(p, lv, c, r):
        q = ex.shadow_quadratic(p, lv, c, r)
        return q._replace(b=-q.b)

    def lagrange_reversed(p, lv, c, r):
        t = algebra.stable_terms(p, lv, c, r)
        return t._replace(delta_s=-t.delta_s)

    def dot_reversed(p, lv, c, r):
        t = algebra.stable_terms(p, lv, c, r)
        return t._replace(ab=-t.ab)

    return [
        proof.Control(segment_gives_the_shadow_quadratic, {"quadratic": b2_reversed},
                      "the segment meets the sphere where a2 s^2 - 2 b2 s + c2 = 0 (b2 = (P - C).(P - L))"),
        proof.Control(vertex_value_is_minus_delta_over_a, {"delta": b2**2 + a2 * c2}, "f(s_v) = -(b2^2 + a2 c2) / a2"),
        proof.Control(endpoint_values, {"claimed": (-c2, a2 + 2 * b2 + c2)}, "f(0) = -c2"),
        proof.Control(endpoint_values, {"claimed": (c2, a2 + b2 + c2)}, "f(1) = a2 + b2 + c2"),
        proof.Control(sturm_sequence_is_f_fprime_delta, {"delta": b2**2 + a2 * c2},
                      "the Sturm sequence ends in (b2^2 + a2 c2) / a2"),
        proof.Control(sturm_sequence_is_f_fprime_delta, {"f": F_OF_S * (s - 2)},
                      "the Sturm sequence of the cubic (s - 2) f(s) has three terms, as f's does"),
        proof.Control(sign_variation_count_matches_predicate, {"predicate_of": lambda sb, sab, sd: sd >= 0 and sb < 0},
                      "Sturm's count is positive exactly when Delta_s >= 0 and b2 < 0 (a2 + b2 > 0 dropped)"),
        proof.Control(receiver_on_the_skin_roots_are_zero_and_minus_two_b_over_a, {"claimed": (0, -b2 / a2)},
                      "with c2 = 0 the roots are 0 and -b2 / a2"),
        proof.Control(z3_decides_the_corrected_statement, {"strict_light": False},
                      "the chapter's printed Theorem 3.1 (f(1) >= 0: a light on the blocker's skin)"),
        proof.Control(z3_decides_the_degenerate_segment, {"light_outside": lambda c: c >= 0},
                      "P = L decides the same way when P = L lies on the blocker's skin"),
        proof.Control(z3_decides_the_closed_ball_reading_under_the_seed_hypotheses, {"closed": False},
                      "under the seed's hypotheses the predicate decides the open reading f(s) = 0 (the printed 3.1)"),
        proof.Control(stable_forms_are_lagrange_identities, {"forms": lagrange_reversed},
                      "Delta_s = |(P-C) x (L-P)|^2 - r^2 a2, Lagrange's form with its sign reversed"),
        proof.Control(stable_forms_are_lagrange_identities, {"forms": dot_reversed},
                      "a2 + b2 = -(L - C).(L - P), the dot product with its sign reversed"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([segment_gives_the_shadow_quadratic, vertex_value_is_minus_delta_over_a, endpoint_values,
                            sturm_sequence_is_f_fprime_delta, sign_variation_count_matches_predicate,
                            receiver_on_the_skin_roots_are_zero_and_minus_two_b_over_a,
                            z3_decides_the_corrected_statement, z3_decides_the_degenerate_segment,
                            z3_decides_the_closed_ball_reading_under_the_seed_hypotheses,
                            stable_forms_are_lagrange_identities])


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------


_DIRECTIONS = unit_vectors()
_SIGNS = st.tuples(*[st.sampled_from((1, -1))] * 3)
_GAPS = log_uniform(1e-6, 1e3)
_INSIDE = st.floats(0.0, 0.999)


def directions() -> st.SearchStrategy[tuple[float, float, float]]:
    """Unit vectors; shrink towards +z."""
    return _DIRECTIONS


#: Pythagorean quadruples (x, y, z, n), x^2 + y^2 + z^2 = n^2: exact points on a sphere's skin
QUADRUPLES = ((1, 2, 2, 3), (2, 3, 6, 7), (1, 4, 8, 9), (2, 6, 9, 11), (3, 4, 0, 5), (4, 4, 7, 9))


@st.composite
def _skin_point(draw, center: tuple[float, ...], quad: tuple[int, int, int, int], unit: float) -> tuple[float, ...]:
    """A point exactly on the sphere of radius n * unit about ``center`` (exact for power-of-two units)."""
    perm = draw(st.permutations(quad[:3]))
    signs = draw(_SIGNS)
    return tuple(center[k] + perm[k] * signs[k] * unit for k in range(3))


@st.composite
def segments(draw, *, min_scale: float = 1e-6, max_scale: float = 1e6,
             receiver: str = "outside", light: str = "outside") -> Segment:
    """Configurations for Theorem 3.1, built directly.

    ``receiver``: "outside" (c2 > 0, safely beyond rounding), "skin" (c2 = 0
    exactly), "any-outside" (either), "inside" (c2 < 0).  ``light``:
    "outside" (strictly), "on" (exactly on the skin), "inside", "on-or-inside".
    Outside lights come in three flavours the shrinker can drop: generic,
    grazing the blocker (Delta_s near 0, down to 1e-16 relative), and behind it.
    Exact skin points use Pythagorean quadruples at a power-of-two scale.
    """
    if receiver not in ("outside", "skin", "any-outside", "inside"):
        raise ValueError(f"unknown receiver kind {receiver!r}")
    if light not in ("outside", "on", "inside", "on-or-inside"):
        raise ValueError(f"unknown light kind {light!r}")
    if receiver == "any-outside":
        receiver = draw(st.sampled_from(["outside", "skin"]))
    if light == "on-or-inside":
        light = draw(st.sampled_from(["on", "inside"]))
    quad = draw(st.sampled_from(QUADRUPLES))
    if receiver == "skin" or light == "on":
        unit = 2.0 ** draw(st.integers(-20, 20))
        c = tuple(draw(st.integers(-8, 8)) * unit for _ in range(3))
        r = quad[3] * unit
    else:
        scale = draw(log_uniform(min_scale, max_scale))
        c = tuple(draw(st.floats(-10.0, 10.0, allow_nan=False)) * scale for _ in range(3))
        r = scale * draw(log_uniform(1e-3, 1.0))
        unit = r / quad[3]

    def around(kind: str) -> tuple[float, ...]:
        if kind not in ("inside", "outside"):
            raise ValueError(f"unknown placement {kind!r}")
        v = draw(_DIRECTIONS)
        rho = r * draw(_INSIDE) if kind == "inside" else r * (1.0 + draw(_GAPS))
        return tuple(c[k] + rho * v[k] for k in range(3))

    # -- the receiver ----------------------------------------------------------------------
    p = draw(_skin_point(c, quad, unit)) if receiver == "skin" else around(receiver)
    # -- the light ---------------------------------------------------------------------------
    if light == "on":
        return Segment(vec3(p), vec3(draw(_skin_point(c, quad, unit))), vec3(c), r, "light on skin")
    if light == "inside":
        return Segment(vec3(p), vec3(around("inside")), vec3(c), r, "light inside")
    flavour = draw(st.sampled_from(["generic", "grazing", "behind"]))
    fvec = tuple(c[k] - p[k] for k in range(3))
    dist = float(np.sqrt(sum(x * x for x in fvec)))
    if flavour == "grazing" and dist > r:
        # a tangent from P to the blocker, tilted by a relative angle eta either way
        m = unit_vector(fvec)
        kx, _ = orthonormal(m)
        alpha = float(np.arcsin(min(r / dist, 1.0)))
        eta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-16.0, -1.0))
        a = alpha * (1.0 + eta)
        tau = tuple(np.cos(a) * m[k] + np.sin(a) * kx[k] for k in range(3))
        lam = dist * draw(st.floats(2.0, 50.0))
        l = tuple(p[k] + lam * tau[k] for k in range(3))
    elif flavour == "behind":
        lam = draw(st.floats(2.5, 50.0))
        l = tuple(p[k] + lam * fvec[k] for k in range(3))
    else:
        flavour = "generic"
        l = around("outside")
    return Segment(vec3(p), vec3(l), vec3(c), float(r), flavour)


# ---------------------------------------------------------------------------------------
# Check against explicit roots at high precision
# ---------------------------------------------------------------------------------------

def root_in_open_interval(seg: Segment) -> tuple[bool, int]:
    """Truth for a segment: the explicit roots decided with certainty (:func:`theorems.oracles.root_in_open_interval`)."""
    return oracles.root_in_open_interval(*oracles.exact_segment(seg.p, seg.l, seg.c, seg.r))


@cache
def _exact_predicate():
    """The renderer's sympy predicate, compiled for exact (Fraction) arguments."""
    p, lv, c, r = ex.POINT, ex.LIGHT.position, ex.BLOCKER.center, ex.BLOCKER.radius
    pred = ex.shadow_predicate(ex.shadow_quadratic(p, lv, c, r))
    return sp.lambdify([*p, *lv, *c, r], pred, modules=[{}, "math"])


def sympy_predicate(seg: Segment) -> bool:
    args = [Fraction(v) for v in (*seg.p, *seg.l, *seg.c, seg.r)]
    return bool(_exact_predicate()(*args))


def check_segment(seg: Segment, tally: dict | None = None) -> tuple[bool, bool]:
    """The predicate (exactly, and the renderer's certified float test) against the roots."""
    truth, digits = root_in_open_interval(seg)
    ok = sympy_predicate(seg) == truth
    certified = bool(shadow.blocked(np.array(seg.p), np.array(seg.l), np.array(seg.c), seg.r,
                                    method="certified"))
    ok = ok and certified == truth
    if tally is not None:
        for m in ("naive", "stable", "roots"):
            got = bool(shadow.blocked(np.array(seg.p), np.array(seg.l), np.array(seg.c), seg.r, method=m))
            tally[m] = tally.get(m, 0) + (got != truth)
    hard = digits != oracles.START_DIGITS or seg.kind == "grazing"
    return ok, hard


# pinned hard cases
EXAMPLES = (
    Segment((0.0, 0.0, 3.0), (0.0, 0.0, -3.0), (0.0, 0.0, 0.0), 1.0, "behind"),            # through the centre
    Segment((3.0, 4.0, 0.0), (0.0, 0.0, 9.0), (0.0, 0.0, 0.0), 5.0, "receiver on skin"),   # c2 = 0 exactly
    Segment((5.0, 0.0, 0.0), (-5.0, 0.0, 0.0), (0.0, 0.0, 0.0), 5.0, "both on skin"),     # excluded: f(1) = 0
)


def verify(max_examples: int = 1000) -> proof.Evidence:
    misses: dict[str, int] = {}
    explicit = tuple(e for e in EXAMPLES if e.kind != "both on skin")
    tally = proof.run_property(segments(receiver="any-outside"), lambda g: check_segment(g, misses), max_examples,
                               explicit=explicit)
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle="explicit roots in mpmath interval arithmetic, doubled from 50 digits until certain, "
                           "exact in Q(sqrt(Delta_s)) past 1600",
                          precision=f">= {oracles.START_DIGITS} digits", failure_example=tally.first_failure,
                          notes={"float_wrong_answers": misses})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _claim(seg: Segment) -> bool:
    return sympy_predicate(seg) == root_in_open_interval(seg)[0]


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase("receiver-outside", segments(receiver="inside"), _claim,
                            pinned=Segment((0.0, 0.0, 0.0), (0.0, 0.0, 2.0), (0.0, 0.0, 0.0), 1.0, "receiver inside")),
        proof.NecessityCase("light-outside", segments(receiver="any-outside", light="on-or-inside"), _claim,
                            pinned=EXAMPLES[2]),
    ]


THEOREM = proof.theorem(
    __name__, id="3.1", title="The Shadow Predicate (Sturm for a segment)",
    hypotheses=(
        proof.Hypothesis("receiver-outside", "c2 = |P - C|^2 - r^2 >= 0"),
        proof.Hypothesis("light-outside", "f(1) = |L - C|^2 - r^2 > 0"),
    ),
    findings=(
        "As printed (f(1) >= 0, a2 > 0) the statement is false: z3 gives "
        "a2 = 2, b2 = -1, c2 = 0, e.g. P = (5, 0, 0), L = (-5, 0, 0) on the sphere of radius 5 about the "
        "origin: roots exactly 0 and 1, none in (0, 1), yet the three signs say shadowed. Corrected: the "
        "light strictly outside (f(1) > 0), which also makes a2 > 0 unnecessary; or read the left side as "
        "f(s) <= 0 for some s in (0, 1), the segment meeting the closed ball.",
        "The seed's Cell 2 says it skips about 1.7% of its cases as degenerate or marginal. Rebuilt here from its "
        "description (report: Pitfalls, computed each run), the skipped cases are receivers or lights inside the "
        "blocker, outside the hypotheses; its degenerate/marginal filter removes none. Here no case is skipped: "
        "every one is decided (intervals at rising precision, then exact arithmetic) and the hard ones are counted.",
    ))
