"""Cell 6 from Python: the derivative's parts against finite differences, its errors, and its evaluation.

Theorem 3.C6 (theorems/boundary_transport.py) checks (a), (b) and (c) on
Hypothesis scenes at 24^2; here the acceptance check at 128^2, what
point-sampled differences miss, the float64 evaluation's running error bound
against mpmath, and the errors a user meets.
"""

from __future__ import annotations

from dataclasses import replace

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from renderers import InvalidArgument, Light, Scene, Sphere, derivative, render
from renderers.derivatives import image as dv
from renderers.derivatives.image import parameters
from renderers.effects.rounding import running
from renderers.formulas import expressions as ex
from renderers.formulas import generated as gen
from renderers.formulas.chambers import lit_of, surface_of
from renderers.scene.camera import pixel_centres
from renderers.scene.model import Shading
from tests._budget import examples
from theorems import boundary_transport as bt
from theorems.inputs.scenes import scenes

#: under -n, this module's tests share one worker, so its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_derivative")

CHAPTER = Scene.default()
#: found by the deep profile: a sphere 0.03 across seen from 68 times as far, where a flat 1e-10 failed
DEEP_FAR_SPHERE = Scene(
    e=1.0, spheres=(Sphere(name="A", center=(0.0, 0.014999999999999998, -2.038515625), radius=0.029999999999999995,
                         material=(0.0, 0.0, 0.0)),),
    lights=(Light(position=(0.6137090304524396, 0.6137090304524396, 2.228645478965784), color=(0.0, 0.0, 0.0),
                  name="L1"),),
    shading=Shading(ambient=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=0.0, shininess=32.0, model="blinn"))


#: the deep profile's: a sphere 0.001 across at the origin, seen from e = 1, a unit sphere just behind it
DEEP_TINY_SPHERE = Scene(
    e=1.0, spheres=(Sphere(name="A", center=(0.0, 0.0, 0.0), radius=0.001, material=(0.0, 0.0, 0.0)),
                    Sphere(name="B", center=(0.0, 0.0, -1.0019999999999998), radius=1.0, material=(0.0, 0.0, 0.0))),
    lights=(Light(position=(0.20378414236419395, 0.20378414236419395, 1.4079758530131161), color=(0.0, 0.0, 0.0),
                  name="L1"),),
    shading=Shading(ambient=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=0.0, shininess=32.0, model="blinn"))
#: and the same sphere alone, 100 times smaller, whose derivatives by e were off by 1.37 times 1024 eps kappa
DEEP_TINY_SPHERE_NEAR = Scene(
    e=0.01, spheres=(Sphere(name="A", center=(0.0, 0.0, 0.0), radius=1e-05, material=(0.0, 0.0, 0.0)),),
    lights=(Light(position=(0.0020378414236419395, 0.0020378414236419395, 0.014079758530131162),
                  color=(0.0, 0.0, 0.0), name="L1"),),
    shading=Shading(ambient=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=0.0, shininess=32.0, model="blinn"))


@pytest.fixture(scope="module")
def chapter_128():
    return derivative(CHAPTER, "B.center.x", 128)


def test_the_smooth_part_agrees_with_differences_of_the_numeric_render_to_a_millionth(chapter_128):
    # the acceptance check: derivative(Scene.default(), "B.center.x", 128).smooth against central differences
    # of render(..., method="numeric") at interior pixels, "about 1e-6 relative"
    v = dv.value_of(CHAPTER, "B.center.x")
    h = bt.STEP
    frames = [render(dv.moved(CHAPTER, "B.center.x", v + k * h), 128, method="numeric") for k in (1, -1)]
    fd = (frames[0].image - frames[1].image) / (2 * h)
    inside = bt.interior_pixels([chapter_128.frame.chambers] + [f.chambers for f in frames])
    assert inside.sum() > 2000, "the frame should have thousands of interior pixels"
    # relative to each pixel's largest channel, where that is at least 1% of the frame's largest (a relative error
    # of a derivative that passes through 0 says nothing)
    scale = np.abs(fd).max(axis=-1)
    big = inside & (scale >= 0.01 * scale[inside].max())
    relative = np.abs(chapter_128.smooth - fd).max(axis=-1)[big] / scale[big]
    assert big.sum() > 1000
    assert np.median(relative) < 1e-7 and relative.max() < 1e-6


