"""Theorem 3.4, the off-axis silhouette is a conic, with a discriminant that factors.

Statement
    Delta_B(x, y) = b_B^2 - A_q c_B is a quadratic polynomial in the pixel
    (x, y), so the blocker's silhouette Delta_B = 0 is a conic.  Writing its
    quadratic part Q_xx x^2 + 2 Q_xy x y + Q_yy y^2,

        Q_xx Q_yy - Q_xy^2 = (|E - C_B|^2 - R_2^2) ((e - b_z)^2 - R_2^2),

    and under the hypotheses both factors are positive and Q_xx < 0: the form
    is negative definite, Delta_B >= 0 is a bounded region, the silhouette an
    ellipse.

Hypotheses
    camera-outside: |E - C_B| > R_2;
    in-front: |e - b_z| > R_2 (the blocker does not straddle the camera plane z = e).

Notation
    Delta_B is the renderer's own expression,
    :func:`renderers.formulas.expressions.camera_hit` for a sphere with every quantity a
    symbol (c_x, c_y, c_z, r, e); the seed's Cell 5(d) factors only the default
    scene's numbers.

Reference
    Chapter 3, §3 Theorem 3.4; Cell 5(d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import mpmath
import numpy as np
import sympy as sp
import z3
from hypothesis import strategies as st

from renderers import Scene, Sphere
from renderers.effects.rounding import SAFETY, camera_radii
from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.formulas import generated as gen
from renderers.predicates.exact import Surd, to_mpf

from . import proof
from .inputs.vectors import log_uniform

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------


@cache
def conic() -> dict[str, sp.Expr]:
    """The coefficients of the renderer's Delta for a sphere, as a polynomial in (x, y)."""
    sphere = ex.sphere(1)
    delta = sp.expand(ex.camera_hit(sphere).delta)
    poly = sp.Poly(delta, ex.x, ex.y)
    return {
        "delta": delta,
        "degree": poly.total_degree(),
        "qxx": poly.coeff_monomial(ex.x**2),
        "qyy": poly.coeff_monomial(ex.y**2),
        "qxy": poly.coeff_monomial(ex.x * ex.y) / 2,
        "lx": poly.coeff_monomial(ex.x) / 2,
        "ly": poly.coeff_monomial(ex.y) / 2,
        "k": poly.coeff_monomial(1),
    }


def _scene_symbols():
    s = ex.sphere(1)
    cx, cy, cz = s.center
    return cx, cy, cz, s.radius


def delta_is_quadratic_in_the_pixel(degree: int = 2) -> proof.ProofStep:
    proof.check(conic()["degree"] == degree, "Delta's degree in (x, y) is not the claimed one",
                f"{conic()['degree']}, not {degree}")
    return proof.step("Delta_B(x, y) is a polynomial of degree 2 in the pixel: the silhouette is a conic",
                      "sympy Poly", "total_degree == 2 with every scene quantity a symbol")


def discriminant_factors(plane_factor=lambda e, cz, r: (e - cz) ** 2 - r**2) -> proof.ProofStep:
    q = conic()
    cx, cy, cz, r = _scene_symbols()
    e = ex.e
    det = sp.expand(q["qxx"] * q["qyy"] - q["qxy"] ** 2)
    power = cx**2 + cy**2 + (e - cz) ** 2 - r**2
    target = power * plane_factor(e, cz, r)
    proof.check(sp.expand(det - target) == 0, "the determinant does not factor as claimed", f"det = {sp.factor(det)}")
    return proof.step("Q_xx Q_yy - Q_xy^2 = (|E - C_B|^2 - R^2)((e - b_z)^2 - R^2)", "sympy factorization",
                      f"factor(det) = {sp.factor(det)}")


def _qxx(cy, e, cz, r):
    return -(cy * cy + (e - cz) * (e - cz) - r * r)


