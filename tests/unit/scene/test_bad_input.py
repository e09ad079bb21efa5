"""Bad input never harms and never lies: typed errors, exact assumption checks, files refused before reading."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from renderers import InvalidArgument, Light, Scene, SceneError, Sphere, census, render
from renderers.audit.census import against_oracle
from renderers.predicates import shadow
from renderers.scene.model import MAX_SCENE_BYTES, Effects

ROOT = Path(__file__).resolve().parents[3]
A = Scene.default().spheres[0]


def _with(**changes) -> Scene:
    return replace(Scene.default(), **changes)


@pytest.mark.parametrize("call, words", [
    (lambda: render(Scene.default(), 8, method="symbolic", plan="garbage"), "plan must be"),
    (lambda: render(_with(e="4"), 8), "camera distance e must be a number"),
    (lambda: render(_with(spheres=(replace(A, radius=None),)), 8), "radius must be a number"),
    (lambda: render(_with(spheres=(replace(A, radius=10**400),)), 8), "too large for a float"),
    (lambda: render(_with(effects=Effects("no")), 8), "shadows True or False"),
    (lambda: render(_with(lights=(replace(Scene.default().lights[0], enabled="no"),)), 8), "enabled must be True"),
    (lambda: render(Scene.default(), 8, method="symbolic", cull="no"), "cull must be True or False"),
    (lambda: render("scene", 8), "needs a renderers.Scene"),
    (lambda: Scene.from_dict({"camera": 4.0, "spheres": [], "shading": "abc"}), "[camera] must be a table"),
    (lambda: Scene.from_dict([1, 2]), "the scene file must be a table"),
])
def test_api_misuse_is_the_project_s_error_naming_the_problem(call, words):
    with pytest.raises(InvalidArgument) as info:
        call()
    assert words in str(info.value)


@pytest.mark.parametrize("call, message", [
    (lambda: census(render(Scene.default(), 8), "b"), "the second argument must be a renderers.Frame (from render), "
                                                      "not str"),
    (lambda: census(None, render(Scene.default(), 8)), "the first argument must be a renderers.Frame (from render), "
                                                       "not NoneType"),
    (lambda: census(render(Scene.default(), 8), render(Scene.default(), 4)),
     "cannot compare frames of shapes (8, 8) and (4, 4)"),
    (lambda: census(render(Scene.default(), 8), render(Scene.default().scaled(2.0), 8)),
     "cannot compare frames of different scenes"),
    (lambda: census(render(Scene.default(), 8), render(Scene.default(), 8), arbiter="float"),
     "unknown arbiter 'float'; use 'exact' or None"),
    (lambda: against_oracle(render(Scene.default(), 8), render(Scene.default(), 8)),
     "the oracle frame must come from method 'exact', not 'symbolic'"),
    (lambda: shadow.blocked(np.zeros(3), np.ones(3), np.full(3, 3.0), 1.0, method="exact"),
     "unknown shadow method 'exact'; choose one of roots, naive, stable, certified"),
    (lambda: shadow.delta_sign(np.zeros(3), np.ones(3), np.full(3, 3.0), 1.0, method="roots"),
     "unknown discriminant method 'roots'; choose one of naive, stable, certified"),
])
def test_the_census_and_shadow_apis_refuse_misuse_in_these_words(call, message):
    with pytest.raises(InvalidArgument) as info:
        call()
    assert str(info.value) == message


def test_a_malformed_table_names_the_key_never_returns_none(tmp_path):
    for text, words in (("camera = 4.0\nspheres = []\n[shading]\n", "[camera] must be a table"),
                        ('shading = "abc"\n[camera]\ne = 4\n[[spheres]]\ncenter = [0,0,0]\nradius = 1\n'
                         "material = [1,1,1]\n", "[shading] must be a table")):
        path = tmp_path / "s.toml"
        path.write_text(text)
        with pytest.raises(SceneError, match=words.replace("[", r"\[")):
            Scene.from_toml(path)
        scene, violations = Scene.from_toml(path, strict=False)
        assert scene is None and violations


def test_a_device_or_an_oversized_file_is_refused_before_it_is_read(tmp_path):
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.from_toml("/dev/zero")
    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:
        fh.truncate(MAX_SCENE_BYTES + 1)  # sparse: no disk used
    with pytest.raises(SceneError, match="more than the"):
        Scene.from_toml(big)


def test_a_scene_file_of_exactly_the_limit_is_read():
    import tempfile

    text = (Path(__file__).resolve().parents[3] / "scenes" / "chapter3.toml").read_bytes()
    with tempfile.TemporaryDirectory() as folder:
        edge = Path(folder) / "edge.toml"
        edge.write_bytes(text + b"#" + b" " * (MAX_SCENE_BYTES - len(text) - 2) + b"\n")
        assert edge.stat().st_size == MAX_SCENE_BYTES
        assert Scene.from_toml(edge) == Scene.from_toml(Path(__file__).resolve().parents[3] / "scenes" / "chapter3.toml")


@given(st.text(min_size=1, max_size=40).filter(lambda t: not any(0xD800 <= ord(c) <= 0xDFFF for c in t)))
def test_to_toml_round_trips_any_name(name):
    scene = _with(spheres=(replace(A, name=name), replace(Scene.default().spheres[1], name=name + "'")),
                  lights=(replace(Scene.default().lights[0], name=name),))
    import tomllib

    back = Scene.from_dict(tomllib.loads(scene.to_toml()), strict=False)[0]  # the file format's own reader
    assert back == scene


def test_names_with_control_characters_are_shown_escaped():
    bad = _with(spheres=(replace(A, name="A\x1b[31m"), replace(A, name="A\x1b[31m", center=(9.0, 9.0, -9.0))))
    with pytest.raises(SceneError) as info:
        bad.check()
    assert "\x1b" not in str(info.value) and "\\x1b" in str(info.value)


_HIDDEN = st.text(min_size=1, max_size=12).filter(
    lambda t: any(not c.isprintable() for c in t) and not any(0xD800 <= ord(c) <= 0xDFFF for c in t))


@given(_HIDDEN, st.sampled_from(["sphere", "light"]))
def test_a_name_holding_a_control_or_invisible_character_is_refused_and_its_message_is_visible_text(name, kind):
    default = Scene.default()
    scene = (_with(spheres=(replace(A, name=name), default.spheres[1])) if kind == "sphere"
             else _with(lights=(replace(default.lights[0], name=name), default.lights[1])))
    found = [v for v in scene.violations() if v.assumption == "names"]
    assert any("control or invisible character" in v.message and v.message.startswith(kind) for v in found), found
    assert all(c.isprintable() for v in found for c in v.message)


@pytest.mark.parametrize("lights, words", [
    (("L1", "L1"), "light name 'L1' is used 2 times"),
    (("", "L1"), "light name 'L1' is used 2 times"),  # an unnamed first light is L1 already
    (("B", ""), "'B' names both a sphere and a light"),
])
def test_two_things_of_one_name_are_refused_so_that_every_flag_and_parameter_names_one(lights, words):
    default = Scene.default()
    scene = _with(lights=tuple(replace(li, name=n) for li, n in zip(default.lights, lights, strict=True)))
    with pytest.raises(SceneError, match=re.escape(words)):
        scene.check()


def test_a_scene_file_nested_past_what_the_reader_recurses_is_refused_in_one_paragraph(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("e = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(SceneError, match="nests its arrays or tables too deeply to read"):
        Scene.from_toml(path)
    proc = subprocess.run([sys.executable, "-m", "reports", "render", "--scene", str(path), "--out",
                           str(tmp_path / "x.png")], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert proc.returncode == 2 and "too deeply" in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.toml"]


# -- the standing assumptions, exactly ---------------------------------------------------


def _two(c2, r2, r1=1.0) -> Scene:
    return _with(spheres=(replace(A, radius=r1), Sphere("B", c2, r2, (0.3, 0.4, 0.6))), lights=())


def test_exactly_tangent_spheres_are_refused():
    assert [v.assumption for v in _two((0.0, 0.0, -3.0), 2.0).violations()] == ["disjoint"]
    assert "touch" in _two((0.0, 0.0, -3.0), 2.0).violations()[0].message


def test_spheres_overlapping_by_one_ulp_are_refused_and_one_ulp_apart_accepted():
    assert [v.assumption for v in _two((0.0, 0.0, -3.0), math.nextafter(2.0, 3.0)).violations()] == ["disjoint"]
    assert _two((0.0, 0.0, -3.0), math.nextafter(2.0, 1.0)).violations() == []
    # off the axis, where |C_A - C_B| is irrational: 3-4-5 makes it exact, one ulp either way decides
    assert [v.assumption for v in _two((3.0, 0.0, -4.0), 4.0).violations()] == ["disjoint"]
    assert _two((3.0, 0.0, -4.0), math.nextafter(4.0, 0.0)).violations() == []


def test_a_light_exactly_on_a_skin_is_refused():
    on = _with(lights=(Light((0.0, 0.0, 1.0), (1.0, 1.0, 1.0)),))  # |L| = 1 exactly: on A
    (v,) = on.violations()
    assert v.assumption == "light-outside" and " on sphere A" in v.message
    assert _with(lights=(Light((0.0, 0.0, math.nextafter(1.0, 2.0)), (1.0, 1.0, 1.0)),)).violations() == []
    # 0.6 and 0.8 are not 3/5 and 4/5: in floats 0.6^2 + 0.8^2 rounds to 1, on the skin, yet exactly the light
    # lies outside A, and the exact check accepts it
    assert 0.6**2 + 0.8**2 == 1.0
    assert _with(lights=(Light((0.6, 0.8, 0.0), (1.0, 1.0, 1.0)),)).violations() == []


def test_a_sphere_touching_the_camera_plane_is_refused_exactly():
    touching = _with(spheres=(A, replace(Scene.default().spheres[1], center=(2.0, 2.0, 3.5), radius=0.5)))
    assert [v.assumption for v in touching.violations()] == ["in-front"]


@pytest.mark.parametrize("k", [-540, -300, 300, 600])
def test_a_valid_scene_at_any_scale_is_accepted(k):
    assert Scene.default().scaled(2.0**k).violations() == []


@pytest.mark.parametrize("scene, words", [
    (_with(lights=(Light((1e200, 0.0, 0.0), (1.0, 1.0, 1.0)),)), "float64 cannot carry"),
    (_with(spheres=(A, replace(Scene.default().spheres[1], radius=5e-324))), "float64 cannot carry"),
    (_with(spheres=(A, replace(Scene.default().spheres[1], center=(0.0, 0.0, -1e6), radius=1e-2))),
     "subtends"),
])
def test_what_float64_cannot_render_is_refused_naming_the_bound(scene, words):
    with pytest.raises(SceneError) as info:
        render(scene, 8)
    assert words in str(info.value) and all(v.assumption == "limits" for v in info.value.violations)


def test_the_scene_check_is_exact_and_fast_on_512_spheres():
    from renderers.scene import layouts

    scene = layouts.field(512, 16)
    assert scene.violations() == []
    moved = replace(scene, spheres=(*scene.spheres[:-1], replace(scene.spheres[-1], center=scene.spheres[-2].center)))
    assert any("intersect" in v.message or "contains" in v.message for v in moved.violations())


# -- memory -------------------------------------------------------------------------------


def test_the_memory_check_honours_a_cgroup_v2_limit(tmp_path):
    from renderers.machine.memory import cgroup_limit

    (tmp_path / "cgroup").write_text("0::/job\n")
    job = tmp_path / "fs" / "job"
    job.mkdir(parents=True)
    (job / "memory.max").write_text(f"{1 << 30}\n")
    (job / "memory.current").write_text(f"{200 << 20}\n")
    assert cgroup_limit(tmp_path / "cgroup", tmp_path / "fs") == (1 << 30) - (200 << 20)
    (job / "memory.max").write_text("max\n")
    assert cgroup_limit(tmp_path / "cgroup", tmp_path / "fs") is None


def test_the_memory_check_honours_a_cgroup_v1_limit(tmp_path):
    from renderers.machine.memory import cgroup_limit

    (tmp_path / "cgroup").write_text("12:cpu,cpuacct:/x\n4:memory:/job\n")
    job = tmp_path / "fs" / "memory" / "job"
    job.mkdir(parents=True)
    (job / "memory.limit_in_bytes").write_text(f"{1 << 30}\n")
    (job / "memory.usage_in_bytes").write_text("0\n")
    assert cgroup_limit(tmp_path / "cgroup", tmp_path / "fs") == 1 << 30


def test_a_frame_the_cgroup_cannot_hold_is_refused_before_any_work(monkeypatch):
    import renderers.machine.memory as r

    monkeypatch.setattr(r, "cgroup_limit", lambda: 1 << 30)  # a 1 GiB container
    with pytest.raises(InvalidArgument, match="available to this process"):
        render(Scene.default(), 6000)


def test_a_frame_one_pixel_high_is_tiled_by_area():
    """Working memory beyond the frame stays within the reserve the memory check counts on, whatever the width."""
    import tracemalloc

    from renderers.machine.memory import WORKING_BYTES

    def working(width: int) -> int:
        tracemalloc.start()
        try:
            frame = render(Scene.default(), width, 1, method="numeric")
            _now, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        return peak - frame.image.nbytes - frame.chambers.nbytes

    narrow, wide = working(1_000_000), working(4_000_000)
    assert wide < WORKING_BYTES, f"{wide / 2**20:.0f} MiB beyond the frame, more than the {WORKING_BYTES >> 20} reserved"
    assert wide < 1.5 * narrow + (8 << 20), f"working memory grew with the width: {narrow >> 20} -> {wide >> 20} MiB"


@pytest.mark.parametrize("where", ["light", "material", "ambient", "kd"])
def test_a_colour_so_large_that_shading_overflows_is_refused(where):
    s = Scene.default()
    huge = 1e308  # found by the deep profile: accepted, then every method overflowed to inf
    if where == "light":
        s = replace(s, lights=(replace(s.lights[0], color=(huge, 1.0, 1.0)),) + s.lights[1:])
    elif where == "material":
        s = replace(s, spheres=(replace(s.spheres[0], material=(huge, 0.1, 0.1)),) + s.spheres[1:])
    elif where == "ambient":
        s = replace(s, shading=replace(s.shading, ambient=(huge, 0.1, 0.1)))
    else:
        s = replace(s, shading=replace(s.shading, kd=huge))
    with pytest.raises(SceneError, match="2\\^64"):
        render(s, 8, method="numeric")


def test_a_sphere_is_too_small_to_see_by_its_angle_from_the_camera_not_by_its_radius():
    # radius 9e-8 subtends 2.1e-7 at 0.42 from the camera (seen) and 2e-8 at 4.5 (below 1e-7: refused)
    a = Sphere("A", (0.0, 0.0, 0.0), 1.0, (0.5, 0.5, 0.5))
    near = Scene(e=1.5, spheres=(a, Sphere("T", (0.3, 0.0, 1.2), 9e-8, (0.5, 0.5, 0.5))), lights=())
    far = replace(near, spheres=(a, Sphere("T", (0.3, 0.0, -3.0), 9e-8, (0.5, 0.5, 0.5))))
    assert near.violations() == []
    assert [v.assumption for v in far.violations()] == ["limits"], far.violations()
    assert "sphere T subtends r / |E - C| = 2e-08 from the camera, below 1e-07" in far.violations()[0].message


def test_a_camera_exactly_on_a_skin_is_not_outside_it_and_one_ulp_off_it_is():
    from renderers.scene.assumptions import camera_outside
    e = Scene.default().e
    # a 3-4-5 triangle: |E - C| = 5 exactly, off the axis
    on = _with(spheres=(A, replace(A, name="B", center=(3.0, 0.0, e - 4.0), radius=5.0)))
    found = camera_outside(on)
    assert [v.assumption for v in found] == ["camera-outside"], f"the camera on B's skin is not refused: {found}"
    assert "not outside sphere B" in found[0].message, found
    assert camera_outside(replace(on, spheres=(A, replace(on.spheres[1], radius=math.nextafter(5.0, 0.0))))) == []


@pytest.mark.parametrize("e", [2.0, 3.5, 1024.0])
def test_the_normalizing_scale_is_refused_where_dividing_by_it_would_round_a_subnormal_radius(e):
    from renderers.scene.assumptions import normalizing_exponent
    k = math.frexp(e)[1] - 1
    assert normalizing_exponent(_with(e=e)) == k >= 1
    # 2^-1074 / 2^k rounds (to 0): the scene is left at its own scale
    tiny = _with(e=e, spheres=(A, replace(A, name="B", center=(0.0, 0.0, -4.0), radius=5e-324)))
    assert normalizing_exponent(tiny) == 0


#: m 2^k for |m| <= 2^53: k up to 970 keeps it within float64 (2^53 2^971 = 2^1024 overflows, as deep found)
_near = st.builds(lambda m, k: math.ldexp(m, k), st.integers(-2**53, 2**53), st.integers(-1074, 970))


@given(_near, _near, st.integers(-3, 3), st.sampled_from([None, "sum", "a"]))
def test_the_sum_comparison_is_exact_even_where_the_float_sum_rounds_onto_c(a, b, ulps, at):
    # c drawn at, and a few ulps from, fl(a + b) or a itself: the ties and near-ties the check must settle
    from fractions import Fraction

    from renderers.scene.assumptions import sum_less_than
    with np.errstate(over="ignore"):
        base = {"sum": a + b, "a": a, None: b}[at]
    if not math.isfinite(base):
        base = math.copysign(np.finfo(float).max, base)
    c = base
    for _ in range(abs(ulps)):
        c = math.nextafter(c, math.copysign(math.inf, ulps))
    if not math.isfinite(c):
        c = base
    got = sum_less_than(np.array([a]), np.array([b]), c)[0]
    assert got == (Fraction(a) + Fraction(b) < Fraction(c)), (a, b, c)


@pytest.mark.parametrize("a, b, c, less", [
    (2.0**60, -1.0, 2.0**60, True),     # fl(a + b) = c, yet a + b is below it
    (2.0**60, 1.0, 2.0**60, False),     # and above it
    (1.0, -2.0**-54, 1.0, True),        # a tie to even, rounded up onto c
    (2.0**-1074, -2.0**-1074, 0.0, False),
    (1.7e308, 1.7e308, 1.7976931348623157e308, False),    # fl(a + b) overflows to inf
    (-1.7e308, -1.7e308, -1.7976931348623157e308, True),
])
def test_the_sum_comparison_settles_the_cases_where_the_float_sum_equals_c_or_overflows(a, b, c, less):
    from renderers.scene.assumptions import sum_less_than
    assert sum_less_than(np.array([a]), np.array([b]), c)[0] == less


def test_a_scene_file_that_grows_past_the_limit_while_it_is_read_is_refused_in_these_words(tmp_path, monkeypatch):
    import io

    from renderers.scene import model as scene_module
    monkeypatch.chdir(tmp_path)  # a short name: a long one is shown shortened
    small = Path("growing.toml")
    small.write_text("e = 4.0\n", encoding="utf-8")
    # the stat said 8 bytes; by the time it is read, the file (another program writing it) holds more than the limit
    monkeypatch.setattr(scene_module, "open", lambda *a, **k: io.BytesIO(b"#" * (MAX_SCENE_BYTES + 1)), raising=False)
    with pytest.raises(SceneError) as info:
        Scene.from_toml(small)
    assert str(info.value) == "scene file 'growing.toml' grew past 16,777,216 bytes while it was read"


def test_a_scene_path_that_cannot_be_looked_up_or_read_is_refused_with_the_system_s_reason(tmp_path, monkeypatch):
    import errno
    import io

    from renderers.scene import model as scene_module
    monkeypatch.chdir(tmp_path)
    Path("plain.toml").write_text("e = 4.0\n", encoding="utf-8")
    # a path through a regular file: the lookup itself fails, with an error other than "no such file"
    with pytest.raises(SceneError) as info:
        Scene.from_toml(Path("plain.toml") / "scene.toml")
    assert str(info.value) == "scene file 'plain.toml/scene.toml' cannot be read: Not a directory"

    # the lookup succeeds and the read fails (a failing disk, a network file system gone away)
    def failing(*_a, **_k) -> io.BytesIO:
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(scene_module, "open", failing, raising=False)
    with pytest.raises(SceneError) as info:
        Scene.from_toml(Path("plain.toml"))
    assert str(info.value) == "scene file 'plain.toml' cannot be read: Input/output error"
