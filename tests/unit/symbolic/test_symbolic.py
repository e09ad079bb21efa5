"""The symbolic chamber renderer: assembly modes, NaN census, mask substitution, compile-once backends."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from renderers import InvalidArgument, Light, Scene, Sphere, render
from renderers.effects.analysis import analyse
from renderers.formulas import expressions as ex
from renderers.scene.model import Effects
from renderers.symbolic import fused


def test_raw_assembly_poisons_pixels_the_other_surface_owns():
    """Seed Cell 7a: 0 * NaN from I_B lands on pixels that belong to sphere A."""
    f = render(Scene.default(), 64, method="symbolic", assembly="raw")
    ok = render(Scene.default(), 64, method="symbolic")
    nan = np.isnan(f.image).any(axis=-1)
    on_a = ok.chambers & 3 == 1
    assert f.stats["nan_pixels"] == int(nan.sum()) > 0
    assert f.stats["nan_on_surface"] == int((nan & (ok.chambers > 0)).sum()) > 0
    assert (nan & on_a).any(), "no NaN on A's pixels: the cross-chamber poisoning did not happen"


@pytest.mark.parametrize("assembly", ["select", "regularized"])
def test_select_and_regularized_assembly_yield_no_nan(assembly):
    f = render(Scene.default(), 64, method="symbolic", assembly=assembly)
    assert f.stats["nan_pixels"] == 0
    assert not np.isnan(f.image).any()


def test_the_three_assemblies_agree_where_raw_is_finite():
    frames = {a: render(Scene.default(), 48, method="symbolic", assembly=a) for a in ("select", "regularized", "raw")}
    np.testing.assert_array_equal(frames["select"].chambers, frames["regularized"].chambers)
    np.testing.assert_array_equal(frames["select"].chambers, frames["raw"].chambers)
    finite = ~np.isnan(frames["raw"].image)
    # regularization changes nothing where Delta >= 0: sqrt(max(v, 0)) == sqrt(v) bit for bit
    np.testing.assert_array_equal(frames["select"].image, frames["regularized"].image)
    np.testing.assert_array_equal(frames["select"].image[finite], frames["raw"].image[finite])


def test_shadows_off_is_every_mask_substituted_by_one():
    """Seed §4 'try this' 1: the shadow lifts; the symbolic path substitutes mask -> 1."""
    scene = Scene.default()
    off = replace(scene, effects=Effects(shadows=False))
    lifted = render(off, 64, method="symbolic")
    # substitute every mask by 1 in the *shadowed* scene's own plan
    ones = analyse(scene).plan.with_shadows([])
    substituted = render(scene, 64, method="symbolic", plan=ones)
    np.testing.assert_array_equal(lifted.chambers, substituted.chambers)
    np.testing.assert_array_equal(lifted.image, substituted.image)
    # and the lift is real: the shadowed frame differs, only where a mask was 0
    shadowed = render(scene, 64, method="symbolic")
    changed = (shadowed.image != lifted.image).any(axis=-1)
    assert changed.any()
    all_lit = (shadowed.chambers & 12) == 12
    assert not (changed & all_lit).any()
    # and the numeric renderer lifts the same shadow
    np.testing.assert_array_equal(render(off, 64, method="numeric").chambers, lifted.chambers)


def test_the_predicate_the_renderers_run_is_the_theorem_s_three_signs():
    gens = {g.name: g for g in ex.generated()}
    (pred,) = gens["shadowed_naive"].outputs
    assert isinstance(pred, sp.And) and len(pred.args) == 3
    # no square root at all: the predicate is polynomial in the point, the light and the blocker
    assert not [a for a in pred.atoms(sp.Pow) if a.exp.is_Rational and a.exp.q == 2]
    # and the camera hit's only root is the root of its Delta, taken once and passed on as q
    delta, t, q = gens["camera_hit"].outputs
    assert {a.base for a in sp.sympify(t).atoms(sp.Pow) if a.exp == sp.Rational(1, 2)} == {delta}
    assert q == sp.sqrt(delta)
    assert ex.q_staged in gens["light_terms_phong"].args and ex.t_staged in gens["hit_point"].args


def _scenes():
    base = Scene.default()
    yield base
    yield base.scaled(2.0)                                                    # moved numbers
    yield replace(base, lights=base.lights[:1])                               # another cull
    yield replace(base, shading=replace(base.shading, ks=0.0, model="phong"))  # no specular, other model
    yield replace(base, effects=Effects(shadows=False))
    yield replace(base, spheres=(*base.spheres, Sphere("C", (-1.6, 0.0, 0.5), 0.3, (0.2, 0.7, 0.2))),
                  lights=(*base.lights, Light((0.0, -6.0, 9.0), (0.3, 0.3, 0.9), "L3")))


def test_no_scene_size_or_cull_compiles_anything_after_the_first_frame():
    """The kernel is generic; moving a sphere, culling an effect or resizing never recompiles."""
    render(Scene.default(), 8, method="symbolic")  # compiles or loads the kernel once
    signatures = list(fused._kernel.signatures)
    assert len(signatures) == 1
    for scene in _scenes():
        for size, cull in ((17, True), (40, False)):
            frame = render(scene, size, method="symbolic", cull=cull)
            assert frame.backend == "fused" and frame.stats["compile_seconds"] == 0.0
    assert list(fused._kernel.signatures) == signatures


def test_the_default_backend_is_the_fused_one_and_equals_the_reference_bit_for_bit():
    a = render(Scene.default(), 96, method="symbolic")
    b = render(Scene.default(), 96, method="symbolic", backend="numpy")
    assert (a.backend, b.backend) == ("fused", "numpy")
    np.testing.assert_array_equal(a.chambers, b.chambers)
    np.testing.assert_array_equal(a.image, b.image)


def test_options_the_fused_backend_cannot_run_fall_back_to_numpy_under_auto():
    assert all(render(Scene.default(), 16, method="symbolic", shadow=test).backend == "fused"
               for test in ("roots", "naive", "stable", "certified"))
    f = render(Scene.default(), 16, method="symbolic", assembly="raw")
    assert f.backend == "numpy"
    with pytest.raises(InvalidArgument, match="fused backend implements select assembly only"):
        render(Scene.default(), 16, method="symbolic", assembly="regularized", backend="fused")


@pytest.mark.parametrize("options, words", [
    ({"assembly": "heaviside"}, "unknown assembly 'heaviside'"),
    ({"shadow": "sturm"}, "unknown shadow test 'sturm'"),
    ({"backend": "gpu"}, "unknown backend 'gpu'"),
    ({"cull": "no"}, "cull must be True or False"),
    ({"plan": "garbage"}, "plan must be a renderers.effects.plan.Plan"),
])
def test_a_bad_option_is_the_project_s_error_naming_it(options, words):
    with pytest.raises(InvalidArgument, match=words):
        render(Scene.default(), 8, method="symbolic", **options)


def test_the_light_terms_refuse_a_shading_model_the_chapter_does_not_have():
    hit = ex.camera_hit(ex.sphere(0))
    with pytest.raises(ValueError, match=r"^unknown shading model 'cook-torrance'$"):
        ex.light_terms(hit, ex.light(0).position, "cook-torrance")


def test_the_symbolic_scene_is_real_with_positive_radii_so_roots_of_squares_simplify():
    # the derivations (3.1's stable forms, 3.4's conic) rely on it: sqrt(r^2) = r, sqrt(c^2) = |c|, conj(c) = c
    spheres = [ex.SPHERE, ex.BLOCKER, ex.sphere(2)]
    coords = [*ex.LIGHT.params, *ex.POINT, *(c for s in spheres for c in s.center)]
    assert all(c.is_real for c in coords) and all(s.radius.is_positive for s in spheres)
    assert [sp.sqrt(c**2) for c in coords] == [sp.Abs(c) for c in coords]
    assert [sp.conjugate(c) for c in coords] == coords
    assert [sp.sqrt(s.radius**2) for s in spheres] == [s.radius for s in spheres]
