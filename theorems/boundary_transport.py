"""Cell 6: inside a chamber the derivative is the chamber expression's; a moving boundary adds [I] v_n along it.

Statement
    Let theta be a scalar of the scene and fix the pixel grid in normalized
    coordinates.  At a point inside a chamber, dI/dtheta is the derivative of
    that chamber's expression.  For the box-filtered image (the average of I
    over a pixel p), whose chamber boundaries are zero sets of curve functions G
    (silhouettes, shadow boundaries),

        d/dtheta avg_p I = avg_p dI/dtheta + (1/|p|) sum_curves  integral_{G = 0, in p} (I_+ - I_-) G_theta / |grad G| ds,

    with I_+ and I_- the image on the sides G > 0 and G < 0: Reynolds transport
    in the image plane, the Dirac part of the gradient living on the curves.
    To first order in a step h, a pixel centre changes chamber exactly where
    some decision quantity G has G and G + h G_theta of opposite signs.

Hypotheses
    regular: grad G != 0 on the part of each curve inside the pixel (a curve that is a point or has a
    cusp there has no normal, and its G_theta / |grad G| is undefined).  The scenes are those the
    standing assumptions admit: disjoint spheres, so the order curve t_A = t_B never enters (Theorem 3.3).

Notation
    :func:`renderers.derivatives.image.derivative` returns ``smooth``, ``boundary``,
    ``total`` and ``swept``; its derivatives are sympy's of
    :func:`renderers.formulas.expressions.gradients`, printed into
    ``renderers/formulas/generated.py`` beside the expressions the renderer runs.

Reference
    Chapter 3, §5 Cell 6; §1 ("shadows add jump discontinuities ... Dirac sheets living on curves"); §6, the
    ledger's row "Derivatives".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp
from hypothesis import strategies as st

from renderers import Light, Scene, Sphere, render
from renderers.derivatives import image as dv
from renderers.effects.rounding import shading_radius
from renderers.formulas.chambers import lit_of, surface_of
from renderers.scene.camera import pixel_centres, pixel_grid
from renderers.scene.model import Shading

from . import oracles, proof
from .inputs.scenes import scenes

# ---------------------------------------------------------------------------------------
# Proof
# ---------------------------------------------------------------------------------------

x, y, theta, c, d = sp.symbols("x y theta c d", real=True)


def leibniz_moves_a_graph_boundary(jump=lambda f_plus, f_minus: f_plus - f_minus) -> proof.ProofStep:
    # sympy, with f_+, f_- and the boundary y = phi(x, theta) arbitrary functions: the column of the pixel at x
    f_p, f_m, phi = sp.Function("f_p"), sp.Function("f_m"), sp.Function("phi")
    column = sp.Integral(f_p(x, y, theta), (y, c, phi(x, theta))) + sp.Integral(f_m(x, y, theta), (y, phi(x, theta), d))
    claimed = (sp.Integral(sp.diff(f_p(x, y, theta), theta), (y, c, phi(x, theta)))
               + sp.Integral(sp.diff(f_m(x, y, theta), theta), (y, phi(x, theta), d))
               + jump(f_p(x, phi(x, theta), theta), f_m(x, phi(x, theta), theta)) * sp.diff(phi(x, theta), theta))
    gap = sp.simplify(sp.diff(column, theta) - claimed)
    proof.check(gap == 0, "Leibniz's rule for the column does not give the jump term", gap)
    return proof.step(
        "for a boundary y = phi(x, theta) inside a pixel's column: d/dtheta of the column's integral is the "
        "integral of the derivative plus (f_+ - f_-) phi_theta at the boundary",
        "sympy, arbitrary functions f_+, f_-, phi (Leibniz's rule)", "integrate over x for the pixel")


def the_graph_term_is_the_curve_term(plus_below: bool = True) -> proof.ProofStep:
    # where G_y != 0 the curve G = 0 is a graph y = phi(x, theta) (implicit function theorem), with
    # phi_theta = -G_theta / G_y and phi_x = -G_x / G_y; take G > 0 below it (G_y < 0, the f_+ side)
    gx, gt = sp.symbols("G_x G_theta", real=True)
    k = sp.Symbol("k", positive=True)  # G_y = -k < 0
    gy = -k if plus_below else k
    phi_theta, phi_x = -gt / gy, -gx / gy
    ds_dx = sp.sqrt(1 + phi_x**2)
    gap = sp.simplify(phi_theta - gt / sp.sqrt(gx**2 + gy**2) * ds_dx)
    proof.check(gap == 0, "phi_theta dx is not G_theta / |grad G| ds", gap)
    return proof.step(
        "phi_theta dx = G_theta / |grad G| ds on the curve, with G > 0 on the f_+ side",
        "sympy, implicit differentiation (G_y < 0)", "the other orientation (G_y > 0) swaps f_+ and f_- and the "
        "sign of phi_theta together; where G_y = 0 but G_x != 0 exchange x and y (hypothesis 'regular')")


def first_order_sweep_is_a_sign_change(rate: float = 1) -> proof.ProofStep:
    # the chamber is a function of the decision quantities' signs; to first order G(theta + h) = G + h G_theta
    h = sp.Symbol("h", real=True)
    g = sp.Function("G")
    series = sp.series(g(theta + h), h, 0, 2).removeO()
    claim = sp.simplify(series - g(theta) - rate * h * sp.diff(g(theta), theta))
    proof.check(claim == 0, "the first-order expansion is not G + h G_theta", claim)
    return proof.step("to first order in h, G(theta + h) = G + h G_theta: a centre changes chamber where some decision "
                      "quantity's sign does", "sympy series", "exactly so where |G + h G_theta| exceeds the remainder "
                      "(renderers.derivatives.image.ambiguous)")


def negative_controls() -> list[proof.Control]:
    return [
        proof.Control(leibniz_moves_a_graph_boundary, {"jump": lambda f_plus, f_minus: f_minus - f_plus},
                      "the column's boundary term is (f_- - f_+) phi_theta, the jump taken the wrong way"),
        proof.Control(the_graph_term_is_the_curve_term, {"plus_below": False},
                      "phi_theta dx = G_theta / |grad G| ds with G > 0 above the curve, the orientation not swapped"),
        proof.Control(first_order_sweep_is_a_sign_change, {"rate": sp.Rational(1, 2)},
                      "to first order G(theta + h) = G + h G_theta / 2"),
    ]


def prove() -> proof.ProofRecord:
    return proof.run_steps([leibniz_moves_a_graph_boundary, the_graph_term_is_the_curve_term,
                            first_order_sweep_is_a_sign_change])


# ---------------------------------------------------------------------------------------
# Check
# ---------------------------------------------------------------------------------------

#: the frame the checks differentiate; the relative steps of the smooth part's differences (a), of the sweep (b)
#: and of the pixel averages' differences (c) (the integrator's 1e-10 over the step stays below 1e-6)
SIZE, STEP, SWEEP_STEP, AVERAGE_STEP = 24, 1e-5, 1e-3, 1e-4


def evaluation_radius(deriv: dv.Derivative) -> np.ndarray:
    """(H, W, 3): a rigorous bound on the float64 evaluation's error in ``deriv.smooth``, the distance from the
    exact value of the same chamber expressions at the same pixel centres: the generated gradient text and
    the terms summed over the lights, run in running-error arithmetic (:func:`renderers.derivatives.image.smooth_radius`,
    :class:`renderers.effects.rounding.Running`).  Derived, not measured: tests/property/derivatives/test_derivative.py checks it
    against the same expressions in 40-digit mpmath."""
    scene = deriv.scene
    norm = scene.normalized()
    w, h = deriv.frame.width, deriv.frame.height
    xs, ys = pixel_centres(norm, w, h)
    gx, gy = (v.ravel() for v in np.meshgrid(xs, ys))
    colour, code = dv.shade(norm, gx, gy)
    radius = dv.smooth_radius(norm, dv.parse(scene, deriv.parameter), gx, gy, code, colour)
    return radius.reshape(h, w, 3) / (scene.e / norm.e)  # a power of two: exact


@dataclass(frozen=True)
class Case:
    scene: Scene
    parameter: str


#: the most halvings :func:`fd_step` makes to keep the moved scenes admissible
ADMISSIBLE_HALVINGS = 60


def fd_step(scene: Scene, parameter: str, relative: float = STEP) -> float:
    """A finite-difference step for the parameter: ``relative`` of its value, or of the first sphere's radius
    (which fixes the field of view) where that is larger, halved until the scene moved by two steps either way
    (the furthest any check moves it) is one the standing assumptions admit.

    Every parameter is a length, so the step scales with the scene (a floor of 1 moved a sphere of radius 5e-5
    right out of its frame, and made every pixel of check (b) ambiguous: the deep profile found it).  The
    statement is about admissible scenes: a step that leaves them breaks its hypotheses, not the claim (the
    deep profile drew a sphere B of radius 629 a gap of 0.32 from a small A: 1e-3 of its radius made B swallow
    A, whose pixels then changed chamber by no first-order law)."""
    v = dv.value_of(scene, parameter)
    h = relative * max(abs(v), scene.spheres[0].radius)
    for _ in range(ADMISSIBLE_HALVINGS):
        if not any(dv.moved(scene, parameter, v + k * h).violations() for k in (-2, 2)):
            return h
        h /= 2
    raise ValueError(f"no step of {parameter} within 2^-{ADMISSIBLE_HALVINGS} of {relative} of its scale keeps the "
                     "scene admissible")


def _radius(frame) -> np.ndarray:
    """The renderer's own per-pixel rounding bound on |I_float - I_exact| (renderers.effects.rounding), (H, W, 1)."""
    scene = frame.scene
    n, k = len(scene.spheres), len(scene.lights)
    gx, gy = pixel_grid(scene, frame.width, frame.height)
    lit = np.zeros(frame.chambers.shape + (k,), dtype=bool)
    for l in range(k):
        lit[..., l] = lit_of(frame.chambers, n, l).astype(bool)
    return shading_radius(scene, gx, gy, surface_of(frame.chambers, n) - 1, lit)[..., None]