def test_the_smooth_part_is_within_the_derived_bound_of_differences_at_every_interior_pixel_at_128(chapter_128):
    # check (a) of theorem 3.C6 at 128^2: within the differences' Richardson estimate (|FD_h - FD_2h| is 3 times
    # FD_h's truncation), the symbolic frames' own rounding bound over the step (renderers.effects.rounding) and the
    # derivative's evaluation (its running error bound, checked against mpmath below)
    fd1, fd2, rounding, same = bt._fd(CHAPTER, "B.center.x", bt.STEP, 128)
    inside = same & bt.interior_pixels([chapter_128.frame.chambers])
    tol = 4.0 * np.abs(fd1 - fd2) + 2.0 * rounding + bt.evaluation_radius(chapter_128)
    assert inside.sum() > 2000
    assert (np.abs(chapter_128.smooth - fd1) <= tol)[inside].all()


def test_point_sampled_differences_miss_the_boundary_part_that_total_carries():
    case = bt.Case(CHAPTER, "B.center.x")
    d = derivative(CHAPTER, "B.center.x", bt.SIZE)
    pixels = bt.boundary_pixels(d.boundary, most=4)
    reference, tol = bt.transport_reference(case, d, pixels)
    total = np.array([d.total[j, i] for j, i in pixels])
    off = np.abs(total - reference) > tol
    assert not off.any(), (f"total is off the independent differences at pixels (row, col) "
                           f"{[pixels[k] for k in np.flatnonzero(off.any(axis=1))]}: total {total[off]}, "
                           f"reference {reference[off]}, tolerance {tol[off]}")
    # the point samples' central difference at the same step: the moving curve changes no sampled centre's
    # chamber, so it sees the smooth part only, and misses the boundary part (more than half the value)
    v, h = dv.value_of(CHAPTER, "B.center.x"), 1e-4
    points = (render(dv.moved(CHAPTER, "B.center.x", v + h), bt.SIZE, method="symbolic").image
              - render(dv.moved(CHAPTER, "B.center.x", v - h), bt.SIZE, method="symbolic").image) / (2 * h)
    missed = np.array([np.abs(points[j, i] - reference[n]).sum() for n, (j, i) in enumerate(pixels)])
    assert (missed > tol.sum(axis=1)).all()
    assert (missed > 0.5 * np.abs(reference).sum(axis=1)).all()


def test_the_boundary_part_is_finite_and_nonzero_only_in_pixels_a_traced_curve_crosses(chapter_128):
    d = chapter_128
    assert np.isfinite(d.total).all() and np.isfinite(d.boundary).all()
    on_curves = np.zeros(d.boundary.shape[:2], dtype=bool)
    for c in d.curves:
        on_curves[c.pixel[:, 1], c.pixel[:, 0]] = True
    assert not np.abs(d.boundary[~on_curves]).any()
    assert {c.kind for c in d.curves} == {"silhouette", "shadow"}


