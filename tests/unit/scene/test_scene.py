"""The standing assumptions: each broken one is named; the default passes."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest

from renderers import InvalidArgument, Scene, SceneError, render

ROOT = Path(__file__).resolve().parents[3]
CHAPTER3 = (ROOT / "scenes" / "chapter3.toml").read_text()


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scene.toml"
    p.write_text(text)
    return p


def test_the_default_scene_file_is_the_default_scene():
    assert Scene.from_toml(ROOT / "scenes" / "chapter3.toml") == Scene.default()


def test_the_default_scene_breaks_no_assumption():
    assert Scene.default().violations() == []


def test_a_scene_round_trips_through_its_toml_text(tmp_path):
    s = Scene.default().scaled(3.0)
    assert Scene.from_toml(write(tmp_path, s.to_toml())) == s
    # every optional field written: a named light, a disabled one, the phong model, shadows off
    named = replace(s.toggled(shadows=False, disabled=["L2"]), shading=replace(s.shading, model="phong"),
                    lights=(replace(s.lights[0], name="key"), replace(s.lights[1], enabled=False)))
    text = named.to_toml()
    assert 'name = "key"' in text and "enabled = false" in text and "shadows = false" in text, text
    assert Scene.from_toml(write(tmp_path, text)) == named


# (edit applied to the chapter-3 file, words the message must contain)
BROKEN = {
    "spheres-intersect": (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 0.7]"),
                          ["spheres A and B intersect", "|C_A - C_B| = 0.994987", "r_A + r_B = 1.32"]),
    "sphere-contains": (("center = [0.5, 0.5, 1.3]", "center = [0.1, 0.1, 0.1]"), ["sphere A contains sphere B"]),
    "camera-inside": (("e = 4.0", "e = 0.5"), ["camera", "not outside sphere A"]),
    "light-inside": (("position = [5.0, 5.0, 10.0]", "position = [0.1, 0.0, 0.0]"), ["light L1", "inside sphere A"]),
    "light-on-skin": (("position = [5.0, 5.0, 10.0]", "position = [1.0, 0.0, 0.0]"), ["light L1", "on sphere A"]),
    "not-in-front": (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 3.9]"),
                     ["sphere B is not fully in front of the camera"]),
    "radius-zero": (("radius = 0.32", "radius = 0.0"), ["sphere B radius 0 is not > 0"]),
    "radius-negative": (("radius = 0.32", "radius = -1.0"), ["sphere B radius -1 is not > 0"]),
    "not-finite": (("radius = 0.32", "radius = nan"), ["sphere B radius nan is not finite"]),
    "inf-center": (("center = [0.5, 0.5, 1.3]", "center = [inf, 0.5, 1.3]"), ["sphere B center", "not finite"]),
    "two-components": (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5]"), ["sphere B center", "3 numbers"]),
    "negative-colour": (("color = [1.0, 1.0, 1.0]", "color = [1.0, -1.0, 1.0]"), ["light L1 color", "negative"]),
    "negative-material": (("material = [0.63, 0.19, 0.16]", "material = [-0.63, 0.19, 0.16]"),
                          ["sphere A material", "negative"]),
    "typo-key": (("radius = 0.32", "raduis = 0.32"), ["unknown key 'raduis'", "missing the key 'radius'"]),
    "missing-key": (("ka = 0.1\n", ""), ["[shading] is missing the key 'ka'"]),
    "unknown-model": (('model = "blinn"', 'model = "cook-torrance"'), ["shading model 'cook-torrance' is unknown"]),
    "unknown-table": (("[effects]", "[effect]"), ["unknown key 'effect'"]),
    "string-for-number": (("ks = 0.5", 'ks = "half"'), ["[shading] ks must be a number"]),
    "negative-ambient": (("ambient = [0.15, 0.15, 0.16]", "ambient = [0.15, -0.15, 0.16]"),
                         ["shading ambient [0.15, -0.15, 0.16] must be finite, >= 0 and <= 2^64"]),
    "enabled-not-a-flag": (("color = [1.0, 1.0, 1.0]\n", 'color = [1.0, 1.0, 1.0]\nenabled = "yes"\n'),
                           ["[[lights]] #1 enabled must be true or false, not 'yes'"]),
}


#: the assumption keys (Violation.assumption, public: the report and --json group violations by them) of each case
KEYS = {
    "camera-inside": {"camera-outside", "field-of-view", "in-front"}, "inf-center": {"finite"},
    "light-inside": {"light-outside"}, "light-on-skin": {"light-outside"}, "missing-key": {"missing-key"},
    "negative-colour": {"colour"}, "negative-material": {"colour"}, "not-finite": {"finite"},
    "not-in-front": {"in-front"}, "radius-negative": {"radius"}, "radius-zero": {"radius"},
    "sphere-contains": {"disjoint"}, "spheres-intersect": {"disjoint"}, "string-for-number": {"format"},
    "two-components": {"vector"}, "typo-key": {"missing-key", "unknown-key"}, "unknown-model": {"model"},
    "unknown-table": {"unknown-key"}, "negative-ambient": {"colour"}, "enabled-not-a-flag": {"format"},
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_scene_breaking_an_assumption_is_rejected_with_a_message_naming_it(tmp_path, case):
    (old, new), words = BROKEN[case]
    assert old in CHAPTER3, f"the edit for {case} no longer applies to scenes/chapter3.toml"
    path = write(tmp_path, CHAPTER3.replace(old, new, 1))
    with pytest.raises(SceneError) as info:
        Scene.from_toml(path)
    for w in words:
        assert w in str(info.value), f"{w!r} not in {info.value}"
    assert {v.assumption for v in info.value.violations} == KEYS[case], info.value.violations


def test_a_light_s_name_and_flag_of_the_wrong_type_are_type_violations():
    from dataclasses import replace

    s = Scene.default()
    bad = replace(s, lights=(replace(s.lights[0], enabled="yes"), replace(s.lights[1], name=7)))
    found = {v.message: v.assumption for v in bad.violations()}
    assert found == {"light L1 enabled must be True or False, not 'yes'": "type",
                     "light #2 name must be a string, not 7": "type"}, found


def test_the_field_of_view_needs_e_greater_than_the_first_radius():
    s = Scene.default()
    from dataclasses import replace
    bad = replace(s, spheres=(replace(s.spheres[0], center=(0.0, 0.0, -10.0), radius=5.0), s.spheres[1]))
    messages = [v.message for v in bad.violations()]
    assert any("is not > R = 5 of the first sphere A" in m for m in messages), messages


def test_every_violation_of_a_scene_is_reported_together(tmp_path):
    text = CHAPTER3.replace("radius = 0.32", "radius = -1.0").replace('model = "blinn"', 'model = "x"')
    with pytest.raises(SceneError) as info:
        Scene.from_toml(write(tmp_path, text))
    assert len(info.value.violations) == 2
    first, second = (v.message for v in info.value.violations)
    assert str(info.value).endswith(f": 2 problems: {first}; {second}"), str(info.value)


def test_non_strict_loading_returns_the_scene_and_its_violations(tmp_path):
    text = CHAPTER3.replace("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 0.7]")
    scene, violations = Scene.from_toml(write(tmp_path, text), strict=False)
    assert scene is not None and scene.spheres[1].center == (0.5, 0.5, 0.7)
    assert [v.assumption for v in violations] == ["disjoint"]


def test_malformed_toml_is_a_scene_error_naming_the_file(tmp_path):
    path = write(tmp_path, "[camera\ne = 4")
    with pytest.raises(SceneError) as info:
        Scene.from_toml(path)
    with pytest.raises(tomllib.TOMLDecodeError) as parsed:  # the stdlib error is what we translate
        tomllib.loads("[camera\ne = 4")
    # the parser's own words follow, whatever this Python's tomllib says
    assert str(info.value) == f"scene file {str(path)!r} is not valid TOML: {parsed.value}", str(info.value)


def test_a_missing_file_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError, match="does not exist"):
        Scene.from_toml(tmp_path / "nope.toml")


def test_render_refuses_a_scene_that_breaks_an_assumption():
    from dataclasses import replace
    s = Scene.default()
    bad = replace(s, spheres=(s.spheres[0], replace(s.spheres[1], center=(0.5, 0.5, 0.7))))
    with pytest.raises(SceneError, match="intersect"):
        render(bad, 8, method="numeric")


@pytest.mark.parametrize("size", [0, -4, 2.5, True])
def test_render_refuses_a_size_that_is_not_a_positive_whole_number(size):
    with pytest.raises(InvalidArgument, match="width"):
        render(Scene.default(), size)


def test_render_refuses_an_unknown_method_or_option():
    with pytest.raises(InvalidArgument, match="unknown render method 'nmeric'"):
        render(Scene.default(), 8, method="nmeric")
    with pytest.raises(InvalidArgument, match="takes no option"):
        render(Scene.default(), 8, method="numeric", assembly="raw")


def test_half_width_follows_the_chapter_formula():
    s = Scene.default()
    assert s.half_width == 1.25 * 4.0 * 1.0 / math.sqrt(15.0)


def test_the_shipped_scale_scenes_are_what_the_generator_writes():
    from renderers.scene import layouts

    for name, make in layouts.SHIPPED.items():
        text = (ROOT / "scenes" / f"{name}.toml").read_text()
        assert Scene.from_toml(ROOT / "scenes" / f"{name}.toml") == make(), f"run: python -m renderers.scene.layouts ({name})"
        assert text.startswith("# Generated by python -m renderers.scene.layouts")


@pytest.mark.parametrize("layout", ["ring", "grid", "field"])
def test_every_layout_satisfies_the_standing_assumptions_up_to_512_spheres_and_32_lights(layout):
    from renderers.scene import layouts

    for n in (2, 8, 32, 128, 512):
        for k in (1, 4, 16, 32):
            assert getattr(layouts, layout)(n, k).violations() == [], (layout, n, k)


@pytest.mark.parametrize("k", [-1000, -500, 0, 500, 700])
def test_the_limits_check_gives_the_same_verdict_at_every_power_of_two_scale(k):
    """Lengths are compared with the scene's own scale 2^k: the chapter scene passes, a light 2^241 e away does not."""
    scale = 2.0**k
    assert Scene.default().scaled(scale).violations() == []
    far = Scene.default()
    far = replace(far, lights=(replace(far.lights[0], position=(2.0**241 * far.e, 0.0, far.e)), *far.lights[1:]))
    found = far.scaled(scale).violations()
    assert [v.assumption for v in found] == ["limits"], found
    assert "below 2^240 times the rest" in found[0].message


