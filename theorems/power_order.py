"""Theorem 3.3, constructive form: the ball with the smaller power is met first.

Statement
    Let two closed balls (C_1, r_1), (C_2, r_2) be disjoint and O any point.
    Along any ray O + t u (t > 0) that meets both, the one met first is the
    one with the smaller power of O, pi_i = |O - C_i|^2 - r_i^2.  From the
    camera this makes the occlusion order one comparison of scene constants per
    frame; from a light it says which of two spheres can shadow the other.

Hypotheses
    disjoint: |C_1 - C_2| > r_1 + r_2.

    The chapter's proof route needs O outside both balls (then the two roots of
    each ball have the same sign and t_near t_far = pi / |u|^2).  The
    conclusion does not: a ball containing O has negative power and is met
    first (its chord contains t = 0, the other's chord lies beyond it).

Notation
    For a ball, |u|^2 t^2 - 2 t u.(C - O) + pi = 0 (the renderer's
    A_q t^2 + 2 b t + c with c = pi, from :func:`renderers.formulas.expressions.camera_hit`);
    chords [t_near, t_far].  Nearer: the smaller first forward hit.

Reference
    Chapter 3, §3 Theorem 3.3 and its proof; §7 pitfall 6.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp
import z3
from hypothesis import strategies as st

from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.predicates.exact import sign_surd, sign_u_plus_root_minus_root
from renderers.scene.model import vec3

from . import proof
from .inputs.vectors import log_uniform, orthonormal, unit

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def _vieta(hit, aq):
    return hit.c / aq, -2 * hit.b / aq


def near_and_far_roots_multiply_to_the_power(claimed=_vieta) -> proof.ProofStep:
    hit = ex.camera_hit(ex.sphere(0))
    aq = ex.a_q()
    t_far = (-hit.b + sp.sqrt(hit.delta)) / aq
    product, total = claimed(hit, aq)
    proof.check(sp.simplify(hit.t * t_far - product) == 0, "t_near t_far is not the claimed product", product)
    proof.check(sp.simplify(hit.t + t_far - total) == 0, "t_near + t_far is not the claimed sum", total)
    return proof.step("t_near * t_far = pi / A_q and t_near + t_far = -2 b / A_q (Vieta, on the renderer's camera ray)",
                      "sympy identity", "c = |E - C|^2 - r^2 is the power of the camera")


def disjoint_balls_share_no_point(apart=lambda d, r1, r2: d > r1 + r2) -> proof.ProofStep:
    # without loss of generality C_1 = 0 and C_2 = (d, 0, 0): rotations and translations keep both sides
    x, y, z, d, r1, r2 = z3.Reals("x y z d r1 r2")
    solver = z3.Solver()
    solver.add(r1 > 0, r2 > 0, apart(d, r1, r2),
               x * x + y * y + z * z <= r1 * r1, (x - d) * (x - d) + y * y + z * z <= r2 * r2)
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds a point in both balls", res)
    return proof.step(
        "disjoint balls share no point, so their chords on any line are disjoint intervals",
        "decision procedure (z3 nonlinear real arithmetic)", "after placing C_1 = 0, C_2 = (d, 0, 0)", asked=solver)


def disjoint_positive_chords_order_their_products(ahead: bool = True) -> proof.ProofStep:
    a, b, c, d = z3.Reals("a b c d")
    solver = z3.Solver()
    solver.add(a > 0 if ahead else z3.BoolVal(True), a <= b, b < c, c <= d, z3.Not(a * b < c * d))
    proof.check(solver.check() == z3.unsat, "chord products not ordered")
    return proof.step("0 < t1n <= t1f < t2n <= t2f implies t1n t1f < t2n t2f: the first chord has the smaller power",
                      "decision procedure (z3)", asked=solver)


def a_ball_containing_the_origin_of_the_ray_is_met_first(forward: bool = True) -> proof.ProofStep:
    # O inside ball 1 (pi_1 < 0): its chord contains 0; ball 2 met forward with a disjoint chord lies beyond
    a, b, c, d = z3.Reals("t1n t1f t2n t2f")
    solver = z3.Solver()
    solver.add(a < 0, b > 0, c <= d, d > 0 if forward else z3.BoolVal(True), z3.Or(b < c, d < a), z3.Not(b < c))
    proof.check(solver.check() == z3.unsat, "inside case not decided")
    return proof.step("if O is inside ball 1 (negative power), ball 2's forward chord lies beyond ball 1's exit",
                      "decision procedure (z3)", "so the conclusion holds for O inside one ball as well", asked=solver)


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(near_and_far_roots_multiply_to_the_power, {"claimed": lambda hit, aq: (hit.c, -2 * hit.b / aq)},
                      "t_near t_far = c, the power without the 1 / A_q"),
        proof.Control(
            near_and_far_roots_multiply_to_the_power, {"claimed": lambda hit, aq: (hit.c / aq, 2 * hit.b / aq)},
            "t_near + t_far = 2 b / A_q, Vieta's sum with its sign slipped"),
        proof.Control(disjoint_balls_share_no_point, {"apart": lambda d, r1, r2: d >= r1 + r2},
                      "tangent balls (|C_1 - C_2| = r_1 + r_2) share no point"),
        proof.Control(disjoint_positive_chords_order_their_products, {"ahead": False},
                      "chords that may start behind the origin are ordered by their products"),
        proof.Control(a_ball_containing_the_origin_of_the_ray_is_met_first, {"forward": False},
                      "a ball containing O is met before a ball the ray meets only backwards"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([near_and_far_roots_multiply_to_the_power, disjoint_balls_share_no_point,
                            disjoint_positive_chords_order_their_products,
                            a_ball_containing_the_origin_of_the_ray_is_met_first])


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RayPair:
    """An origin, a direction, and two balls the ray meets."""

    o: tuple[float, float, float]
    u: tuple[float, float, float]
    c1: tuple[float, float, float]
    r1: float
    c2: tuple[float, float, float]
    r2: float


_COMP = st.floats(-1.0, 1.0, allow_nan=False)


def _perp(u, a, b):
    e1, e2 = orthonormal(u)
    return tuple(a * e1[k] + b * e2[k] for k in range(3))


@st.composite
def ray_pairs(draw, *, overlap: bool = False, inside: bool = False) -> RayPair:
    """A ray from O through two balls, built directly.

    Ball i sits at distance d_i along the ray u with a lateral offset smaller
    than its radius, so the ray meets it.  Disjoint (default): d_2 - d_1 >
    r_1 + r_2 (then |C_1 - C_2| >= d_2 - d_1).  ``overlap=True`` drops
    disjointness: d_2 - d_1 < r_1 + r_2 with zero offsets, so the balls
    interpenetrate.  ``inside=True`` puts O inside ball 1.  Either ball may be
    the larger; scales 1e-6 to 1e6.  Disjoint balls nearly touch in one case of four, with no offsets.
    """
    scale = draw(log_uniform(1e-6, 1e6))
    o = tuple(draw(_COMP) * 10 * scale for _ in range(3))
    u = unit((draw(_COMP), draw(_COMP), draw(_COMP) + 2.0))
    r1 = scale * draw(log_uniform(1e-3, 1e2))
    r2 = scale * draw(log_uniform(1e-3, 1e2))
    if inside:
        d1 = r1 * draw(st.floats(0.0, 0.9))
    else:
        d1 = r1 * (1.0 + draw(log_uniform(1e-6, 1e2)))
    if overlap:
        gap = (r1 + r2) * draw(st.floats(0.05, 0.95))
        d2 = d1 + gap
        off1 = off2 = (0.0, 0.0, 0.0)
    else:
        # one case in four nearly touching (the hard family): no lateral offsets, |C_1 - C_2| - r_1 - r_2 at most
        # 1e-7 (r_1 + r_2), so that even a run of 100 examples meets some (all but 0.75^100 ~ 3e-13 of them)
        touching = draw(st.integers(0, 3)) == 0
        d2 = d1 + (r1 + r2) * (1.0 + draw(log_uniform(1e-9, 1e-7) if touching else log_uniform(1e-9, 1e2)))
        f1, f2 = (0.0, 0.0) if touching else (draw(st.floats(0.0, 0.99)), draw(st.floats(0.0, 0.99)))
        ang1, ang2 = draw(st.floats(0.0, 6.283)), draw(st.floats(0.0, 6.283))
        off1 = _perp(u, f1 * r1 * np.cos(ang1), f1 * r1 * np.sin(ang1))
        off2 = _perp(u, f2 * r2 * np.cos(ang2), f2 * r2 * np.sin(ang2))
    c1 = tuple(o[k] + d1 * u[k] + off1[k] for k in range(3))
    c2 = tuple(o[k] + d2 * u[k] + off2[k] for k in range(3))
    if draw(st.booleans()):  # list the far ball first: the claim must not depend on the order given
        c1, r1, c2, r2 = c2, r2, c1, r1
    return RayPair(o, u, vec3(c1), float(r1), vec3(c2), float(r2))


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------


def _fr(v):
    return [Fraction(x) for x in v]


def first_hit(o, u, c, r):
    """Exact data of a ball's first forward hit: (beta, disc, |u|^2, inside) or None."""
    O, U, C = _fr(o), _fr(u), _fr(c)
    # the ray O + t u is the segment from O to O + u: the one quadratic, |u|^2 t^2 + 2 b t + power
    q = algebra.segment_quadratic(O, tuple(O[k] + U[k] for k in range(3)), C, Fraction(r))
    uu, beta, power = q.a, -q.b, q.c                         # t = (beta -+ sqrt(disc)) / uu
    disc = algebra.discriminant(q)
    if disc < 0:
        return None
    inside = power < 0
    if not inside and sign_surd(beta, Fraction(1), disc) <= 0:  # far root <= 0: behind the origin
        return None
    return beta, disc, uu, inside, power


