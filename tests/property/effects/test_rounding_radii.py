"""The rounding radii (renderers.effects.rounding) against exact arithmetic: sound, and not vacuous.

A radius too small lets a renderer's honest rounding fail a test; a radius too large lets every test that uses
it pass without testing anything.  So each radius is checked both ways: at least the true error (computed
exactly, in rationals for the camera discriminant, by the exact oracle's high-precision shading for the
pixel), everywhere it is used; and within a stated factor of the worst true error on the shipped hard scenes.
The factors are measured (the radii count OPS = 16 operations for several orders of evaluation where one
order needs about 11, and the shading bound adds Lipschitz constants at their worst), and they are the
statement: a radius that grows past them, or an error that grows past the radius, fails here.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from renderers import Scene, render
from renderers.effects.rounding import Running, camera_radii
from renderers.formulas import algebra
from renderers.formulas import generated as gen
from renderers.predicates.exact import oracle_pixels
from renderers.scene.camera import pixel_grid
from tests._budget import examples
from tests._frames import interior_tolerance
from theorems.inputs.scenes import scenes

ROOT = Path(__file__).resolve().parents[3]
HARD = ("chapter3", "chapter3_scaled_1e6", "far_tiny_blocker", "grazing_shadow", "nearly_touching")
#: the worst true error over a hard scene reaches at least 1 / FACTOR of its radius (measured: the camera
#: discriminant's worst error is 0.06-0.18 of rho(Delta), so the radius is 6-17 times the error; the shading's
#: is 0.006-0.016 of its radius, 60-170 times)
DELTA_FACTOR, SHADING_FACTOR = 32, 512


def _exact_delta_error(scene: Scene, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """|Delta_float - Delta_exact| of sphere k's camera discriminant at the points, Delta_exact in rationals."""
    s = scene.spheres[k]
    with np.errstate(invalid="ignore"):  # sqrt(Delta) of the pixels that miss; only Delta is compared
        got = np.asarray(gen.camera_hit(x, y, scene.e, *s.center, s.radius)[0], dtype=np.float64)
    centre = tuple(Fraction(v) for v in s.center)
    out = np.empty(x.shape)
    for idx in np.ndindex(x.shape):
        q = algebra.camera_quadratic(Fraction(scene.e), Fraction(float(x[idx])), Fraction(float(y[idx])), centre,
                                     Fraction(s.radius))
        out[idx] = abs(float(algebra.discriminant(q) - Fraction(float(got[idx]))))
    return out


@pytest.mark.parametrize("name", HARD)
def test_the_camera_discriminant_s_radius_bounds_its_error_and_is_within_a_stated_factor_of_it(name):
    scene = Scene.from_toml(ROOT / "scenes" / f"{name}.toml").normalized()
    x, y = pixel_grid(scene, 32, 32)
    worst = 0.0
    for k in range(len(scene.spheres)):
        err = _exact_delta_error(scene, k, x, y)
        rho = camera_radii(scene, k, x, y).rho_delta
        assert (err <= rho).all(), f"sphere {k}: error {err.max():.3e} above its radius"
        worst = max(worst, float((err / rho).max()))
    assert worst >= 1.0 / DELTA_FACTOR, f"the radius is {1 / worst:.0f} times the worst error: too loose to test"


@settings(max_examples=examples(0.02))
@given(scenes(max_spheres=3, max_lights=0), st.integers(0, 2**32 - 1))
def test_the_camera_discriminant_s_radius_bounds_its_error_on_random_scenes(scene, seed):
    norm = scene.normalized()
    x, y = pixel_grid(norm, 24, 24)
    pick = np.random.default_rng(seed).choice(x.size, size=24, replace=False)
    px, py = x.ravel()[pick], y.ravel()[pick]
    for k in range(len(norm.spheres)):
        err = _exact_delta_error(norm, k, px, py)
        assert (err <= camera_radii(norm, k, px, py).rho_delta).all()


@pytest.mark.parametrize("name", HARD)
def test_the_shading_radius_bounds_the_error_against_the_exact_oracle_and_is_within_a_stated_factor(name):
    scene = Scene.from_toml(ROOT / "scenes" / f"{name}.toml").normalized()
    n = 24
    frame = render(scene, n, method="symbolic")
    codes, _ties, colours = oracle_pixels(scene, n, n, [(j, i) for j in range(n) for i in range(n)], shade=True,
                                          progress=False)
    assert colours is not None
    right = (codes.reshape(n, n) == frame.chambers) & (frame.chambers > 0)
    err = np.abs(np.clip(frame.image, 0.0, 1.0) - colours.reshape(n, n, 3)).max(axis=-1)
    rho = interior_tolerance(frame)
    assert right.sum() > 100
    assert (err <= rho)[right].all(), f"error {err[right].max():.3e} above the shading radius"
    worst = float((err / np.maximum(rho, np.finfo(np.float64).tiny))[right].max())
    assert worst >= 1.0 / SHADING_FACTOR, f"the radius is {1 / worst:.0f} times the worst error: too loose to test"