@pytest.mark.parametrize("far", ["sphere centre", "light"])
def test_the_limits_check_reads_every_length_sphere_centres_and_light_positions_alike(far):
    # mutant: the lengths read as the lights' and the camera's alone (the spheres' centres dropped)
    # survived: the test above moves a light only
    s = Scene.default()
    x = 2.0**241 * s.e
    if far == "light":
        s = replace(s, lights=(replace(s.lights[0], position=(x, 0.0, s.e)), *s.lights[1:]))
    else:
        s = replace(s, spheres=(*s.spheres[:-1], replace(s.spheres[-1], center=(x, 0.0, 0.0))))
    carried = [v.message for v in s.violations() if v.message.startswith("float64 cannot carry")]
    assert len(carried) == 1 and f"to {x:.3g}: no scaling brings {x:.3g} below 2^240 times the rest" in carried[0], (
        f"a {far} 2^241 e away is not refused by the length range; the scene's violations:",
        [v.message for v in s.violations()])


def test_a_problem_with_an_unnamed_light_names_it_by_its_place_counting_from_one():
    s = Scene.default()
    lights = tuple(replace(li, name="") for li in s.lights)
    bad = replace(s, lights=lights[:1] + (replace(lights[1], color=(-1.0, 0.0, 0.0)),) + lights[2:])
    messages = [v.message for v in bad.violations()]
    assert any(m.startswith("light L2 color") for m in messages), messages
    # and in the check that lights are outside every sphere (the mutant L{i - 1} there would survive without it)
    inside = replace(s, lights=lights[:1] + (replace(lights[1], position=s.spheres[1].center),) + lights[2:])
    messages = [v.message for v in inside.violations() if v.assumption == "light-outside"]
    assert len(messages) == 1 and messages[0].startswith("light L2 at "), messages