def _windowed_agrees(scene: Scene, parameter: str, size: int, full, window: list[tuple[int, int]]) -> None:
    windowed = derivative(scene, parameter, size, pixels=window)
    rows, cols = (np.array([p[k] for p in window], dtype=np.int64) for k in (0, 1))
    np.testing.assert_array_equal(windowed.total[rows, cols], full.total[rows, cols])
    np.testing.assert_array_equal(windowed.quadrature_error[rows, cols], full.quadrature_error[rows, cols])
    np.testing.assert_array_equal(windowed.smooth, full.smooth)
    np.testing.assert_array_equal(windowed.boundary, full.boundary)
    # elsewhere: the same where no curve is near (the midpoint rule), NaN where the adaptive rule was not run
    inside = np.zeros(full.total.shape[:2], dtype=bool)
    inside[rows, cols] = True
    near = dv._near_curves(list(full.curves), size, size)
    skipped = np.isnan(windowed.total)
    np.testing.assert_array_equal(skipped, np.repeat((near & ~inside)[..., None], 3, axis=-1))
    np.testing.assert_array_equal(np.isnan(windowed.quadrature_error), skipped)
    np.testing.assert_array_equal(windowed.total[~skipped], full.total[~skipped])


def test_a_windowed_derivative_is_the_whole_frame_s_at_every_pixel_of_the_window_at_128(chapter_128):
    # Cell 6's check (c) differentiates with a window of its boundary pixels: what it checks is derivative()'s
    window = bt.boundary_pixels(chapter_128.boundary, most=12)
    assert len(window) == 12
    _windowed_agrees(CHAPTER, "B.center.x", 128, chapter_128, window)


@settings(max_examples=examples(0.001, minimum=4))
@given(bt.cases(), st.integers(1, 6))
@example(bt.MIDPOINT_ALONG_A_CURVE, 3)
@example(bt.SHADOW_LEAVING_BY_A_SIDE, 3)
def test_a_windowed_derivative_is_the_whole_frame_s_in_its_window_bit_for_bit(case, most):
    full = derivative(case.scene, case.parameter, bt.SIZE)
    window = bt.boundary_pixels(full.boundary, most=most)
    assume(window)
    _windowed_agrees(case.scene, case.parameter, bt.SIZE, full, window)


@pytest.mark.parametrize("pixels, words", [
    ([(0, 8)], r"pixel \(0, 8\) is outside the 8x8 frame"),
    ([(-1, 0)], r"pixel \(-1, 0\) is outside"),
    ([(0.5, 1.0)], "pairs of whole numbers"),
    ([1, 2, 3], "pairs of whole numbers"),
    ([(1, 2), (3,)], "pairs of whole numbers"),
])
def test_a_window_outside_the_frame_or_not_of_pixel_pairs_is_refused(pixels, words):
    with pytest.raises(InvalidArgument, match=words):
        derivative(CHAPTER, "e", 8, pixels=pixels)


@pytest.fixture(scope="module")
def mp_light_gradient():
    g = next(g for g in ex.gradients() if g.name == "light_gradient_blinn")
    return sp.lambdify(g.args, list(g.outputs), modules="mpmath", cse=True)


def _surface_points(norm: Scene, seed: int, most: int = 12):
    """Up to ``most`` pixel centres of a 24^2 frame on sphere 0, chosen by ``seed``."""
    xs, ys = pixel_centres(norm, 24, 24)
    gx, gy = (v.ravel() for v in np.meshgrid(xs, ys))
    colour, code = dv.shade(norm, gx, gy)
    on = np.flatnonzero(surface_of(code, len(norm.spheres)) == 1)
    pick = np.random.default_rng(seed).choice(on, size=min(most, on.size), replace=False) if on.size else on
    return gx[pick], gy[pick], code[pick], colour[pick]


def _off(got: np.ndarray, want: list) -> np.ndarray:
    """|got - want| computed in mpmath (no rounding of ``want`` to float64 first), as floats."""
    return np.array([float(abs(mpmath.mpf(float(g)) - v)) for g, v in zip(np.ravel(got), want, strict=True)])