_OPS = {  # each operation of the generated text: Running's, float64's, and the exact one (mpmath)
    "add": (lambda a, b: a + b, lambda a, b: a + b, lambda a, b: a + b),
    "sub": (lambda a, b: a - b, lambda a, b: a - b, lambda a, b: a - b),
    "mul": (lambda a, b: a * b, lambda a, b: a * b, lambda a, b: a * b),
    "div": (lambda a, b: a / b, lambda a, b: a / b, lambda a, b: a / b),
    "rdiv": (lambda a, b: 1.0 / b, lambda a, b: 1.0 / b, lambda a, b: 1 / b),
    "sqrt": (lambda a, b: np.sqrt(a), lambda a, b: np.sqrt(a), lambda a, b: mpmath.sqrt(a)),
    "pow": (lambda a, b: np.maximum(a, 0.0) ** 31.0, lambda a, b: np.maximum(a, 0.0) ** 31.0,
            lambda a, b: max(a, 0) ** 31),
    "pow_fraction": (lambda a, b: np.maximum(a, 0.0) ** 0.3, lambda a, b: np.maximum(a, 0.0) ** 0.3,
                     lambda a, b: max(a, 0) ** mpmath.mpf(0.3)),
    "max": (lambda a, b: np.maximum(a, b), lambda a, b: np.maximum(a, b), max),
    "neg": (lambda a, b: -a, lambda a, b: -a, lambda a, b: -a),
}
_VALUES = st.floats(-1e3, 1e3, allow_nan=False).filter(lambda v: v == 0 or abs(v) > 1e-30)


@settings(max_examples=examples(0.2, minimum=50))
@given(st.sampled_from(sorted(_OPS)), _VALUES, _VALUES, st.integers(-60, 1), st.integers(-60, 1),
       st.sampled_from([-1.0, -0.5, 0.0, 0.5, 1.0]), st.sampled_from([-1.0, 0.0, 1.0]))
@example("sqrt", 1e-20, 1.0, -1, 0, -1.0, 0.0)    # an argument whose error reaches down to half of it
@example("sqrt", 1e-20, 1.0, 1, 0, -0.5, 0.0)     # and past 0, where the exact operand is 0
@example("div", 1.0, 1e-3, 0, -9, 0.0, 1.0)       # a divisor with 1e-12 of room
@example("pow", 0.9, 0.0, -20, 0, -1.0, 0.0)
@example("pow", 158.02883784913115, 0.0, 0, 0, -1.0, -1.0)  # deep found it: array and scalar pow differ in a bit
def test_each_running_operation_rounds_as_float64_does_and_bounds_the_exact_result(name, a, b, ka, kb, ta, tb):
    # operands a, b carrying bounds 2^ka |a|, 2^kb |b|; the exact operands anywhere in those intervals (both
    # ends included); the result's bound covers the exact operation on them, and its value is float64's
    run, plain, exact = _OPS[name]
    ra, rb = Running(a, abs(a) * 2.0**ka), Running(b, abs(b) * 2.0**kb)
    with np.errstate(all="ignore"):
        got = run(ra, rb)
        # the same numpy operation on arrays, as Running and the reference backend run it: numpy's array pow is a
        # SIMD loop and its scalar pow the C library's, which may differ in the last bit (both are within the 1 ulp
        # the bound allows)
        want_float = plain(np.array([a]), np.array([b]))[0]
    assert np.array_equal(got.value, want_float, equal_nan=True)
    with mpmath.workdps(60):
        xa = mpmath.mpf(a) + mpmath.mpf(ta) * mpmath.mpf(float(ra.bound))
        xb = mpmath.mpf(b) + mpmath.mpf(tb) * mpmath.mpf(float(rb.bound))
        try:
            truth = exact(xa, xb)
        except ZeroDivisionError:
            truth = mpmath.inf
        assume(not isinstance(truth, mpmath.mpc))  # an exact operand outside the domain: no exact result to bound
        assume(np.isfinite(float(got.value)) and np.isfinite(float(got.bound)))  # else nothing is claimed
        assert abs(mpmath.mpf(float(got.value)) - truth) <= mpmath.mpf(float(got.bound))


def _squarings(x: np.ndarray, times: int) -> np.ndarray:
    for _ in range(times):
        x = x * x
    return x


def test_a_whole_specular_exponent_below_two_to_the_sixteen_is_taken_by_squaring_and_one_at_it_by_pow():
    # the contract of renderers.formulas.algebra.specular_power (its docstring): the chapter's 32 and every whole exponent
    # below 2^16 as binary exponentiation, the same multiplications in numpy and numba; from 2^16 on, numpy's **.
    # A power of two is pure squarings, which differ from pow in the last bits for most cosines.
    x = np.random.default_rng(3).random(4096)
    near_one = 1.0 - np.arange(1, 4097) * 2.0**-50     # where x^(2^16) is neither 0 nor 1
    assert np.array_equal(algebra.specular_power(x, 32.0), _squarings(x, 5))
    assert not np.array_equal(_squarings(x, 5), x**32.0)
    assert np.array_equal(algebra.specular_power(near_one, 2.0**15), _squarings(near_one, 15))
    assert np.array_equal(algebra.specular_power(near_one, 2.0**16), near_one**2.0**16)
    assert not np.array_equal(_squarings(near_one, 16), near_one**2.0**16)
    # the cosine is clamped at 0 first, and a fractional exponent is pow's
    assert np.array_equal(algebra.specular_power(-x, 32.0), np.zeros_like(x))
    assert np.array_equal(algebra.specular_power(x, 31.5), x**31.5)
