"""The symbolic chamber renderer: assembly modes, NaN census, mask substitution."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from renderers import Effects, Scene, SceneError, render
from renderers import expressions as ex
from renderers.symbolic import Plan, compile_plan, derive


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
    # substitute every mask by 1 in the *shadowed* scene's own compiled chambers
    full = Plan.full(scene)
    ones = replace(full, shadow_tests=frozenset())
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


def test_the_predicate_in_the_compiled_code_is_the_theorem_s_three_signs():
    exprs = derive(Plan.full(Scene.default()), ex.raw_root)
    pred = exprs["shadowed_0_0_1"]
    assert isinstance(pred, sp.And) and len(pred.args) == 3
    # no square root at all: the predicate is polynomial in the staged near root t_0 ...
    assert not [a for a in pred.atoms(sp.Pow) if a.exp == sp.Rational(1, 2)]
    t0, _q0 = ex.stage_symbols(0)
    assert t0 in pred.free_symbols
    # ... and the only root is the camera's Delta, taken once by the hit stage
    roots = {a.base for a in sp.sympify(exprs["t_0"]).atoms(sp.Pow) if a.exp == sp.Rational(1, 2)}
    assert roots == {exprs["delta_0"]}
    assert exprs["q_0"] == sp.sqrt(exprs["delta_0"])


def test_compiled_functions_are_cached_per_structure_not_per_frame():
    compile_plan.cache_clear()
    render(Scene.default(), 8, method="symbolic")
    moved = Scene.default().scaled(2.0)
    render(moved, 8, method="symbolic")
    info = compile_plan.cache_info()
    assert info.misses == 1 and info.hits == 1


def test_an_unknown_assembly_is_a_scene_error():
    with pytest.raises(SceneError, match="unknown assembly 'heaviside'"):
        render(Scene.default(), 8, method="symbolic", assembly="heaviside")
