"""The shadow and hit tests in their formulations, against exact arithmetic on every hard family.

* ``certified`` is never wrong, on Hypothesis draws (steered by ``target``
  towards the boundary) and on the fixed populations the accuracy table uses;
* ``stable`` is wrong only where a value lies inside its stated error bound;
* the certified filter's error bounds (both stages) hold, checked in exact rationals;
* ``naive`` is measurably wrong on grazing segments (the demonstration stays true);
* power-of-two scaling changes no answer of any method;
* the camera's hit test and ordering sign, and the stable near root within its bound.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings, target
from hypothesis import strategies as st

from renderers.effects.rounding import Running
from renderers.formulas import algebra, floats
from renderers.predicates import shadow, visibility
from tests._budget import batch_size, examples
from theorems.inputs import families
from theorems.inputs.families import RTG_DISTANCES, SHADOW_FAMILIES, population, shadow_cases


def exact_values(p, l, c, r):
    P, L, C = ([Fraction(float(v)) for v in x] for x in (p, l, c))
    R = Fraction(float(r))
    d = [L[i] - P[i] for i in range(3)]
    f = [P[i] - C[i] for i in range(3)]
    g = [L[i] - C[i] for i in range(3)]
    a2 = sum(v * v for v in d)
    b2 = sum(f[i] * d[i] for i in range(3))
    c2 = sum(v * v for v in f) - R * R
    return b2 * b2 - a2 * c2, b2, sum(g[i] * d[i] for i in range(3))


def closeness(p, l, c, r) -> float:
    """-log10 of |Delta_s| relative to its scale: large near the boundary (for hypothesis.target)."""
    delta, _b, _ab = exact_values(p, l, c, r)
    _vals, errs = shadow.stable_terms(np.asarray(p), l, c, r)
    scale = float(errs[0]) / shadow.FILTER_GAMMA
    if delta == 0 or scale == 0:
        return 20.0
    return min(20.0, -math.log10(abs(float(delta)) / scale + 1e-300))


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_certified_is_never_wrong_on_any_family(family):
    @settings(max_examples=examples(0.2, 20))
    @given(shadow_cases(family))
    def prop(case):
        p, l, c, r = case
        target(closeness(p, l, c, r), label="closeness to the boundary")
        assert bool(shadow.blocked(p, l, c, r, method="certified")) == shadow.exact_blocked(p, l, c, r)

    prop()
    batch = population(family, batch_size(400), seed=11)
    got = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="certified")
    truth = np.array([shadow.exact_blocked(*batch.row(i)) for i in range(len(batch))])
    np.testing.assert_array_equal(got, truth)


def exact_answers(p, l, c, r) -> tuple[bool, int]:
    """Blocked and sign(Delta_s) from :func:`exact_values`, this module's own Fraction arithmetic."""
    delta, b2, ab = exact_values(p, l, c, r)
    return bool(delta >= 0 and b2 < 0 and ab > 0), (delta > 0) - (delta < 0)


#: any finite double, subnormals included, of either sign
ANY_DOUBLE = st.floats(allow_nan=False, allow_infinity=False)


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_exact_fallback_in_scaled_integers_answers_as_fraction_arithmetic_on_every_family(family):
    # the certified predicate's last stage runs the one formula on integers (every input times one power of two):
    # the same answers as rationals, where the hard families put Delta_s, b2 and a2 + b2 at or near zero
    @settings(max_examples=examples(0.2, 20))
    @given(shadow_cases(family))
    def prop(case):
        assert (shadow.exact_blocked(*case), shadow.exact_delta_sign(*case)) == exact_answers(*case)

    prop()
    batch = population(family, batch_size(300), seed=13)
    for i in range(len(batch)):
        assert (shadow.exact_blocked(*batch.row(i)), shadow.exact_delta_sign(*batch.row(i))) == \
            exact_answers(*batch.row(i)), batch.row(i)


@settings(max_examples=examples(0.5, 50))
@given(st.lists(ANY_DOUBLE, min_size=9, max_size=9), ANY_DOUBLE)
@example([5e-324, 0.0, 0.0, 0.0, 0.0, 1e308, 0.0, 0.0, 1e300], 1e300)    # the two ends of the double range
@example([1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0], 1.0)           # a segment tangent to the sphere: Delta_s = 0
@example([3.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0)           # through the centre
@example([2.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0)            # Delta_s = 1 exactly, in integers
def test_the_exact_fallback_in_scaled_integers_answers_as_fraction_arithmetic_across_the_double_range(v, r):
    p, l, c = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9])
    assert (shadow.exact_blocked(p, l, c, r), shadow.exact_delta_sign(p, l, c, r)) == exact_answers(p, l, c, r)


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_certified_error_bound_holds_in_exact_arithmetic(family):
    batch = population(family, batch_size(300), seed=12)
    vals, errs = shadow.stable_terms(batch.p, batch.l, batch.c, batch.r)
    for i in range(len(batch)):
        exact = exact_values(*batch.row(i))
        for k in range(3):
            if not np.isfinite(vals[i, k]):
                continue
            assert abs(Fraction(float(vals[i, k])) - exact[k]) <= Fraction(float(errs[i, k])), (family, i, k)


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_first_stage_error_bound_holds_in_exact_arithmetic(family):
    batch = population(family, batch_size(300), seed=20)
    vals, errs, sane = shadow.stage1_terms(batch.p, batch.l, batch.c, batch.r)
    assert sane.mean() > 0.5  # the range guard leaves most cases to the bound under test
    for i in np.flatnonzero(sane):
        exact = exact_values(*batch.row(i))
        for k in range(3):
            assert abs(Fraction(float(vals[i, k])) - exact[k]) <= Fraction(float(errs[i, k])), (family, i, k)