def quadratic_part_is_negative_definite(in_front: bool = True, qxx_form=_qxx) -> proof.ProofStep:
    # Q_xx as a formula of the scene (``qxx_form``, in sympy and in z3 alike): the renderer's, then decided
    q = conic()
    cx, cy, cz, r = _scene_symbols()
    e = ex.e
    proof.check(sp.expand(q["qxx"] - qxx_form(cy, e, cz, r)) == 0, "the renderer's Q_xx is not the claimed form",
                qxx_form(cy, e, cz, r))
    # decide: the hypotheses imply Q_xx < 0 and det > 0
    X, Y, Z, R, E = z3.Reals("cx cy cz r e")
    qxx = qxx_form(Y, E, Z, R)
    det = (X * X + Y * Y + (E - Z) * (E - Z) - R * R) * ((E - Z) * (E - Z) - R * R)
    solver = z3.Solver()
    solver.add(R > 0, X * X + Y * Y + (E - Z) * (E - Z) > R * R,
               (E - Z) * (E - Z) > R * R if in_front else z3.BoolVal(True), z3.Not(z3.And(qxx < 0, det > 0)))
    proof.check(solver.check() == z3.unsat, "z3 did not decide definiteness")
    return proof.step(
        "under camera-outside and in-front, Q_xx < 0 and the determinant > 0: negative definite, an ellipse",
        "sympy identity + decision procedure (z3)", "Q_xx = -(c_y^2 + (e - c_z)^2 - r^2); Sylvester", asked=solver)


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(delta_is_quadratic_in_the_pixel, {"degree": 1},
                      "Delta_B is linear in the pixel: silhouettes are lines"),
        proof.Control(discriminant_factors, {"plane_factor": lambda e, cz, r: (e - cz) ** 2 + r**2},
                      "the determinant's second factor is (e - b_z)^2 + R^2, a sign slipped"),
        proof.Control(quadratic_part_is_negative_definite, {"in_front": False},
                      "the quadratic part is negative definite without 'in front' (a sphere the camera plane cuts)"),
        proof.Control(
            quadratic_part_is_negative_definite, {"qxx_form": lambda cy, e, cz, r: -(cy * cy + (e - cz) * (e - cz)
                                                                                     + r * r)},
            "Q_xx = -(c_y^2 + (e - c_z)^2 + r^2), the radius's sign slipped"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([delta_is_quadratic_in_the_pixel, discriminant_factors, quadratic_part_is_negative_definite])


# ---------------------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Blocker:
    e: float
    c: tuple[float, float, float]
    r: float


_COMP = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def blockers(draw, *, straddle: bool = False, camera_inside: bool = False) -> Blocker:
    """A sphere seen by the camera at (0, 0, e), built to satisfy exactly the hypotheses asked for.

    Default: in front (e - c_z = r (1 + g), g log-uniform 1e-9 .. 1e3, so the
    conic can be a very elongated ellipse) and hence outside.  ``straddle``:
    |e - c_z| < r with a lateral offset > r (camera outside, in-front dropped).
    ``camera_inside``: the centre within r of E (camera-outside dropped).
    """
    e = draw(log_uniform(1e-2, 1e2))
    r = e * draw(log_uniform(1e-3, 1e1))
    if camera_inside:
        v = (draw(_COMP), draw(_COMP), draw(_COMP))
        n = max(float(np.sqrt(sum(a * a for a in v))), 1e-9)
        rho = r * draw(st.floats(0.0, 0.99))
        return Blocker(e, (rho * v[0] / n, rho * v[1] / n, e + rho * v[2] / n), r)
    if straddle:
        dz = r * draw(st.floats(-0.99, 0.99))
        lateral = r * (1.0 + draw(log_uniform(1e-3, 1e2)))
        phi = draw(st.floats(0.0, 6.283))
        return Blocker(e, (lateral * float(np.cos(phi)), lateral * float(np.sin(phi)), e - dz), r)
    depth = r * (1.0 + draw(log_uniform(1e-9, 1e3)))
    ox, oy = draw(_COMP) * 3 * depth, draw(_COMP) * 3 * depth
    return Blocker(e, (ox, oy, e - depth), r)


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------

N_POINTS = 8


@cache
def _coefficient_functions():
    """The coefficients of the renderer's Delta (:func:`conic`), for exact (Fraction) arguments."""
    cx, cy, cz, r = _scene_symbols()
    q = conic()
    names = ("qxx", "qyy", "qxy", "lx", "ly", "k")
    return {n: sp.lambdify((cx, cy, cz, r, ex.e), q[n], modules=[{}, "math"]) for n in names}


def exact_coefficients(b: Blocker) -> dict[str, Fraction]:
    args = [Fraction(v) for v in (*b.c, b.r, b.e)]
    return {n: Fraction(fn(*args)) for n, fn in _coefficient_functions().items()}


def is_ellipse(b: Blocker) -> bool:
    q = exact_coefficients(b)
    return q["qxx"] < 0 and q["qxx"] * q["qyy"] - q["qxy"] ** 2 > 0


def points_on_the_conic(b: Blocker, n: int = N_POINTS) -> list[tuple[Fraction, Surd]]:
    """Points (x, y) with Delta_B(x, y) = 0 exactly: x rational inside the ellipse, y in Q(sqrt(d)).

    For a fixed x, Delta_B is a quadratic in y with rational coefficients, so
    both roots y = (-(Q_xy x + L_y) +- sqrt(D)) / Q_yy are surds.
    """
    q = exact_coefficients(b)
    det = q["qxx"] * q["qyy"] - q["qxy"] ** 2
    xc = -(q["qyy"] * q["lx"] - q["qxy"] * q["ly"]) / det
    yc = -(q["qxx"] * q["ly"] - q["qxy"] * q["lx"]) / det
    value_c = q["lx"] * xc + q["ly"] * yc + q["k"]  # Delta at the centre
    hx = math.sqrt(float(-value_c * q["qyy"] / det))  # the ellipse's half-width in x
    out = []
    for k in range(n):
        x = xc + Fraction(0.999 * hx * math.cos(2 * math.pi * (k + 0.5) / n))
        lin = q["qxy"] * x + q["ly"]
        d = lin * lin - q["qyy"] * (q["qxx"] * x * x + 2 * q["lx"] * x + q["k"])
        sign = 1 if k % 2 else -1
        out.append((x, Surd(-lin / q["qyy"], Fraction(sign) / q["qyy"], d)))
    return out


def is_zero(v) -> bool:
    return (v.a == 0 and v.b == 0) if isinstance(v, Surd) else v == 0


def tangent_exactly(b: Blocker, x: Fraction, y: Surd) -> bool:
    """Independent of Delta: the ray through (x, y) is tangent to the sphere, |f x D|^2 = r^2 |D|^2, exactly."""
    e = Fraction(b.e)
    d = (x, y, -e)
    f = algebra.sub(tuple(map(Fraction, b.c)), algebra.eye(e))  # C - E
    xr = algebra.cross(f, d)
    return is_zero(Fraction(b.r) ** 2 * algebra.dot(d, d) - algebra.dot(xr, xr))


def check_blocker(b: Blocker) -> tuple[bool, bool]:
    """Ellipse; exact points of the renderer's conic are exactly tangent rays; the renderer's Delta on them."""
    ok = is_ellipse(b)
    pts = points_on_the_conic(b)
    ok = ok and all(is_zero(algebra.discriminant(algebra.camera_quadratic(
        Fraction(b.e), x, y, tuple(map(Fraction, b.c)), Fraction(b.r)))) for x, y in pts)
    ok = ok and all(tangent_exactly(b, x, y) for x, y in pts)
    # the symbolic renderer's Delta at the float points: zero within its rounding radius plus the
    # first-order change from rounding the point itself, |grad Delta| |x~ - x| <= (|dDelta/dx| |x| + |dDelta/dy| |y|) u
    scene = Scene(e=b.e, spheres=(Sphere("B", b.c, b.r, (0.5,) * 3),), lights=())
    xs = np.array([float(x) for x, _ in pts])
    with mpmath.workdps(50):  # each point rounded once to float (a + b sqrt(d) in floats may cancel)
        ys = np.array([float(to_mpf(y.a) + to_mpf(y.b) * mpmath.sqrt(to_mpf(y.d))) for _, y in pts])
    with np.errstate(invalid="ignore"):  # t is NaN where the float point falls just outside: unused here
        delta, _t, _q = gen.camera_hit(xs, ys, b.e, *b.c, b.r)
    rad = camera_radii(scene, 0, xs, ys)
    q = {k: float(v) for k, v in exact_coefficients(b).items()}
    gx = 2 * (q["qxx"] * xs + q["qxy"] * ys + q["lx"])
    gy = 2 * (q["qxy"] * xs + q["qyy"] * ys + q["ly"])
    moved = (np.abs(gx * xs) + np.abs(gy * ys)) * 2.0**-53
    ok = ok and bool(np.all(np.abs(delta) <= SAFETY * (rad.rho_delta + moved)))
    # eigenvalue ratio det / (trace)^2 below 1e-4: axes ratio beyond 100, a thin, ill-conditioned conic
    elongated = (q["qxx"] * q["qyy"] - q["qxy"] ** 2) / (q["qxx"] + q["qyy"]) ** 2 < 1e-4
    return ok, bool(elongated)


def verify(max_examples: int = 1000) -> proof.Evidence:
    tally = proof.run_property(blockers(), check_blocker, max_examples)
    return proof.Evidence(examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
                          oracle=f"{N_POINTS} points per conic, exact in Q(sqrt(d)): on the renderer's Delta = 0 and "
                           "tangent by an independent ray-sphere test (Lagrange's |f x D|^2 = r^2 |D|^2); "
                           "definiteness exactly in rationals",
                          precision="exact", failure_example=tally.first_failure)


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def necessity_cases() -> list[proof.NecessityCase]:
    return [
        proof.NecessityCase("camera-outside", blockers(camera_inside=True), is_ellipse,
                            pinned=Blocker(4.0, (0.0, 0.0, 4.0), 1.0)),          # camera at the centre
        proof.NecessityCase(
            "in-front", blockers(straddle=True), is_ellipse,
            pinned=Blocker(4.0, (2.0, 0.0, 4.0), 1.0)),          # centre on the camera plane: a hyperbola
    ]


THEOREM = proof.theorem(
    __name__, id="3.4", title="The off-axis silhouette is a conic",
    hypotheses=(proof.Hypothesis("camera-outside", "|E - C_B| > R_2"),
                proof.Hypothesis("in-front", "|e - b_z| > R_2")))
