"""The scene model and its standing assumptions (chapter §2).

A scene is immutable data: a pinhole camera at E = (0, 0, e) looking down -z,
any number of spheres (at least one), any number of point lights, shading
parameters and effect toggles.  Every theorem of the chapter is exact only
under the *standing assumptions*, so they are checked when a scene is built
from a file, stated one by one, never smuggled:

1. every number is finite;
2. radii are positive; vectors have 3 components; colours and materials are
   non-negative;
3. spheres are pairwise disjoint: neither intersecting nor containing one
   another (``|C_i - C_j| > r_i + r_j``);
4. the camera is strictly outside every sphere (``|E - C| > r``);
5. every light is strictly outside every sphere (``|L - C| > r``): a light on a
   sphere's skin makes the Shadow Predicate's ``a2 + b2 > 0`` test degenerate;
6. every sphere lies fully in front of the camera (``c_z + r < e``);
7. ``e > R`` for the first sphere, whose radius defines the field of view;
8. the file has no missing keys, no unknown keys and a known shading model.

A violation raises :class:`SceneError` naming the assumption, the objects and
the numbers; all violations of a scene are reported together.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .chambers import CODE_BITS, code_bits
from .errors import SceneError, Violation

Vec3 = tuple[float, float, float]

SHADING_MODELS = ("blinn", "phong")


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
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SceneError(f"scene file {str(path)!r} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(f"scene file {str(path)!r} cannot be read: {exc}") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"scene file {str(path)!r} is not valid TOML: {exc}") from None
        return cls.from_dict(data, strict=strict, source=str(path))

    @classmethod
    def from_dict(
        cls, data: Mapping[str, Any], *, strict: bool = True, source: str = "scene"
    ) -> Any:
        """Build from the parsed TOML table; see :meth:`from_toml`."""
        parser = _Parser(source)
        scene = parser.scene(data)
        violations = list(parser.violations)
        if scene is not None:
            violations += check_assumptions(scene)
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
        r = self.spheres[0].radius
        return 1.25 * self.e * r / math.sqrt(self.e * self.e - r * r)

    def sphere_index(self, name: str) -> int:
        for i, s in enumerate(self.spheres):
            if s.name == name:
                return i
        raise SceneError(f"no sphere named {name!r}; the scene has {[s.name for s in self.spheres]}")

    def light_name(self, index: int) -> str:
        return self.lights[index].name or f"L{index + 1}"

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

    def to_toml(self) -> str:
        """The scene in the file format :meth:`from_toml` reads."""

        def vec(v: Sequence[float]) -> str:
            return "[" + ", ".join(repr(float(c)) for c in v) + "]"

        out = ["[camera]", f"e = {float(self.e)!r}", ""]
        for s in self.spheres:
            out += ["[[spheres]]", f"name = {s.name!r}".replace("'", '"'), f"center = {vec(s.center)}",
                    f"radius = {float(s.radius)!r}", f"material = {vec(s.material)}", ""]
        for li in self.lights:
            out += ["[[lights]]", f"position = {vec(li.position)}", f"color = {vec(li.color)}"]
            if li.name:
                out.append(f'name = "{li.name}"')
            if not li.enabled:
                out.append("enabled = false")
            out.append("")
        sh = self.shading
        out += ["[shading]", f"ambient = {vec(sh.ambient)}", f"ka = {float(sh.ka)!r}",
                f"kd = {float(sh.kd)!r}", f"ks = {float(sh.ks)!r}",
                f"shininess = {float(sh.shininess)!r}", f'model = "{sh.model}"', "",
                "[effects]", f"shadows = {'true' if self.effects.shadows else 'false'}", ""]
        return "\n".join(out)


# ---------------------------------------------------------------------------------------
# The standing assumptions
# ---------------------------------------------------------------------------------------


def _dist(p: Sequence[float], q: Sequence[float]) -> float:
    return math.sqrt(sum((a - b) ** 2 for a, b in zip(p, q, strict=True)))


def _finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def check_assumptions(scene: Scene) -> list[Violation]:
    """Every standing assumption the scene breaks, in a stable order."""
    v: list[Violation] = []
    # -- 1-2: numbers, shapes, signs ------------------------------------------------------
    if not math.isfinite(scene.e):
        v.append(Violation("finite", f"camera distance e = {scene.e} is not finite"))
    if len(scene.spheres) < 1:
        v.append(Violation("spheres", "the scene has no sphere; at least one is needed"))
    names = [s.name for s in scene.spheres]
    for n in sorted({n for n in names if names.count(n) > 1}):
        v.append(Violation("names", f"sphere name {n!r} is used {names.count(n)} times"))
    for s in scene.spheres:
        for label, vec in (("center", s.center), ("material", s.material)):
            if len(vec) != 3:
                v.append(Violation("vector", f"sphere {s.name} {label} has {len(vec)} components, not 3"))
            elif not _finite(vec):
                v.append(Violation("finite", f"sphere {s.name} {label} {list(vec)} is not finite"))
        if not math.isfinite(s.radius):
            v.append(Violation("finite", f"sphere {s.name} radius {s.radius} is not finite"))
        elif s.radius <= 0:
            v.append(Violation("radius", f"sphere {s.name} radius {s.radius:g} is not > 0"))
        if len(s.material) == 3 and any(c < 0 for c in s.material):
            v.append(Violation("colour", f"sphere {s.name} material {list(s.material)} has a negative component"))
    for i, li in enumerate(scene.lights):
        nm = li.name or f"L{i + 1}"
        for label, vec in (("position", li.position), ("color", li.color)):
            if len(vec) != 3:
                v.append(Violation("vector", f"light {nm} {label} has {len(vec)} components, not 3"))
            elif not _finite(vec):
                v.append(Violation("finite", f"light {nm} {label} {list(vec)} is not finite"))
        if len(li.color) == 3 and any(c < 0 for c in li.color):
            v.append(Violation("colour", f"light {nm} color {list(li.color)} has a negative component"))
    sh = scene.shading
    if len(sh.ambient) != 3:
        v.append(Violation("vector", f"shading ambient has {len(sh.ambient)} components, not 3"))
    elif not _finite(sh.ambient) or any(c < 0 for c in sh.ambient):
        v.append(Violation("colour", f"shading ambient {list(sh.ambient)} must be finite and >= 0"))
    for key in ("ka", "kd", "ks", "shininess"):
        val = getattr(sh, key)
        if not math.isfinite(val) or val < 0:
            v.append(Violation("shading", f"shading {key} = {val} must be finite and >= 0"))
    if sh.model not in SHADING_MODELS:
        v.append(Violation("model", f"shading model {sh.model!r} is unknown; use one of {list(SHADING_MODELS)}"))
    bits = code_bits(len(scene.spheres), len(scene.lights))
    if bits > CODE_BITS:
        v.append(Violation("limits", f"{len(scene.spheres)} spheres and {len(scene.lights)} lights need {bits} bits "
                           f"of chamber code, more than the {CODE_BITS} an int64 code holds "
                           f"(the surface index takes {bits - len(scene.lights)}, each light one)"))
    if v:  # geometry below needs sound numbers
        return v

    # -- 3: spheres pairwise disjoint ------------------------------------------------------
    sp = scene.spheres
    for i in range(len(sp)):
        for j in range(i + 1, len(sp)):
            a, b = sp[i], sp[j]
            d = _dist(a.center, b.center)
            if d <= abs(a.radius - b.radius):
                big, small = (a, b) if a.radius >= b.radius else (b, a)
                v.append(Violation(
                    "disjoint",
                    f"sphere {big.name} contains sphere {small.name}: |C_{a.name} - C_{b.name}| = "
                    f"{d:.6g} <= |r_{a.name} - r_{b.name}| = {abs(a.radius - b.radius):.6g}"))
            elif d <= a.radius + b.radius:
                v.append(Violation(
                    "disjoint",
                    f"spheres {a.name} and {b.name} intersect: |C_{a.name} - C_{b.name}| = {d:.6g} "
                    f"<= r_{a.name} + r_{b.name} = {a.radius + b.radius:.6g}"))
    # -- 4: camera outside every sphere ------------------------------------------------------
    for s in sp:
        d = _dist(scene.eye, s.center)
        if d <= s.radius:
            v.append(Violation(
                "camera-outside",
                f"the camera E = (0, 0, {scene.e:g}) is not outside sphere {s.name}: "
                f"|E - C_{s.name}| = {d:.6g} <= r_{s.name} = {s.radius:.6g}"))
    # -- 5: lights outside every sphere ------------------------------------------------------
    for i, li in enumerate(scene.lights):
        nm = li.name or f"L{i + 1}"
        for s in sp:
            d = _dist(li.position, s.center)
            if d <= s.radius:
                where = "on" if d == s.radius else "inside"
                v.append(Violation(
                    "light-outside",
                    f"light {nm} at {list(li.position)} is {where} sphere {s.name}: "
                    f"|L - C_{s.name}| = {d:.6g} <= r_{s.name} = {s.radius:.6g}"))
    # -- 6: spheres fully in front of the camera ----------------------------------------------
    for s in sp:
        if not s.center[2] + s.radius < scene.e:
            v.append(Violation(
                "in-front",
                f"sphere {s.name} is not fully in front of the camera: "
                f"c_z + r = {s.center[2] + s.radius:.6g} >= e = {scene.e:.6g}"))
    # -- 7: the field of view is defined ------------------------------------------------------
    if not scene.e > sp[0].radius:
        v.append(Violation(
            "field-of-view",
            f"e = {scene.e:.6g} is not > R = {sp[0].radius:.6g} of the first sphere "
            f"{sp[0].name}, which defines the field of view"))
    return v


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
            self.fail(f"{where} has an unknown key {k!r} (allowed: {', '.join(allowed)})", "unknown-key")
        return not (required - table.keys())

    def number(self, where: str, value: Any) -> float | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"{where} must be a number, not {value!r}")
            return None
        return float(value)

    def vector(self, where: str, value: Any) -> Vec3 | None:
        if not isinstance(value, list) or len(value) != 3:
            self.fail(f"{where} must be a list of 3 numbers, not {value!r}", "vector")
            return None
        comps = [self.number(f"{where}[{k}]", c) for k, c in enumerate(value)]
        if any(c is None for c in comps):
            return None
        return (comps[0], comps[1], comps[2])  # type: ignore[return-value]

    def scene(self, data: Mapping[str, Any]) -> Scene | None:
        n0 = len(self.violations)
        self.keys("the scene file", data, {"camera", "spheres", "shading"}, {"lights", "effects"})
        e = None
        if isinstance(data.get("camera"), Mapping) and self.keys("[camera]", data["camera"], {"e"}, set()):
            e = self.number("[camera] e", data["camera"]["e"])
        spheres = []
        raw_spheres = data.get("spheres", [])
        if not isinstance(raw_spheres, list):
            self.fail("spheres must be an array of tables ([[spheres]])")
            raw_spheres = []
        for k, t in enumerate(raw_spheres):
            where = f"[[spheres]] #{k + 1}"
            if not self.keys(where, t, {"center", "radius", "material"}, {"name"}):
                continue
            name = t.get("name", chr(ord("A") + k) if k < 26 else f"S{k + 1}")
            if not isinstance(name, str):
                self.fail(f"{where} name must be a string, not {name!r}")
                continue
            c = self.vector(f"sphere {name} center", t["center"])
            r = self.number(f"sphere {name} radius", t["radius"])
            m = self.vector(f"sphere {name} material", t["material"])
            if c is not None and r is not None and m is not None:
                spheres.append(Sphere(name, c, r, m))
        lights = []
        raw_lights = data.get("lights", [])
        if not isinstance(raw_lights, list):
            self.fail("lights must be an array of tables ([[lights]])")
            raw_lights = []
        for k, t in enumerate(raw_lights):
            where = f"[[lights]] #{k + 1}"
            if not self.keys(where, t, {"position", "color"}, {"name", "enabled"}):
                continue
            name = t.get("name", f"L{k + 1}")
            enabled = t.get("enabled", True)
            if not isinstance(name, str) or not isinstance(enabled, bool):
                self.fail(f"{where}: name must be a string and enabled a boolean")
                continue
            p = self.vector(f"light {name} position", t["position"])
            col = self.vector(f"light {name} color", t["color"])
            if p is not None and col is not None:
                lights.append(Light(p, col, name, enabled))
        shading = None
        if isinstance(data.get("shading"), Mapping):
            sh = data["shading"]
            req = {"ambient", "ka", "kd", "ks", "shininess", "model"}
            if self.keys("[shading]", sh, req, set()):
                amb = self.vector("[shading] ambient", sh["ambient"])
                nums = {k: self.number(f"[shading] {k}", sh[k]) for k in ("ka", "kd", "ks", "shininess")}
                model = sh["model"]
                if not isinstance(model, str):
                    self.fail(f"[shading] model must be a string, not {model!r}", "model")
                elif amb is not None and all(x is not None for x in nums.values()):
                    shading = Shading(amb, nums["ka"], nums["kd"], nums["ks"], nums["shininess"], model)  # type: ignore[arg-type]
        effects = Effects()
        if "effects" in data and self.keys("[effects]", data["effects"], set(), {"shadows"}):
            sh_on = data["effects"].get("shadows", True)
            if not isinstance(sh_on, bool):
                self.fail(f"[effects] shadows must be true or false, not {sh_on!r}")
            else:
                effects = Effects(shadows=sh_on)
        if len(self.violations) > n0 or e is None or shading is None:
            return None
        return Scene(e, tuple(spheres), tuple(lights), shading, effects)