def nearer_is_smaller_power(case: RayPair) -> tuple[bool, bool]:
    """Exact: which ball's first forward hit is nearer, against the power comparison."""
    h1 = first_hit(case.o, case.u, case.c1, case.r1)
    h2 = first_hit(case.o, case.u, case.c2, case.r2)
    if h1 is None or h2 is None:
        return False, True  # the strategy promised a ray meeting both
    (b1, d1, _uu, in1, p1), (b2, d2, _, in2, p2) = h1, h2
    # first forward hit: beta - sqrt(disc) outside, beta + sqrt(disc) inside; compare (times uu > 0)
    s1 = 1 if in1 else -1
    s2 = 1 if in2 else -1
    # sign(t1 - t2) = sign((b1 - b2) + s1 sqrt(d1) - s2 sqrt(d2))
    if s1 == -1 and s2 == -1:
        sign = sign_u_plus_root_minus_root(b1 - b2, d2, d1)
    elif s1 == 1 and s2 == 1:
        sign = sign_u_plus_root_minus_root(b1 - b2, d1, d2)
    elif s1 == 1:
        sign = _sign_sum_of_roots(b1 - b2, d1, d2)
    else:
        sign = -_sign_sum_of_roots(b2 - b1, d2, d1)
    ok = sign != 0 and (sign < 0) == (p1 < p2)
    # hard: nearly touching balls, whose chords nearly meet
    gap = float(np.linalg.norm(np.subtract(case.c1, case.c2))) - case.r1 - case.r2
    return ok, bool(abs(gap) <= 1e-6 * (case.r1 + case.r2))