def test_a_misspelt_key_is_reported_as_an_unknown_key_and_a_missing_one(tmp_path):
    text = CHAPTER3.replace("radius = 0.32", "raduis = 0.32", 1)
    _, violations = Scene.from_toml(write(tmp_path, text), strict=False)
    kinds = {v.assumption: v.message for v in violations}
    assert set(kinds) == {"unknown-key", "missing-key"}, kinds
    assert "unknown key 'raduis'" in kinds["unknown-key"] and "the key 'radius'" in kinds["missing-key"], kinds


def test_both_shading_models_of_the_chapter_load(tmp_path):
    for model in ("blinn", "phong"):
        scene = Scene.from_toml(write(tmp_path, CHAPTER3.replace('model = "blinn"', f'model = "{model}"', 1)))
        assert scene.shading.model == model


@pytest.mark.parametrize("k", [0, -530])
def test_the_squared_distance_sign_is_exact_on_near_tangent_spheres(k):
    # two spheres placed tangent in floats: |C_1 - C_2|^2 - (r_1 + r_2)^2 is a few roundings from 0, of either
    # sign, and the float difference often has the wrong one: the margin (gamma(8) of the terms) must send those
    # rows to exact arithmetic (a mutant, u = 2^-53 made 3^-53, would survive without this test).  At 2^-530 the squares fall among the
    # subnormals, whose rounding is absolute: no relative margin holds there, and those rows go exact too
    from fractions import Fraction

    import numpy as np

    from renderers.scene.assumptions import squared_distance_sign

    rng = np.random.default_rng(18)
    n = 4000
    p = np.ldexp(rng.uniform(-10, 10, (n, 3)), k)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r1, r2 = np.ldexp(rng.uniform(0.1, 2, n), k), np.ldexp(rng.uniform(0.1, 2, n), k)
    q = p + u * (r1 + r2)[:, None]
    got = squared_distance_sign(p, q, (r1, r2), (1, 1))
    exact = []
    for i in range(n):
        d = sum((Fraction(float(a)) - Fraction(float(b))) ** 2 for a, b in zip(p[i], q[i], strict=True))
        v = d - (Fraction(float(r1[i])) + Fraction(float(r2[i]))) ** 2
        exact.append((v > 0) - (v < 0))
    wrong = np.flatnonzero(got != np.array(exact))
    assert wrong.size == 0, (f"{wrong.size} of {n} near-tangent pairs get the wrong sign, first row {wrong[0]}: "
                             f"p {p[wrong[0]]}, q {q[wrong[0]]}, radii {r1[wrong[0]]}, {r2[wrong[0]]}")