def interior_pixels(chambers: list[np.ndarray]) -> np.ndarray:
    """(H, W) bool: pixels whose chamber is the same in every map and in all 8 neighbours (no chamber boundary
    within a pixel of the centre)."""
    base = chambers[0]
    same = np.all([c == base for c in chambers], axis=0) & (base > 0)
    pad = np.pad(base, 1, mode="edge")
    h, w = base.shape
    for dj in (-1, 0, 1):
        for di in (-1, 0, 1):
            same &= pad[1 + dj:1 + dj + h, 1 + di:1 + di + w] == base
    return same


def _fd(scene: Scene, parameter: str, h: float, size: int):
    """Central differences of the symbolic render at h and 2h, their rounding bound, and where all five frames
    share the chambers."""
    v = dv.value_of(scene, parameter)
    frames = {k: render(dv.moved(scene, parameter, v + k * h), size, method="symbolic") for k in (-2, -1, 1, 2)}
    base = render(scene, size, method="symbolic")
    same = np.all([f.chambers == base.chambers for f in frames.values()], axis=0) & (base.chambers > 0)
    fd1 = (frames[1].image - frames[-1].image) / (2 * h)
    fd2 = (frames[2].image - frames[-2].image) / (4 * h)
    rounding = (_radius(frames[1]) + _radius(frames[-1])) / (2 * h) + (_radius(frames[2]) + _radius(frames[-2])) / (4 * h)
    return fd1, fd2, rounding, same


