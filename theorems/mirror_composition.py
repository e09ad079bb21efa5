"""Cell 8(b), reflection is composition: the mirror ray's hit test is two signs in the oracle's own field.

Statement
    Let the camera ray through the pixel (x, y) meet sphere A = (C_A, r_A) at
    its near root t_A, at P = E + t_A D, and let

        R = D - 2 ((D.F) / r_A^2) F,   F = P - C_A,

    be D mirrored about A's normal F / r_A.  For a sphere B = (C_B, r_B)
    disjoint from A, the mirror ray P + s R meets B at some s > 0 iff

        Delta_r >= 0  and  b_r < 0,

    with (a_r, b_r, c_r) the ray's quadratic against B and Delta_r = b_r^2 - a_r c_r.
    Every one of these quantities is a + b sqrt(Delta_A) with a, b rational in
    the inputs: the composition stays in Q(sqrt(Delta_A)), the field in which
    the exact oracle already decides every chamber, so the mirror hit is decided
    exactly there too.  Written as one expression in the pixel, Delta_r is
    (U + V sqrt(Delta_A)) / (r_A^4 A_q^6) with polynomials U, V: with A at the
    origin as in the seed, of degrees 14 and 13 in (x, y).

Hypotheses
    on-A: P lies on A (|F| = r_A), so F / r_A is the unit normal and R the mirror image of D;
    outside-B: P lies outside B (c_r > 0), which A and B being disjoint guarantees.

Notation
    :func:`renderers.formulas.algebra.mirror_direction`, :func:`renderers.formulas.algebra.ray_quadratic`
    and :func:`renderers.formulas.algebra.ray_meets_ahead`, run in exact surds
    (:class:`renderers.predicates.exact.Surd`), mpmath and float64; the hit point is
    :func:`renderers.formulas.algebra.hit_point` at the near root.

Reference
    Chapter 3, §5 Cell 8(b), "reflection is composition, and composition is swell"; the teaser for Chapter 4.
"""

from __future__ import annotations

import math
import random
from dataclasses import replace
from fractions import Fraction
from functools import cache

import mpmath
import sympy as sp
import z3

from renderers.formulas import algebra
from renderers.predicates import visibility
from renderers.predicates.exact import Surd, near_root_surd, sign
from renderers.scene.model import vec3

from . import oracles, proof
from .inputs.mirrors import Mirror, mirrors

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def _length_change(d, f, r):
    return 4 * algebra.dot(d, f) ** 2 * (algebra.dot(f, f) - r**2) / r**4


def the_mirror_keeps_the_ray_s_length_on_the_sphere(claimed=_length_change) -> proof.ProofStep:
    # sympy in full generality: R.R - D.D = 4 (D.F)^2 (F.F - r^2) / r^4, which vanishes on the sphere
    d = sp.symbols("d_x d_y d_z", real=True)
    p = sp.symbols("p_x p_y p_z", real=True)
    c = sp.symbols("c_x c_y c_z", real=True)
    r = sp.Symbol("r", positive=True)
    m = algebra.mirror_direction(d, p, c, r)
    f = algebra.sub(p, c)
    gap = sp.simplify(algebra.dot(m, m) - algebra.dot(d, d) - claimed(d, f, r))
    proof.check(gap == 0, "|R|^2 - |D|^2 is not 4 (D.F)^2 (|F|^2 - r^2) / r^4", gap)
    return proof.step(
        "|R|^2 = |D|^2 + 4 (D.F)^2 (|F|^2 - r_A^2) / r_A^4: on A the mirror keeps the ray's length",
        "sympy identity, general symbols", "so R is D reflected in the plane normal to F exactly when on-A holds")


