"""Theorem 3.2, the self-shadow equivalence: the diffuse clamp is the self-occlusion test.

Statement
    For a point P on a sphere (C, r) and a light L strictly outside it, the
    open segment from P to L meets the sphere again iff mu < 0, where
    mu = N . (L - P)/|L - P| and N = (P - C)/r.  So the renderers' diffuse
    clamp max(0, mu) already is the self-shadow test, and no sphere is ever
    tested against itself.

Hypotheses
    light-outside: |L - C| > r.

    (P on the sphere is the setting, not a hypothesis: it makes c2 = 0.)

    Correction to the seed.  The seed writes "self-shadowed <=> mu < 0 <=>
    max(0, mu) = 0".  The second equivalence fails on the terminator: at
    mu = 0, max(0, mu) = 0 but the point is not self-shadowed.  Nothing renders
    differently there (the diffuse term is 0 either way), but the clamp covers
    only the diffuse term: the specular term max(0, N.H)^n is not gated by mu
    in the chapter's shading, so self-shadowed points (mu < 0) still receive a
    highlight where N.H > 0.  The check counts those pixels on the chapter
    scene (``Evidence.notes``).

Notation
    With c2 = |P - C|^2 - r^2 = 0: f(s) = a2 s^2 + 2 b2 s, a2 = |L - P|^2,
    b2 = (P - C).(L - P) (:func:`renderers.formulas.expressions.shadow_quadratic` with
    the sphere as its own blocker); mu from :func:`renderers.formulas.expressions.light_terms`.

Reference
    Chapter 3, §3 Theorem 3.2; §7 pitfall 3; Cell 5(d).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import sympy as sp
import z3
from hypothesis import strategies as st

from renderers import Scene
from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.formulas import generated as gen
from renderers.formulas.floats import gamma
from renderers.scene.camera import pixel_grid

from . import proof
from .inputs.segments import Segment
from .inputs.vectors import log_uniform, orthonormal, unit, unit_vectors
from .oracles import exact_segment, root_in_open_interval

s, a2, b2 = sp.symbols("s a_2 b_2", real=True)

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def roots_are_zero_and_minus_two_b_over_a(claimed=(0, -2 * b2 / a2)) -> proof.ProofStep:
    roots = sp.solve(sp.Eq(a2 * s**2 + 2 * b2 * s, 0), s)
    proof.check(set(roots) == set(claimed), "the roots are not the claimed ones", roots)
    return proof.step("with c2 = 0 the roots of f are s = 0 and s = -2 b2 / a2", "sympy solve")


def far_end_value_is_the_light_power(end: int = 1) -> proof.ProofStep:
    p, lv, c, r = ex.POINT, ex.LIGHT.position, ex.BLOCKER.center, ex.BLOCKER.radius
    q = ex.shadow_quadratic(p, lv, c, r)
    proof.check(sp.expand(algebra.value(q, end) - algebra.power(lv, c, r)) == 0,
                "f at that end is not the light's power |L - C|^2 - r^2", f"f({end})")
    return proof.step("f(1) = a2 + 2 b2 + c2 = |L - C|^2 - r^2, so a2 + 2 b2 > 0 when c2 = 0 and L is outside",
                      "sympy identity")


def b2_is_r_times_length_times_mu(length=sp.sqrt) -> proof.ProofStep:
    # the renderer's mu at its own hit point, against the self-quadratic's b2
    sphere = ex.SPHERE
    hit = ex.camera_hit(sphere)
    lv = ex.LIGHT.position
    mu = ex.light_terms(hit, lv, "blinn").mu
    q = ex.shadow_quadratic(hit.point, lv, sphere.center, sphere.radius)
    proof.check(sp.simplify(q.b - sphere.radius * length(q.a) * mu) == 0, "b2 is not the claimed multiple of mu",
                f"b2 != r {length(sp.Symbol('a2'))} mu")
    return proof.step("b2 = r |L - P| mu, so sign(b2) = sign(mu) (for the renderer's own mu)", "sympy identity",
                      "simplify(b2 - r sqrt(a2) mu) == 0 at the camera hit point of renderers.formulas.expressions")


def _blocked_inside(A, B, S):
    """Exists s in (0, 1) with f(s) = 0, for the receiver's own sphere (c2 = 0: P lies on it), in z3's reals."""
    return z3.Exists([S], z3.And(S > 0, S < 1, algebra.value(algebra.Quadratic(A, B, 0), S) == 0))


def z3_decides_the_reduced_statement(light_outside: bool = True) -> proof.ProofStep:
    A, B, S = z3.Reals("a2 b2 s")
    solver = z3.Solver()
    exists = _blocked_inside(A, B, S)
    solver.add(A > 0, A + 2 * B > 0 if light_outside else z3.BoolVal(True), z3.Not(exists == (B < 0)))
    res = solver.check()
    proof.check(res == z3.unsat, "z3 finds the reduced statement false", res)
    return proof.step("for all a2 > 0, b2 with a2 + 2 b2 > 0: (exists s in (0,1), a2 s^2 + 2 b2 s = 0) <=> b2 < 0",
                      "decision procedure (z3 nonlinear real arithmetic)", "negation unsat", asked=solver)


def z3_finds_the_terminator_gap(reading=lambda b: b <= 0) -> proof.ProofStep:
    A, B, S = z3.Reals("a2 b2 s")
    solver = z3.Solver()
    exists = _blocked_inside(A, B, S)
    # "self-shadowed <=> max(0, mu) = 0", i.e. <=> b2 <= 0
    solver.add(A > 0, A + 2 * B > 0, z3.Not(exists == reading(B)))
    proof.check(solver.check() == z3.sat, "expected the terminator counterexample")
    m = solver.model()
    proof.check(m[B] is not None and m.eval(B).as_fraction() == 0, "the counterexample is not on the terminator", m)
    return proof.step("'self-shadowed <=> max(0, mu) = 0' fails exactly on the terminator b2 = 0 (mu = 0)",
                      "decision procedure (z3)", f"model {m}", asked=solver)


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(roots_are_zero_and_minus_two_b_over_a, {"claimed": (0, -b2 / a2)},
                      "the roots are 0 and -b2 / a2"),
        proof.Control(far_end_value_is_the_light_power, {"end": 0},
                      "f(0), the receiver's own power |P - C|^2 - r^2, is the light's"),
        proof.Control(b2_is_r_times_length_times_mu, {"length": lambda a: 2 * sp.sqrt(a)}, "b2 = 2 r |L - P| mu"),
        proof.Control(z3_decides_the_reduced_statement, {"light_outside": False},
                      "self-shadowed <=> b2 < 0 with the light anywhere, inside the sphere too"),
        proof.Control(z3_finds_the_terminator_gap, {"reading": lambda b: b < -1},
                      "'self-shadowed <=> b2 < -1' fails only on the terminator b2 = 0, as max(0, mu) = 0 does"),
        proof.Control(z3_finds_the_terminator_gap, {"reading": lambda b: b < 0},
                      "'self-shadowed <=> mu < 0' also fails somewhere (it does not: it is the theorem)"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([roots_are_zero_and_minus_two_b_over_a, far_end_value_is_the_light_power,
                            b2_is_r_times_length_times_mu, z3_decides_the_reduced_statement,
                            z3_finds_the_terminator_gap])


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------


_DIRECTIONS = unit_vectors()


@st.composite
def surface_lights(draw, *, min_scale: float = 1e-6, max_scale: float = 1e6, light: str = "outside") -> Segment:
    """A point on a sphere (as float, see :func:`check_surface_light`) and a light.

    ``light``: "outside" (|L - C| > r, with a branch of terminator cases, mu
    near 0 down to 1e-16) or "inside".
    """
    if light not in ("outside", "inside"):
        raise ValueError(f"unknown light kind {light!r}")
    scale = draw(log_uniform(min_scale, max_scale))
    c = tuple(draw(st.floats(-10.0, 10.0, allow_nan=False)) * scale for _ in range(3))
    r = scale * draw(log_uniform(1e-3, 1.0))
    n = draw(_DIRECTIONS)
    p = tuple(c[k] + r * n[k] for k in range(3))
    if light == "inside":
        v = draw(_DIRECTIONS)
        rho = r * draw(st.floats(0.0, 0.999))
        return Segment(p, tuple(c[k] + rho * v[k] for k in range(3)), c, r, "light inside")
    if draw(st.booleans()):
        # terminator: L in the tangent plane at P, tilted by eta above or below it
        t, _ = orthonormal(n)
        eta = draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-16.0, -1.0))
        # |L - C|^2 - |P - C|^2 = lam (lam + 2 (P - C).dir) >= lam (lam - 2 r |eta|): outside when lam > 2 r |eta|
        lam = r * (2.0 * abs(eta) + draw(log_uniform(1e-2, 1e4)))
        dirn = unit(tuple(t[k] + eta * n[k] for k in range(3)))
        l = tuple(p[k] + lam * dirn[k] for k in range(3))
        return Segment(p, l, c, r, "terminator")
    v = draw(_DIRECTIONS)
    rho = r * (1.0 + draw(log_uniform(1e-6, 1e4)))
    return Segment(p, tuple(c[k] + rho * v[k] for k in range(3)), c, r)


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------


def check_surface_light(case: Segment) -> tuple[bool, bool, dict]:
    """mu < 0 (exactly) against the explicit roots of the self-quadratic.

    A float point is not exactly on the float sphere.  The check takes P as
    given and the sphere to be the one through P with centre C, radius
    |P - C| (irrational in general): then c2 = 0 exactly, the theorem's
    setting.  The renderer's N = (P - C)/r uses the nominal r > 0, which scales
    mu by |P - C|/r and cannot change its sign.  The light must be strictly
    outside *that* sphere; a terminator light within rounding of it is
    counted as hard.
    """
    q = exact_segment(case.p, case.l, case.c, 0)  # the sphere through P about C: c2 = 0 exactly
    A, B = q.a, q.b
    light_outside = algebra.power(tuple(map(Fraction, case.l)), tuple(map(Fraction, case.c)), 0) > q.c
    truth, _digits = root_in_open_interval(A, B, Fraction(0))
    mu_negative = B < 0  # sign(mu) = sign(N.d) = sign(f.d) = sign(B), decided exactly
    # a float mu = N.w may differ in sign only within rounding of the terminator:
    # n_i = (p_i - c_i)/r carries gamma(2); w_i = d_i/|d| carries gamma(6) (the difference, the sum of squares
    # gamma(5) halved by the root plus its u, the division); each product n_i w_i gamma(9), their sum gamma(11):
    # |mu~ - mu| <= gamma(11) sum |n_i w_i|
    fd = np.array(case.p) - np.array(case.c)
    dd = np.array(case.l) - np.array(case.p)
    n, w = fd / case.r, dd / np.sqrt(np.dot(dd, dd))
    mu_float = float(np.dot(n, w))
    mu_bound = gamma(11) * float(np.abs(n) @ np.abs(w))
    float_ok = (mu_float < 0) == mu_negative or abs(mu_float) <= mu_bound
    hard = case.kind == "terminator" or abs(mu_float) <= 1e-8
    return (mu_negative == truth) and float_ok, hard, {"light_outside": light_outside}


def _check(case: Segment) -> tuple[bool, bool]:
    ok, hard, info = check_surface_light(case)
    # a light the strategy failed to keep outside counts as a failure: nothing is skipped
    return ok and info["light_outside"], hard


def highlights_on_self_shadowed_points(size: int = 128) -> dict:
    """Pixels of the chapter scene where mu < 0 but the specular term is > 0 (the renderers' own functions)."""
    scene = Scene.default()
    a = scene.spheres[0]
    x, y = pixel_grid(scene, size, size)
    out = {}
    with np.errstate(invalid="ignore"):
        delta, t, q = gen.camera_hit(x, y, scene.e, *a.center, a.radius)
        on = delta >= 0
        for l, light in enumerate(scene.lights):
            mu, cos = gen.light_terms_blinn(x, y, scene.e, t, q, *a.center, a.radius, *light.position)
            spec = algebra.specular_power(cos, scene.shading.shininess)
            out[scene.light_name(l)] = int((on & (mu < 0) & (spec > 0)).sum())
    return {"size": size, "sphere": a.name, "pixels_mu_negative_with_highlight": out}


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(surface_lights(), _check, max_examples)
    return proof.Evidence(
        examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
        oracle="explicit roots of a2 s^2 + 2 b2 s (0 and -2 b2/a2) in exact rationals; sign(mu) exactly",
        precision="exact", failure_example=tally.first_failure,
        notes={"specular_on_self_shadow": highlights_on_self_shadowed_points()})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _claim(case: Segment) -> bool:
    return check_surface_light(case)[0]


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase(
            "light-outside", surface_lights(light="inside"), _claim,
            pinned=Segment((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, "light inside")),
    ]


THEOREM = proof.theorem(
    __name__, id="3.2", title="The self-shadow was already there (the diffuse clamp)",
    hypotheses=(proof.Hypothesis("light-outside", "|L - C| > r"),),
    findings=(
        "'mu < 0 <=> max(0, mu) = 0' fails on the terminator (mu = 0): not self-shadowed, yet the clamp is 0; "
        "the rendered diffuse term is 0 either way.",
        "The clamp gates only the diffuse term: the chapter's specular term is not gated by mu, so self-shadowed "
        "points can carry a highlight (counted on the chapter scene in the evidence notes).",
    ))