def _running(batch) -> list[Running]:
    """The inputs P, L, C, r as exact floats (bound 0) for a running error analysis."""
    return ([Running(batch.p[:, k]) for k in range(3)] + [Running(batch.l[:, k]) for k in range(3)]
            + [Running(batch.c[:, k]) for k in range(3)] + [Running(batch.r)])


def first_stage_needs(batch) -> tuple[np.ndarray, np.ndarray]:
    """How much of stage 1's threshold e each case's rigorous error bound uses, for Delta_s and the dot products.

    The running analysis (:class:`renderers.effects.rounding.Running`) runs ``_stage1_terms``'
    own operations and bounds each result's distance from its exact value.
    Stage 1 accepts Delta_s past e, and a dot product m where fl(m s) > e, so
    where m s (1 + u) > e: sound exactly when e >= bound(Delta_s) and e >= bound(m) s (1 + u).
    Returns those two ratios (<= 1 is sound), where e is finite.
    """
    delta, b2, ab, s, e = shadow._stage1_terms.py_func(*_running(batch))
    finite = np.isfinite(e.value)
    dots = np.maximum(b2.bound, ab.bound) * s.value * (1 + floats.U)
    return delta.bound[finite] / e.value[finite], dots[finite] / e.value[finite]


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_first_stage_threshold_covers_a_running_error_analysis_of_its_own_operations(family):
    batch = population(family, batch_size(2000), seed=21)
    delta, b2, ab, s, e = shadow._stage1_terms.py_func(*_running(batch))
    for i in np.flatnonzero(np.isfinite(e.value)):
        e_q, s_q = Fraction(float(e.value[i])), Fraction(float(s.value[i]))
        assert e_q >= Fraction(float(delta.bound[i])), \
            f"{family} row {i}: stage 1's e = {e.value[i]:.3e} is below Delta_s's rigorous bound {delta.bound[i]:.3e}"
        for name, q in (("b2", b2), ("a2 + b2", ab)):
            assert e_q >= Fraction(float(q.bound[i])) * s_q * (1 + Fraction(1, 2**53)), \
                (f"{family} row {i}: stage 1's e / (s (1 + u)) = {e.value[i] / s.value[i]:.3e} is below {name}'s "
                 f"rigorous bound {q.bound[i]:.3e}")


def test_the_first_stage_constant_has_no_room_to_be_halved_or_doubled():
    """STAGE1_K is what the derivation needs: on the hard families the running bounds use 60 to 100% of e.

    Below 50% a halved constant would pass every soundness check; the dot
    products' rigorous bounds reach about 79% here (the derivation's
    Cauchy-Schwarz step costs the rest).
    """
    worst = {}
    for family in sorted(SHADOW_FAMILIES):
        d, m = first_stage_needs(population(family, batch_size(2000), seed=21))
        worst[family] = max(d.max(), m.max())
    assert max(worst.values()) <= 1.0
    assert min(worst.values()) >= 0.6, f"stage 1's threshold is looser than its derivation needs: {worst}"


def test_stage_one_decides_nearly_every_case_away_from_the_boundary_either_way():
    """Its witness decides "blocked" and "not blocked" alike: on the families whose segments are not grazing, at
    most 0.1% go on to stage 2 (none at the ci size), whichever answer they have."""
    answers = []
    for family in ("extreme-scale", "generic", "light-skin", "receiver-skin", "tangent-end"):
        batch = population(family, batch_size(20000), seed=23)
        stats: dict[str, int] = {}
        answers.append(shadow.certified(batch.p, batch.l, batch.c, batch.r, stats=stats))
        assert stats["refined"] <= 1e-3 * len(batch), f"{family}: stage 1 left {stats['refined']} of {len(batch)} undecided"
    blocked = np.concatenate(answers).mean()
    assert 0.1 < blocked < 0.9, f"the populations should hold both answers ({blocked:.0%} blocked)"


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_second_stage_bounds_cover_a_running_error_analysis_and_use_most_of_themselves(family):
    """Stage 2's bounds (FILTER_GAMMA for Delta_s, DOT_GAMMA for the dot products) against a running analysis
    of algebra.stable_terms, the formula its kernels compile: sound at every case, and each tight enough
    that the analysis needs more than half of it somewhere (so a halved constant fails here)."""
    batch = population(family, batch_size(2000), seed=22)
    x = _running(batch)
    st = algebra.stable_terms(tuple(x[0:3]), tuple(x[3:6]), tuple(x[6:9]), x[9])
    vals, errs = shadow.stable_terms(batch.p, batch.l, batch.c, batch.r)
    for k, (name, q) in enumerate((("Delta_s", st.delta_s), ("b2", st.b2), ("a2 + b2", st.ab))):
        assert np.array_equal(q.value, vals[:, k], equal_nan=True)  # the analysis ran the very operations
        ok = np.isfinite(errs[:, k]) & np.isfinite(q.bound)
        used = q.bound[ok] / errs[ok, k]
        bad = np.flatnonzero(used > 1)
        assert bad.size == 0, f"{family}: stage 2's bound on {name} is below its rigorous bound at rows {bad[:5]}"
        if family != "tiny-distant" or k:  # there Delta_s's terms are dominated by the underflow term
            assert used.max() > 0.5, f"{family}: stage 2's bound on {name} has room to be halved ({used.max():.2f})"


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_stable_is_wrong_only_inside_its_error_bound(family):
    batch = population(family, batch_size(2000), seed=13)
    got = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="stable")
    truth = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="certified")
    vals, errs = shadow.stable_terms(batch.p, batch.l, batch.c, batch.r)
    wrong = np.flatnonzero(got != truth)
    inside = (np.abs(vals) <= errs).any(axis=-1)
    assert inside[wrong].all(), f"stable wrong outside its bound at rows {wrong[~inside[wrong]][:5]}"


