"""The scene model and its standing assumptions (chapter §2).

A scene is immutable data: a pinhole camera at E = (0, 0, e) looking down -z,
any number of spheres (at least one), any number of point lights, shading
parameters and effect toggles.  Every theorem of the chapter is exact only
under the *standing assumptions*, so they are checked, exactly, whenever a
scene is built from a file or rendered (:mod:`renderers.scene.assumptions`):

1. every number is finite and of the right type;
2. radii are positive; vectors have 3 components; colours and materials are
   non-negative;
3. spheres are pairwise disjoint: neither intersecting, touching nor containing
   one another (``|C_i - C_j| > r_i + r_j``);
4. the camera is strictly outside every sphere (``|E - C| > r``);
5. every light is strictly outside every sphere (``|L - C| > r``): a light on a
   sphere's skin makes the Shadow Predicate's ``a2 + b2 > 0`` test degenerate;
6. every sphere lies fully in front of the camera (``c_z + r < e``);
7. ``e > R`` for the first sphere, whose radius defines the field of view;
8. the file has no missing keys, no unknown keys and a known shading model;

and the limits of float64 are respected: the chamber code fits 63 bits, the
lengths span at most 2^400 either side of e, every sphere subtends at least
1e-7 from the camera.  A violation raises :class:`SceneError` naming the
assumption, the objects and the numbers; all violations of a scene are
reported together.
"""

from __future__ import annotations

import math
import stat
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any

from ..errors import SceneError, Violation, shown
from ..formulas import algebra
from . import assumptions

Vec3 = tuple[float, float, float]


def vec3(values: Any) -> Vec3:
    """Three floats from any 3-sequence (a numpy row, a list, a generator's tuple)."""
    x, y, z = values
    return float(x), float(y), float(z)

SHADING_MODELS = assumptions.SHADING_MODELS


@dataclass(frozen=True)
class Sphere:
    name: str
    center: Vec3
    radius: float
    material: Vec3


@dataclass(frozen=True)
class Light:
    position: Vec3
    color: Vec3
    name: str = ""
    enabled: bool = True


@dataclass(frozen=True)
class Shading:
    ambient: Vec3 = (0.15, 0.15, 0.16)
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.5
    shininess: float = 32.0
    model: str = "blinn"


@dataclass(frozen=True)
class Effects:
    """Declared effect toggles.  ``shadows = false`` turns every lit mask to 1."""

    shadows: bool = True


