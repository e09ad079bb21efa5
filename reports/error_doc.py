"""``docs/scene-errors.md``: every way a scene can be refused, and the message a user gets for it.

Each case is one change to the chapter's scene, either to its file (``scenes/chapter3.toml``, edited as
text) or to ``Scene.default()`` through the API (a Python expression, shown as it is run).  The document
gives, for each, every violation the scene checks report: its assumption key (``Violation.assumption``,
the field a program can match on) and its message.  Last, the files refused as a whole (missing, a folder,
too large, not UTF-8) and the error's text as a user reads it.  ``tests/unit/scene/test_error_doc.py`` checks
that the committed document is what the checks say now, so a changed message or a changed verdict fails
until the document is regenerated and the change is read:

    python -m reports.error_doc docs/scene-errors.md
"""

from __future__ import annotations

import contextlib
import math
import sys
import tempfile
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from renderers import Light, Scene, SceneError, Sphere
from renderers.scene.model import MAX_SCENE_BYTES, Effects, Shading

CHAPTER3 = Path(__file__).resolve().parents[1] / "scenes" / "chapter3.toml"

_SPHERES = ('[[spheres]]\nname = "A"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = [0.63, 0.19, 0.16]\n\n'
            '[[spheres]]\nname = "B"\ncenter = [0.5, 0.5, 1.3]\nradius = 0.32\nmaterial = [0.33, 0.44, 0.62]\n\n')
_LIGHTS = ('[[lights]]\nposition = [5.0, 5.0, 10.0]\ncolor = [1.0, 1.0, 1.0]\n\n'
           '[[lights]]\nposition = [-6.0, 2.0, 8.0]\ncolor = [0.9, 0.65, 0.25]\n\n')


@dataclass(frozen=True)
class FileCase:
    """Edits of the chapter's scene file: each ``(old, new)`` replaces the first ``old``, in order."""

    name: str
    what: str
    edits: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class ApiCase:
    """A Python expression over ``S = Scene.default()``: a scene whose ``violations()`` are listed, or a call
    that raises :class:`SceneError`."""

    name: str
    what: str
    expression: str


