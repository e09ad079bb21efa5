"""The numeric baseline: per-pixel branching and explicit camera roots.

Two renderers of the same math (seed Cells 1 and 4):

* :func:`render_loop` ("numeric-loop") walks the pixels one at a time with
  runtime ifs and early exits, exactly as a classic ray tracer does;
* :func:`render_vectorized` ("numeric") does the same arithmetic on whole
  arrays, with boolean masks in place of ifs, and evaluates each surface only
  on the pixels it owns.

Both find the camera ray's near root explicitly, t = (-b - sqrt(Delta)) / A_q,
written here and not taken from :mod:`renderers.formulas.algebra`, so that this baseline
and the symbolic renderer (which derives its expressions in sympy) check each
other.  Shadows are the certified Shadow Predicate by default: exact for the
float inputs, so a light a hair from a sphere's skin is never wrongly cleared.
The vectorized renderer also takes the chapter's fragile formulations
(``shadow="roots"``, the explicit roots s = (-b2 -+ sqrt(Delta_s)) / a2 tested
against (0, 1), and ``"naive"``, ``"stable"``), which the report measures
against the exact oracle; they are chosen by name, never by default.

Shared conventions (every renderer follows them): nearest hit wins, ties go
to the sphere listed first (the seed's t_A <= t_B); blockers are the *other*
spheres; self-shadowing is the diffuse clamp max(0, mu) (Theorem 3.2).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidArgument
from ..formulas.chambers import light_bit
from ..frame import Frame
from ..predicates.shadow import METHODS as shadow_methods
from ..predicates.shadow import blocked, certified_one
from ..scene.camera import pixel_centres, pixel_x, pixel_y, tiles_by_area
from ..scene.model import Scene

# ---------------------------------------------------------------------------------------
# One pixel at a time
# ---------------------------------------------------------------------------------------


def _ray_hit(e: float, x: float, y: float, aq: float, c: tuple[float, float, float], r: float) -> float | None:
    """Near root t of the camera ray against sphere (c, r), or None on a miss."""
    ecx, ecy, ecz = -c[0], -c[1], e - c[2]
    b = ecx * x + ecy * y + ecz * (-e)
    cc = ecx * ecx + ecy * ecy + ecz * ecz - r * r
    disc = b * b - aq * cc
    if disc < 0.0:
        return None
    return (-b - math.sqrt(disc)) / aq


def render_loop(scene: Scene, width: int, height: int) -> Frame:
    """Seed Cell 1, generalised to N spheres and K lights."""
    e = scene.e
    h = scene.half_width
    sh = scene.shading
    n = len(scene.spheres)
    img = np.zeros((height, width, 3))
    code = np.zeros((height, width), dtype=np.int64)
    ambient = [sh.ka * a for a in sh.ambient]
    spheres = [(s.center, s.radius, s.material) for s in scene.spheres]
    lights = [(li.position, li.color, li.enabled) for li in scene.lights]
    for j in range(height):
        y = float(pixel_y(h, j, height))
        for i in range(width):
            x = float(pixel_x(h, i, width))
            aq = x * x + y * y + e * e
            # ---- nearest surface: first listed wins ties ----
            owner, t = -1, math.inf
            for k, (c, r, _m) in enumerate(spheres):
                tk = _ray_hit(e, x, y, aq, c, r)
                if tk is not None and tk < t:
                    owner, t = k, tk
            if owner < 0:
                continue  # background
            c, r, mat = spheres[owner]
            p = (t * x, t * y, e + t * (-e))
            nx, ny, nz = (p[0] - c[0]) / r, (p[1] - c[1]) / r, (p[2] - c[2]) / r
            vx, vy, vz = -p[0], -p[1], e - p[2]
            vn = math.sqrt(vx * vx + vy * vy + vz * vz)
            vx, vy, vz = vx / vn, vy / vn, vz / vn
            col = list(ambient)
            cd = owner + 1
            for li, (pos, color, enabled) in enumerate(lights):
                if not enabled:
                    continue
                seg = (pos[0] - p[0], pos[1] - p[1], pos[2] - p[2])
                a2 = seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]
                # ---- shadow ray against every other sphere: the certified predicate, one segment at a time ----
                if scene.effects.shadows and any(certified_one(p, pos, spheres[b][0], spheres[b][1])
                                                 for b in range(n) if b != owner):
                    continue  # this light contributes nothing
                cd |= light_bit(n, li)
                wn = math.sqrt(a2)
                wx, wy, wz = seg[0] / wn, seg[1] / wn, seg[2] / wn
                mu = nx * wx + ny * wy + nz * wz
                if sh.model == "phong":
                    rx, ry, rz = 2.0 * mu * nx - wx, 2.0 * mu * ny - wy, 2.0 * mu * nz - wz
                    spec = max(0.0, rx * vx + ry * vy + rz * vz) ** sh.shininess
                else:
                    hx, hy, hz = wx + vx, wy + vy, wz + vz
                    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
                    spec = max(0.0, (nx * hx + ny * hy + nz * hz) / hn) ** sh.shininess
                diffuse = max(0.0, mu)
                for k in range(3):
                    col[k] += color[k] * (sh.kd * mat[k] * diffuse + sh.ks * spec)
            img[j, i] = col
            code[j, i] = cd
    return Frame(np.clip(img, 0.0, 1.0), code, scene, "numeric-loop")


# ---------------------------------------------------------------------------------------
# Whole arrays, masks instead of ifs
# ---------------------------------------------------------------------------------------


def nearest_surface(scene: Scene, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Owner index (-1 for background) and near-root t, by explicit roots."""
    e = scene.e
    aq = x * x + y * y + e * e
    owner = np.full(x.shape, -1, dtype=np.int32)
    best = np.full(x.shape, np.inf)
    for k, s in enumerate(scene.spheres):
        c, r = s.center, s.radius
        ecx, ecy, ecz = -c[0], -c[1], e - c[2]
        b = ecx * x + ecy * y + ecz * (-e)
        cc = ecx * ecx + ecy * ecy + ecz * ecz - r * r
        disc = b * b - aq * cc
        hit = disc >= 0.0
        t = np.full(x.shape, np.inf)
        t[hit] = (-b[hit] - np.sqrt(disc[hit])) / aq[hit]
        take = hit & (t < best)
        owner[take] = k
        best[take] = t[take]
    return owner, best