def test_naive_is_measurably_wrong_on_grazing_segments():
    batch = population("grazing", batch_size(4000), seed=14)
    truth = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="certified")
    naive = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="naive")
    stable = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method="stable")
    naive_wrong, stable_wrong = int((naive != truth).sum()), int((stable != truth).sum())
    assert naive_wrong > 0, "the naive three signs no longer fail on grazing segments"
    assert stable_wrong < naive_wrong


@pytest.mark.parametrize("method", shadow.METHODS)
def test_power_of_two_scaling_changes_no_answer(method):
    batch = population("generic", batch_size(3000), seed=15)
    base = shadow.blocked(batch.p, batch.l, batch.c, batch.r, method=method)
    for k in (-60, -17, 1, 33, 60):
        f = 2.0**k
        scaled = shadow.blocked(batch.p * f, batch.l * f, batch.c * f, batch.r * f, method=method)
        np.testing.assert_array_equal(base, scaled)


@pytest.mark.parametrize("family", sorted(families.CAMERA_FAMILIES))
def test_the_certified_hit_test_is_exact_on_camera_families(family):
    batch = population(family, batch_size(1500), seed=16)
    got = shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method="certified")
    truth = np.array([shadow.exact_delta_sign(*batch.row(i)) for i in range(len(batch))])
    np.testing.assert_array_equal(got, truth)


@settings(max_examples=examples(0.1, 20))
@given(families.camera_cases("camera-tiny-far"))
@example(families.build("camera-tiny-far", [[0.1, 0, 0.5, 0.5, 0, 0, 0, 0, 0, 0]]).row(0))  # 100 radii
@example(families.build("camera-tiny-far", [[0.3, 0, 0.5, 0.5, 0, 0, 0, 0, 0, 0]]).row(0))  # 200 radii
@example(families.build("camera-tiny-far", [[0.5, 0, 0.5, 0.5, 0, 0, 0, 0, 0, 0]]).row(0))  # 2000 radii
@example(families.build("camera-tiny-far", [[0.7, 0, 0.5, 0.5, 0, 0, 0, 0, 0, 0]]).row(0))  # 4100 radii (RTG ch. 7)
def test_a_unit_sphere_far_down_the_ray_is_seen_exactly(case):
    p, l, c, r = case
    assert int(shadow.delta_sign(p, l, c, r, method="certified")) == shadow.exact_delta_sign(p, l, c, r)


def test_float32_naive_loses_a_unit_sphere_4100_radii_away():
    """Ray Tracing Gems ch. 7: in float32 the far sphere's discriminant is rounding noise."""
    u = np.random.default_rng(17).random((batch_size(400), families.K))
    u[:, 0] = 0.7  # the 4100-radii distance
    u[:, 4] = u[:, 4] * 0.25  # rays within half a radius of the centre: all true hits
    b = families.build("camera-tiny-far", u)
    truth = shadow.delta_sign(b.p, b.l, b.c, b.r, method="certified")
    assert (truth > 0).all()
    f32 = [a.astype(np.float32) for a in (b.p, b.l, b.c, b.r)]
    naive32 = shadow.delta_sign(*f32, method="naive")
    stable32 = shadow.delta_sign(*f32, method="stable")
    assert (naive32 != truth).mean() > 0.2
    assert (stable32 != truth).mean() < (naive32 != truth).mean()
    assert RTG_DISTANCES[3] == 4100.0


@pytest.mark.parametrize("family", ["camera-generic", "camera-tiny-far"])
def test_the_stable_near_root_is_within_its_stated_bound(family):
    import mpmath

    b = population(family, batch_size(300), seed=18)
    e, x, y = b.p[:, 2], b.l[:, 0], b.l[:, 1]
    hits = shadow.delta_sign(b.p, b.l, b.c, b.r) > 0
    assert hits.sum() > 50
    t = visibility.near_root(e, x, y, b.c, b.r)
    bound = visibility.near_root_error_bound(e, x, y, b.c, b.r)
    with mpmath.workdps(60):
        for i in np.flatnonzero(hits):
            E, X, Y = (mpmath.mpf(float(v)) for v in (e[i], x[i], y[i]))
            C = [mpmath.mpf(float(v)) for v in b.c[i]]
            f = [-C[0], -C[1], E - C[2]]
            d = [X, Y, -E]
            aq = sum(v * v for v in d)
            bb = sum(f[k] * d[k] for k in range(3))
            cc = sum(v * v for v in f) - mpmath.mpf(float(b.r[i])) ** 2
            t_true = (-bb - mpmath.sqrt(bb * bb - aq * cc)) / aq
            assert abs(t[i] - t_true) <= 2 * bound[i] * abs(t_true), (family, i)


