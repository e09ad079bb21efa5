"""Theorem 3.4's cases: each necessity strategy breaks its own hypothesis only, and the ellipse test is strict."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings

from tests._budget import examples
from theorems import conic_silhouette
from theorems.conic_silhouette import Blocker


def _camera_outside(b: Blocker) -> bool:
    return math.dist((0.0, 0.0, b.e), b.c) > b.r


def _in_front(b: Blocker) -> bool:
    return abs(b.e - b.c[2]) > b.r


@settings(max_examples=examples(0.5))
@given(conic_silhouette.blockers(straddle=True))
def test_the_straddling_blockers_break_in_front_and_keep_the_camera_outside(b):
    assert not _in_front(b) and _camera_outside(b), b


@settings(max_examples=examples(0.5))
@given(conic_silhouette.blockers(camera_inside=True))
def test_the_camera_inside_blockers_break_camera_outside_only(b):
    assert not _camera_outside(b), b


@settings(max_examples=examples(0.5))
@given(conic_silhouette.blockers())
def test_the_property_s_blockers_meet_both_hypotheses(b):
    assert _in_front(b) and _camera_outside(b), b


def test_a_parabola_is_not_an_ellipse():
    # a unit sphere tangent to the camera plane z = e, off the axis: q_xx = -1/4 < 0 but q_xx q_yy - q_xy^2 = 0
    b = Blocker(4.0, (1.0, 0.5, 3.0), 1.0)
    q = conic_silhouette.exact_coefficients(b)
    assert q["qxx"] < 0 and q["qxx"] * q["qyy"] - q["qxy"] ** 2 == 0, q
    assert conic_silhouette.is_ellipse(b) is False
    assert conic_silhouette.is_ellipse(Blocker(4.0, (0.3, 0.2, 0.0), 1.0)) is True


@pytest.mark.parametrize("part", ["is_ellipse", "is_zero", "tangent_exactly"])
def test_the_check_fails_when_any_one_of_its_parts_does(monkeypatch, part):
    # the check is the conjunction of its parts: each part, made to fail alone, fails the check
    b = Blocker(4.0, (0.3, 0.2, 0.0), 1.0)
    assert conic_silhouette.check_blocker(b)[0] is True
    monkeypatch.setattr(conic_silhouette, part, lambda *args: False)
    assert conic_silhouette.check_blocker(b)[0] is False, f"check_blocker passes with {part} failing"