def test_a_sphere_list_holding_something_else_is_a_type_violation():
    from dataclasses import replace

    s = Scene.default()
    found = [(v.assumption, v.message) for v in replace(s, spheres=(s.spheres[0], "B")).violations()]
    assert found and all(a == "type" for a, _ in found) and "spheres" in found[0][1], found


@pytest.mark.parametrize("k", [-300, -7, 0, 9, 200])
def test_normalizing_brings_e_into_one_two_and_undoes_a_power_of_two_scaling(k):
    base = Scene.default()
    n = base.scaled(2.0**k).normalized()
    assert 1.0 <= n.e < 2.0 and n == base.normalized(), (n.e, n)


def test_the_messages_of_a_bad_ambient_and_a_bad_enabled_flag_are_these_sentences(tmp_path):
    ambient = CHAPTER3.replace("ambient = [0.15, 0.15, 0.16]", "ambient = [0.15, -0.15, 0.16]", 1)
    flag = CHAPTER3.replace("color = [1.0, 1.0, 1.0]\n", 'color = [1.0, 1.0, 1.0]\nenabled = "yes"\n', 1)
    for text, message in ((ambient, "shading ambient [0.15, -0.15, 0.16] must be finite, >= 0 and <= 2^64"),
                          (flag, "[[lights]] #1 enabled must be true or false, not 'yes'")):
        _, violations = Scene.from_toml(write(tmp_path, text), strict=False)
        assert [v.message for v in violations] == [message], violations