def a_ray_from_outside_meets_a_sphere_ahead_iff_two_signs(outside: bool = True) -> proof.ProofStep:
    # z3, a decision procedure for real arithmetic: the quantifier over s > 0 eliminated, for a > 0 and c > 0
    a, b, c, s = z3.Reals("a b c s")
    meets = z3.Exists([s], z3.And(s > 0, a * s * s + 2 * b * s + c == 0))
    signs = z3.And(b * b - a * c >= 0, b < 0)
    solver = z3.Solver()
    solver.add(a > 0, c > 0 if outside else z3.BoolVal(True), z3.Not(meets == signs))
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds a ray on which meeting B ahead and the two signs disagree", res)
    return proof.step(
        "for a > 0 and c > 0: (exists s > 0 with a s^2 + 2 b s + c = 0) iff b^2 - a c >= 0 and b < 0",
        "decision procedure (z3, nonlinear real arithmetic)", "the mirror ray's Shadow Predicate", asked=solver)


def a_point_of_a_lies_outside_a_disjoint_b(apart=lambda d, ra, rb: d > ra + rb) -> proof.ProofStep:
    # z3 on the reals, with C_A at the origin and C_B on the x axis (a rotation and a translation of the scene):
    # |P| = r_A and |C_B| > r_A + r_B force |P - C_B| > r_B
    px, py, pz, dist, ra, rb = z3.Reals("p_x p_y p_z d r_A r_B")
    solver = z3.Solver()
    solver.add(ra > 0, rb > 0, apart(dist, ra, rb), px * px + py * py + pz * pz == ra * ra,
               z3.Not((px - dist) ** 2 + py * py + pz * pz - rb * rb > 0))
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds a point of A that a disjoint B holds", res)
    return proof.step(
        "a point of A lies outside any sphere B disjoint from A: c_r > 0", "decision procedure (z3)",
        "coordinates with C_A = 0 and C_B on the x axis; the statement is invariant under rigid motions", asked=solver)


def the_composition_stays_in_q_sqrt_delta(quadratic=None) -> proof.ProofStep:
    # the closure argument, run: every quantity is built from the rationals and t_A in Q(sqrt(Delta_A)) by +, -, *
    # and division by the rational r_A^2 only; the exact surd type would raise on anything else.  Run on random
    # rational inputs (a, b rational; d the pixel's Delta_A), each quantity comes back as a + b sqrt(d)
    rng = random.Random(3)
    for _ in range(8):
        case = _random_rational_case(rng)
        q = (quadratic or exact_mirror_quadratic)(case)
        for v in (*q, algebra.discriminant(q)):
            proof.check(isinstance(v, Surd), "a mirror quantity left Q(sqrt(Delta_A))", repr(v))
    return proof.step(
        "every mirror quantity (R, a_r, b_r, c_r, Delta_r) is a + b sqrt(Delta_A), a and b rational",
        "closure of Q(sqrt(Delta_A)) under +, -, * and rational division, run in renderers.predicates.exact.Surd",
        "so their signs are decided exactly by renderers.predicates.exact.sign_surd")