def check_smooth(case: Case, deriv: dv.Derivative) -> bool:
    """(a): smooth = central differences wherever the chamber holds over the step, within the Richardson
    estimate of the differences' truncation (|FD_h - FD_2h| is about 3 times FD_h's error), the frames'
    rounding bound over the step (renderers.effects.rounding) and the derivative's own evaluation."""
    h = fd_step(case.scene, case.parameter)
    fd1, fd2, rounding, same = _fd(case.scene, case.parameter, h, SIZE)
    tol = 4.0 * np.abs(fd1 - fd2) + 2.0 * rounding + evaluation_radius(deriv)
    return bool((np.abs(deriv.smooth - fd1) <= tol)[same].all())


def check_swept(case: Case, deriv: dv.Derivative, step_h: float) -> tuple[bool, int]:
    """(b): swept(h) = the pixels whose exact chamber changes, except where the linearization is ambiguous."""
    later = dv.moved(case.scene, case.parameter, dv.value_of(case.scene, case.parameter) + step_h)
    exact = oracles.chambers(case.scene, SIZE, SIZE).codes != oracles.chambers(later, SIZE, SIZE).codes
    wrong = exact != deriv.swept(step_h)
    unsure = dv.ambiguous(case.scene, case.parameter, SIZE, SIZE, step_h)
    return bool(not (wrong & ~unsure).any()), int(unsure.sum())