def _gradient_errors(mp_gradient, scene: Scene, seed: int, most: int = 12):
    """The light gradient's 22 outputs at up to ``most`` pixel centres on sphere 0: each one's distance from
    the same expressions in 40-digit mpmath, and its running error bound, (22, n) each."""
    norm = scene.normalized()
    x, y, _code, _colour = _surface_points(norm, seed, most)
    args = (norm.e, *dv._sphere_args(norm, 0), *norm.lights[0].position)
    with np.errstate(invalid="ignore", divide="ignore"):
        got = running(gen.light_gradient_blinn, x, y, *args)
        plain = gen.light_gradient_blinn(x, y, *args)
    # the running arithmetic rounds exactly as float64 does: its values are the renderer's, bit for bit
    assert all(np.array_equal(r.value, np.asarray(v) + 0 * x, equal_nan=True) for r, v in zip(got, plain, strict=True))
    with mpmath.workdps(40):
        want = [mp_gradient(mpmath.mpf(float(px)), mpmath.mpf(float(py)), *map(mpmath.mpf, args))
                for px, py in zip(x, y, strict=True)]
        off = np.array([_off(r.value, [w[k] for w in want]) for k, r in enumerate(got)]).reshape(len(got), -1)
    return off, np.array([r.bound for r in got]).reshape(len(got), -1)


@settings(max_examples=examples(0.005, minimum=4))
@given(scenes(max_spheres=2, min_lights=1, max_lights=1, model="blinn"), st.integers(0, 2**32 - 1))
@example(DEEP_FAR_SPHERE, 0)  # the deep profile's: a flat 1e-10 failed here at 3.4e-10
@example(DEEP_TINY_SPHERE, 0)  # and here EVALUATION_ULPS = 256 (a measured constant times kappa) at 657
@example(DEEP_TINY_SPHERE_NEAR, 0)  # and 1024 at 1.37 times it: the derivatives by e, by more than kappa
def test_the_derivative_expressions_evaluate_within_their_running_error_bound_of_mpmath(mp_light_gradient,
                                                                                         scene, seed):
    # the generated float64 text against the same expressions in 40-digit mpmath, at pixel centres on sphere 0:
    # each of the 22 outputs within the rigorous bound the same text carries in running-error arithmetic
    off, bound = _gradient_errors(mp_light_gradient, scene, seed)
    worst = np.unravel_index(np.argmax(off / bound), off.shape) if off.size else None
    assert (off <= bound).all(), f"output {worst[0]} is {float((off / bound)[worst]):.3g} times its bound off mpmath"


#: the running bound is sound by construction; it is not vacuous either: on the pinned scenes the worst true
#: error over 48 points reaches 1/RUNNING_FACTOR of its bound (measured 1/7 to 1/23: the bound adds every
#: operation's worst case, where the errors partly cancel)
RUNNING_FACTOR = 64


@pytest.mark.parametrize("scene", [CHAPTER, DEEP_FAR_SPHERE, DEEP_TINY_SPHERE, DEEP_TINY_SPHERE_NEAR],
                         ids=["chapter", "far_sphere", "tiny_sphere", "tiny_sphere_near"])
def test_the_running_error_bound_is_within_a_stated_factor_of_the_worst_true_error(mp_light_gradient, scene):
    off, bound = _gradient_errors(mp_light_gradient, scene, 0, most=48)
    assert (off <= bound).all()
    assert (off / bound).max() >= 1.0 / RUNNING_FACTOR, f"the bound is {float(bound.max()):.3g} at most, " \
        f"{float(1.0 / (off / bound).max()):.3g} times the worst error"


@settings(max_examples=examples(0.005, minimum=4))
@given(scenes(max_spheres=2, min_lights=1, max_lights=2, model="blinn"), st.sampled_from(["e", "A.radius", "A.center.z",
                                                                              "L1.position.x"]),
       st.integers(0, 2**32 - 1))
@example(CHAPTER, "B.center.x", 0)
@example(replace(DEEP_TINY_SPHERE, shading=CHAPTER.shading,  # the tiny sphere, coloured
                 spheres=tuple(replace(s, material=(0.9, 0.5, 0.2)) for s in DEEP_TINY_SPHERE.spheres),
                 lights=tuple(replace(li, color=(1.0, 1.0, 1.0)) for li in DEEP_TINY_SPHERE.lights)), "e", 0)