def _sign_sum_of_roots(u: Fraction, p: Fraction, q: Fraction) -> int:
    """sign(u + sqrt(p) + sqrt(q)), exactly."""
    if u >= 0:
        return 1 if (u > 0 or p > 0 or q > 0) else 0
    # sqrt(p) + sqrt(q) against w = -u > 0; both sides >= 0, so square: sign((p + q - w^2) + 2 sqrt(pq))
    w = -u
    return sign_surd(p + q - w * w, Fraction(2), p * q)


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(ray_pairs(), nearer_is_smaller_power, max_examples)
    inside = proof.run_property(ray_pairs(inside=True), nearer_is_smaller_power, max(100, max_examples // 10))
    return proof.Evidence(examples=tally.examples + inside.examples, hard_examples=tally.hard + inside.hard,
                          failures=tally.failures + inside.failures,
                          oracle="first forward hits compared exactly in Q(sqrt(disc_1), sqrt(disc_2)); powers in "
                           "rationals",
                          precision="exact", failure_example=tally.first_failure or inside.first_failure,
                          notes={"rays_from_inside_one_ball": inside.examples})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _claim(case: RayPair) -> bool:
    return nearer_is_smaller_power(case)[0]


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase(
            "disjoint", ray_pairs(overlap=True), _claim,
            # two balls about the same line, the big one's centre farther: it is met first yet has
            # the larger power
            pinned=RayPair((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, 3.0), 1.0, (0.0, 0.0, 5.0), 4.0)),
    ]


THEOREM = proof.theorem(
    __name__, id="3.3c", title="The constant order, constructive: the smaller power is met first",
    hypotheses=(proof.Hypothesis("disjoint", "|C_1 - C_2| > r_1 + r_2"),),
    findings=(
        "O outside both balls, which the proof route via t_near t_far = power needs, is not needed for the "
        "conclusion: a ball containing O has negative power and is met first (z3 step; checked on rays from "
        "inside one ball).",
    ))