def transport_reference(case: Case, deriv: dv.Derivative, pixels: list[tuple[int, int]],
                        both_ways: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(c)'s reference and tolerance at the pixels (j, i), (len(pixels), 3) each: central differences of the
    independently integrated pixel averages, and the a posteriori bound on |total - reference|: FD at h and 2h,
    and at h / 2 (``both_ways``; Richardson each way), the derivative's own tracing at two oversamplings (its
    boundary part, the one part the oversampling changes), its quadrature's own error estimate, and the
    integrator's tolerance divided by the step.  Without ``both_ways`` the bound is never larger."""
    h = fd_step(case.scene, case.parameter, AVERAGE_STEP)
    v = dv.value_of(case.scene, case.parameter)
    w, hh = deriv.frame.width, deriv.frame.height

    def fd(step_h):
        plus, e_plus = oracles.pixel_averages(dv.moved(case.scene, case.parameter, v + step_h).normalized(), w, hh,
                                              pixels, errors=True)
        minus, e_minus = oracles.pixel_averages(dv.moved(case.scene, case.parameter, v - step_h).normalized(), w, hh,
                                                pixels, errors=True)
        return (plus - minus) / (2 * step_h), (e_plus + e_minus) / (2 * step_h)

    (f_h, e_h), (f_2h, e_2h) = fd(h), fd(2 * h)
    richardson, integrated = np.abs(f_h - f_2h), e_h + e_2h
    if both_ways:
        # for a smooth average, f_h's error is |f_h - f_2h| / 3 and also 4 |f_h/2 - f_h| / 3: the larger is kept.
        # Where the steps are not yet in that asymptotic range the two disagree (a drawn case: f_h was 6.8e-6
        # off, where |f_h - f_2h| was 1.5e-6, its error 4.5 times larger at 4h than at h)
        f_half, e_half = fd(h / 2)
        richardson, integrated = np.maximum(richardson, 4.0 * np.abs(f_half - f_h)), integrated + 4.0 * e_half
    finer = dv.boundary_part(case.scene, case.parameter, w, hh, oversample=2 * deriv.oversample)
    tracing = np.array([np.abs(deriv.boundary[j, i] - finer[j, i]) for j, i in pixels])
    # the integrator's tolerance is 1e-10 of a pixel average (2e-6 after the difference quotient's 1 / (2 h) at
    # the chapter's scale); where it could not reach it (its depth or piece budget), its own estimate says so
    quad = np.array([deriv.quadrature_error[j, i] for j, i in pixels])
    return f_h, 4.0 * (richardson + tracing + quad + integrated) + 2e-10 / h


def check_total(case: Case, deriv: dv.Derivative, pixels: list[tuple[int, int]]) -> bool:
    """(c): total = central differences of the independently integrated pixel averages on boundary pixels,
    within :func:`transport_reference`'s a posteriori bound.  The bound from h and 2h alone is never larger than
    the one from both ways, so a total within it is within both; the differences at h / 2 are taken only for the
    pixels it leaves (a filter: the same decisions, at two thirds of the reference's cost)."""
    if not pixels:
        return True
    got = np.array([deriv.total[j, i] for j, i in pixels])
    reference, tol = transport_reference(case, deriv, pixels, both_ways=False)
    left = [p for p, ok in zip(pixels, (np.abs(got - reference) <= tol).all(axis=1), strict=True) if not ok]
    if not left:
        return True
    reference, tol = transport_reference(case, deriv, left)
    return bool((np.abs(np.array([deriv.total[j, i] for j, i in left]) - reference) <= tol).all())