def the_composed_discriminant_reduces_to_u_plus_v_root(quadratic=None) -> proof.ProofStep:
    sizes = composition_sizes()
    reduced_form_matches_the_staged_surds(quadratic=quadratic)
    return proof.step(f"with A at the origin, Delta_r = (U + V sqrt(Delta_A)) / (r_A^4 A_q^6), U of degree "
                      f"{sizes['u_degree']} and V of degree {sizes['v_degree']} in (x, y)",
                      "sympy: the numerator as a polynomial in w = sqrt(Delta_A), reduced modulo w^2 - Delta_A; "
                      "checked equal to the staged surds exactly at random rational points",
                      f"{sizes['u_ops']} + {sizes['v_ops']} operations (count_ops), against the staged form's "
                      f"{sizes['staged_ops']} after CSE")


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(the_mirror_keeps_the_ray_s_length_on_the_sphere,
                      {"claimed": lambda d, f, r: 2 * algebra.dot(d, f) ** 2 * (algebra.dot(f, f) - r**2) / r**4},
                      "|R|^2 - |D|^2 = 2 (D.F)^2 (|F|^2 - r^2) / r^4, half the true change"),
        proof.Control(a_ray_from_outside_meets_a_sphere_ahead_iff_two_signs, {"outside": False},
                      "from any origin, even inside the sphere, the ray meets it ahead iff the two signs hold"),
        proof.Control(a_point_of_a_lies_outside_a_disjoint_b, {"apart": lambda d, ra, rb: d >= ra + rb},
                      "a point of A lies strictly outside a B that touches A"),
        proof.Control(the_composition_stays_in_q_sqrt_delta, {"quadratic": float_mirror_quadratic},
                      "the mirror quadratic as float64 computes it is in Q(sqrt(Delta_A))"),
        proof.Control(the_composed_discriminant_reduces_to_u_plus_v_root,
                      {"quadratic": lambda case: exact_mirror_quadratic(replace(case, r_b=2 * case.r_b))},
                      "U + V sqrt(Delta_A) is the discriminant of the mirror ray against a B of twice the radius"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([the_mirror_keeps_the_ray_s_length_on_the_sphere,
                            a_ray_from_outside_meets_a_sphere_ahead_iff_two_signs,
                            a_point_of_a_lies_outside_a_disjoint_b, the_composition_stays_in_q_sqrt_delta,
                            the_composed_discriminant_reduces_to_u_plus_v_root])


# ---------------------------------------------------------------------------------------
# The composition, measured
# ---------------------------------------------------------------------------------------


def _seed_setting():
    """The seed's Cell 8(b) symbols: A at the origin with radius r_A, camera at e, B symbolic."""
    x, y = sp.symbols("x y", real=True)
    e, ra, rb = sp.symbols("e r_A r_B", positive=True)
    cb = sp.symbols("b_x b_y b_z", real=True)
    return x, y, e, ra, rb, cb


@cache
def _reduced():
    """U, V and Delta_A (sympy) of the composed mirror discriminant, A at the origin; and w's degree before."""
    x, y, e, ra, rb, cb = _seed_setting()
    w = sp.Symbol("w", positive=True)
    # the formulas run in sympy's ring of polynomials over Q: the same polynomials as sympy's expressions expanded
    # (0.16 s here, 4.3 s expanded); w first in the lex order, so the remainder below is of degree < 2 in w
    _, w_, x_, y_, e_, ra_, rb_, *cb_ = sp.ring([w, x, y, e, ra, rb, *cb], sp.QQ)
    zero = (0 * w_,) * 3
    cam = algebra.camera_quadratic(e_, x_, y_, zero, ra_)
    delta_a = algebra.discriminant(cam)
    d = algebra.sub(algebra.image_point(e_, x_, y_), algebra.eye(e_))
    eye = algebra.eye(e_)
    # scaled so that every quantity is a polynomial: t = (-b - w) / A_q, so F = P - 0 scaled by A_q is
    # A_q E + (-b - w) D, and R scaled by r_A^2 A_q^2 is r_A^2 A_q^2 D - 2 (D.F_s) F_s
    f = tuple(cam.a * eye[i] + (-cam.b - w_) * d[i] for i in range(3))
    k = 2 * algebra.dot(d, f)
    r_scaled = tuple(ra_**2 * cam.a**2 * d[i] - k * f[i] for i in range(3))
    g = algebra.sub(f, tuple(cam.a * v for v in cb_))     # A_q (P - C_B)
    num = algebra.dot(g, r_scaled) ** 2 - algebra.dot(r_scaled, r_scaled) * (algebra.dot(g, g) - rb_**2 * cam.a**2)
    reduced = num.rem(w_**2 - delta_a)
    u, v = reduced.coeff_wrt(w_, 0).as_expr(), reduced.coeff_wrt(w_, 1).as_expr()
    return u, v, delta_a.as_expr(), int(num.degree(w_)), int(reduced.degree(w_))


def composition_sizes() -> dict:
    """Degree and size of the composed mirror discriminant, with A at the origin (the seed's placement)."""
    return dict(_sizes())


@cache
def _sizes() -> tuple[tuple[str, int], ...]:
    """:func:`composition_sizes`'s items, counted once (count_ops and the staged form's CSE take seconds).

    The hit point is written with t = -(b + w) / A_q, w standing for
    sqrt(Delta_A); scaled by A_q (F) and r_A^2 A_q^2 (R), every quantity is a
    polynomial, and Delta_r r_A^4 A_q^6 is reduced modulo w^2 = Delta_A to U + V w.
    """
    x, y = _seed_setting()[:2]
    u, v, _delta_a, before, after = _reduced()
    return (("w_degree_before", before), ("w_degree_after", after),
            ("u_degree", int(sp.Poly(u, x, y).total_degree())), ("v_degree", int(sp.Poly(v, x, y).total_degree())),
            ("u_ops", int(sp.count_ops(u))), ("v_ops", int(sp.count_ops(v))), ("staged_ops", _staged_ops()))


def reduced_form_matches_the_staged_surds(cases: int = 3, quadratic=None) -> None:
    """U + V sqrt(Delta_A), divided by r_A^4 A_q^6, equals the staged Delta_r exactly (A at the origin), the
    staged quadratic being :func:`exact_mirror_quadratic` unless ``quadratic`` (a negative control's) is given."""
    x, y, e, ra, rb, cb = _seed_setting()
    u, v, _delta_a, _, _ = _reduced()
    rng = random.Random(5)
    for _ in range(cases):
        case = _random_rational_case(rng, centred=True)
        dr = algebra.discriminant((quadratic or exact_mirror_quadratic)(case))
        fe, fx, fy, _a, fra, fb, frb = _fractions(case)
        values = {x: fx, y: fy, e: fe, ra: fra, rb: frb, **dict(zip(cb, fb, strict=True))}
        values = {k: sp.Rational(val.numerator, val.denominator) for k, val in values.items()}
        aq = fx * fx + fy * fy + fe * fe
        den = sp.Rational((fra**4 * aq**6).numerator, (fra**4 * aq**6).denominator)
        got_u, got_v = u.xreplace(values), v.xreplace(values)
        want_u = sp.Rational(dr.a.numerator, dr.a.denominator) * den
        want_v = sp.Rational(dr.b.numerator, dr.b.denominator) * den
        proof.check(got_u == want_u and got_v == want_v, "U + V w disagrees with the staged surd",
                    f"at {case}: {got_u} vs {want_u}, {got_v} vs {want_v}")


def _staged_ops() -> int:
    """count_ops of the staged mirror test (t, P, R, the quadratic) after sympy's CSE: what a kernel evaluates."""
    x, y, e, ra, rb, cb = _seed_setting()
    q = sp.Symbol("q", positive=True)  # sqrt(Delta_A), taken once
    zero = (sp.Integer(0),) * 3
    cam = algebra.camera_quadratic(e, x, y, zero, ra)
    t = algebra.near_root(cam, q)
    p = algebra.hit_point(e, x, y, t)
    d = algebra.sub(algebra.image_point(e, x, y), algebra.eye(e))
    m = algebra.mirror_direction(d, p, zero, ra)
    quad = algebra.ray_quadratic(p, m, cb, rb)
    outputs = [algebra.discriminant(cam), algebra.discriminant(quad), quad.b]
    repl, reduced = sp.cse(outputs)
    return int(sum(sp.count_ops(v) for _, v in repl) + sum(sp.count_ops(v) for v in reduced))


def seed_count() -> int:
    """The seed's own number: count_ops of sp.expand(b_r^2 - a_r c_r) with the square root written out.

    About 45 s of sympy on this machine: computed where the seed's number is
    shown (the report and the notebook), not in the property checks.
    """
    x, y, e, ra, rb, cb = _seed_setting()
    zero = (sp.Integer(0),) * 3
    cam = algebra.camera_quadratic(e, x, y, zero, ra)
    t = algebra.near_root(cam, sp.sqrt(algebra.discriminant(cam)))
    p = algebra.hit_point(e, x, y, t)
    d = algebra.sub(algebra.image_point(e, x, y), algebra.eye(e))
    quad = algebra.ray_quadratic(p, algebra.mirror_direction(d, p, zero, ra), cb, rb)
    return int(sp.count_ops(sp.expand(algebra.discriminant(quad))))


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------


def _fractions(case: Mirror):
    fr = Fraction
    return fr(case.e), fr(case.x), fr(case.y), tuple(map(fr, case.a)), fr(case.r_a), tuple(map(fr, case.b)), \
        fr(case.r_b)


def exact_mirror_quadratic(case: Mirror) -> algebra.Quadratic:
    """The mirror ray's quadratic against B, every coefficient exactly in Q(sqrt(Delta_A))."""
    e, x, y, a, r_a, b, r_b = _fractions(case)
    t = near_root_surd(algebra.camera_quadratic(e, x, y, a, r_a))
    p = algebra.hit_point(e, x, y, t)
    d = algebra.sub(algebra.image_point(e, x, y), algebra.eye(e))
    return algebra.ray_quadratic(p, algebra.mirror_direction(d, p, a, r_a), b, r_b)


def float_mirror_quadratic(case: Mirror) -> algebra.Quadratic:
    """The same in float64, with the near root as the renderers take it (the stable form)."""
    t = float(visibility.near_root(case.e, case.x, case.y, case.a, case.r_a))
    p = algebra.hit_point(case.e, case.x, case.y, t)
    d = algebra.sub(algebra.image_point(case.e, case.x, case.y), algebra.eye(case.e))
    return algebra.ray_quadratic(p, algebra.mirror_direction(d, p, case.a, case.r_a), case.b, case.r_b)


def _mp_near_mirror_root(case: Mirror, digits: int = 60):
    """s of the mirror ray's first hit on B, in mpmath at ``digits`` (None on a miss)."""
    with mpmath.workdps(digits):
        e, x, y, a, r_a, b, r_b = (mpmath.mpf(v) if not isinstance(v, tuple) else tuple(map(mpmath.mpf, v))
                                   for v in (case.e, case.x, case.y, case.a, case.r_a, case.b, case.r_b))
        cam = algebra.camera_quadratic(e, x, y, a, r_a)
        t = algebra.near_root(cam, mpmath.sqrt(algebra.discriminant(cam)))
        p = algebra.hit_point(e, x, y, t)
        d = algebra.sub(algebra.image_point(e, x, y), algebra.eye(e))
        q = algebra.ray_quadratic(p, algebra.mirror_direction(d, p, a, r_a), b, r_b)
        disc = algebra.discriminant(q)
        if disc < 0:
            return None
        s = (-q.b - mpmath.sqrt(disc)) / q.a
        return s if s > 0 else None


class FloatStray:
    """How far float64 strays from the exact mirror test: wrong answers, and the hit parameter's error."""

    def __init__(self) -> None:
        self.cases = 0
        self.wrong = 0
        self.hits = 0
        self.max_relative_error = 0.0

    def record(self, case: Mirror, exact: bool) -> None:
        self.cases += 1
        q = float_mirror_quadratic(case)
        got = bool(algebra.ray_meets_ahead(q))
        self.wrong += got != exact
        if exact and got:
            disc = algebra.discriminant(q)
            s64 = (-q.b - math.sqrt(disc)) / q.a if disc >= 0 else math.nan
            s = _mp_near_mirror_root(case)
            if s is not None and s64 > 0:
                self.hits += 1
                self.max_relative_error = max(self.max_relative_error, float(abs((s64 - s) / s)))

    def as_dict(self) -> dict:
        return {"cases": self.cases, "float64_wrong": self.wrong, "hits_timed": self.hits,
                "max_relative_error_of_s": self.max_relative_error}


def check_case(case: Mirror, stray: FloatStray | None = None) -> tuple[bool, bool]:
    q = exact_mirror_quadratic(case)
    claim = bool(algebra.ray_meets_ahead(q))            # the two signs, exactly, by the renderers' formula
    truth, digits = oracles.root_ahead(q)               # the explicit roots
    if stray is not None:
        stray.record(case, truth)
    outside = sign(q.c) > 0
    return claim == truth and outside, "grazing" in case.kind or digits != oracles.START_DIGITS


def _random_rational_case(rng: random.Random, centred: bool = False) -> Mirror:
    """A mirror case from dyadic floats (for the proof's exact steps): a random front hit, B somewhere above."""
    while True:
        e = rng.uniform(3.0, 6.0)
        a = (0.0, 0.0, 0.0) if centred else vec3(rng.uniform(-0.5, 0.5) for _ in range(3))
        x, y = rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)
        cam = algebra.camera_quadratic(e, x, y, a, 1.0)
        if algebra.discriminant(cam) > 0:
            return Mirror(e, x, y, a, 1.0, vec3((rng.uniform(2, 4), rng.uniform(2, 4), rng.uniform(-1, 1))), 0.5)


