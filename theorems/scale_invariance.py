"""Scale invariance: the image does not change when every length of the scene is multiplied by one lambda > 0.

Statement
    Multiply every length of a scene (the camera distance e, every centre and
    radius, every light position, and so the pixel grid) by one lambda > 0.
    Then every quantity the renderers evaluate is homogeneous in lambda:
    Delta and Delta_s of degree 4, b, c, a2, b2, c2 and sqrt(Delta) of degree 2,
    the hit point of degree 1, and the near root t, mu, the specular cosine and
    every sign condition of degree 0.  So every chamber and every colour is
    unchanged: the image is invariant.  For lambda a power of two the float
    evaluation is invariant too, bit for bit (every correctly rounded operation
    commutes with an exact scaling, while nothing under- or overflows), which is
    what lets the renderers normalize a scene's scale before any arithmetic.

Hypotheses
    uniform: one factor lambda for every length (colours and shading unchanged);
    positive: lambda > 0.

Notation
    The generated functions of renderers/formulas/generated.py, as sympy expressions
    (:func:`renderers.formulas.expressions.frame_functions`); lambda scales x, y, e, the sphere's
    and blocker's centres and radii, the light and the point.
    :meth:`renderers.scene.model.Scene.normalized` applies the power of two.

Reference
    Chapter 3, §2 (the scene) and §3 (the quantities); a claim of this suite, behind the renderers'
    normalization of scale.
"""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import strategies as st

from renderers import InvalidArgument, Scene, render
from renderers.formulas import expressions as ex

from . import proof
from .inputs.scenes import scenes

lam = sp.Symbol("lambda", positive=True)

#: the lengths among the generated functions' arguments (everything but the staged t and q, which are outputs)
LENGTHS = {ex.x, ex.y, ex.e, *ex.SPHERE.params, *ex.LIGHT.params, *ex.BLOCKER.params, *ex.POINT}
#: the degree each generated output has in lambda
DEGREES = {"camera_hit": (4, 0, 2), "camera_hit_regularized": (4, 0, 2), "hit_point": (1, 1, 1), "light_mu": (0,),
           "light_terms_blinn": (0, 0), "light_terms_phong": (0, 0)}
#: staged inputs scale as the outputs they stand for: t is of degree 0, q = sqrt(Delta) of degree 2
STAGED = {ex.t_staged: ex.t_staged, ex.q_staged: lam**2 * ex.q_staged}

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


def _scaled(expr, lengths=LENGTHS):
    return expr.xreplace({**{s: lam * s for s in lengths}, **STAGED})


def every_generated_quantity_is_homogeneous(degrees_of=DEGREES) -> proof.ProofStep:
    gens = {g.name: g for g in ex.frame_functions()}
    checked = 0
    for name, degrees in degrees_of.items():
        for out, d in zip(gens[name].outputs, degrees, strict=True):
            # max(v, 0) is v wherever the regularized root is read (Delta >= 0: a hit); where Delta < 0 its t
            # belongs to no pixel.  And max(lambda^4 v, 0) = lambda^4 max(v, 0) for lambda > 0 in any case.
            out = out.replace(sp.Max, lambda *args: args[0] if args[1] == 0 else args[1])
            proof.check(sp.simplify(_scaled(out) - lam**d * out) == 0, "an output is not homogeneous of its degree",
                        f"{name}, degree {d}")
            checked += 1
    return proof.step(
        f"each of the {checked} numeric outputs the renderers evaluate is homogeneous of its degree in lambda",
        "sympy identity", "simplify(f(lambda v) - lambda^d f(v)) == 0; the proof's first half")