def boundary_pixels(boundary: np.ndarray, most: int = 3) -> list[tuple[int, int]]:
    """A few pixels with the largest boundary part, (H, W, 3) (the checks' window)."""
    size = np.abs(boundary).max(axis=-1)
    order = np.argsort(size.ravel())[::-1][:most]
    return [(int(k // size.shape[1]), int(k % size.shape[1])) for k in order if size.ravel()[k] > 0]


def check_case(case: Case) -> tuple[bool, bool]:
    # check (c) reads the total at the window's pixels only: the derivative integrates its pixel averages there
    # (the same values as without a window: tests/property/derivatives/test_derivative.py)
    window = boundary_pixels(dv.boundary_part(case.scene, case.parameter, SIZE))
    deriv = dv.derivative(case.scene, case.parameter, SIZE, pixels=window)
    ok_a = check_smooth(case, deriv)
    ok_b, unsure = check_swept(case, deriv, fd_step(case.scene, case.parameter, SWEEP_STEP))
    ok_c = check_total(case, deriv, window)
    return ok_a and ok_b and ok_c, unsure > 0


@st.composite
def cases(draw) -> Case:
    scene = draw(scenes(max_spheres=2, max_lights=2))
    return Case(scene, draw(st.sampled_from(dv.parameters(scene))))


#: the ci profile's scene where the midpoint rule along the curve summed to 1e-4 of a pixel (A's
#: silhouette against a large B behind it): pinned, so that check (c) fails if the pieces' rule regresses
MIDPOINT_ALONG_A_CURVE = Case(Scene(
    e=1.00028111678778,
    spheres=(Sphere("A", (0.1250819530614846, 0.017868850437354943, -1.91506300708639), 0.1786885043735494,
                    (0.8037502511356449, 0.0, 0.0)),
             Sphere("B", (1.2083816841648772e-270, 0.8638387890838708, -14.70964396834514), 12.625820793733455,
                    (0.056154184330440074, 8.598776668508196e-254, 0.5698926668502985))),
    lights=(Light((2.1943281496435225, 1.8731013325612964, 2.1524621290414743),
                  (0.3333333333333333, 0.6337091684758326, 0.09781052928212633), "L1"),),
    shading=Shading((0.4949947621268195, 0.7711257557054334, 0.45939053129707486), 5.944932540973831e-210,
                    0.5985823887374965, 2.5942942219027462e-242, 100.0, "phong")), "A.radius")
#: the deep profile's scene where the shadow of a small A on B leaves a pixel through its side just
#: off the box rule's halving point (the kink no node saw: the reference pixel average was 1.5e-7 off at a claimed
#: 1e-12, so check (c) failed at 4.8e-5): pinned, so that the reference's integrator cannot regress
SHADOW_LEAVING_BY_A_SIDE = Case(Scene(
    e=0.2625792012863486,
    spheres=(Sphere("A", (3.6817503421317224e-29, 0.0020360664960088824, -0.5493509110417605), 0.0029340676123845734,
                    (0.7606768082204278, 0.7487283045154175, 0.14379558961687947)),
             Sphere("B", (-0.005408653828152512, 0.005878960424945425, -1.2701336407543815), 0.7178003672222536,
                    (5e-324, 0.11010264904242309, 0.5026923195280902))),
    lights=(Light((0.028279292212488986, 0.02158102489034182, 0.31129890626400014),
                  (0.7796000820921005, 0.04435331577392066, 0.6939398694886011), "L1"),
            Light((1.0289389523878358, 0.8807858151535733, 3.655603723498542),
                  (0.37915170210098437, 1e-09, 6.103515625e-05), "L2")),
    shading=Shading((3.9098222005662864e-70, 0.8266844153359341, 0.5), 0.6670636238471569, 0.09841885606981096,
                    0.5051603363197809, 32.0, "phong")), "L2.position.z")
EXAMPLES = tuple(Case(Scene.default(), p) for p in ("B.center.x", "L1.position.y", "A.radius", "e")) + (
    MIDPOINT_ALONG_A_CURVE, SHADOW_LEAVING_BY_A_SIDE)


def verify(max_examples: int = 1000) -> proof.Evidence:
    # each example differentiates a whole frame and integrates its boundary pixels twice, the derivative's and
    # the reference's (0.1 to 2 s): costly_examples of the profile's count (ci: 105, deep: 1,054), after the
    # chapter scene's four parameters and the pinned cases
    tally = proof.run_property(cases(), check_case, max(1, proof.costly_examples(max_examples) - len(EXAMPLES)),
                               explicit=EXAMPLES)
    return proof.Evidence(
        examples=tally.examples, hard_examples=tally.hard, failures=tally.failures,
        oracle="central differences of the symbolic renders (a); the exact chambers at theta and "
         "theta + h, filtered: float64 intervals, exact rationals where they cannot decide (b); the box-filtered image integrated independently by scanlines "
         "and Gauss-Legendre, differenced (c)",
        precision="Richardson and refinement estimates per pixel", failure_example=tally.first_failure,
        notes={"frame": SIZE, "relative steps (a, b, c)": [STEP, SWEEP_STEP, AVERAGE_STEP]})


# ---------------------------------------------------------------------------------------
# Necessity
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Disc:
    """The region G = theta - (x - a)^2 - (y - b)^2 > 0 in the unit pixel [0, 1]^2, at theta."""

    a: float
    b: float
    theta: float


def _transport_holds(disc: Disc) -> bool:
    """d/dtheta of the region's area = the curve term, both exactly (sympy), for a disc that may be a point."""
    a, b, t = (sp.nsimplify(v) for v in (disc.a, disc.b, disc.theta))
    inside = 0 < a < 1 and 0 < b < 1
    if not inside:
        return True
    # area = pi theta while the disc fits (theta small); its derivative pi.  The curve term: the circle of radius
    # sqrt(theta), G_theta / |grad G| = 1 / (2 sqrt(theta)), times the length 2 pi sqrt(theta): pi, for theta > 0
    # only; at theta = 0 the curve is a point with grad G = 0 and the integral over it is 0
    if t == 0:
        curve = sp.Integer(0)
    else:
        r = sp.sqrt(t)
        curve = (1 / (2 * r)) * 2 * sp.pi * r
    return bool(sp.simplify(curve - sp.pi) == 0)


def necessity_cases() -> list[proof.NecessityCase]:
    points = st.builds(Disc, st.floats(0.2, 0.8), st.floats(0.2, 0.8), st.just(0.0))
    return [
        proof.NecessityCase(
            "regular", points, _transport_holds,
            # a disc being born at the pixel's centre: its area grows at pi, the curve term sees no curve
            pinned=Disc(0.5, 0.5, 0.0), describe=lambda d: f"G = theta - (x - {d.a})^2 - (y - {d.b})^2 "
                                                     f"at theta = {d.theta}: area rate pi, curve term 0"),
    ]


THEOREM = proof.theorem(
    __name__, id="3.C6", title="Derivatives in the presence of visibility (Cell 6)",
    hypotheses=(proof.Hypothesis("regular", "grad G != 0 on each curve inside the pixel"),),
    examples_for=proof.costly_examples,
    # in 15 tests under every profile: the first holds the six pinned cases (about 8 s under ci), the others
    # 7 drawn examples each under ci
    parts=15,
    findings=("The seed's Cell 6 shows finite differences of point samples, whose 'fringes' along the shadow "
              "boundary are the Dirac part seen through a step: a point-sampled difference is 0 or [I] / (2 h) at a "
              "boundary pixel, never the derivative of the filtered image; here the Dirac part is computed as a "
              "curve integral and checked against differences of the exactly filtered image.",
              "The smooth part is unbounded at a silhouette (dt/dtheta carries 1 / sqrt(Delta)); it is integrable, "
              "and its pixel average needs a quadrature that cancels the singularity and adapts to it "
              "(renderers.derivatives.quadrature)."))
