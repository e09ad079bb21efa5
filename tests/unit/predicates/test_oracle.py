"""The exact oracle: sign decisions in Q(sqrt d), ties, and arbitration."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from renderers import Scene, census, render
from renderers.audit.census import against_oracle
from renderers.predicates.exact import Oracle, Surd, sign_surd, sign_u_plus_root_minus_root

rationals = st.fractions(min_value=-100, max_value=100, max_denominator=1000)
squares = st.fractions(min_value=0, max_value=100, max_denominator=1000)


@given(rationals, rationals, squares)
def test_sign_surd_is_the_sign_of_a_plus_b_root_d(a, b, d):
    import mpmath
    with mpmath.workdps(80):
        v = mpmath.mpf(a.numerator) / a.denominator + mpmath.mpf(b.numerator) / b.denominator * mpmath.sqrt(
            mpmath.mpf(d.numerator) / d.denominator)
        expected = 0 if abs(v) < mpmath.mpf(10) ** -60 else (1 if v > 0 else -1)
    assert sign_surd(a, b, d) == expected


@given(rationals, squares, squares)
def test_sign_of_u_plus_root_p_minus_root_q(u, p, q):
    import mpmath
    with mpmath.workdps(80):
        v = (mpmath.mpf(u.numerator) / u.denominator + mpmath.sqrt(mpmath.mpf(p.numerator) / p.denominator)
             - mpmath.sqrt(mpmath.mpf(q.numerator) / q.denominator))
        expected = 0 if abs(v) < mpmath.mpf(10) ** -60 else (1 if v > 0 else -1)
    assert sign_u_plus_root_minus_root(u, p, q) == expected


@pytest.mark.parametrize("a, b, d, s", [
    (F(3), F(-1), F(9), 0),      # 3 - sqrt 9 is exactly zero: a tie, not a guess
    (F(-2), F(1), F(4), 0),
    (F(1), F(-1), F(2), -1),
    (F(0), F(0), F(5), 0),
])
def test_exact_zeros_are_exact(a, b, d, s):
    assert sign_surd(a, b, d) == s


@pytest.mark.parametrize("model", ["blinn", "phong"])
def test_the_oracle_agrees_with_both_renderers_on_a_small_default_frame_in_each_shading_model(model):
    # mutant: the oracle's staged square root passed as None would survive without this test: only phong's terms read it
    from dataclasses import replace

    from renderers.formulas.expressions import MODELS

    assert set(MODELS) == {"blinn", "phong"}
    scene = replace(Scene.default(), shading=replace(Scene.default().shading, model=model))
    o = render(scene, 32, method="exact")
    assert o.stats["tie_pixels"] == 0
    for method in ("numeric", "symbolic"):
        f = render(scene, 32, method=method)
        cmp = against_oracle(f, o)
        c = census(f, o, arbiter="exact")
        # every pixel where a renderer differs from the oracle is an arbitrated flip it lost
        assert cmp.wrong_chambers == c.flips == c.arbitration["b_right"] + c.arbitration["tie"]
        assert cmp.max_error_eps < 1e4
        assert np.array_equal(f.chambers, o.chambers)


@pytest.mark.parametrize("off", ["L1", "L2"])
def test_the_oracle_lights_by_every_enabled_light_whichever_light_is_disabled(off):
    # mutant: the oracle's light loop ending at a disabled light (break for continue) left L2 unlit
    # whenever L1 was off; only scenes with the last light disabled were rendered exactly
    from renderers.formulas.chambers import light_bit

    scene = Scene.default().toggled(disabled=[off])
    n = len(scene.spheres)
    o = render(scene, 24, method="exact")
    on = [light_bit(n, k) for k, li in enumerate(scene.lights) if li.enabled]
    lit = [int(np.count_nonzero(o.chambers & bit)) for bit in on]
    assert len(on) == 1 and lit[0] > 0, f"with {off} off, no pixel is lit by the other light ({lit})"
    dark = light_bit(n, [li.name for li in scene.lights].index(off))
    assert not np.any(o.chambers & dark), f"a pixel is lit by the disabled {off}"
    f = render(scene, 24, method="numeric")
    assert np.array_equal(f.chambers, o.chambers), f"{int(np.count_nonzero(f.chambers != o.chambers))} pixels differ"


def test_a_pixel_exactly_on_a_silhouette_is_reported_as_a_tie():
    # sphere A of radius 3 seen from e = 5: Delta_A(x, 0) = 225 - 16 x^2 = 0 at x = 15/4, a float
    scene = Scene(e=5.0, spheres=(Scene.default().spheres[0].__class__("A", (0.0, 0.0, 0.0), 3.0, (1, 0, 0)),))
    dec = Oracle(scene).decide(3.75, 0.0)
    assert dec.tie and dec.owner == 0
    off = Oracle(scene).decide(3.75 + 2**-40, 0.0)
    assert not off.tie and off.owner == -1


def test_census_labels_flips_by_the_boundary_they_lie_on():
    from renderers.audit.census import boundary_label
    s = Scene.default()
    assert boundary_label(s, 0, 13) == "silhouette A"
    assert boundary_label(s, 14, 13) == "order A|B"
    assert boundary_label(s, 13, 9) == "shadow on A from L1"
    assert boundary_label(s, 13, 1) == "shadow on A from L1+L2"


def _with_chambers(frame, changes: dict[tuple[int, int], int]):
    from dataclasses import replace

    codes = frame.chambers.copy()
    for (j, i), code in changes.items():
        codes[j, i] = code
    return replace(frame, chambers=codes)


def test_injected_flips_are_arbitrated_to_the_renderer_that_kept_the_exact_chamber():
    # mutant: swapping the census's verdicts (a_right <-> b_right) would survive every other test, because the shipped
    # scenes have no flips; here the flips are planted, and the oracle's verdict is known for each
    scene = Scene.default()
    numeric, symbolic = render(scene, 32, method="numeric"), render(scene, 32, method="symbolic")
    pixels = [(8, 20), (16, 16), (20, 9)]
    truth = [int(symbolic.chambers[p]) for p in pixels]
    wrong = {p: c ^ 0b100 if c else 1 for p, c in zip(pixels, truth, strict=True)}  # another light bit or a surface
    broken = _with_chambers(symbolic, wrong)
    c = census(numeric, broken)
    assert c.flips == 3 and c.arbitration == {"a_right": 3, "b_right": 0, "neither": 0, "tie": 0}, (
        f"planted wrong codes {wrong} in the second frame (the first keeps the exact ones {truth}), but the census "
        f"arbitrated {c.arbitration} with verdicts {c.flip_verdicts}")
    assert sorted(c.flip_verdicts["a_right"]) == sorted(pixels)
    c = census(broken, numeric)
    assert c.arbitration == {"a_right": 0, "b_right": 3, "neither": 0, "tie": 0}, (
        f"the same planted flips with the frames swapped: expected b_right 3, got {c.arbitration}")
    both = _with_chambers(numeric, {pixels[0]: (wrong[pixels[0]] ^ 0b1000)})
    c = census(both, _with_chambers(symbolic, {pixels[0]: wrong[pixels[0]]}))
    assert c.arbitration == {"a_right": 0, "b_right": 0, "neither": 1, "tie": 0}, (
        f"both frames wrong at {pixels[0]} (exact {truth[0]}): expected neither 1, got {c.arbitration}")


def test_a_flip_at_a_pixel_the_oracle_calls_a_tie_is_arbitrated_a_tie_whichever_frame_has_the_oracle_s_code():
    # the census's tie verdict was reached by no test (the shipped scenes have no flips on a tie).  A of radius 3
    # seen from e = 5 in a 5 x 5 frame: the pixel centres (0, +-3.75) and (+-3.75, 0) lie exactly on the silhouette
    # (Delta = 225 - 16 x^2 = 0), hit by convention and missed by a hair.  A miss planted at (2, 4) is a tie, in either
    # order of the frames; one planted at (1, 1), well inside, is arbitrated to the frame that kept the hit
    from renderers import Sphere

    scene = Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 3.0, (1.0, 0.0, 0.0)),), lights=())
    o = render(scene, 5, method="exact")
    assert o.stats["tie_pixels"] == 4 and bool(o.stats["ties"][2, 4]) and not o.stats["ties"][1, 1]
    numeric = render(scene, 5, method="numeric")
    assert np.array_equal(numeric.chambers, o.chambers)
    missed = _with_chambers(numeric, {(2, 4): 0, (1, 1): 0})
    for a, b, right in ((numeric, missed, "a_right"), (missed, numeric, "b_right")):
        c = census(a, b)
        want = {"a_right": 0, "b_right": 0, "neither": 0} | {"tie": 1, right: 1}
        assert c.flips == 2 and c.arbitration == want, f"planted misses at (2, 4), a tie, and (1, 1): {c.arbitration}"
        assert c.flip_verdicts["tie"] == [(2, 4)] and c.flip_verdicts[right] == [(1, 1)], c.flip_verdicts


@pytest.mark.parametrize("method", ["roots", "naive", "stable", "certified"])
def test_every_formulation_blocks_a_segment_exactly_tangent_to_the_blocker_as_exact_arithmetic_does(method):
    # mutant: the naive kernel's Delta_s >= 0 made strict would survive every other test.  The segment y = 1 from
    # (-2, 1, 0) to (2, 1, 0) touches the unit sphere at (0, 1, 0): a2 = 16, b2 = -8, c2 = 4, Delta_s = 0 in every
    # arithmetic, and f(1/2) = 0 with 1/2 in (0, 1), so Theorem 3.1 calls it blocked
    from renderers.predicates import shadow

    p, l, c, r = np.array([-2.0, 1.0, 0.0]), np.array([2.0, 1.0, 0.0]), np.zeros(3), 1.0
    assert shadow.exact_blocked(p, l, c, r) is True
    got = bool(shadow.blocked(p[None, :], l, c, np.float64(r), method=method)[0])
    assert got is True, f"{method}: a segment tangent to the blocker (Delta_s = 0 exactly) is called lit"
    # and a hair off the skin, on the far side: lit in every arithmetic
    p2, l2 = np.array([-2.0, 1.0 + 2.0**-40, 0.0]), np.array([2.0, 1.0 + 2.0**-40, 0.0])
    assert shadow.exact_blocked(p2, l2, c, r) is False
    assert not bool(shadow.blocked(p2[None, :], l2, c, np.float64(r), method=method)[0]), method


def _value(x, dps=80):
    import mpmath

    def mp(q):
        return mpmath.mpf(q.numerator) / q.denominator

    with mpmath.workdps(dps):
        return mp(x.a) + mp(x.b) * mpmath.sqrt(mp(x.d)) if isinstance(x, Surd) else mp(F(x))


@given(rationals, rationals, rationals, rationals, squares, st.one_of(rationals, st.integers(-5, 5)),
       st.sampled_from(["surd", "rational", "itself"]))
def test_surd_arithmetic_and_comparisons_are_those_of_the_real_numbers(a, b, a2, b2, d, q, other):
    # each operator of Q(sqrt d) against 80-digit mpmath, with equal operands among the cases (x against
    # itself, and a surd with b = 0 against its rational): a comparison that drops equality, or an operator
    # with a wrong sign, fails here
    import mpmath
    x = Surd(a, b, d)
    o = {"surd": Surd(a2, b2, d), "rational": q, "itself": x}[other]
    if other == "rational" and b == 0:
        x = Surd(F(q), F(0), d)  # equal values, one a surd
    with mpmath.workdps(80):
        xv, ov = _value(x), _value(o)
        tie = abs(xv - ov) < mpmath.mpf(10) ** -60
        assert (x < o) == (not tie and xv < ov) and (x > o) == (not tie and xv > ov), (x, o)
        assert (x <= o) == (tie or xv < ov) and (x >= o) == (tie or xv > ov), (x, o)
        for got, want in ((x + o, xv + ov), (x - o, xv - ov), (-x, -xv), (x * o, xv * ov)):
            assert abs(_value(got) - want) <= mpmath.mpf(10) ** -50 * (1 + abs(want)), (x, o, got)
        if not isinstance(o, Surd):
            for got, want in ((o + x, ov + xv), (o - x, ov - xv), (o * x, ov * xv)):
                assert abs(_value(got) - want) <= mpmath.mpf(10) ** -50 * (1 + abs(want)), (x, o, got)


def _tangent_from_the_second_light() -> Scene:
    """A pixel whose segment to L2 grazes B exactly: the image centre hits A at P = (0, 0, 1), and P -> L2 runs
    along +x, at distance 0.5 = r_B from B's centre (2, 0.5, 1): Delta_s = 0 in every arithmetic.  L1 is far
    from every boundary there."""
    from renderers import Light, Sphere

    return Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 1.0, (0.6, 0.2, 0.2)),
                                 Sphere("B", (2.0, 0.5, 1.0), 0.5, (0.2, 0.6, 0.2))),
                 lights=(Light((1.0, 0.3, 10.0), (1.0, 1.0, 1.0), "L1"), Light((4.0, 0.0, 1.0), (1.0, 1.0, 1.0), "L2")),
                 shading=Scene.default().shading)


def test_a_flip_is_within_rounding_exactly_where_the_bit_it_changes_is_decided_near_zero():
    # mutant: the census's light loop made to stop at the first light whose bit does not differ ('continue'
    # -> 'break') survived, and so did a broken surface pair ('lo, hi = None'): here each path is taken once
    from renderers.audit.census import flip_is_within_rounding
    from renderers.formulas.chambers import light_bit

    scene = _tangent_from_the_second_light()
    frame = render(scene, 33, method="exact")
    code = int(frame.chambers[16, 16])
    assert code == 1 | light_bit(2, 0) and frame.stats["ties"][16, 16], (
        f"the centre pixel should be on A, lit by L1 and exactly on L2's shadow boundary: code {code}")
    assert flip_is_within_rounding(scene, 33, 33, 16, 16, code, code ^ light_bit(2, 1)) is True, (
        "a flip of L2's bit, whose segment grazes B exactly, is not called within rounding")
    assert flip_is_within_rounding(scene, 33, 33, 16, 16, code, code ^ light_bit(2, 0)) is False, (
        "a flip of L1's bit, decided far from zero, is called within rounding")
    on_b = (code & ~0b11) | 2  # the same lights, surface B: A's and B's silhouettes are far from the centre
    assert flip_is_within_rounding(scene, 33, 33, 16, 16, code, on_b) is False


def test_census_and_oracle_comparisons_are_immutable_records_of_their_frames():
    import dataclasses

    from renderers.audit.census import against_oracle

    scene = Scene.default()
    numeric, exact = render(scene, 16, method="numeric"), render(scene, 16, method="exact")
    cmp = against_oracle(numeric, exact)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cmp.wrong_chambers = 0
    c = census(numeric, exact)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.flips = 0
    d = c.as_dict()
    assert d["size"] == [16, 16] and d["flips"] == c.flips, d
    # the ledger's JSON (symrender census --json): each field under its own name
    assert d == {"methods": ["numeric", "exact"], "size": [16, 16], "interior_pixels": c.interior_pixels,
                 "interior_max": c.interior_max, "interior_max_eps": c.interior_max / np.finfo(np.float64).eps,
                 "interior_nan": c.interior_nan, "flips": c.flips, "flips_by_boundary": c.flips_by_boundary,
                 "arbitration": c.arbitration}, d
    assert cmp.as_dict() == {"method": "numeric", "wrong_chambers": cmp.wrong_chambers, "ties": cmp.ties,
                             "max_abs_error": cmp.max_abs_error, "max_error_eps": cmp.max_error_eps}, cmp.as_dict()


@pytest.mark.parametrize(("signs", "tie"), [
    ((0, -1, 1), True),    # Delta_s = 0, b2 < 0, a2 + b2 > 0: tangent, blocked; Delta_s < 0 would light it
    ((0, 1, 1), False),    # b2 > 0: lit whatever the sign of Delta_s
    ((1, 0, 1), True),     # b2 = 0: lit, and b2 < 0 would shadow it
    ((1, -1, 0), True),    # a2 + b2 = 0: lit, and a2 + b2 > 0 would shadow it
    ((-1, 0, 0), False),   # Delta_s < 0: lit whatever b2 and a2 + b2 are
    ((0, 0, 0), True),
    ((1, -1, 1), False),   # no zero: no tie
])
def test_a_shadow_decision_is_a_tie_exactly_when_resolving_its_zero_signs_could_change_it(signs, tie):
    from renderers.predicates.exact import _predicate_tie

    assert _predicate_tie(signs) is tie, f"signs (Delta_s, b2, a2 + b2) = {signs}"


def test_the_near_root_is_minus_b_minus_root_delta_over_a_for_a_not_one():
    from renderers.formulas.algebra import Quadratic, near_root

    # a t^2 + 2 b t + c with a = 2, b = -3, c = 4: Delta = b^2 - a c = 1, roots (3 -+ 1) / 2 = 1 and 2
    q = Quadratic(2.0, -3.0, 4.0)
    assert near_root(q, 1.0) == 1.0 and q.a * 1.0 + 2 * q.b + q.c == 0


def test_the_oracle_shows_a_progress_bar_when_asked_hides_it_when_told_and_decides_by_the_terminal_otherwise(capsys):
    from renderers.predicates.exact import _progress

    items = list(range(3000))
    assert _progress(items, False, "exact") is items and _progress(items[:1999], True, "exact") == items[:1999]
    shown = _progress(items, True, "exact")
    assert shown.disable is False and list(shown) == items
    err = capsys.readouterr().err
    assert "exact" in err  # drawn on stderr
    # and cleared when done (its last write blanks the line), so the rest of the output reads as if it had not been
    assert err.endswith("\r") and err.rsplit("\r", 2)[-2].strip() == "", repr(err[-120:])
    auto = _progress(items, None, "exact")  # no terminal under pytest's capture: hidden
    assert auto.disable is True and list(auto) == items


def test_the_oracle_s_bar_starts_at_2000_pixels_and_names_the_oracle(capsys):
    # mutant: the bar's label rewritten and its threshold moved to 2001 would survive without this test.  From 2000 items the
    # bar is drawn (tqdm), below it the items pass through; oracle_pixels labels its bar "exact oracle"
    from renderers import Sphere
    from renderers.predicates.exact import _progress, oracle_pixels

    items = list(range(2000))
    assert _progress(items[:1999], True, "x") == items[:1999]
    bar = _progress(items, True, "x")
    assert bar is not items and bar.total == 2000 and list(bar) == items
    capsys.readouterr()
    scene = Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 1.0, (1.0, 0.0, 0.0)),), lights=())
    codes, _ties, _ = oracle_pixels(scene, 50, 40, [(j, i) for j in range(40) for i in range(50)], progress=True)
    assert codes.shape == (2000,) and 0 < int(codes.sum()) < 2000
    err = capsys.readouterr().err
    assert "\rexact oracle:   0%|" in err, repr(err[:200])


def test_the_oracle_s_quantities_at_a_hit_point_of_exact_coordinates_are_the_ones_worked_by_hand():
    # mutant: the quantity a2 + b2 given as a2 - b2 would survive without this test.  The central ray from e = 5 meets A (unit,
    # at the origin) at P = (0, 0, 1) exactly (Delta_A = 25, t = 4/5).  To L = (4, 0, 6) past B = (3, 0, -3),
    # r = 1/2: d = L - P = (4, 0, 5) and f = P - C_B = (-3, 0, 4), so a2 = 41, b2 = f.d = 8, a2 + b2 = 49 and
    # Delta_s = b2^2 - a2 (|f|^2 - r^2) = 64 - 41 * 24.75 = -950.75
    from renderers import Light, Sphere

    white = (1.0, 1.0, 1.0)
    scene = Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 1.0, white), Sphere("B", (3.0, 0.0, -3.0), 0.5, white)),
                  lights=(Light((4.0, 0.0, 6.0), white, "L1"),))
    assert scene.violations() == []
    got = {k: float(v) for k, v in Oracle(scene).quantities(0.0, 0.0, 0).items()}
    assert got == {("delta", 0): 25.0, ("delta", 1): -218.75, ("delta_s", 0, 1): -950.75, ("b2", 0, 1): 8.0,
                   ("ab", 0, 1): 49.0}, got


def test_where_two_near_hits_coincide_the_pixel_is_a_tie_kept_by_the_first_listed_sphere():
    # disjointness dropped (as 3.3's necessity case drops it): spheres at (-+3, 0, -10) of radius 5 cross on
    # the circle x = 0, y^2 + (z + 10)^2 = 16, and the central ray enters both at (0, 0, -6), transversally
    sphere = Scene.default().spheres[0].__class__
    scene = Scene(e=5.0, spheres=(sphere("A", (-3.0, 0.0, -10.0), 5.0, (1, 0, 0)),
                                  sphere("B", (3.0, 0.0, -10.0), 5.0, (0, 1, 0))))
    dec = Oracle(scene).decide(0.0, 0.0)
    assert (dec.tie, dec.owner) == (True, 0), dec
    # a hair to the right, B's hit is the nearer one, and decided
    right = Oracle(scene).decide(2.0**-20, 0.0)
    assert (right.tie, right.owner) == (False, 1), right


def test_the_census_s_interior_maximum_is_the_largest_difference_where_the_chambers_agree_and_skips_nan():
    from dataclasses import replace as swap
    a = render(Scene.default(), 16, method="numeric")
    image = a.image.copy()
    agree = np.argwhere(a.chambers == a.chambers)  # every pixel: the chambers are a's own
    (i, j), (k, m) = agree[37], agree[100]
    image[i, j, 1] += 2.0**-20
    image[k, m, 0] = np.nan  # a NaN pixel is counted apart, not taken as the maximum
    c = census(a, swap(a, image=image), arbiter=None)
    assert (c.interior_max, c.interior_nan) == (2.0**-20, 1), c


def _small_sphere_in_front() -> Scene:
    """B (r = 1/4) straight in front of A (r = 1) on the camera's axis: the centre pixel's ray hits both, each
    with a discriminant below 1 once the scene is normalized."""
    from renderers import Light, Sphere

    return Scene(e=5.0, spheres=(Sphere("A", (0.0, 0.0, 0.0), 1.0, (0.6, 0.2, 0.2)),
                                 Sphere("B", (0.0, 0.0, 2.0), 0.25, (0.2, 0.6, 0.2))),
                 lights=(Light((1.0, 0.3, 10.0), (1.0, 1.0, 1.0), "L1"),), shading=Scene.default().shading)


def test_the_oracle_gives_the_depth_difference_of_every_pair_of_hit_spheres_small_discriminants_included():
    # mutant: the oracle's order quantity kept only where Delta >= 1 would survive without this test.  On the axis the near hits
    # are the spheres' front poles, at t_k = (e - z_k - r_k) / e along d = (0, 0, -e)
    scene = _small_sphere_in_front().normalized()
    q = Oracle(scene).quantities(0.0, 0.0, 1)
    assert 0 < q[("delta", 0)] < 1 and 0 < q[("delta", 1)] < 1, {k: float(v) for k, v in q.items()}
    t = [(F(scene.e) - F(s.center[2]) - F(s.radius)) / F(scene.e) for s in scene.spheres]
    assert ("order", 0, 1) in q, f"no depth difference for two hit spheres: keys {sorted(q)}"
    assert q[("order", 0, 1)] == _value(t[0] - t[1]), (float(q[("order", 0, 1)]), float(t[0] - t[1]))


def test_a_flip_between_two_surfaces_is_within_rounding_where_their_depths_are_within_their_radii(monkeypatch):
    # mutant: the census's depth-order check made to look up no key would survive without this test.  Between disjoint spheres
    # the depth gap is at least the front sphere's chord 2 sqrt(Delta) / a, so with the true radii the discriminant
    # check decides first; the order check is tested here with the discriminants' radii set to 0 and each depth's to
    # a share of the gap: within rounding exactly when the gap is at most SAFETY times their sum
    import importlib

    from renderers.effects.rounding import SAFETY, CameraRadii

    census = importlib.import_module("renderers.audit.census")  # the module (the package's `census` is its function)
    scene = _small_sphere_in_front()
    frame = render(scene, 33, method="exact")
    on_b = int(frame.chambers[16, 16])
    on_a = (on_b & ~0b11) | 1
    assert on_b & 0b11 == 2 and not frame.stats["ties"][16, 16], f"the centre pixel should be on B: code {on_b}"
    assert census.flip_is_within_rounding(scene, 33, 33, 16, 16, on_a, on_b) is False, (
        "a flip between A and B far from both silhouettes is called within rounding")
    gap = 0.25  # t_A - t_B on the axis, normalized (the test above)
    real = census.camera_radii
    for factor, within in ((1.25, True), (1.0, True), (0.8, False)):
        share = factor / (2 * SAFETY)  # SAFETY * (rho_A + rho_B) = factor * gap

        def radii(scene_, k, x, y, share=share):
            r = real(scene_, k, x, y)
            return CameraRadii(r.b, r.delta, np.zeros_like(r.rho_delta), r.t, np.full_like(r.rho_t, share * gap))
        monkeypatch.setattr(census, "camera_radii", radii)
        assert census.flip_is_within_rounding(scene, 33, 33, 16, 16, on_a, on_b) is within, (
            f"SAFETY x the depth radii = {factor} x the gap: the flip should {'' if within else 'not '}be within "
            "rounding")