def test_the_certified_order_matches_the_exact_order_on_nearly_touching_spheres():
    rng = np.random.default_rng(19)
    e = 6.0
    # two unit spheres one behind the other on the optical axis, 1e-12 apart: every pixel near the axis
    # sees both, and the order is the exact one
    c1, c2 = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, -2.0 - 1e-12])
    x = rng.uniform(-0.3, 0.3, batch_size(300))
    y = rng.uniform(-0.3, 0.3, batch_size(300))
    both = (visibility.hit_sign(e, x, y, c1, 1.0) > 0) & (visibility.hit_sign(e, x, y, c2, 1.0) > 0)
    assert both.sum() > 100
    stats: dict = {}
    got = visibility.order_sign(e, x[both], y[both], c1, 1.0, c2, 1.0, stats=stats)
    truth = [visibility.exact_order_sign(e, xi, yi, c1, 1.0, c2, 1.0) for xi, yi in zip(x[both], y[both], strict=True)]
    np.testing.assert_array_equal(got, truth)
    assert (got == -1).all() and stats["evaluated"] == both.sum()


def test_certified_is_exact_for_a_receiver_inside_the_blocker_on_a_segment_square_to_its_radius():
    # outside Theorem 3.1's hypotheses (c2 < 0), the three signs are still what certified computes exactly:
    # with d perpendicular to f = P - C, b2 = f.d is a few roundings from 0, of either sign, while
    # Delta_s = -a2 c2 and a2 + b2 are far from it, so only the test of b2's sign decides, in stage 2 or exact
    rng = np.random.default_rng(21)
    n = batch_size(2000)
    c = rng.uniform(-10, 10, (n, 3))
    r = rng.uniform(0.5, 5, n)
    u = rng.normal(size=(n, 3))
    f = u / np.linalg.norm(u, axis=1)[:, None] * (r * rng.uniform(0.0, 0.99, n))[:, None]
    p = c + f
    d = np.cross(p - c, rng.normal(size=(n, 3))) * rng.uniform(0.1, 20, n)[:, None]
    l = p + d
    got = shadow.blocked(p, l, c, r, method="certified")
    truth = np.array([shadow.exact_blocked(p[i], l[i], c[i], r[i]) for i in range(n)])
    wrong = np.flatnonzero(got != truth)
    assert wrong.size == 0, (f"certified is wrong on {wrong.size} of {n} segments from inside the blocker, first at "
                             f"P={p[wrong[0]].tolist()}, L={l[wrong[0]].tolist()}, C={c[wrong[0]].tolist()}, "
                             f"r={r[wrong[0]]!r}: exact says {truth[wrong[0]]}")
    assert 0.2 < truth.mean() < 0.8, truth.mean()  # b2's sign falls both ways: both answers are tested


def test_stage_one_leaves_a_witness_exactly_at_its_bound_undecided_and_certified_still_answers_exactly():
    # |t| <= e is undecided (module docstring).  A receiver inside the unit sphere, a distance beta from its centre
    # on the segment's line: f.d = -beta is the only small term, so t = fl(beta dx s) is about 2 beta while e = K s^2
    # with s about 2.  Scanning beta near e / (s dx) lands t on e exactly; there t > 0 and the exact answer is
    # "blocked", so a stage 1 that decided at |t| == e would answer "not blocked" (t > e is false) and be wrong
    def at(beta):
        p, l, c, r = (-beta, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0
        delta, b2, ab, s, e = shadow._stage1_terms(*p, *l, *c, r)
        return (p, l, c, r), shadow._stage1_witness(delta, b2, ab, s), e, s

    beta = 2 * shadow.STAGE1_K
    for _ in range(3):  # beta -> e / (s dx), with dx = fl(1 + beta)
        _case, _t, e, s = at(beta)
        beta = e / (s * (1 + beta))
    step = math.ulp(beta)
    on_bound = [case for case, t, e, _s in map(at, (beta + k * step for k in range(-60, 61))) if t == e]
    assert on_bound, f"no receiver distance within 60 ulps of {beta!r} puts stage 1's witness exactly on its bound"
    for p, l, c, r in on_bound:
        assert shadow.stage1(*p, *l, *c, r) == (False, False), (
            f"stage 1 decided at |t| == e for P={p}: {shadow.stage1(*p, *l, *c, r)}; the bound says undecided")
        truth = shadow.exact_blocked(p, l, c, r)
        got = bool(shadow.blocked(np.array(p), np.array(l), np.array(c), np.array(r), method="certified"))
        assert truth and got == truth, f"at |t| == e, P={p}: certified says {got}, exact says {truth}"


@pytest.mark.parametrize("method", [*shadow.METHODS, "delta_sign"])
def test_every_method_broadcasts_its_arguments_as_numpy_does(method):
    # one receiver and one light against a grid of blockers (m, n, 3) with one radius per column (n,): the answer
    # has the blockers' shape (m, n), and each element is the answer for its own blocker
    rng = np.random.default_rng(5)
    p, l = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 10.0])
    c = np.concatenate([rng.uniform(-1.5, 1.5, (3, 4, 2)), rng.uniform(1.0, 9.0, (3, 4, 1))], axis=-1)
    r = rng.uniform(0.5, 1.5, 4)
    run = ((lambda *a: shadow.delta_sign(*a)) if method == "delta_sign"
           else (lambda *a: shadow.blocked(*a, method=method)))
    got = run(p, l, c, r)
    one = np.array([[run(p, l, c[i, j], r[j]) for j in range(4)] for i in range(3)])
    assert got.shape == (3, 4) and one.shape == (3, 4), (got.shape, one.shape)
    assert (got == one).all() and 0 < (got > 0).sum() < got.size, (got, one)  # both answers occur