def test_the_smooth_part_is_within_its_running_error_bound_of_the_same_terms_in_mpmath(mp_light_gradient, scene,
                                                                                       parameter, seed):
    # the smooth part's terms, summed over the lights (renderers.derivatives.image._light_terms, the function
    # smooth_pieces runs) in 40-digit mpmath, against the float64 smooth part: within smooth_radius, the bound
    # check (a) of theorem 3.C6 adds to its tolerance
    assume(parameter in parameters(scene))
    norm = scene.normalized()
    p = dv.parse(norm, parameter)
    x, y, code, colour = _surface_points(norm, seed)
    assume(x.size)

    def mp_evaluate(fn, *args):
        pts = [[mpmath.mpf(float(v)) for v in np.broadcast_to(a, x.shape)] for a in args]
        rows = [mp_light_gradient(*point) for point in zip(*pts, strict=True)]
        return [np.array([row[k] for row in rows], dtype=object) for k in range(len(rows[0]))]

    with mpmath.workdps(40):
        exact = np.zeros(x.shape + (3,), dtype=object)
        for on, _l, lit, _mu, _cos, term in dv._light_terms(norm, p, x, y, code, mp_evaluate):
            exact[on] += np.where(lit[:, None], term, 0)
        got, _pieces = dv.smooth_pieces(norm, p, x, y, code, colour)
        bound = dv.smooth_radius(norm, p, x, y, code, colour)
        counted = got != 0
        off = _off(got[counted], list(exact[counted]))
    bad = off > bound[counted]
    assert not bad.any(), (f"d/d {parameter}: {int(bad.sum())} of {bad.size} smooth-part values are off the same "
                           f"terms in mpmath by more than smooth_radius, up to {float((off / bound[counted]).max()):.3g}"
                           " times it")


@settings(max_examples=examples(0.05, 20))
@given(scenes(max_spheres=2, max_lights=2), st.integers(0, 2**32 - 1))
@example(CHAPTER, 0)
def test_a_point_s_piece_code_is_the_same_alone_as_among_other_points_and_as_smooth_pieces_says(scene, seed):
    # the quadrature's breakpoint searches compare piece codes computed in different calls: a point's code must not
    # depend on the points it shares a call with (a shadowed point facing its light is where it could)
    norm = scene.normalized()
    rng = np.random.default_rng(seed)
    h = norm.half_width
    x, y = rng.uniform(-h, h, 96), rng.uniform(-h, h, 96)
    together = dv.piece_codes(norm, x, y)
    alone = np.array([dv.piece_codes(norm, x[i:i + 1], y[i:i + 1])[0] for i in range(x.size)])
    np.testing.assert_array_equal(together, alone)
    colour, code = dv.shade(norm, x, y)
    _smooth, pieces = dv.smooth_pieces(norm, dv.parse(norm, dv.parameters(norm)[0]), x, y, code, colour)
    np.testing.assert_array_equal(together, pieces)


@settings(max_examples=examples(0.05, 20))
@given(scenes(max_spheres=2, max_lights=2), st.integers(0, 2**32 - 1), st.sampled_from(["blinn", "phong"]))
@example(CHAPTER, 0, "blinn")
def test_the_compiled_light_gradients_are_the_generated_text_on_arrays_bit_for_bit(scene, seed, model):
    # the smooth part runs the generated gradients point by point in numba; numpy on arrays is the reference
    norm = scene.normalized()
    rng = np.random.default_rng(seed)
    h = norm.half_width
    x, y = rng.uniform(-h, h, 300), rng.uniform(-h, h, 300)
    fn = gen.light_gradient_blinn if model == "blinn" else gen.light_gradient_phong
    for sphere in norm.spheres:
        for light in norm.lights:
            args = (norm.e, *sphere.center, sphere.radius, *light.position)
            with np.errstate(invalid="ignore", divide="ignore"):
                reference = fn(x, y, *args)
            compiled = dv._compiled(fn, x, y, *args)
            assert len(compiled) == len(reference) == 22
            for got, want in zip(compiled, reference, strict=True):
                np.testing.assert_array_equal(got, np.broadcast_to(want, x.shape))


