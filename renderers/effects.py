"""Effects analysis: decide per scene which effects exist, and simulate only those.

Every decision is conservative: it drops an effect only when a theorem or
the scene's declarations show it cannot change a pixel.

Declared:
    shadows = false (every lit mask is 1); a disabled light (no bit, no term);
    a light of colour (0, 0, 0) (its terms are 0; its lit bit stays, so the
    chamber map is unchanged); ks = 0 (no specular term); ka = 0 (no ambient).

Derived:
    * shadow (receiver R, light L, blocker B): B can shadow R only if B's cone
      of directions from L overlaps R's, *and* B comes first along those rays:
      by Theorem 3.3c seen from the light (O = L outside two disjoint balls),
      the first ball met is the one of smaller power |L - C|^2 - r^2.  A plain
      distance test is not enough (on the chapter scene it would miss the
      light-2 case, where the cones overlap by about 0.1 degree);
    * order: if no two silhouettes overlap (their cones from the camera are
      apart), no ordering is needed; otherwise the order is the constant power
      comparison of Theorem 3.3, fixed for the frame;
    * spheres whose silhouette cone misses the view frustum's bounding cone are
      not evaluated as surfaces (they still cast shadows).

Margins: cone angles are widened by ``ANGLE_MARGIN`` (radians) and power gaps
must exceed ``POWER_MARGIN`` relative, so rounding in the float hit points,
about 1e-15 relative, can never make a culled test matter.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from .scene import Scene
from .symbolic import Plan

ANGLE_MARGIN = 1e-9
POWER_MARGIN = 1e-9


@dataclass(frozen=True)
class EffectRecord:
    kind: str            # "shadow", "order", "light", "specular", "ambient", "sphere"
    reason: str
    receiver: str | None = None
    blocker: str | None = None
    light: str | None = None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class EffectsReport:
    simulated: tuple[EffectRecord, ...]
    culled: tuple[EffectRecord, ...]
    plan: Plan

    def describe(self) -> str:
        lines = ["simulated:"] + [f"  {_line(r)}" for r in self.simulated]
        lines += ["culled:"] + ([f"  {_line(r)}" for r in self.culled] or ["  nothing"])
        return "\n".join(lines)


def _line(r: EffectRecord) -> str:
    who = ", ".join(f"{k} {v}" for k, v in (("receiver", r.receiver), ("blocker", r.blocker), ("light", r.light))
                    if v is not None)
    return f"{r.kind}" + (f" ({who})" if who else "") + f": {r.reason}"


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _norm(v) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def cone(origin, center, radius) -> tuple[tuple[float, float, float], float]:
    """The cone of directions from ``origin`` to a ball: unit axis and half-angle."""
    v = _sub(center, origin)
    d = _norm(v)
    return (v[0] / d, v[1] / d, v[2] / d), math.asin(min(1.0, radius / d))


def cones_overlap(a, b) -> tuple[bool, float]:
    """Whether two cones share a direction, and the angular gap (negative: overlap)."""
    (u, alpha), (w, beta) = a, b
    cosang = max(-1.0, min(1.0, u[0] * w[0] + u[1] * w[1] + u[2] * w[2]))
    gap = math.acos(cosang) - alpha - beta
    return gap < ANGLE_MARGIN, gap


def power(origin, center, radius) -> float:
    v = _sub(origin, center)
    return v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - radius * radius


def analyse(scene: Scene) -> EffectsReport:
    """The effects the scene calls for, the ones it does not, and why; with the compile plan."""
    sim: list[EffectRecord] = []
    cul: list[EffectRecord] = []
    spheres = scene.spheres
    n = len(spheres)
    names = [s.name for s in spheres]
    sh = scene.shading
    eye = scene.eye
    # -- declared -----------------------------------------------------------------------------
    lights = set()
    shaded = set()
    for l, li in enumerate(scene.lights):
        nm = scene.light_name(l)
        if not li.enabled:
            cul.append(EffectRecord("light", "disabled in the scene file", light=nm))
            continue
        lights.add(l)
        if max(li.color) == 0.0:
            cul.append(EffectRecord("light", "colour (0, 0, 0): its terms are 0 (its lit bit is kept)", light=nm))
        else:
            shaded.add(l)
            sim.append(EffectRecord("light", f"enabled, colour {list(li.color)}", light=nm))
    specular = sh.ks != 0.0
    (sim if specular else cul).append(EffectRecord("specular", f"ks = {sh.ks}"))
    (sim if sh.ka != 0.0 and max(sh.ambient) > 0 else cul).append(
        EffectRecord("ambient", f"ka = {sh.ka}, ambient = {list(sh.ambient)}"))
    # -- spheres in view ------------------------------------------------------------------------
    h = scene.half_width
    frustum = ((0.0, 0.0, -1.0), math.atan(h * math.sqrt(2.0) / scene.e))
    visible = set()
    for k, s in enumerate(spheres):
        ok, gap = cones_overlap(cone(eye, s.center, s.radius), frustum)
        if ok:
            visible.add(k)
            sim.append(EffectRecord("sphere", "its silhouette meets the view", receiver=names[k]))
        else:
            cul.append(EffectRecord("sphere", f"its silhouette misses the view by {math.degrees(gap):.3g} deg "
                                    "(it still casts shadows)", receiver=names[k]))
    # -- order -------------------------------------------------------------------------------------
    overlapping = []
    for i in range(n):
        for j in range(i + 1, n):
            if i in visible and j in visible:
                ok, gap = cones_overlap(cone(eye, spheres[i].center, spheres[i].radius),
                                        cone(eye, spheres[j].center, spheres[j].radius))
                if ok:
                    overlapping.append((i, j))
                else:
                    cul.append(EffectRecord("order", f"silhouettes apart by {math.degrees(gap):.3g} deg: "
                                            "no pixel sees both", receiver=names[i], blocker=names[j]))
    pw = [power(eye, s.center, s.radius) for s in spheres]
    order = tuple(sorted(range(n), key=lambda k: (pw[k], k)))
    safe = all(abs(pw[i] - pw[j]) > POWER_MARGIN * max(abs(pw[i]), abs(pw[j])) for i, j in overlapping)
    if overlapping and safe:
        for i, j in overlapping:
            near, far = (i, j) if pw[i] < pw[j] else (j, i)
            sim.append(EffectRecord("order", f"silhouettes overlap; constant order (Thm 3.3): {names[near]} is "
                                    f"nearer, camera power {pw[near]:.6g} < {pw[far]:.6g}",
                                    receiver=names[far], blocker=names[near]))
    elif overlapping:
        order = None
        sim.append(EffectRecord("order", "camera powers within the margin: decided per pixel"))
    # -- shadows --------------------------------------------------------------------------------------
    tests = set()
    for l in sorted(lights):
        lp = scene.lights[l].position
        nm = scene.light_name(l)
        for r in range(n):
            for b in range(n):
                if r == b:
                    continue
                if not scene.effects.shadows:
                    continue
                if r not in visible:
                    continue
                ok, gap = cones_overlap(cone(lp, spheres[r].center, spheres[r].radius),
                                        cone(lp, spheres[b].center, spheres[b].radius))
                pr, pb = power(lp, spheres[r].center, spheres[r].radius), power(lp, spheres[b].center, spheres[b].radius)
                blocker_first = pb < pr * (1.0 + POWER_MARGIN) + POWER_MARGIN * abs(pr)
                who = dict(receiver=names[r], blocker=names[b], light=nm)
                if not ok:
                    cul.append(EffectRecord("shadow", f"cones from the light apart by {math.degrees(gap):.3g} deg", **who))
                elif not blocker_first:
                    cul.append(EffectRecord("shadow", f"cones overlap by {math.degrees(-gap):.3g} deg but the receiver "
                                            f"comes first from the light (power {pr:.6g} < {pb:.6g}, Thm 3.3c)", **who))
                else:
                    tests.add((r, l, b))
                    sim.append(EffectRecord("shadow", f"cones overlap by {math.degrees(-gap):.3g} deg and the blocker "
                                            f"comes first (power {pb:.6g} < {pr:.6g})", **who))
    if not scene.effects.shadows:
        cul.append(EffectRecord("shadow", "shadows = false in the scene: every lit mask is 1"))
    plan = replace(Plan.full(scene), shadow_tests=frozenset(tests), specular=specular, order=order,
                   shaded=frozenset(shaded), visible=frozenset(visible), lights=frozenset(lights))
    return EffectsReport(tuple(sim), tuple(cul), plan)