def every_sign_condition_is_invariant(lengths=LENGTHS, hit_degree: int = 4) -> proof.ProofStep:
    gens = {g.name: g for g in ex.frame_functions()}
    checked = 0
    for name in ("shadowed_naive", "shadowed_stable"):
        (pred,) = gens[name].outputs
        for rel in pred.atoms(sp.Rel):
            diff = rel.lhs - rel.rhs
            d = sp.degree(sp.Poly(sp.expand(_scaled(diff, lengths)), lam))
            proof.check(sp.expand(_scaled(diff, lengths) - lam**d * diff) == 0, "a sign condition is not homogeneous",
                        f"{name}: {rel}")
            checked += 1
    delta = gens["camera_hit"].outputs[0]
    proof.check(sp.expand(_scaled(delta, lengths) - lam**hit_degree * delta) == 0,
                "the hit test Delta >= 0 is not homogeneous of the claimed degree", hit_degree)
    return proof.step(f"each of the {checked + 1} sign conditions (the hit test, Theorem 3.1's signs) compares a "
                      "homogeneous polynomial with 0: with lambda > 0 its sign is unchanged", "sympy identity",
                      "lambda^d > 0 multiplies each side; the proof's second half")


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(every_generated_quantity_is_homogeneous, {"degrees_of": {**DEGREES, "hit_point": (0, 0, 0)}},
                      "the hit point is of degree 0, a direction rather than a point"),
        proof.Control(every_sign_condition_is_invariant, {"lengths": LENGTHS - {ex.BLOCKER.radius}},
                      "the signs are invariant under a scaling that leaves the blocker's radius fixed"),
        proof.Control(every_sign_condition_is_invariant, {"hit_degree": 2},
                      "the hit test's Delta is homogeneous of degree 2, as a squared length is"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([every_generated_quantity_is_homogeneous, every_sign_condition_is_invariant])


# ---------------------------------------------------------------------------------------
# Check: power-of-two scalings render bit for bit, or are refused
# ---------------------------------------------------------------------------------------


#: past 2^+-240 a quantity of degree 4 in the lengths (the camera's Delta: b^2 - a c, each term of degree 2) moves
#: by more than 2^+-960, to the edge of float64's exponent range (2^+-1022): those scalings are the hard cases
HARD_EXPONENT = 240


def check_scaling(case: tuple[Scene, int]) -> tuple[bool, bool]:
    scene, k = case
    scaled = scene.scaled(2.0**k)
    try:
        scaled.check()
    except InvalidArgument as exc:
        # refused only for float64's limits, never as a broken assumption
        return all(v.assumption == "limits" for v in getattr(exc, "violations", ())), True
    for method in ("symbolic", "numeric"):
        a, b = render(scene, 7, 6, method=method), render(scaled, 7, 6, method=method)
        if not (np.array_equal(a.chambers, b.chambers) and np.array_equal(a.image, b.image, equal_nan=True)):
            return False, abs(k) > HARD_EXPONENT
    return True, abs(k) > HARD_EXPONENT


def scalings():
    return st.tuples(scenes(max_spheres=3, max_lights=2), st.integers(-500, 500))


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(
        scalings(), check_scaling, max_examples, explicit=((Scene.default(), 300), (Scene.default(), -300),
                                           (Scene.default(), 600), (Scene.default(), -540)))
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle="the unscaled scene's own frames, symbolic and numeric, compared bit for bit",
                          precision="exact (bit for bit)", failure_example=tally.first_failure)


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def _mu_invariant(case: tuple[dict, dict]) -> bool:
    """mu at a point, with the given scalings of the sphere's and the light's lengths, equals mu unscaled."""
    values, factors = case
    mu = next(g for g in ex.frame_functions() if g.name == "light_mu").outputs[0]
    base = mu.subs(values)
    scaled = mu.subs({s: v * factors.get(s, factors["all"]) for s, v in values.items()})
    return bool(abs(sp.N(scaled - base, 30)) < 1e-20)


def _point() -> dict:
    return {ex.x: sp.Rational(1, 10), ex.y: sp.Rational(-1, 5), ex.e: 4, ex.t_staged: sp.Rational(3, 4),
            ex.SPHERE.params[0]: 0, ex.SPHERE.params[1]: 0, ex.SPHERE.params[2]: 0, ex.SPHERE.params[3]: 1,
            ex.LIGHT.params[0]: 5, ex.LIGHT.params[1]: 5, ex.LIGHT.params[2]: 10}


@st.composite
def _non_uniform(draw):
    other = draw(st.sampled_from([sp.Rational(1, 2), 2, 3]))
    return _point(), {"all": 1, ex.SPHERE.params[3]: other}  # only the radius scales


@st.composite
def _negative(draw):
    return _point(), {"all": -draw(st.sampled_from([sp.Integer(1), sp.Integer(2), sp.Rational(1, 2)]))}


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase("uniform", _non_uniform(), _mu_invariant,
                            pinned=(_point(), {"all": 1, ex.SPHERE.params[3]: 2})),
        proof.NecessityCase(
            "positive", _negative(), _mu_invariant, pinned=(_point(), {"all": -1}),
            describe=lambda c: f"lambda = {c[1]['all']}: w = (L - P)/|L - P| flips, so mu changes sign"),
    ]


THEOREM = proof.theorem(
    __name__, id="3.S1",
    title="The image is invariant under a uniform scaling (the renderers' normalization)",
    hypotheses=(proof.Hypothesis("uniform", "one factor lambda for every length"),
                proof.Hypothesis("positive", "lambda > 0")))