@dataclass(frozen=True)
class Scene:
    """Camera distance ``e``, spheres, lights, shading and effects.

    Construct directly for programmatic use and call :meth:`check` (or
    :func:`renderers.render`, which checks) to enforce the assumptions.
    """

    e: float
    spheres: tuple[Sphere, ...]
    lights: tuple[Light, ...] = ()
    shading: Shading = field(default_factory=Shading)
    effects: Effects = field(default_factory=Effects)

    def __hash__(self) -> int:
        return self._hash

    @cached_property
    def _hash(self) -> int:
        """The hash a frozen dataclass gives, of the fields' tuple, made once: a scene of many spheres is hashed at
        each cached stage of every render."""
        return hash(tuple(getattr(self, f.name) for f in fields(self)))

    def __getstate__(self) -> dict[str, Any]:
        """The fields alone: what is made once a scene stays in its process (a string's hash differs between
        processes)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    # -- construction ---------------------------------------------------------------
    @classmethod
    def default(cls) -> Scene:
        """The chapter-3 scene (seed Cell 1, ``SC3``)."""
        return cls(
            e=4.0,
            spheres=(
                Sphere("A", (0.0, 0.0, 0.0), 1.0, (0.63, 0.19, 0.16)),
                Sphere("B", (0.5, 0.5, 1.3), 0.32, (0.33, 0.44, 0.62)),
            ),
            lights=(
                Light((5.0, 5.0, 10.0), (1.0, 1.0, 1.0), "L1"),
                Light((-6.0, 2.0, 8.0), (0.9, 0.65, 0.25), "L2"),
            ),
            shading=Shading(),
            effects=Effects(),
        )

    @classmethod
    def from_toml(cls, path: str | Path, *, strict: bool = True) -> Any:
        """Read a scene file.

        With ``strict=True`` (default) return the :class:`Scene` or raise
        :class:`SceneError`.  With ``strict=False`` return ``(scene, violations)``
        where ``scene`` is built whenever the file is well-formed (even if it
        breaks the geometric assumptions) and is ``None`` otherwise.
        """
        text = _read_scene_file(Path(path))
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"scene file {str(path)!r} is not valid TOML: {exc}") from None
        except RecursionError:  # tomllib reads nested arrays and inline tables by recursion
            raise SceneError(f"scene file {str(path)!r} nests its arrays or tables too deeply to read; a scene "
                             "nests them two levels deep") from None
        return cls.from_dict(data, strict=strict, source=str(path))

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], *, strict: bool = True, source: str = "scene"
    ) -> Any:
        """Build from the parsed TOML table; see :meth:`from_toml`."""
        parser = _Parser(source)
        scene = parser.scene(data)
        # a scene is built only from a table with nothing wrong in it: then its violations are the assumptions'
        violations = list(parser.violations) if scene is None else check_assumptions(scene)
        if strict:
            if violations:
                raise SceneError(_summary(source, violations), violations)
            return scene
        return scene, violations

    # -- assumptions -----------------------------------------------------------------
    def violations(self) -> list[Violation]:
        return check_assumptions(self)

    def check(self) -> Scene:
        """Return ``self`` if every standing assumption holds, else raise."""
        found = check_assumptions(self)
        if found:
            raise SceneError(_summary("scene", found), found)
        return self

    # -- derived quantities ------------------------------------------------------------
    @property
    def eye(self) -> Vec3:
        return (0.0, 0.0, self.e)

    @property
    def half_width(self) -> float:
        """h = 1.25 e R / sqrt(e^2 - R^2), with R the first sphere's radius."""
        return algebra.half_width(self.e, self.spheres[0].radius, math.sqrt)

    def sphere_index(self, name: str) -> int:
        for i, s in enumerate(self.spheres):
            if s.name == name:
                return i
        raise SceneError(f"no sphere named {name!r}; the scene has {[s.name for s in self.spheres]}")

    def light_name(self, index: int) -> str:
        return self.lights[index].name or f"L{index + 1}"

    def toggled(self, *, shadows: bool | None = None, disabled: Sequence[str] = ()) -> Scene:
        """The scene with its effect toggles changed: shadows on or off, the named lights turned off.

        The chapter's Try 1 (cast shadows off) and Try 2 (light 2 off) as data;
        an unknown light name raises :class:`SceneError` listing the names.
        """
        names = [self.light_name(i) for i in range(len(self.lights))]
        unknown = [n for n in disabled if n not in names]
        if unknown:
            raise SceneError(f"no light named {', '.join(map(repr, unknown))}; the scene's lights are "
                             f"{', '.join(names) or 'none'}")
        lights = tuple(replace(li, enabled=False) if names[i] in disabled else li for i, li in enumerate(self.lights))
        effects = self.effects if shadows is None else replace(self.effects, shadows=shadows)
        return replace(self, lights=lights, effects=effects)

    def scaled(self, factor: float) -> Scene:
        """Every length multiplied by ``factor`` (colours and shading unchanged)."""

        def mul(v: Vec3) -> Vec3:
            return (v[0] * factor, v[1] * factor, v[2] * factor)

        return replace(
            self,
            e=self.e * factor,
            spheres=tuple(replace(s, center=mul(s.center), radius=s.radius * factor) for s in self.spheres),
            lights=tuple(replace(li, position=mul(li.position)) for li in self.lights),
        )

    def normalized(self) -> Scene:
        """The scene scaled by the power of two that brings e into [1, 2) (itself if that would round a number).

        The image is invariant under a uniform scaling (every mask and term is
        homogeneous of degree 0: :mod:`theorems.scale_invariance` proves it), and
        a power of two scales every float exactly and commutes with every
        correctly rounded operation, so rendering the normalized scene gives the
        image of the scene itself, bit for bit, while no square under- or
        overflows (:func:`renderers.scene.assumptions.length_range` bounds the rest).
        """
        return self._normalized

    @cached_property
    def _normalized(self) -> Scene:
        """:meth:`normalized`, made once a scene (a scene never changes): frames of one scene share it, and with it
        its cached hash and the renderers' caches keyed by it."""
        k = assumptions.normalizing_exponent(self)
        if k == 0:
            return self

        def mul(v: Vec3) -> Vec3:
            return (math.ldexp(v[0], -k), math.ldexp(v[1], -k), math.ldexp(v[2], -k))

        return replace(
            self,
            e=math.ldexp(self.e, -k),
            spheres=tuple(replace(s, center=mul(s.center), radius=math.ldexp(s.radius, -k)) for s in self.spheres),
            lights=tuple(replace(li, position=mul(li.position)) for li in self.lights),
        )

    def to_toml(self) -> str:
        """The scene in the file format :meth:`from_toml` reads."""

        def vec(v: Sequence[float]) -> str:
            return "[" + ", ".join(repr(float(c)) for c in v) + "]"

        out = ["[camera]", f"e = {float(self.e)!r}", ""]
        for s in self.spheres:
            out += ["[[spheres]]", f"name = {toml_string(s.name)}", f"center = {vec(s.center)}",
                    f"radius = {float(s.radius)!r}", f"material = {vec(s.material)}", ""]
        for li in self.lights:
            out += ["[[lights]]", f"position = {vec(li.position)}", f"color = {vec(li.color)}"]
            if li.name:
                out.append(f"name = {toml_string(li.name)}")
            if not li.enabled:
                out.append("enabled = false")
            out.append("")
        sh = self.shading
        out += ["[shading]", f"ambient = {vec(sh.ambient)}", f"ka = {float(sh.ka)!r}",
                f"kd = {float(sh.kd)!r}", f"ks = {float(sh.ks)!r}",
                f"shininess = {float(sh.shininess)!r}", f"model = {toml_string(sh.model)}", "",
                "[effects]", f"shadows = {'true' if self.effects.shadows else 'false'}", ""]
        return "\n".join(out)