@pytest.mark.parametrize("k", [300, 400, 537])
def test_where_every_quantity_of_stage_one_underflows_to_zero_it_decides_nothing(k):
    # at a scale of 2^-k, Delta_s, -b2 s and (a2 + b2) s all round to 0 and so does K s^2: only stage 1's absolute
    # term STAGE1_TINY keeps it from deciding, and the exact stages then give each answer
    scale = 2.0**-k
    ends = np.array([-2.0, 0.0, 0.0]) * scale, np.array([2.0, 0.0, 0.0]) * scale
    for centre, blocked in (((0.0, 2.0, 0.0), False), ((0.0, 0.5, 0.0), True)):
        c, r = np.array(centre) * scale, scale
        decided, _ = shadow.stage1(*ends[0], *ends[1], *c, r)
        assert not decided, (k, centre)
        assert bool(shadow.blocked(*ends, c, r, method="certified")) is blocked is shadow.exact_blocked(*ends, c, r)


def test_stage_two_s_underflow_terms_cover_dot_products_that_fall_into_the_subnormals():
    """TINY_DOT and TINY_DELTA are the absolute errors of gradual underflow: with |P - C| and |L - P| near 2^-537
    each product f_i d_i lies among the subnormals, where rounding is absolute and the relative bounds (DOT_GAMMA
    e_b, FILTER_GAMMA e_d) underflow to nothing.  Checked in exact arithmetic: every value is within its bound of
    the exact one, and the dot products are off by more than 0 (so an absolute term is needed)."""
    rng = np.random.default_rng(31)
    n = 300
    unit = rng.normal(size=(n, 3))
    f = np.ldexp(unit / np.linalg.norm(unit, axis=1)[:, None], -536)
    d = np.ldexp(rng.uniform(-1.0, 1.0, (n, 3)), -537)
    p = np.zeros((n, 3))
    batch = families.Batch(p, p + d, p - f, np.linalg.norm(f, axis=1) * rng.uniform(0.5, 0.999, n))
    assert (np.abs(f * d).max(axis=1) < np.finfo(np.float64).smallest_normal).all()
    vals, errs = shadow.stable_terms(batch.p, batch.l, batch.c, batch.r)
    off = np.zeros((n, 3))
    for i in range(n):
        exact = exact_values(batch.p[i], batch.l[i], batch.c[i], batch.r[i])
        off[i] = [abs(Fraction(float(vals[i, k])) - exact[k]) for k in range(3)]
        for k, name in enumerate(("Delta_s", "b2", "a2 + b2")):
            assert off[i, k] <= Fraction(float(errs[i, k])), (
                f"stage 2's {name} is off by {float(off[i, k])!r}, past its bound {errs[i, k]!r}, at P={batch.p[i]}, "
                f"L={batch.l[i]}, C={batch.c[i]}, r={batch.r[i]!r}")
    assert (off[:, 1] > 0).mean() > 0.1 and (off[:, 2] > 0).mean() > 0.1, (off[:, 1:] > 0).mean(axis=0)


def test_certified_counts_every_test_the_ones_stage_one_leaves_and_the_ones_that_go_exact():
    # 40 segments tangent to the blocker exactly (Delta_s = 0: no float bound decides them, each goes exact) among
    # 200 far from any boundary (stage 1 decides them); the counts accumulate over calls (the report sums them)
    rng = np.random.default_rng(9)
    x = rng.uniform(1.0, 3.0, 40)
    tangent = (np.stack([-x, np.ones(40), np.zeros(40)], 1), np.stack([x, np.ones(40), np.zeros(40)], 1))
    far = (rng.uniform(-1, 1, (200, 3)) + [0.0, 0.0, 10.0], rng.uniform(-1, 1, (200, 3)) + [0.0, 0.0, 20.0])
    p, l = np.concatenate([tangent[0], far[0]]), np.concatenate([tangent[1], far[1]])
    stats: dict = {}
    got = shadow.certified(p, l, np.zeros(3), 1.0, stats=stats)
    assert got[:40].all() and not got[40:].any()  # tangent inside the open segment: blocked (Theorem 3.1)
    assert stats["evaluated"] == 240 and stats["exact_fallbacks"] == 40 and 40 <= stats["refined"] < 240, stats
    first = dict(stats)
    shadow.certified(p, l, np.zeros(3), 1.0, stats=stats)
    assert stats == {k: 2 * v for k, v in first.items()}, (first, stats)


