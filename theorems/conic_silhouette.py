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
    :func:`renderers.expressions.camera_hit` for a sphere with every quantity a
    symbol (c_x, c_y, c_z, r, e); the seed's Cell 5(d) factors only the default
    scene's numbers.

Reference
    Chapter 3, §3 Theorem 3.4; Cell 5(d).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import mpmath
import numpy as np
import sympy as sp
import z3
from hypothesis import strategies as st

from renderers import Scene, Sphere
from renderers import expressions as ex
from renderers.rounding import SAFETY, camera_radii
from renderers.strategies import log_uniform
from renderers.symbolic import Plan, compile_plan, parameter_values

from ._core import (
    Evidence,
    Hypothesis,
    NecessityCase,
    ProofRecord,
    ProofStep,
    Theorem,
    check,
    run_property,
    run_steps,
    step,
)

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


def delta_is_quadratic_in_the_pixel() -> ProofStep:
    check(conic()["degree"] == 2, f"Delta has degree {conic()['degree']} in (x, y)")
    return step("Delta_B(x, y) is a polynomial of degree 2 in the pixel: the silhouette is a conic",
                "sympy Poly", "total_degree == 2 with every scene quantity a symbol")


def discriminant_factors() -> ProofStep:
    q = conic()
    cx, cy, cz, r = _scene_symbols()
    e = ex.e
    det = sp.expand(q["qxx"] * q["qyy"] - q["qxy"] ** 2)
    power = cx**2 + cy**2 + (e - cz) ** 2 - r**2
    target = power * ((e - cz) ** 2 - r**2)
    check(sp.expand(det - target) == 0, f"det = {sp.factor(det)}")
    return step("Q_xx Q_yy - Q_xy^2 = (|E - C_B|^2 - R^2)((e - b_z)^2 - R^2)", "sympy factorization",
                f"factor(det) = {sp.factor(det)}")


def quadratic_part_is_negative_definite() -> ProofStep:
    q = conic()
    cx, cy, cz, r = _scene_symbols()
    e = ex.e
    check(sp.expand(q["qxx"] + cy**2 + (e - cz) ** 2 - r**2) == 0, "Q_xx != -(c_y^2 + (e - c_z)^2 - r^2)")
    # decide: the hypotheses imply Q_xx < 0 and det > 0
    X, Y, Z, R, E = z3.Reals("cx cy cz r e")
    qxx = -(Y * Y + (E - Z) * (E - Z) - R * R)
    det = (X * X + Y * Y + (E - Z) * (E - Z) - R * R) * ((E - Z) * (E - Z) - R * R)
    solver = z3.Solver()
    solver.add(R > 0, X * X + Y * Y + (E - Z) * (E - Z) > R * R, (E - Z) * (E - Z) > R * R,
               z3.Not(z3.And(qxx < 0, det > 0)))
    check(solver.check() == z3.unsat, "z3 did not decide definiteness")
    return step("under camera-outside and in-front, Q_xx < 0 and the determinant > 0: negative definite, an ellipse",
                "sympy identity + decision procedure (z3)", "Q_xx = -(c_y^2 + (e - c_z)^2 - r^2); Sylvester")


def prove() -> ProofRecord:
    return run_steps([delta_is_quadratic_in_the_pixel, discriminant_factors, quadratic_part_is_negative_definite])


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

DIGITS = 50
N_POINTS = 8


@cache
def _coefficient_functions():
    cx, cy, cz, r = _scene_symbols()
    q = conic()
    names = ("qxx", "qyy", "qxy", "lx", "ly", "k")
    return {n: sp.lambdify((cx, cy, cz, r, ex.e), q[n], modules="mpmath") for n in names}


def _exact_form(b: Blocker) -> tuple[Fraction, Fraction]:
    """Q_xx and the determinant of the quadratic part, exactly."""
    cx, cy, cz, r, e = (Fraction(v) for v in (*b.c, b.r, b.e))
    qxx = cx * cx - (cx * cx + cy * cy + (e - cz) ** 2 - r * r)
    qyy = cy * cy - (cx * cx + cy * cy + (e - cz) ** 2 - r * r)
    qxy = cx * cy
    return qxx, qxx * qyy - qxy * qxy


def is_ellipse(b: Blocker) -> bool:
    qxx, det = _exact_form(b)
    return qxx < 0 and det > 0


def points_on_the_conic(b: Blocker, angles: list[float]) -> list[tuple[mpmath.mpf, mpmath.mpf]]:
    """Points with Delta_B = 0, from the renderer's coefficients, at DIGITS digits."""
    f = _coefficient_functions()
    args = [mpmath.mpf(v) for v in (*b.c, b.r, b.e)]
    q = {n: fn(*args) for n, fn in f.items()}
    # centre of the conic: grad Delta = 0
    det = q["qxx"] * q["qyy"] - q["qxy"] ** 2
    xc = (-q["lx"] * q["qyy"] + q["ly"] * q["qxy"]) / det
    yc = (-q["ly"] * q["qxx"] + q["lx"] * q["qxy"]) / det
    out = []
    for th in angles:
        ct, st_ = mpmath.cos(th), mpmath.sin(th)
        # Delta(xc + p ct, yc + p st) = A p^2 + C (no linear term at the centre)
        a = q["qxx"] * ct**2 + 2 * q["qxy"] * ct * st_ + q["qyy"] * st_**2
        c = (q["qxx"] * xc**2 + 2 * q["qxy"] * xc * yc + q["qyy"] * yc**2
             + 2 * q["lx"] * xc + 2 * q["ly"] * yc + q["k"])
        p = mpmath.sqrt(-c / a)
        out.append((xc + p * ct, yc + p * st_))
    return out