EXAMPLES = (
    # the seed's scene: A at the origin, B where SC3 puts it, the pixel at A's centre: the mirror ray goes straight
    # back up the axis and misses B
    Mirror(4.0, 0.0, 0.0, (0.0, 0.0, 0.0), 1.0, (0.5, 0.5, 1.3), 0.32, "missing ahead"),
    # an on-axis hit: the mirror ray goes back to the camera and crosses a B placed on the axis between
    Mirror(4.0, 0.0, 0.0, (0.0, 0.0, 0.0), 1.0, (0.0, 0.0, 2.5), 0.5, "crossing ahead"),
)


def verify(max_examples: int = 1000) -> proof.Evidence:
    stray = FloatStray()
    tally = proof.run_property(mirrors(), lambda c: check_case(c, stray), max_examples, explicit=EXAMPLES)
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle="the mirror ray's explicit roots in mpmath intervals at rising precision, exactly in "
                           "Q(sqrt(Delta_A)) past them; the two signs exactly in renderers.predicates.exact.Surd",
                          precision=">= 50 digits, then exact", failure_example=tally.first_failure,
                          notes={"composition": composition_sizes(), "float64": stray.as_dict()})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _claim(case: Mirror) -> bool:
    q = exact_mirror_quadratic(case)
    return bool(algebra.ray_meets_ahead(q)) == oracles.root_ahead(q)[0]