@pytest.mark.parametrize("method", shadow.METHODS)
def test_lit_is_the_and_of_its_method_s_own_shadow_tests_over_the_blockers(method):
    # Cell 8(a) with each formulation: lit by L past every blocker, in that formulation, not another; on grazing
    # segments the formulations disagree, so a product taken in the wrong one shows.  Two blockers per point: the
    # family's, and one far off the segments
    batch = population("grazing", batch_size(4000), seed=14)
    far_c, far_r = np.array([50.0, 50.0, 50.0]), 1.0
    stats: dict = {}
    kw = {"stats": stats} if method == "certified" else {}
    got = np.array([shadow.lit(batch.p[i:i + 1], batch.l[i], np.stack([batch.c[i], far_c]), [batch.r[i], far_r],
                               method=method, **kw)[0] for i in range(200)])
    own = ~shadow.blocked(batch.p[:200], batch.l[:200], batch.c[:200], batch.r[:200], method=method)
    assert (got == own).all(), np.flatnonzero(got != own)[:5]
    if method == "certified":
        assert stats["evaluated"] == 2 * 200, stats  # every point against both blockers, counted
    truth = ~shadow.blocked(batch.p[:200], batch.l[:200], batch.c[:200], batch.r[:200], method="certified")
    naive = ~shadow.blocked(batch.p[:200], batch.l[:200], batch.c[:200], batch.r[:200], method="naive")
    assert (naive != truth).any(), "the first 200 grazing segments no longer tell naive from certified"


def test_the_stable_tangency_sign_is_stable_s_float_value_and_can_be_wrong_where_certified_is_not():
    batch = population("grazing", batch_size(4000), seed=14)
    vals, _errs = shadow.stable_terms(batch.p, batch.l, batch.c, batch.r)
    stable = shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method="stable")
    certified = shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method="certified")
    assert (stable == np.sign(vals[:, 0])).all()
    assert (stable != certified).any(), "stable's float sign of Delta_s never differs from the exact one here"


@pytest.mark.parametrize("method", shadow.METHODS)
def test_lit_is_the_product_over_every_blocker_for_each_of_several_points(method):
    # mutant: lit reading its points as one row (reshape(+1, 3)) survived, every test giving it one point.
    # Five points against three blockers, each point lit only where no blocker's exact test blocks its segment
    p = np.array([[0.0, 0.0, 3.0], [2.0, 0.0, 0.0], [0.0, -2.0, 0.0], [-3.0, 0.5, 0.0], [0.0, 0.0, -2.5]])
    l = np.array([0.0, 0.0, 10.0])
    c = np.array([[0.0, 0.0, 1.0], [2.0, 0.0, 2.0], [-2.4, 0.4, 2.0]])
    r = np.array([0.5, 0.5, 0.5])
    want = np.array([not any(shadow.exact_blocked(pi, l, ci, ri) for ci, ri in zip(c, r, strict=True)) for pi in p])
    assert want.tolist() == [True, False, True, False, False]  # each blocker casts a shadow on some point
    got = shadow.lit(p, l, c, r, method=method)
    assert got.shape == (5,) and got.tolist() == want.tolist(), f"{method}: lit {got.tolist()}, exact {want.tolist()}"


def test_rounded_up_is_the_least_float_at_or_above_its_rational():
    # mutant: rounded_up made to step past a float that is its rational exactly survived
    from renderers.formulas.floats import gamma_exact, rounded_up

    one_ulp = Fraction(2) ** -52
    assert rounded_up(Fraction(1)) == 1.0 and rounded_up(Fraction(3, 4)) == 0.75  # exact: themselves
    assert rounded_up(1 + one_ulp / 4) == 1.0 + 2.0**-52  # rounds to nearest (1.0), then up
    assert rounded_up(1 - one_ulp / 4) == 1.0  # rounds to nearest (1.0), already above
    for n in (1, 4, 9, 30):
        x = rounded_up(gamma_exact(n))
        assert Fraction(x) >= gamma_exact(n) > Fraction(math.nextafter(x, 0.0)), n


def test_every_kernel_of_the_shadow_tests_is_compiled_by_numba():
    # mutant: a kernel's @jit removed survived (Python runs it to the same values, only slower); the
    # fused backend is compiled: each *_kernel is a numba dispatcher
    import numba

    kernels = {name: f for name, f in vars(shadow).items() if name.endswith("_kernel")}
    assert len(kernels) >= 9, sorted(kernels)
    plain = sorted(name for name, f in kernels.items() if not isinstance(f, numba.core.registry.CPUDispatcher))
    assert plain == [], f"kernels left to Python: {plain}"


def test_gamma_n_is_n_u_over_1_minus_n_u_correctly_rounded():
    # mutant: gamma(n) as n u (1 - n u) and as n u / (1 + n u) survived, each off by about 2 n u relative
    # (some ulps), below what the bounds' tests can see.  n u and 1 - n u are exact floats, so the one division
    # rounds gamma(n) to the float nearest the exact n u / (1 - n u)
    from renderers.formulas.floats import gamma, gamma_exact

    for n in range(1, 65):
        assert gamma(n) == float(gamma_exact(n)), (n, gamma(n), float(gamma_exact(n)))