def test_scaling_multiplies_every_length_and_nothing_else():
    s = Scene.default()
    t = s.scaled(3.0)
    assert t.e == 3.0 * s.e and t.shading == s.shading and t.effects == s.effects
    for a, b in zip(s.spheres, t.spheres, strict=True):
        assert b.center == tuple(3.0 * v for v in a.center) and b.radius == 3.0 * a.radius
        assert (b.name, b.material) == (a.name, a.material)
    for a, b in zip(s.lights, t.lights, strict=True):
        assert b.position == tuple(3.0 * v for v in a.position) and (b.color, b.name, b.enabled) == (
            a.color, a.name, a.enabled)


def test_unnamed_spheres_are_named_a_to_z_then_by_their_place_counting_from_one():
    data = tomllib.loads(CHAPTER3)
    template = {k: v for k, v in data["spheres"][0].items() if k != "name"}
    data["spheres"] = [{**template, "center": [3.0 * k, 0.0, -40.0], "radius": 1.0} for k in range(28)]
    scene, _ = Scene.from_dict(data, strict=False)
    names = [s.name for s in scene.spheres]
    assert names == [*"ABCDEFGHIJKLMNOPQRSTUVWXYZ", "S27", "S28"], names


def test_every_sphere_and_light_a_file_gets_wrong_is_reported_not_only_the_first():
    data = tomllib.loads(CHAPTER3)
    a, b = data["spheres"]
    l1, l2 = data["lights"]
    data["spheres"] = [{**a, "name": 1}, {**b, "radius": "big"}, {"radius": 1.0}, {**b, "name": "C", "center": "up"}]
    data["lights"] = [{**l1, "enabled": "yes"}, {**l2, "name": 2}, {"position": [0.0, 0.0, 9.0]},
                      {**l2, "name": "L4", "color": [1.0, "red", 0.0]}]
    scene, found = Scene.from_dict(data, strict=False)
    assert scene is None
    assert [(v.assumption, v.message) for v in found] == [
        ("format", "[[spheres]] #1 name must be a string, not 1"),
        ("format", "sphere B radius must be a number, not 'big'"),
        ("missing-key", "[[spheres]] #3 is missing the key 'center'"),
        ("missing-key", "[[spheres]] #3 is missing the key 'material'"),
        ("vector", "sphere C center must be a list of 3 numbers, not 'up'"),
        ("format", "[[lights]] #1 enabled must be true or false, not 'yes'"),
        ("format", "[[lights]] #2 name must be a string, not 2"),
        ("missing-key", "[[lights]] #3 is missing the key 'color'"),
        ("format", "light L4 color[1] must be a number, not 'red'"),
    ], found


