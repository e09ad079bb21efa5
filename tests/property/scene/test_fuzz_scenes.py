"""Fuzz: any document gives a Scene or the project's error, and an accepted scene renders right or is refused.

Hypothesis mutates the chapter scene: keys deleted or added, values replaced by
values of every TOML type (huge and tiny magnitudes, inf and NaN, strings,
booleans, arrays, tables), magnitudes scaled by 10^+-400; and, as text, bytes of
the file inserted, deleted or replaced.  Loading must return a Scene or raise
:class:`renderers.InvalidArgument` (a SceneError), nothing else; an accepted
scene must render with every method, or be refused with the project's error.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from renderers import InvalidArgument, Scene, render
from tests._budget import examples

ROOT = Path(__file__).resolve().parents[3]
TEXT = (ROOT / "scenes" / "chapter3.toml").read_text()
BASE = tomllib.loads(TEXT)

_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([1e308, -1e308, 5e-324, 1e-300, 0.0, -0.0, 2**63, -(2**63), 10**400]) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8)


def _paths(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield (*prefix, k)
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield (*prefix, i)
            yield from _paths(v, (*prefix, i))


ALL_PATHS = list(_paths(BASE))


@st.composite
def mutated_documents(draw):
    doc = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(ALL_PATHS))
        parent = doc
        try:
            for key in path[:-1]:
                parent = parent[key]
            current = parent[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue
        if not isinstance(parent, (dict, list)):  # an earlier mutation made it a string: indexable, not assignable
            continue
        action = draw(st.sampled_from(["delete", "replace", "scale", "add"]))
        if action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif action == "replace":
            parent[path[-1]] = draw(_values)
        elif action == "scale" and isinstance(current, (int, float)) and not isinstance(current, bool):
            try:
                parent[path[-1]] = current * 10.0 ** draw(st.integers(-400, 400))
            except OverflowError:  # an integer beyond float range: a mutation of its own
                parent[path[-1]] = float("inf")
        elif action == "add" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=6))] = draw(_values)
    return doc


@st.composite
def mutated_texts(draw):
    text = bytearray(TEXT.encode())
    for _ in range(draw(st.integers(1, 6))):
        i = draw(st.integers(0, len(text) - 1))
        action = draw(st.sampled_from(["insert", "delete", "replace"]))
        byte = draw(st.binary(min_size=1, max_size=3))
        if action == "insert":
            text[i:i] = byte
        elif action == "delete":
            del text[i:i + len(byte)]
        else:
            text[i:i + len(byte)] = byte
    return bytes(text)


def assert_renders_right_or_refused(scene: Scene) -> None:
    for method in ("numeric", "symbolic", "exact"):
        try:
            frame = render(scene, 6, 5, method=method)
        except InvalidArgument:
            continue
        assert frame.image.shape == (5, 6, 3) and np.isfinite(frame.image).all()


def _with_camera(e: float) -> dict:
    doc = copy.deepcopy(BASE)
    doc["camera"]["e"] = e
    return doc


def loaded_or_refused(load: Callable[[], Scene]) -> Scene | None:
    """The scene ``load`` gives, or None where it refuses with the project's error, which must name what is wrong."""
    try:
        scene = load()
    except InvalidArgument as exc:
        event("refused")
        assert str(exc), "a refusal names what is wrong"
        return None
    event("accepted")
    assert isinstance(scene, Scene)
    return scene


@settings(max_examples=examples(0.2))
@given(mutated_documents())
@example(_with_camera(3.9999999999999996e-308))  # deep found it: the limits check scaled 10 by 2^1021 and overflowed
@example(_with_camera(5e-324))
def test_any_document_loads_as_a_scene_or_the_project_s_error(doc):
    scene = loaded_or_refused(lambda: Scene.from_dict(doc))
    if scene is not None:
        assert scene.violations() == []
        assert_renders_right_or_refused(scene)


@settings(max_examples=examples(0.2))
@given(mutated_texts())
def test_any_scene_file_loads_as_a_scene_or_the_project_s_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("fuzz") / "scene.toml"
    path.write_bytes(data)
    scene = loaded_or_refused(lambda: Scene.from_toml(path))
    if scene is not None:
        assert_renders_right_or_refused(scene)


@settings(max_examples=examples(0.05))
@given(st.integers(-500, 500))
def test_a_uniformly_scaled_scene_gives_the_unscaled_chambers_or_a_refusal(k):
    scaled = Scene.default().scaled(2.0**k)
    try:
        scaled.check()
    except InvalidArgument as exc:
        event("refused")
        assert all(v.assumption == "limits" for v in exc.violations)
    else:
        event("rendered")
        for method in ("numeric", "symbolic"):
            a, b = render(Scene.default(), 24, method=method), render(scaled, 24, method=method)
            np.testing.assert_array_equal(a.chambers, b.chambers)
            np.testing.assert_array_equal(a.image, b.image)


@pytest.mark.parametrize("k", [-1022, -1030, -1060, -1070, -1074])
def test_a_scene_scaled_into_float64_s_subnormal_range_is_checked_without_overflow(k):
    """The checks scale by 2^-k with ldexp and compare exactly, where 2.0 ** -k itself overflows (it did at -1060)."""
    scene = Scene.default().scaled(2.0**k)  # rounds to subnormals: a coarser scene, but a scene
    try:
        scene.check()
    except InvalidArgument:
        return
    assert_renders_right_or_refused(scene)