FILE_CASES = (
    FileCase("spheres-intersect", "sphere B moved into A", (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 0.7]"),)),
    FileCase("spheres-touch", "sphere B moved to touch A exactly",
             (("center = [0.5, 0.5, 1.3]", "center = [1.25, 0.0, 0.0]"), ("radius = 0.32", "radius = 0.25"))),
    FileCase("sphere-contains", "sphere B moved inside A", (("center = [0.5, 0.5, 1.3]", "center = [0.1, 0.1, 0.1]"),)),
    FileCase("camera-inside", "the camera inside A", (("e = 4.0", "e = 0.5"),)),
    FileCase("field-of-view", "the camera nearer than the first sphere's radius, A moved aside",
             (("e = 4.0", "e = 0.9"), ("center = [0.0, 0.0, 0.0]", "center = [5.0, 0.0, -3.0]"))),
    FileCase("light-inside", "light L1 inside A", (("position = [5.0, 5.0, 10.0]", "position = [0.1, 0.0, 0.0]"),)),
    FileCase("light-on-skin", "light L1 exactly on A's skin",
             (("position = [5.0, 5.0, 10.0]", "position = [1.0, 0.0, 0.0]"),)),
    FileCase("not-in-front", "sphere B reaching past the camera plane",
             (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5, 3.9]"),)),
    FileCase("radius-zero", "B's radius 0", (("radius = 0.32", "radius = 0.0"),)),
    FileCase("radius-negative", "B's radius negative", (("radius = 0.32", "radius = -1.0"),)),
    FileCase("radius-nan", "B's radius not a number", (("radius = 0.32", "radius = nan"),)),
    FileCase("radius-too-large", "B's radius an integer past float64",
             (("radius = 0.32", "radius = 1" + "0" * 400),)),
    FileCase("center-infinite", "B's centre at infinity", (("center = [0.5, 0.5, 1.3]", "center = [inf, 0.5, 1.3]"),)),
    FileCase("center-two-numbers", "B's centre of two numbers", (("center = [0.5, 0.5, 1.3]", "center = [0.5, 0.5]"),)),
    FileCase("center-string", "a component of B's centre a string",
             (("center = [0.5, 0.5, 1.3]", 'center = [0.5, "0.5", 1.3]'),)),
    FileCase("duplicate-name", "both spheres named A", (('name = "B"', 'name = "A"'),)),
    FileCase("name-not-a-string", "B's name a number", (('name = "B"', "name = 2"),)),
    FileCase("duplicate-light-name", "light L2 named L1",
             (("position = [-6.0, 2.0, 8.0]", 'name = "L1"\nposition = [-6.0, 2.0, 8.0]'),)),
    FileCase("sphere-and-light-one-name", "light L1 named B",
             (("position = [5.0, 5.0, 10.0]", 'name = "B"\nposition = [5.0, 5.0, 10.0]'),)),
    FileCase("name-with-a-control-character", "B's name holding a terminal escape",
             (('name = "B"', 'name = "B\\u001b[31m"'),)),
    FileCase("name-with-an-invisible-character", "A's name holding a right-to-left override",
             (('name = "A"', 'name = "A\\u202e"'),)),
    FileCase("material-negative", "A's material negative", (("material = [0.63, 0.19, 0.16]",
                                                             "material = [-0.63, 0.19, 0.16]"),)),
    FileCase("material-huge", "A's material past 2^64", (("material = [0.63, 0.19, 0.16]",
                                                         "material = [1e20, 0.19, 0.16]"),)),
    FileCase("colour-negative", "light L1's colour negative", (("color = [1.0, 1.0, 1.0]", "color = [1.0, -1.0, 1.0]"),)),
    FileCase("colour-huge", "light L1's colour past 2^64", (("color = [1.0, 1.0, 1.0]", "color = [1.0, 1e20, 1.0]"),)),
    FileCase("light-position-infinite", "light L2 at infinity",
             (("position = [-6.0, 2.0, 8.0]", "position = [-6.0, -inf, 8.0]"),)),
    FileCase("ambient-negative", "the ambient light negative",
             (("ambient = [0.15, 0.15, 0.16]", "ambient = [0.15, -0.15, 0.16]"),)),
    FileCase("ka-negative", "ka negative", (("ka = 0.1", "ka = -0.1"),)),
    FileCase("kd-huge", "kd past 2^64", (("kd = 0.7", "kd = 1e20"),)),
    FileCase("shininess-nan", "the shininess not a number", (("shininess = 32.0", "shininess = nan"),)),
    FileCase("unknown-model", "a shading model the chapter does not have",
             (('model = "blinn"', 'model = "cook-torrance"'),)),
    FileCase("model-not-a-string", "the shading model a number", (('model = "blinn"', "model = 3"),)),
    FileCase("string-for-number", "ks a string", (("ks = 0.5", 'ks = "half"'),)),
    FileCase("misspelt-key", "B's radius misspelt", (("radius = 0.32", "raduis = 0.32"),)),
    FileCase("missing-key", "the shading without ka", (("ka = 0.1\n", ""),)),
    FileCase("unknown-table", "the effects table misspelt", (("[effects]", "[effect]"),)),
    FileCase("camera-not-a-table", "the camera a number", (("[camera]\ne = 4.0", "camera = 4.0"),)),
    FileCase("no-sphere", "both spheres removed", ((_SPHERES, ""),)),
    FileCase("spheres-not-tables", "the spheres a number", ((_SPHERES, ""), ("[camera]", "spheres = 3\n\n[camera]"))),
    FileCase("lights-not-tables", "the lights a string", ((_LIGHTS, ""), ("[camera]", 'lights = "two"\n\n[camera]'))),
    FileCase("enabled-not-a-flag", "light L1 enabled \"yes\"",
             (("color = [1.0, 1.0, 1.0]\n", 'color = [1.0, 1.0, 1.0]\nenabled = "yes"\n'),)),
    FileCase("shadows-not-a-flag", "the shadows switch 1", (("shadows = true", "shadows = 1"),)),
)

API_CASES = (
    ApiCase("e-not-a-number", "the camera distance a string", 'replace(S, e="4")'),
    ApiCase("e-infinite", "the camera at infinity", "replace(S, e=math.inf)"),
    ApiCase("e-too-large", "the camera distance an integer past float64", "replace(S, e=10**400)"),
    ApiCase("no-sphere", "no sphere at all", "replace(S, spheres=())"),
    ApiCase("spheres-not-spheres", "the spheres numbers", "replace(S, spheres=(1, 2))"),
    ApiCase("lights-not-lights", "the lights strings", 'replace(S, lights=("L1",))'),
    ApiCase("sphere-name-not-a-string", "A's name a number",
            "replace(S, spheres=(replace(S.spheres[0], name=7), S.spheres[1]))"),
    ApiCase("sphere-name-surrogate", "A's name a lone surrogate",
            'replace(S, spheres=(replace(S.spheres[0], name="\\ud800"), S.spheres[1]))'),
    ApiCase("radius-none", "B's radius None (not a number, and float() refuses it)",
            "replace(S, spheres=(S.spheres[0], replace(S.spheres[1], radius=None)))"),
    ApiCase("radius-a-string", "B's radius a string", 'replace(S, spheres=(S.spheres[0], replace(S.spheres[1], '
                                                        'radius="0.32")))'),
    ApiCase("center-two-numbers", "B's centre of two numbers",
            "replace(S, spheres=(S.spheres[0], replace(S.spheres[1], center=(0.5, 0.5))))"),
    ApiCase("center-a-number", "B's centre one number",
            "replace(S, spheres=(S.spheres[0], replace(S.spheres[1], center=0.5)))"),
    ApiCase("center-a-string", "B's centre a string of three characters",
            'replace(S, spheres=(S.spheres[0], replace(S.spheres[1], center="0.5")))'),
    ApiCase("material-two-numbers", "A's material of two numbers",
            "replace(S, spheres=(replace(S.spheres[0], material=(0.5, 0.5)), S.spheres[1]))"),
    ApiCase("position-a-string", "L1's position a string",
            'replace(S, lights=(replace(S.lights[0], position="above"), S.lights[1]))'),
    ApiCase("color-holding-a-string", "a component of L2's colour a string",
            'replace(S, lights=(S.lights[0], replace(S.lights[1], color=(0.9, "0.65", 0.25))))'),
    ApiCase("ambient-two-numbers", "the ambient light of two numbers",
            "replace(S, shading=replace(S.shading, ambient=(0.15, 0.15)))"),
    ApiCase("ka-a-string", "ka a string", 'replace(S, shading=replace(S.shading, ka="0.1"))'),
    ApiCase("shininess-none", "the shininess missing", "replace(S, shading=replace(S.shading, shininess=None))"),
    ApiCase("light-name-not-a-string", "L2's name a number", "replace(S, lights=(S.lights[0], replace(S.lights[1], "
                                                              "name=7)))"),
    ApiCase("enabled-not-a-flag", "L1 enabled \"yes\"", 'replace(S, lights=(replace(S.lights[0], enabled="yes"), '
                                                        "S.lights[1]))"),
    ApiCase("shading-not-shading", "the shading missing", "replace(S, shading=None)"),
    ApiCase("model-not-a-string", "the shading model a number", "replace(S, shading=replace(S.shading, model=3))"),
    ApiCase("effects-not-effects", "the shadows switch a string", 'replace(S, effects=Effects(shadows="on"))'),
    ApiCase("code-too-long", "80 lights: more chamber bits than an int64 holds", "replace(S, lights=S.lights * 40)"),
    ApiCase("lengths-too-far-apart", "a light 2^300 away", "replace(S, lights=(Light((2.0**300, 0.0, 0.0), "
                                                            "(1.0, 1.0, 1.0)),))"),
    ApiCase("radius-too-small", "B's radius 2^-300", "replace(S, spheres=(S.spheres[0], replace(S.spheres[1], "
                                                      "radius=2.0**-300)))"),
    ApiCase("too-small-to-see", "B's radius 1e-9",
            "replace(S, spheres=(S.spheres[0], replace(S.spheres[1], radius=1e-9)))"),
    ApiCase("unknown-sphere", "asking for a sphere by a name it does not have", 'S.sphere_index("Z")'),
    ApiCase("unknown-light", "turning off a light it does not have", 'S.toggled(disabled=["L9"])'),
)


@dataclass(frozen=True)
class ReadCase:
    """A scene file that is refused as a whole, before or while it is read: ``write`` makes it as ``scene.toml``
    in an empty folder, and the document gives the :class:`SceneError`'s text."""

    name: str
    what: str
    write: Callable[[Path], object]


def _edited(*edits: tuple[str, str]) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        text = CHAPTER3.read_text()
        for old, new in edits:
            text = text.replace(old, new, 1)
        path.write_text(text)
    return write


READ_CASES = (
    ReadCase("missing", "no such file", lambda path: None),
    ReadCase("a-folder", "a folder of that name", lambda path: path.mkdir()),
    ReadCase("too-large", f"a file one byte over the limit ({MAX_SCENE_BYTES:,} bytes)",
             lambda path: path.write_bytes(b"#" * (MAX_SCENE_BYTES + 1))),
    ReadCase("not-utf-8", "a file that is not UTF-8 text", lambda path: path.write_bytes(b"e = 4.0 # \xff\n")),
    ReadCase("nested-too-deeply", "an array nested 100,000 deep (within the size limit)",
             lambda path: path.write_text("e = " + "[" * 100_000 + "]" * 100_000 + "\n")),
    ReadCase("one-problem", "the chapter's file with B's radius 0: the message says the problem",
             _edited(("radius = 0.32", "radius = 0.0"))),
    ReadCase("two-problems", "the chapter's file with B's radius 0 and ka negative: every problem, counted",
             _edited(("radius = 0.32", "radius = 0.0"), ("ka = 0.1", "ka = -0.1"))),
)


def read_error(case: ReadCase) -> str:
    """The :class:`SceneError` text for the case's file, read as ``scene.toml`` from the current folder."""
    with tempfile.TemporaryDirectory() as tmp, contextlib.chdir(tmp):
        case.write(Path("scene.toml"))
        try:
            Scene.from_toml("scene.toml")
        except SceneError as exc:
            return str(exc)
    raise ValueError(f"{case.name}: the file is read without an error, so it is no error")


def file_violations(case: FileCase, text: str) -> list[tuple[str, str]]:
    """(assumption, message) of each violation of the chapter's file ``text`` after the case's edits."""
    for old, new in case.edits:
        if old not in text:
            raise ValueError(f"{case.name}: the edit of {old!r} no longer applies to {CHAPTER3.name}")
        text = text.replace(old, new, 1)
    _scene, found = Scene.from_dict(tomllib.loads(text), strict=False, source=case.name)
    return [(v.assumption, v.message) for v in found]


def api_violations(case: ApiCase) -> list[tuple[str, str]]:
    """(assumption, message) of each violation of the case's scene; ("refused", message) for a call refused."""
    names = {"S": Scene.default(), "replace": replace, "math": math, "Scene": Scene, "Sphere": Sphere,
             "Light": Light, "Shading": Shading, "Effects": Effects}
    try:
        result = eval(case.expression, names)  # this module's own constant expressions, never user input
    except SceneError as exc:
        return [("refused", str(exc))]
    return [(v.assumption, v.message) for v in result.violations()]


def _block(name: str, what: str, change: str, found: list[tuple[str, str]]) -> str:
    if not found:
        raise ValueError(f"{name}: the checks accept this scene, so it is no error")
    lines = [f"### `{name}`: {what}", "", change, ""]
    lines += [f"- `{key}`: {message}" for key, message in found]
    return "\n".join(lines) + "\n"


def _code(text: str) -> str:
    """An edit's text as code: a long line cut to its start, a block of lines named by its first."""
    lines = text.strip("\n").split("\n")
    if len(lines) > 3:
        return f"the {len(lines)} lines from `{lines[0]}`"
    if len(text) > 60:
        return f"`{text[:40]}...` ({len(text)} characters)"
    return "`" + text.replace("\n", "\\n") + "`"


def file_block(case: FileCase, text: str) -> str:
    change = "; ".join(f"{_code(old)} → {_code(new) if new else 'removed'}" for old, new in case.edits)
    return _block(case.name, case.what, f"In the file: {change}", file_violations(case, text))


def api_block(case: ApiCase) -> str:
    return _block(case.name, case.what, f"`{case.expression}`", api_violations(case))


HEADER = ("# What a scene can get wrong\n\nGenerated by `python -m reports.error_doc docs/scene-errors.md`; do not "
          "edit by hand. Each case changes the chapter's scene once and lists every violation the checks report: "
          "its assumption key (`Violation.assumption`, the field a program can match on), then its message. A scene with any violation is refused by every renderer and every command "
          "(exit code 2, with the messages); the API raises `SceneError`, whose `violations` are these.\n")


def document() -> str:
    text = CHAPTER3.read_text()
    parts = [HEADER, "## In a scene file\n\nEach edit is made to `scenes/chapter3.toml`.\n"]
    parts += [file_block(c, text) for c in FILE_CASES]
    parts += ["## Through the API\n\nEach expression is evaluated with `S = Scene.default()` (`from renderers import "
              "Scene, Sphere, Light`, `from renderers.scene.model import Shading, Effects`, `from dataclasses import "
              "replace`); a call that is refused is listed under `refused`.\n"]
    parts += [api_block(c) for c in API_CASES]
    parts += ["## Reading the file\n\nA file refused as a whole, before or while it is read, and what the error says "
              "(`SceneError`'s text; on the command line, after `symrender: error: `). Each is `scene.toml` in the "
              "current folder.\n"]
    parts += [f"### `{c.name}`: {c.what}\n\n- {read_error(c)}\n" for c in READ_CASES]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    from ._files import write_document

    return write_document(sys.argv[1:] if argv is None else argv, "python -m reports.error_doc", "docs/scene-errors.md", lambda: document())


if __name__ == "__main__":
    raise SystemExit(main())