def _one_by_one(batch) -> list[tuple[bool, int, int]]:
    """(answer, refined, exact fallbacks) of the certified filter on each segment of a batch alone."""
    rows = []
    for i in range(len(batch)):
        stats: dict[str, int] = {}
        got = shadow.certified(batch.p[i:i + 1], batch.l[i:i + 1], batch.c[i:i + 1], batch.r[i:i + 1], stats=stats)
        rows.append((bool(got[0]), stats["refined"], stats["exact_fallbacks"]))
    return rows


@pytest.mark.parametrize("family", ["grazing", "nearly-touching"])
def test_stage_two_decides_segments_of_both_answers_that_stage_one_leaves(family):
    # mutant: stage 2 deciding only "blocked" (sure_false = None) survived: every case it then leaves
    # goes exact and gets the right answer anyway.  Stage 2 exists to keep those cases out of exact arithmetic:
    # of the segments stage 1 leaves, it settles some of each answer, and each answer it settles is exact
    batch = population(family, batch_size(2000), seed=22)
    rows = _one_by_one(batch)
    for answer in (False, True):
        left = [i for i, (a, refined, _) in enumerate(rows) if a == answer and refined]
        settled = [i for i in left if not rows[i][2]]
        assert len(left) >= 50 and len(settled) > 0.03 * len(left), (
            f"{family}: of {len(left)} segments stage 1 left undecided whose answer is {answer}, stage 2 settled "
            f"{len(settled)}")
        wrong = [i for i in settled if shadow.exact_blocked(batch.p[i], batch.l[i], batch.c[i], batch.r[i]) != answer]
        assert wrong == [], f"{family}: stage 2 settled rows {wrong[:5]} wrongly"


def test_stage_two_decides_up_to_safe_max_and_leaves_every_segment_past_it_to_exact_arithmetic():
    # mutant: SAFE_MAX = 3^250 for 2^250 survived.  Stage 2's bounds assume no intermediate overflows,
    # which holds while every difference and r stay within 2^250: squares within 2^500, each cross component's
    # bound within 2^501, its square within 2^1002, and e_d's four terms within 2^1004.  Segments stage 2 settles at
    # their own scale are scaled by powers of two (no rounding changes) until their spread is in (2^249, 2^250]:
    # stage 2 still settles them; doubled, past 2^250, every one goes exact, with the same answer
    batch = population("nearly-touching", batch_size(2000), seed=22)
    rows = _one_by_one(batch)
    keep = np.array([i for i, (_a, refined, fallback) in enumerate(rows) if refined and not fallback][:40])
    assert keep.size == 40, keep.size
    p, l, c, r = batch.p[keep], batch.l[keep], batch.c[keep], batch.r[keep]
    spread = np.max(np.abs(np.concatenate([l - p, p - c, r[:, None]], axis=1)), axis=1)
    k = 250 - np.ceil(np.log2(spread))
    for extra, past in ((0, False), (1, True)):
        f = np.ldexp(1.0, (k + extra).astype(int))[:, None]
        top = np.max(np.abs(np.concatenate([(l - p) * f, (p - c) * f, r[:, None] * f], axis=1)), axis=1)
        assert ((top > 2.0**250) == past).all(), (extra, top / 2.0**250)
        went_exact = {}
        for name, run in (("certified", lambda *a, stats: shadow.certified(*a, stats=stats)),
                          ("delta_sign", lambda *a, stats: shadow.delta_sign(*a, method="certified", stats=stats))):
            stats: dict[str, int] = {}
            got = run(p * f, l * f, c * f, r * f[:, 0], stats=stats)
            assert (got == run(p, l, c, r, stats={})).all(), f"{name}: scaling by a power of two changed an answer"
            went_exact[name] = stats["exact_fallbacks"]
        # below: the filter settles all 40 in stage 2, as at their own scale, and the tangency sign most of them
        settled = went_exact == {"certified": 40, "delta_sign": 40} if past else (
            went_exact["certified"] == 0 and went_exact["delta_sign"] < 40)
        assert settled, f"spread {'past' if past else 'within'} 2^250: went exact {went_exact}"


def test_each_filter_constant_is_the_least_float_that_meets_the_inequalities_its_derivation_states():
    # mutant: stage 1's constant with 1.5 gamma(6) (1 - gamma(11)) for 1.5 gamma(6) / (1 - gamma(11))
    # survived: a relative 2e-15 smaller, far below what sampled errors can show.  The derivation states what each
    # constant must satisfy (module docstring); each is rounded up, so one float less fails it
    from renderers.formulas.floats import gamma_exact as g
    from renderers.predicates.shadow import DOT_GAMMA, FILTER_GAMMA, STAGE1_K

    def stage1(k: float) -> bool:  # e = K s^2 covers gamma(13) s^2 / 2 and e / s covers 1.5 gamma(6) s, as computed
        return (Fraction(k) * (1 - g(17)) >= g(13) / 2) and (Fraction(k) * (1 - g(11)) >= Fraction(3, 2) * g(6))

    def dots(k: float) -> bool:  # sum |f_i d_i| undershoots by gamma(5), the product by one more u
        return Fraction(k) * (1 - g(7)) >= g(6)

    for name, k, meets in (("STAGE1_K", STAGE1_K, stage1), ("DOT_GAMMA", DOT_GAMMA, dots)):
        assert meets(k) and not meets(math.nextafter(k, 0.0)), f"{name} = {k!r} is not the least float meeting it"
    # FILTER_GAMMA is gamma(16), a named gamma rather than the least float: it must cover gamma(12) / (1 - gamma(14))
    assert Fraction(FILTER_GAMMA) >= g(12) / (1 - g(14)), FILTER_GAMMA