def test_a_lit_point_s_piece_code_carries_its_light_s_diffuse_and_specular_signs_and_an_unlit_point_s_does_not():
    # piece code = chamber * 2^(2K+3) + clip bits << 2K + sides; light l's sides are bits 2l (mu > 0) and 2l + 1
    # (cos > 0), read from the generated light terms here, where the light lights the point, and 0 elsewhere
    scene = CHAPTER.normalized()
    n, k_lights = len(scene.spheres), len(scene.lights)
    h = scene.half_width
    gx, gy = (v.ravel() for v in np.meshgrid(np.linspace(-h, h, 160), np.linspace(-h, h, 160)))
    piece = dv.piece_codes(scene, gx, gy)
    _colour, code = dv.shade(scene, gx, gy)
    terms = gen.light_terms_blinn if scene.shading.model == "blinn" else gen.light_terms_phong
    seen = set()
    for k, sphere in enumerate(scene.spheres):
        on = np.flatnonzero(surface_of(code, n) == k + 1)
        args = (*sphere.center, sphere.radius)
        _delta, t, q = gen.camera_hit(gx[on], gy[on], scene.e, *args)
        for l, light in enumerate(scene.lights):
            lit = lit_of(code[on], n, l).astype(bool)
            mu, cos = terms(gx[on], gy[on], scene.e, t, q, *args, *light.position)
            for bit, value in ((2 * l, mu > 0), (2 * l + 1, cos > 0)):
                got = (piece[on] >> bit) & 1
                np.testing.assert_array_equal(got, (value & lit).astype(np.int64), err_msg=f"sphere {k}, bit {bit}")
                seen |= {(bit, bool(v), bool(w)) for v, w in zip(value, lit, strict=True)}
    # the frame holds each sign of each bit where lit, and points a light does not reach that face it
    assert all((b, True, True) in seen and (b, False, True) in seen for b in range(2 * k_lights)), sorted(seen)
    assert any((b, True, False) in seen for b in range(0, 2 * k_lights, 2)), sorted(seen)


def test_every_parameter_name_is_accepted_and_an_unknown_one_is_refused_with_the_list():
    names = parameters(CHAPTER)
    assert names[0] == "e" and "B.center.x" in names and "L2.position.z" in names and "A.radius" in names
    with pytest.raises(InvalidArgument, match=r"unknown scene parameter 'B\.centre\.x'; this scene has e, "
                                              r"A\.center\.x"):
        derivative(CHAPTER, "B.centre.x", 8)
    with pytest.raises(InvalidArgument, match="unknown scene parameter 3"):
        derivative(CHAPTER, 3, 8)


@pytest.mark.parametrize("kwargs, words", [
    ({"width": 0}, "must be positive"),
    ({"width": 600}, "more than this module differentiates"),
    ({"width": 8, "oversample": 0}, "oversample must be a whole number"),
    ({"width": 8, "oversample": True}, "oversample must be a whole number"),
])
def test_bad_sizes_are_refused_before_any_work(kwargs, words):
    with pytest.raises(InvalidArgument, match=words):
        derivative(CHAPTER, "e", **kwargs)


def test_a_parameter_moved_to_a_value_the_assumptions_refuse_is_refused():
    with pytest.raises(InvalidArgument, match="must be finite"):
        dv.moved(CHAPTER, "B.radius", float("nan"))
    with pytest.raises(InvalidArgument, match="spheres A and B intersect"):
        derivative(dv.moved(CHAPTER, "B.center.z", CHAPTER.spheres[0].center[2]), "e", 8)