# ---------------------------------------------------------------------------------------
# The standing assumptions
# ---------------------------------------------------------------------------------------


def check_types(scene: Scene) -> list[Violation]:
    """Every field the right kind of thing: numbers, 3-vectors, strings, booleans."""
    out: list[Violation] = []
    assumptions.real("camera distance e", scene.e, out)
    if not isinstance(scene.spheres, (tuple, list)) or not all(isinstance(s, Sphere) for s in scene.spheres):
        out.append(Violation("type", "spheres must be a tuple of renderers.Sphere"))
        return out
    if not isinstance(scene.lights, (tuple, list)) or not all(isinstance(li, Light) for li in scene.lights):
        out.append(Violation("type", "lights must be a tuple of renderers.Light"))
        return out
    for k, s in enumerate(scene.spheres):
        label = f"sphere {shown(s.name)}" if isinstance(s.name, str) else f"sphere #{k + 1}"
        if not isinstance(s.name, str):
            out.append(Violation("type", f"{label} name must be a string, not {shown(repr(s.name))}"))
        elif not _writable(s.name):
            out.append(Violation("type", f"{label} name holds a lone surrogate, which no file can store"))
        assumptions.vector(f"{label} center", s.center, out)
        assumptions.real(f"{label} radius", s.radius, out)
        assumptions.vector(f"{label} material", s.material, out)
    for k, li in enumerate(scene.lights):
        label = f"light {shown(li.name) or k + 1}" if isinstance(li.name, str) else f"light #{k + 1}"
        if not isinstance(li.name, str):
            out.append(Violation("type", f"{label} name must be a string, not {shown(repr(li.name))}"))
        assumptions.vector(f"{label} position", li.position, out)
        assumptions.vector(f"{label} color", li.color, out)
        if not isinstance(li.enabled, bool):
            out.append(Violation("type", f"{label} enabled must be True or False, not {shown(repr(li.enabled))}"))
    sh = scene.shading
    if not isinstance(sh, Shading):
        out.append(Violation("type", "shading must be a renderers.scene.model.Shading"))
    else:
        assumptions.vector("shading ambient", sh.ambient, out)
        for key in ("ka", "kd", "ks", "shininess"):
            assumptions.real(f"shading {key}", getattr(sh, key), out)
        if not isinstance(sh.model, str):
            out.append(Violation("type", f"shading model must be a string, not {shown(repr(sh.model))}"))
    if not isinstance(scene.effects, Effects) or not isinstance(scene.effects.shadows, bool):
        out.append(Violation("type", "effects must be renderers.scene.model.Effects with shadows True or False"))
    return out