def test_a_light_or_material_with_a_zero_component_is_accepted_and_a_negative_one_refused():
    s = Scene.default()
    red = replace(s, lights=(replace(s.lights[0], color=(1.0, 0.0, 0.0)), *s.lights[1:]),
                  spheres=(replace(s.spheres[0], material=(0.0, 0.0, 0.5)), *s.spheres[1:]))
    assert red.violations() == []
    assert [v.assumption for v in replace(red, lights=(replace(s.lights[0], color=(1.0, -0.0, -1e-300)),)).violations()] \
        == ["colour"]


@pytest.mark.parametrize("what", ["light", "material"])
def test_a_colour_component_of_exactly_2_to_the_64_is_accepted_and_the_next_float_refused(what):
    # mutant: the light colour's limit made strict (> 2^64 -> >= 2^64) would survive without this test
    import math

    from renderers.scene.assumptions import COLOUR_MAX

    s = Scene.default()

    def with_component(c):
        if what == "light":
            return replace(s, lights=(replace(s.lights[0], color=(c, 0.0, 0.0)), *s.lights[1:]))
        return replace(s, spheres=(replace(s.spheres[0], material=(c, 0.0, 0.0)), *s.spheres[1:]))

    assert COLOUR_MAX == 2.0**64
    assert with_component(COLOUR_MAX).violations() == [], f"a {what} colour component of 2^64 is refused"
    found = with_component(math.nextafter(COLOUR_MAX, math.inf)).violations()
    assert [v.assumption for v in found] == ["colour"] and "a component above 2^64" in found[0].message, found


def test_a_light_built_without_a_name_is_named_by_its_place_counting_from_one():
    # mutant: Light's default name made non-empty would survive without this test; every unnamed light in the tests had name=""
    from renderers import Light

    s = Scene.default()
    light = Light((1.0, 2.0, 3.0), (-1.0, 0.0, 0.0))
    assert light.name == ""
    messages = [v.message for v in replace(s, lights=(*s.lights, light)).violations()]
    assert messages == [f"light L{len(s.lights) + 1} color [-1.0, 0.0, 0.0] has a negative component"], messages


def test_a_sphere_subtending_exactly_the_least_angular_radius_is_accepted_and_one_ulp_less_refused():
    # mutant: the angular size's limit made inclusive (< -> <=) would survive without this test.  A centre 1 below the camera
    # makes r / |E - C| = r exactly
    import math

    from renderers import Sphere
    from renderers.scene.assumptions import MIN_ANGULAR_RADIUS

    s = Scene.default()

    def tiny(r):
        return replace(s, spheres=(*s.spheres, Sphere("T", (0.0, 0.0, s.e - 1.0), r, (0.5, 0.5, 0.5))))

    assert tiny(MIN_ANGULAR_RADIUS).violations() == [], tiny(MIN_ANGULAR_RADIUS).violations()
    found = [v.message for v in tiny(math.nextafter(MIN_ANGULAR_RADIUS, 0.0)).violations()]
    assert len(found) == 1 and found[0].startswith("sphere T subtends r / |E - C| = 1e-07 from the camera, below 1e-07"), (
        found)


def test_a_sphere_is_found_by_its_name_and_an_unknown_name_is_refused_naming_the_scene_s_spheres():
    s = Scene.default()
    assert [s.sphere_index(sp.name) for sp in s.spheres] == list(range(len(s.spheres)))
    with pytest.raises(SceneError) as info:
        s.sphere_index("Z")
    assert str(info.value) == "no sphere named 'Z'; the scene has ['A', 'B']"


def test_a_scene_whose_e_is_already_in_one_two_normalizes_to_itself():
    s = Scene.default().scaled(2.0 ** -math.floor(math.log2(Scene.default().e)))
    assert 1.0 <= s.e < 2.0 and s.normalized() is s