def render_vectorized(scene: Scene, width: int, height: int, *, shadow: str = "certified") -> Frame:
    """Seed Cell 4, generalised: the loop's arithmetic on arrays.

    ``shadow`` is the shadow test's formulation (:func:`renderers.predicates.shadow.blocked`):
    "certified" (the default, exact for the float inputs), or one of the chapter's
    fragile ones, measured in the report: "roots" (explicit roots), "naive" or "stable".
    """
    if shadow not in shadow_methods:
        raise InvalidArgument(f"unknown shadow test {shadow!r}; choose one of {', '.join(shadow_methods)}")
    xs, ys = pixel_centres(scene, width, height)
    image = np.empty((height, width, 3))
    code = np.empty((height, width), dtype=np.int64)
    for j0, j1, i0, i1 in tiles_by_area(width, height):
        image[j0:j1, i0:i1], code[j0:j1, i0:i1] = _rows(scene, xs[i0:i1], ys[j0:j1], shadow)
    return Frame(image, code, scene, "numeric", {"shadow": shadow})


def _rows(scene: Scene, xs: np.ndarray, ys: np.ndarray, shadow: str) -> tuple[np.ndarray, np.ndarray]:
    """One tile of rows: the vectorized renderer proper."""
    width, height = xs.size, ys.size
    e = scene.e
    sh = scene.shading
    n = len(scene.spheres)
    x, y = (a.ravel() for a in np.meshgrid(xs, ys))
    owner, t_all = nearest_surface(scene, x, y)
    img = np.zeros((x.size, 3))
    img[:] = [sh.ka * a for a in sh.ambient]
    img[owner < 0] = 0.0
    code = np.where(owner >= 0, owner + 1, 0).astype(np.int64)
    for k, s in enumerate(scene.spheres):
        idx = np.flatnonzero(owner == k)
        if idx.size == 0:
            continue
        c, r, mat = s.center, s.radius, np.asarray(s.material)
        t, xk, yk = t_all[idx], x[idx], y[idx]
        px, py, pz = t * xk, t * yk, e + t * (-e)
        nx, ny, nz = (px - c[0]) / r, (py - c[1]) / r, (pz - c[2]) / r
        vx, vy, vz = -px, -py, e - pz
        vn = np.sqrt(vx * vx + vy * vy + vz * vz)
        vx, vy, vz = vx / vn, vy / vn, vz / vn
        col = img[idx]
        for li, light in enumerate(scene.lights):
            if not light.enabled:
                continue
            pos = light.position
            sx, sy, sz = pos[0] - px, pos[1] - py, pos[2] - pz
            a2 = sx * sx + sy * sy + sz * sz
            lit = np.ones(idx.size, dtype=bool)
            if scene.effects.shadows:
                p = np.stack([px, py, pz], axis=-1)
                for b, blocker in enumerate(scene.spheres):
                    if b != k:
                        lit &= ~blocked(p, np.asarray(pos), np.asarray(blocker.center), blocker.radius, method=shadow)
            code[idx[lit]] |= light_bit(n, li)
            wn = np.sqrt(a2)
            wx, wy, wz = sx / wn, sy / wn, sz / wn
            mu = nx * wx + ny * wy + nz * wz
            if sh.model == "phong":
                rx, ry, rz = 2.0 * mu * nx - wx, 2.0 * mu * ny - wy, 2.0 * mu * nz - wz
                spec = np.maximum(0.0, rx * vx + ry * vy + rz * vz) ** sh.shininess
            else:
                hx, hy, hz = wx + vx, wy + vy, wz + vz
                hn = np.sqrt(hx * hx + hy * hy + hz * hz)
                spec = np.maximum(0.0, (nx * hx + ny * hy + nz * hz) / hn) ** sh.shininess
            diffuse = np.maximum(0.0, mu)
            term = np.asarray(light.color) * (sh.kd * mat * diffuse[:, None] + sh.ks * spec[:, None])
            col[lit] += term[lit]
        img[idx] = col
    return np.clip(img.reshape(height, width, 3), 0.0, 1.0), code.reshape(height, width)
