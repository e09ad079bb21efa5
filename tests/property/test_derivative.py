"""Cell 6 from Python: the derivative's parts against finite differences, its errors, and its evaluation.

Theorem 3.C6 (theorems/boundary_transport.py) checks (a), (b) and (c) on
Hypothesis scenes at 24^2; here the issue's own acceptance at 128^2, what
point-sampled differences miss, the float64 evaluation's bound EVALUATION_ULPS
measured against mpmath, and the errors a user meets.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderers import InvalidArgument, Light, Scene, Shading, Sphere, derivative, parameters, render
from renderers import derivatives as dv
from renderers import expressions as ex
from renderers import generated as gen
from renderers.camera import pixel_centres
from renderers.chambers import surface_of
from theorems import boundary_transport as bt
from theorems.inputs.scenes import scenes

from .._budget import examples

CHAPTER = Scene.default()
#: issue 14 (deep profile): a sphere 0.03 across seen from 68 times as far, where a flat 1e-10 failed
ISSUE_14_FAR_SPHERE = Scene(
    e=1.0, spheres=(Sphere(name="A", center=(0.0, 0.014999999999999998, -2.038515625), radius=0.029999999999999995,
                         material=(0.0, 0.0, 0.0)),),
    lights=(Light(position=(0.6137090304524396, 0.6137090304524396, 2.228645478965784), color=(0.0, 0.0, 0.0),
                  name="L1"),),
    shading=Shading(ambient=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=0.0, shininess=32.0, model="blinn"))


#: the deep profile's: a sphere 0.001 across at the origin, seen from e = 1, a unit sphere just behind it
ISSUE_14_TINY_SPHERE = Scene(
    e=1.0, spheres=(Sphere(name="A", center=(0.0, 0.0, 0.0), radius=0.001, material=(0.0, 0.0, 0.0)),
                    Sphere(name="B", center=(0.0, 0.0, -1.0019999999999998), radius=1.0, material=(0.0, 0.0, 0.0))),
    lights=(Light(position=(0.20378414236419395, 0.20378414236419395, 1.4079758530131161), color=(0.0, 0.0, 0.0),
                  name="L1"),),
    shading=Shading(ambient=(0.0, 0.0, 0.0), ka=0.0, kd=0.0, ks=0.0, shininess=32.0, model="blinn"))


@pytest.fixture(scope="module")
def chapter_128():
    return derivative(CHAPTER, "B.center.x", 128)


def test_the_smooth_part_agrees_with_differences_of_the_numeric_render_to_a_millionth(chapter_128):
    # the issue's acceptance: derivative(Scene.default(), "B.center.x", 128).smooth against central differences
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
    # FD_h's truncation), the symbolic frames' own rounding bound over the step (renderers.rounding) and the
    # derivative's evaluation (EVALUATION_ULPS, measured below)
    fd1, fd2, rounding, same = bt._fd(CHAPTER, "B.center.x", bt.STEP, 128)
    inside = same & bt.interior_pixels([chapter_128.frame.chambers])
    tol = 4.0 * np.abs(fd1 - fd2) + 2.0 * rounding + bt.evaluation_radius(CHAPTER, chapter_128.frame,
                                                                          chapter_128.smooth)
    assert inside.sum() > 2000
    assert (np.abs(chapter_128.smooth - fd1) <= tol)[inside].all()


def test_point_sampled_differences_miss_the_boundary_part_that_total_carries():
    case = bt.Case(CHAPTER, "B.center.x")
    d = derivative(CHAPTER, "B.center.x", bt.SIZE)
    pixels = bt.boundary_pixels(d, most=4)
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


@pytest.fixture(scope="module")
def mp_light_gradient():
    g = next(g for g in ex.gradients() if g.name == "light_gradient_blinn")
    return sp.lambdify(g.args, list(g.outputs), modules="mpmath", cse=True)


@settings(max_examples=examples(0.005, minimum=4))
@given(scenes(max_spheres=2, max_lights=1, model="blinn"), st.integers(0, 2**32 - 1))
@example(ISSUE_14_FAR_SPHERE, 0)  # the deep profile's: a flat 1e-10 failed here at 3.4e-10
@example(ISSUE_14_TINY_SPHERE, 0)  # and here EVALUATION_ULPS = 256 did, at 657 (the derivatives by e)
def test_the_derivative_expressions_evaluate_within_EVALUATION_ULPS_of_mpmath(mp_light_gradient, scene, seed):
    # the generated float64 text against the same expressions in 40-digit mpmath, at pixel centres on sphere 0:
    # each output's error, relative to its largest magnitude over the sample, within EVALUATION_ULPS * eps * kappa
    # (kappa the camera quadratic's condition at the point)
    if not scene.lights:
        return
    norm = scene.normalized()
    xs, ys = pixel_centres(norm, 24, 24)
    gx, gy = (v.ravel() for v in np.meshgrid(xs, ys))
    surface = surface_of(dv.shade(norm, gx, gy)[1], len(norm.spheres)) - 1
    kappa = bt.condition(norm, gx, gy, surface)
    on = np.flatnonzero((surface == 0) & np.isfinite(kappa) & (kappa > 0))
    if not on.size:
        return
    pick = np.random.default_rng(seed).choice(on, size=min(12, on.size), replace=False)
    args = (norm.e, *dv._sphere_args(norm, 0), *norm.lights[0].position)
    got = np.array(gen.light_gradient_blinn(gx[pick], gy[pick], *args), dtype=np.float64)
    with mpmath.workdps(40):
        want = np.array([[float(v) for v in mp_light_gradient(mpmath.mpf(float(x)), mpmath.mpf(float(y)),
                                                              *map(mpmath.mpf, args))]
                         for x, y in zip(gx[pick], gy[pick], strict=True)]).T
    scale = np.abs(want).max(axis=1, keepdims=True)
    rel = np.abs(got - want) / np.where(scale > 0, scale, 1.0)
    bound = bt.EVALUATION_ULPS * np.finfo(np.float64).eps * kappa[pick][None, :]
    assert (rel <= bound).all(), f"worst {float((rel / bound).max()):.2f} of the bound"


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