def test_the_certified_tangency_sign_is_exact_for_float32_inputs_too():
    # mutant: certified delta_sign leaving float32 inputs in float32 (mode == 3 for mode == 2) survived.
    # Its bounds are float64's: float32 inputs are widened first (exactly), and each sign is then the exact sign of
    # Delta_s for the float32 values.  On grazing segments float32 arithmetic with float64 bounds gets many wrong
    batch = population("grazing", batch_size(2000), seed=14)
    p, l, c, r = (np.asarray(v, dtype=np.float32) for v in (batch.p, batch.l, batch.c, batch.r))
    got = shadow.delta_sign(p, l, c, r, method="certified")
    want = np.array([shadow.exact_delta_sign(p[i], l[i], c[i], r[i]) for i in range(len(r))])
    wrong = np.flatnonzero(got != want)
    assert wrong.size == 0, f"{wrong.size} of {len(r)} float32 segments get a wrong sign, first rows {wrong[:5]}"


def test_the_tangency_sign_is_settled_by_its_bound_at_a_spread_of_exactly_2_to_the_250_and_goes_exact_past_it():
    # mutant: the tangency sign's limit as >= SAFE_MAX survived: the bound holds up to 2^250 inclusive
    # (the derivation's squares stay within 2^500), so a segment of exactly that spread is settled without exact
    # arithmetic, and one whose light is one float further is not.  The sign is +1 both times (the blocker's centre
    # is 2^247 off the segment's line, within its radius 2^248)
    p, c, r = np.array([[0.0, 0.0, 0.0]]), np.array([[2.0**249, 2.0**247, 0.0]]), np.array([2.0**248])
    for light_x, exact in ((2.0**250, 0), (math.nextafter(2.0**250, math.inf), 1)):
        stats: dict[str, int] = {}
        got = shadow.delta_sign(p, np.array([[light_x, 0.0, 0.0]]), c, r, method="certified", stats=stats)
        assert got.tolist() == [1] and stats == {"evaluated": 1, "exact_fallbacks": exact}, (light_x, got, stats)


def test_the_tangency_sign_s_counts_add_up_over_calls():
    # mutant: delta_sign reading its running count under another key (so each call restarted it) survived
    batch = population("grazing", batch_size(2000), seed=14)
    stats: dict[str, int] = {}
    for _ in range(2):
        shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method="certified", stats=stats)
    once: dict[str, int] = {}
    shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method="certified", stats=once)
    assert once["exact_fallbacks"] > 0 and stats == {k: 2 * v for k, v in once.items()}, (once, stats)


def test_the_roots_formulation_tests_the_open_interval_even_at_roots_of_exactly_0_and_1():
    # mutant: the far root's test as s2 <= 1 survived.  P = (-1, 0, 0) and L = (1, 0, 0) on the unit
    # sphere: a2 = 4, b2 = -2, c2 = 0, roots exactly 0 and 1, neither inside (0, 1), so "roots" (the classic open
    # interval test) calls it unblocked; the chord's interior lies inside the ball, where no root is
    p, l = np.array([[-1.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    q = shadow.coefficients(p, l, np.zeros(3), 1.0)
    assert (float(q.a[0]), float(q.b[0]), float(q.c[0])) == (4.0, -2.0, 0.0)
    assert shadow.blocked(p, l, np.zeros(3), 1.0, method="roots").tolist() == [False]


@pytest.mark.parametrize("method", sorted(shadow.DELTA_MODES))
def test_every_tangency_sign_method_gives_both_signs_as_exact_arithmetic_does_away_from_zero(method):
    # mutant: the naive sign as (v > 0) + (v < 0) (+1 where Delta_s < 0) survived.  On generic segments,
    # far from tangency, every method's sign is the exact one, and both signs occur
    batch = population("generic", batch_size(2000), seed=15)
    got = shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, method=method)
    want = np.array([shadow.exact_delta_sign(batch.p[i], batch.l[i], batch.c[i], batch.r[i]) for i in range(len(batch))])
    wrong = np.flatnonzero(got != want)
    assert wrong.size == 0 and set(want.tolist()) == {-1, 1}, (method, wrong[:5], sorted(set(want.tolist())))


@pytest.mark.parametrize("family", sorted(SHADOW_FAMILIES))
def test_the_one_segment_certified_test_gives_the_exact_answer_on_every_family(family):
    # certified_one is the numeric loop's shadow test: stage 1 in floats, exact arithmetic where it cannot decide
    batch = population(family, batch_size(400), seed=11)
    undecided = wrong = 0
    for i in range(len(batch)):
        p, l, c, r = batch.p[i], batch.l[i], batch.c[i], float(batch.r[i])
        undecided += not shadow.stage1(*p, *l, *c, r)[0]
        wrong += shadow.certified_one(p, l, c, r) != shadow.exact_blocked(p, l, c, r)
    assert wrong == 0, f"{family}: {wrong} of {len(batch)} wrong ({undecided} left to exact arithmetic by stage 1)"
    if family in ("grazing", "nearly-touching"):  # where stage 1 leaves cases open: the exact path is taken
        assert undecided > 0, f"{family}: stage 1 decided every case, so the exact path went untested"