def _writable(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def check_assumptions(scene: Scene) -> list[Violation]:
    """Every standing assumption the scene breaks, in a stable order (:mod:`renderers.scene.assumptions`).

    Scenes are immutable: the answer is cached per scene (a scene built from
    lists rather than tuples is unhashable and checked every time).
    """
    try:
        return list(_cached_violations(scene))
    except TypeError:  # unhashable: lists inside
        return _violations(scene)


def _violations(scene: Scene) -> list[Violation]:
    return check_types(scene) or assumptions.violations(scene)


@lru_cache(maxsize=64)
def _cached_violations(scene: Scene) -> tuple[Violation, ...]:
    return tuple(_violations(scene))


def toml_string(text: str) -> str:
    """A TOML basic string holding ``text`` exactly: quote, backslash and control characters escaped."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


#: a scene file larger than this is refused before it is read (a 512-sphere scene is about 80 KB)
MAX_SCENE_BYTES = 16 << 20


def _read_scene_file(path: Path) -> str:
    """The file's text: a regular file of at most MAX_SCENE_BYTES, UTF-8 (a leading byte-order mark dropped);
    refused otherwise, before reading."""
    where = shown(str(path))
    try:
        st = path.stat()
    except FileNotFoundError:
        raise SceneError(f"scene file {where!r} does not exist") from None
    except OSError as exc:
        raise SceneError(f"scene file {where!r} cannot be read: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise SceneError(f"scene file {where!r} is not a regular file (a device, FIFO or folder is refused)")
    if st.st_size > MAX_SCENE_BYTES:
        raise SceneError(f"scene file {where!r} has {st.st_size:,} bytes, more than the {MAX_SCENE_BYTES:,} a scene "
                         "file may have")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SCENE_BYTES + 1)
        if len(raw) > MAX_SCENE_BYTES:
            raise SceneError(f"scene file {where!r} grew past {MAX_SCENE_BYTES:,} bytes while it was read")
        return raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8")  # a byte-order mark, as some editors write: not text
    except OSError as exc:
        raise SceneError(f"scene file {where!r} cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise SceneError(f"scene file {where!r} is not UTF-8 text: {exc.reason} at byte {exc.start}") from None


def _summary(source: str, violations: Sequence[Violation]) -> str:
    if len(violations) == 1:
        return f"{source}: {violations[0].message}"
    return f"{source}: {len(violations)} problems: " + "; ".join(x.message for x in violations)


# ---------------------------------------------------------------------------------------
# Reading the file format
# ---------------------------------------------------------------------------------------


class _Parser:
    """Turns the TOML tables into dataclasses, collecting every format error."""

    TOP = {"camera", "spheres", "lights", "shading", "effects"}

    def __init__(self, source: str) -> None:
        self.source = source
        self.violations: list[Violation] = []

    def fail(self, msg: str, key: str = "format") -> None:
        self.violations.append(Violation(key, msg))

    def keys(self, where: str, table: Any, required: set[str], optional: set[str]) -> bool:
        if not isinstance(table, Mapping):
            self.fail(f"{where} must be a table, not {type(table).__name__}")
            return False
        for k in sorted(required - table.keys()):
            self.fail(f"{where} is missing the key {k!r}", "missing-key")
        for k in sorted(table.keys() - required - optional):
            allowed = sorted(required | optional)
            self.fail(f"{where} has an unknown key {shown(repr(k))} (allowed: {', '.join(allowed)})", "unknown-key")
        return not (required - table.keys())

    def number(self, where: str, value: Any) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"{where} must be a number, not {shown(repr(value))}")
            return None
        try:
            return float(value)
        except OverflowError:
            self.fail(f"{where} = {shown(value, 40)} is too large for a float", "finite")
            return None

    def vector(self, where: str, value: Any) -> Vec3 | None:
        if not isinstance(value, list) or len(value) != 3:
            self.fail(f"{where} must be a list of 3 numbers, not {shown(repr(value))}", "vector")
            return None
        comps = [self.number(f"{where}[{k}]", c) for k, c in enumerate(value)]
        if any(c is None for c in comps):
            return None
        return (comps[0], comps[1], comps[2])  # type: ignore[return-value]

    def name(self, where: str, table: Mapping[str, Any], default: str) -> str | None:
        name = table.get("name", default)
        if not isinstance(name, str):
            self.fail(f"{where} name must be a string, not {shown(repr(name))}")
            return None
        return name

    def camera(self, data: Mapping[str, Any]) -> float | None:
        if "camera" in data and self.keys("[camera]", data["camera"], {"e"}, set()):
            return self.number("[camera] e", data["camera"]["e"])
        return None

    def spheres(self, data: Mapping[str, Any]) -> list[Sphere]:
        raw = data.get("spheres", [])
        if not isinstance(raw, list):
            self.fail(f"spheres must be an array of tables ([[spheres]]), not {shown(repr(raw))}")
            return []
        out = []
        for k, t in enumerate(raw):
            where = f"[[spheres]] #{k + 1}"
            if not self.keys(where, t, {"center", "radius", "material"}, {"name"}):
                continue
            name = self.name(where, t, chr(ord("A") + k) if k < 26 else f"S{k + 1}")
            if name is None:
                continue
            label = f"sphere {shown(name)}"
            c, r, m = (self.vector(f"{label} center", t["center"]), self.number(f"{label} radius", t["radius"]),
                       self.vector(f"{label} material", t["material"]))
            if c is not None and r is not None and m is not None:
                out.append(Sphere(name, c, r, m))
        return out

    def lights(self, data: Mapping[str, Any]) -> list[Light]:
        raw = data.get("lights", [])
        if not isinstance(raw, list):
            self.fail(f"lights must be an array of tables ([[lights]]), not {shown(repr(raw))}")
            return []
        out = []
        for k, t in enumerate(raw):
            where = f"[[lights]] #{k + 1}"
            if not self.keys(where, t, {"position", "color"}, {"name", "enabled"}):
                continue
            name = self.name(where, t, f"L{k + 1}")
            enabled = t.get("enabled", True)
            if not isinstance(enabled, bool):
                self.fail(f"{where} enabled must be true or false, not {shown(repr(enabled))}")
                continue
            if name is None:
                continue
            p = self.vector(f"light {shown(name)} position", t["position"])
            col = self.vector(f"light {shown(name)} color", t["color"])
            if p is not None and col is not None:
                out.append(Light(p, col, name, enabled))
        return out

    def shading(self, data: Mapping[str, Any]) -> Shading | None:
        req = {"ambient", "ka", "kd", "ks", "shininess", "model"}
        if "shading" not in data or not self.keys("[shading]", data["shading"], req, set()):
            return None
        sh = data["shading"]
        amb = self.vector("[shading] ambient", sh["ambient"])
        nums = {k: self.number(f"[shading] {k}", sh[k]) for k in ("ka", "kd", "ks", "shininess")}
        model = sh["model"]
        if not isinstance(model, str):
            self.fail(f"[shading] model must be a string, not {shown(repr(model))}", "model")
            return None
        if amb is None or any(x is None for x in nums.values()):
            return None
        return Shading(amb, nums["ka"], nums["kd"], nums["ks"], nums["shininess"], model)  # type: ignore[arg-type]

    def effects(self, data: Mapping[str, Any]) -> Effects:
        if "effects" not in data or not self.keys("[effects]", data["effects"], set(), {"shadows"}):
            return Effects()
        shadows = data["effects"].get("shadows", True)
        if not isinstance(shadows, bool):
            self.fail(f"[effects] shadows must be true or false, not {shown(repr(shadows))}")
            return Effects()
        return Effects(shadows=shadows)

    def scene(self, data: Any) -> Scene | None:
        """The scene, when the table has nothing wrong in it; else None, with at least one violation saying why."""
        n0 = len(self.violations)
        if not self.keys("the scene file", data, {"camera", "spheres", "shading"}, {"lights", "effects"}):
            return None
        e, spheres, lights = self.camera(data), self.spheres(data), self.lights(data)
        shading, effects = self.shading(data), self.effects(data)
        # camera and shading give None only after a violation saying why: a None here always has its reason
        if len(self.violations) > n0 or e is None or shading is None:
            return None
        return Scene(e, tuple(spheres), tuple(lights), shading, effects)