def _off_sphere(case: Mirror) -> bool:
    """The claim with the normal taken as F / r for an r that is not |F|: the 'mirror' is then no reflection."""
    e, x, y, a, r_a, b, r_b = _fractions(case)
    t = near_root_surd(algebra.camera_quadratic(e, x, y, a, r_a))
    p = algebra.hit_point(e, x, y, t)
    d = algebra.sub(algebra.image_point(e, x, y), algebra.eye(e))
    formula = algebra.ray_quadratic(p, algebra.mirror_direction(d, p, a, 2 * r_a), b, r_b)   # |F| = r_A, not 2 r_A
    true_mirror = algebra.ray_quadratic(p, algebra.mirror_direction(d, p, a, r_a), b, r_b)
    return bool(algebra.ray_meets_ahead(formula)) == oracles.root_ahead(true_mirror)[0]


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase(
            "on-A", mirrors(), _off_sphere,
            # on the axis the normal is parallel to D: with the wrong scale the 'mirror' keeps going down
            # (R = D - D / 2) and misses the B that the true mirror ray crosses
            pinned=Mirror(4.0, 0.0, 0.0, (0.0, 0.0, 0.0), 1.0, (0.0, 0.0, 2.5), 0.5, "crossing ahead")),
        proof.NecessityCase("outside-B", mirrors(inside=True), _claim,
                            # P = (0, 0, 1) inside B: the mirror ray leaves B ahead, yet b_r >= 0
                            pinned=Mirror(4.0, 0.0, 0.0, (0.0, 0.0, 0.0), 1.0, (0.0, 0.0, 0.9), 0.5, "P inside B")),
    ]


THEOREM = proof.theorem(
    __name__, id="3.C8b", title="Reflection is composition (Cell 8b)",
    hypotheses=(proof.Hypothesis("on-A", "P lies on sphere A, so F / r_A is the unit normal"),
                proof.Hypothesis("outside-B", "P lies outside sphere B (c_r > 0), as when A and B are disjoint")),
    slow_measurements=lambda: {"seed_expanded_ops": seed_count()},
    findings=("The seed's normal N = P / R holds only for A at the origin (as in SC3); the normal is "
              "(P - C_A) / r_A in general, and written as D - 2 (D.F) F / r_A^2 no square root enters.",
              "The seed's 'monster' (the expanded discriminant, count in the report and the notebook) is an "
              "artefact of expanding: the same Delta_r is U + V sqrt(Delta_A) over r_A^4 A_q^6 (sizes in the "
              "evidence), the staged form costs a few hundred operations after CSE, and its sign is decided "
              "exactly in Q(sqrt(Delta_A)), the field the oracle already uses."))