def test_a_scene_built_from_lists_is_checked_as_the_same_scene_built_from_tuples():
    # a scene holding lists is unhashable, so its check is not cached: it must give the same violations
    s = Scene.default()
    a, b = s.spheres
    overlapping = replace(s, spheres=(a, replace(b, center=(a.center[0] + a.radius / 2, a.center[1], a.center[2]))))
    listed = replace(overlapping, spheres=tuple(replace(sp, center=list(sp.center)) for sp in overlapping.spheres))
    with pytest.raises(TypeError):
        hash(listed)
    assert listed.violations() == overlapping.violations() != [], listed.violations()
    assert replace(s, spheres=tuple(replace(sp, center=list(sp.center)) for sp in s.spheres)).violations() == []


def test_of_two_coincident_spheres_the_first_listed_is_named_as_containing_the_other():
    # mutant: choosing the container by r_a > r_b rather than >= would survive without this test: only equal radii tell them
    # apart, and one ball contains the other with equal radii only when they coincide
    s = Scene.default()
    a = s.spheres[0]
    twins = replace(s, spheres=(a, replace(a, name="B")))
    messages = [v.message for v in twins.violations() if v.assumption == "disjoint"]
    assert messages == ["sphere A contains sphere B: |C_A - C_B| = 0 <= |r_A - r_B| = 0"], messages


def test_a_scene_of_one_sphere_is_accepted_and_one_of_none_is_refused():
    # mutant: asking for two spheres (< 2 for < 1) would survive without this test: every scene the checks' tests accepted had two
    s = Scene.default()
    assert replace(s, spheres=s.spheres[:1]).violations() == []
    assert [(v.assumption, v.message) for v in replace(s, spheres=()).violations()] == [
        ("spheres", "the scene has no sphere; at least one is needed")]


def test_a_shininess_past_2_to_the_64_is_accepted_where_the_coefficients_are_refused():
    # mutant: the exemption of shininess from the 2^64 limit, its key misspelt, would survive without this test.  An exponent
    # makes max(0, cos)^n smaller, never larger, so no size of it overflows; ka, kd, ks past 2^64 are refused
    s = Scene.default()
    for key in ("ka", "kd", "ks", "shininess"):
        broken = [v.message for v in replace(s, shading=replace(s.shading, **{key: 2.0**70})).violations()]
        want = [] if key == "shininess" else [f"shading {key} = 1.18059e+21 is above 2^64, where the shading would "
                                              "overflow"]
        assert broken == want, (key, broken)


def test_a_scene_built_without_lights_has_none_and_is_rendered():
    # mutant: the lights' default as None would survive without this test: every scene the tests built named its lights
    s = Scene(e=5.0, spheres=Scene.default().spheres[:1])
    assert s.lights == () and s.violations() == []
    assert render(s, 8, method="numeric").chambers.max() == 1  # the sphere, with no light bit


def test_a_scene_file_with_a_byte_order_mark_reads_as_the_same_file_without_it(tmp_path):
    text = (Path(__file__).resolve().parents[3] / "scenes" / "chapter3.toml").read_bytes()
    marked = tmp_path / "marked.toml"
    marked.write_bytes(b"\xef\xbb\xbf" + text)
    assert Scene.from_toml(marked) == Scene.default()


def test_a_scene_is_normalized_and_hashed_once_and_sent_to_another_process_without_either():
    import pickle
    import subprocess
    import sys

    from renderers.scene import layouts

    scene = layouts.grid(32, 2)
    assert scene.normalized() is scene.normalized() and scene.normalized() != scene
    assert hash(scene) == hash(replace(scene)) and replace(scene) == scene  # a fresh equal scene hashes alike
    sent = pickle.dumps(scene)
    assert sorted(pickle.loads(sent).__dict__) == ["e", "effects", "lights", "shading", "spheres"]
    # a string's hash differs between processes: a hash made here would be wrong there
    there = subprocess.run([sys.executable, "-c", "import pickle, sys\nfrom renderers.scene import layouts\n"
                            "print(hash(pickle.loads(sys.stdin.buffer.read())) == hash(layouts.grid(32, 2)))"],
                           input=sent, capture_output=True, check=True).stdout
    assert there.strip() == b"True"