def tangency_residual(b: Blocker, x: mpmath.mpf, y: mpmath.mpf) -> mpmath.mpf:
    """Independent ray-sphere test: (distance from C to the ray line - r) / r."""
    e = mpmath.mpf(b.e)
    d = [x, y, -e]
    f = [mpmath.mpf(b.c[0]), mpmath.mpf(b.c[1]), mpmath.mpf(b.c[2]) - e]  # C - E
    cr = [f[1] * d[2] - f[2] * d[1], f[2] * d[0] - f[0] * d[2], f[0] * d[1] - f[1] * d[0]]
    dist = mpmath.sqrt(sum(v * v for v in cr)) / mpmath.sqrt(sum(v * v for v in d))
    return abs(dist - b.r) / b.r


def check_blocker(b: Blocker) -> tuple[bool, bool]:
    """Ellipse, tangent rays on the conic at 50 digits, and the renderer's Delta on them."""
    ok = is_ellipse(b)
    with mpmath.workdps(DIGITS):
        pts = points_on_the_conic(b, [2 * mpmath.pi * k / N_POINTS + 0.1 for k in range(N_POINTS)])
        worst = max(tangency_residual(b, x, y) for x, y in pts)
        ok = ok and worst < mpmath.mpf(10) ** (-(DIGITS - 10))
    # the symbolic renderer's compiled Delta at the float points: zero within its rounding radius
    scene = Scene(e=b.e, spheres=(Sphere("B", b.c, b.r, (0.5,) * 3),), lights=())
    compiled = compile_plan(Plan.full(scene), "raw")
    xs = np.array([float(p[0]) for p in pts])
    ys = np.array([float(p[1]) for p in pts])
    with np.errstate(invalid="ignore"):  # t is NaN where the float point falls just outside: unused here
        delta, _t, _q = compiled.hit[0](xs, ys, *parameter_values(scene))
    rad = camera_radii(scene, 0, xs, ys)
    # the float point itself is off the conic by rounding: |Delta(x~)| <= |grad| |x~ - x| + rho
    with mpmath.workdps(DIGITS):
        grad = []
        f = _coefficient_functions()
        q = {n: fn(*[mpmath.mpf(v) for v in (*b.c, b.r, b.e)]) for n, fn in f.items()}
        for x, y in pts:
            gx = 2 * (q["qxx"] * x + q["qxy"] * y + q["lx"])
            gy = 2 * (q["qxy"] * x + q["qyy"] * y + q["ly"])
            grad.append(float((abs(gx) * abs(x) + abs(gy) * abs(y)) * mpmath.mpf(2) ** -53))
    ok = ok and bool(np.all(np.abs(delta) <= SAFETY * (rad.rho_delta + np.array(grad))))
    qxx, det = _exact_form(b)
    qyy = det / qxx + (Fraction(b.c[0]) * Fraction(b.c[1])) ** 2 / qxx if qxx else Fraction(0)
    # eigenvalue ratio det / (trace)^2 below 1e-4: axes ratio beyond 100, a thin, ill-conditioned conic
    elongated = float(det) / float(qxx + qyy) ** 2 < 1e-4
    return ok, elongated


def verify(max_examples: int = 1000) -> Evidence:
    tally = run_property(blockers(), check_blocker, max_examples)
    return Evidence(tally.examples, tally.hard, tally.failures,
                    f"{N_POINTS} points per conic at {DIGITS} digits, tangency by an independent ray-sphere "
                    f"distance test (< 1e-{DIGITS - 10} relative); definiteness exactly in rationals",
                    f"{DIGITS} digits", tally.first_failure)


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


def necessity_cases() -> list[NecessityCase]:
    return [
        NecessityCase("camera-outside", blockers(camera_inside=True), is_ellipse,
                      pinned=Blocker(4.0, (0.0, 0.0, 4.0), 1.0)),          # camera at the centre
        NecessityCase("in-front", blockers(straddle=True), is_ellipse,
                      pinned=Blocker(4.0, (2.0, 0.0, 4.0), 1.0)),          # centre on the camera plane: a hyperbola
    ]


THEOREM = Theorem(
    id="3.4",
    title="The off-axis silhouette is a conic",
    statement="Delta_B is quadratic in the pixel; its quadratic part has determinant "
              "(|E - C_B|^2 - R^2)((e - b_z)^2 - R^2), negative definite under the hypotheses: an ellipse.",
    hypotheses=(Hypothesis("camera-outside", "|E - C_B| > R_2"),
                Hypothesis("in-front", "|e - b_z| > R_2")),
    reference="Chapter 3 §3, Theorem 3.4; Cell 5(d)",
    prove=prove,
    verify=verify,
    necessity_cases=necessity_cases,
)
