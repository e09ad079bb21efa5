"""Hypothesis strategies for valid scenes, built directly (no filtering).

Every scene drawn here satisfies the standing assumptions *by construction*:

* sphere 0 (which fixes the field of view) has radius R0 < e and sits fully in
  front of the camera;
* every other sphere is placed on an "onion" around the camera: its shell of
  distances from E, [|E - C| - r, |E - C| + r], is disjoint from every other
  sphere's shell, so no two spheres can meet; at most one sphere sits in the
  gap between the camera and sphere 0 (like the chapter's blocker B);
* every light is placed at a distance from E that falls in a gap between the
  shells, so it is outside every sphere.

Magnitudes are drawn log-uniformly (exponent, then mantissa) and every draw
shrinks towards the simple case: offsets to 0, directions to the optical axis,
radii to mid-range.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from hypothesis import strategies as st

from renderers import Light, Scene, Sphere
from renderers.formulas import algebra
from renderers.scene.camera import pixel_x, pixel_y
from renderers.scene.model import Effects, Shading

from .vectors import log_uniform, orthonormal, unit


def _colour() -> st.SearchStrategy[tuple[float, float, float]]:
    c = st.floats(0.0, 1.0, allow_nan=False)
    return st.tuples(c, c, c)


@st.composite
def scenes(draw, *, min_spheres: int = 1, max_spheres: int = 3, min_lights: int = 0, max_lights: int = 2,
           min_rel_radius: float = 1e-3, max_rel_radius: float = 1e3,
           model: str | None = None) -> Scene:
    """Valid scenes with min_spheres..max_spheres spheres and min_lights..max_lights lights.

    Radii of the spheres after the first are ``e * [min_rel_radius, max_rel_radius]``.
    """
    if not 1 <= min_spheres <= max_spheres:
        raise ValueError(f"need 1 <= min_spheres <= max_spheres, got {min_spheres}, {max_spheres}")
    if not 0 <= min_lights <= max_lights:
        raise ValueError(f"need 0 <= min_lights <= max_lights, got {min_lights}, {max_lights}")
    e = draw(log_uniform(1e-2, 1e2))
    eye = (0.0, 0.0, e)
    # -- sphere 0: defines the field of view ----------------------------------------------
    r0 = e * draw(log_uniform(1e-3, 0.9))
    off = st.floats(-1.0, 1.0, allow_nan=False)
    c0 = (draw(off) * r0, draw(off) * r0, draw(st.floats(-3.0, 0.95, allow_nan=False)) * (e - r0))
    spheres = [(c0, r0)]
    h_over_e = 1.25 * r0 / math.sqrt(e * e - r0 * r0)
    view = st.floats(-1.2 * h_over_e, 1.2 * h_over_e, allow_nan=False)
    n = draw(st.integers(min_spheres, max_spheres))
    d0 = math.dist(eye, c0)
    inner_used = False
    for _ in range(1, n):
        direction = unit((draw(view), draw(view), -1.0))
        cos = -direction[2]
        if not inner_used and d0 - r0 > 0 and draw(st.booleans()):
            # between the camera and sphere 0, like the chapter's blocker
            inner_used = True
            avail = d0 - r0
            d = avail * draw(st.floats(0.5, 0.95))
            r = min(d * cos, avail - d) * draw(st.floats(0.05, 0.99))
        else:
            r = e * draw(log_uniform(min_rel_radius, max_rel_radius))
            outer = max(math.dist(eye, c) + rr for c, rr in spheres)
            gap = r * draw(log_uniform(1e-6, 1.0))
            d = max(outer + r + gap, r / cos * (1.0 + draw(log_uniform(1e-6, 1.0))))
        spheres.append(((eye[0] + d * direction[0], eye[1] + d * direction[1], eye[2] + d * direction[2]), r))
    # -- lights, each in a radial gap between the spheres' shells ------------------------
    shells = sorted((math.dist(eye, c) - r, math.dist(eye, c) + r) for c, r in spheres)
    gaps = [(0.0, shells[0][0])] + [(a[1], b[0]) for a, b in itertools.pairwise(shells) if b[0] > a[1]]
    gaps.append((shells[-1][1], shells[-1][1] * 4.0 + e))
    lights = []
    comp = st.floats(-1.0, 1.0, allow_nan=False)
    for k in range(draw(st.integers(min_lights, max_lights))):
        lo, hi = gaps[draw(st.integers(0, len(gaps) - 1))]
        rho = lo + (hi - lo) * draw(st.floats(0.05, 0.95))
        u = unit((draw(comp) + 0.5, draw(comp) + 0.5, draw(comp) + 1.0 + 1e-3))
        pos = (eye[0] + rho * u[0], eye[1] + rho * u[1], eye[2] + rho * u[2])
        lights.append(Light(pos, draw(_colour()), f"L{k + 1}"))
    shading = Shading(
        ambient=draw(_colour()),
        ka=draw(st.floats(0.0, 1.0)), kd=draw(st.floats(0.0, 1.0)), ks=draw(st.floats(0.0, 1.0)),
        shininess=draw(st.sampled_from([32.0, 1.0, 8.0, 100.0])),
        model=model or draw(st.sampled_from(["blinn", "phong"])),
    )
    names = [chr(ord("A") + k) for k in range(n)]
    return Scene(
        e=e,
        spheres=tuple(Sphere(nm, c, r, draw(_colour())) for nm, (c, r) in zip(names, spheres, strict=True)),
        lights=tuple(lights),
        shading=shading,
        effects=Effects(shadows=draw(st.booleans().map(lambda b: not b))),
    )


# ---------------------------------------------------------------------------------------
# Scenes with a boundary through a chosen pixel
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BoundaryPixel:
    """A scene, an image size and a pixel that a chamber boundary passes through."""

    scene: Scene
    width: int
    height: int
    pixel: tuple[int, int]  # (row, column)
    boundary: str           # "silhouette" or "shadow"


def _chapter_base(e: float) -> Scene:
    base = Scene.default()
    return Scene(e=e, spheres=(base.spheres[0],), lights=base.lights, shading=base.shading)


@st.composite
def silhouette_pixel_scenes(draw, *, min_size: int = 8, max_size: int = 16) -> BoundaryPixel:
    """Sphere B sized so that its silhouette passes through a pixel centre.

    A is the chapter's unit sphere; B's centre sits a distance rho off the
    pixel's ray, a fraction t0 of the way from the camera, and its radius is
    that distance computed in float64, so Delta_B at that pixel is zero up to
    rounding.  Valid by construction for e > 3 (see the bounds in the code).
    """
    e = draw(st.floats(3.2, 6.0))
    w = draw(st.integers(min_size, max_size))
    h = draw(st.integers(min_size, max_size))
    base = _chapter_base(e)
    j, i = draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1))
    x, y = pixel_x(base.half_width, i, w), pixel_y(base.half_width, j, h)
    d = (x, y, -e)
    t0 = draw(st.floats(0.2, 0.4))
    rho = draw(st.floats(0.02, 0.3))
    phi = draw(st.floats(0.0, 2.0 * math.pi))
    u, v = orthonormal(d)
    off = tuple(rho * (math.cos(phi) * u[k] + math.sin(phi) * v[k]) for k in range(3))
    q = (t0 * x, t0 * y, e - t0 * e)
    c = tuple(q[k] + off[k] for k in range(3))
    f = (c[0], c[1], c[2] - e)  # C - E
    cr = algebra.cross(f, d)
    r = math.sqrt(sum(z * z for z in cr)) / math.sqrt(x * x + y * y + e * e)
    b = Sphere("B", c, r, (0.33, 0.44, 0.62))
    scene = Scene(e=e, spheres=(base.spheres[0], b), lights=base.lights, shading=base.shading)
    return BoundaryPixel(scene, w, h, (j, i), "silhouette")


@st.composite
def shadow_pixel_scenes(draw, *, min_size: int = 8, max_size: int = 16) -> BoundaryPixel:
    """A light placed so the shadow segment from a pixel's hit point on A grazes B.

    B floats above the hit point P (its direction m has m.N >= 0.3, its radius
    is at most a quarter of its distance d), and the light lies on a tangent
    from P to B, beyond the tangent point: Delta_s = 0 up to rounding.  The
    bounds in the code make the scene valid by construction.
    """
    e = draw(st.floats(3.2, 6.0))
    n = draw(st.integers(min_size, max_size))
    base = _chapter_base(e)
    hw = base.half_width
    rho_a = e / math.sqrt(e * e - 1.0)
    inside = [(j, i) for j in range(n) for i in range(n)
              if pixel_x(hw, i, n) ** 2 + pixel_y(hw, j, n) ** 2 < (0.7 * rho_a) ** 2]
    j, i = draw(st.sampled_from(inside))
    x, y = pixel_x(hw, i, n), pixel_y(hw, j, n)
    aq = x * x + y * y + e * e
    delta = e * e - (e * e - 1.0) * (x * x + y * y)  # the chapter's Delta_A with R = 1
    t = (e * e - math.sqrt(delta)) / aq
    p = (t * x, t * y, e - t * e)
    nrm = unit(p)
    tu, tv = orthonormal(nrm)
    # a direction m in the upper hemisphere over P, at least 0.3 up
    up = draw(st.floats(0.3, 1.0))
    ang = draw(st.floats(0.0, 2.0 * math.pi))
    side = math.sqrt(1.0 - up * up)
    m = unit(tuple(up * nrm[k] + side * (math.cos(ang) * tu[k] + math.sin(ang) * tv[k]) for k in range(3)))
    dist = draw(st.floats(0.5, 1.5))
    r = dist * draw(st.floats(0.05, 0.25))
    c = tuple(p[k] + dist * m[k] for k in range(3))
    alpha = math.asin(r / dist)
    ku, kv = orthonormal(m)
    beta = draw(st.floats(0.0, 2.0 * math.pi))
    kdir = tuple(math.cos(beta) * ku[k] + math.sin(beta) * kv[k] for k in range(3))
    tau = tuple(math.cos(alpha) * m[k] + math.sin(alpha) * kdir[k] for k in range(3))
    lam = dist * draw(st.floats(3.0, 10.0))
    light_pos = tuple(p[k] + lam * tau[k] for k in range(3))
    lights = (Light(light_pos, (1.0, 1.0, 1.0), "L1"),)
    b = Sphere("B", c, r, (0.33, 0.44, 0.62))
    scene = Scene(e=e, spheres=(base.spheres[0], b), lights=lights, shading=base.shading)
    return BoundaryPixel(scene, n, n, (j, i), "shadow")


# ---------------------------------------------------------------------------------------
# Crowds: many spheres and lights, valid by construction
# ---------------------------------------------------------------------------------------


@st.composite
def crowds(draw, *, min_spheres: int = 1, max_spheres: int = 40, min_lights: int = 1, max_lights: int = 8,
           scale: tuple[float, float] = (1e-3, 1e3)) -> Scene:
    """A big sphere A and up to ``max_spheres - 1`` small ones in front of it, with 1..``max_lights`` lights.

    The small spheres sit one per cell of a grid of cubes of side ``s`` over
    the view, between A and the camera and around A; each lies inside its own
    cell (radius below 0.45 s, centre jittered within the slack), so no two
    can meet, and no cell touches A's ball or reaches the camera plane.
    Lights sit at the centres of empty cells (at least s/2 from every sphere)
    or far away.  Everything is scaled by a log-uniform factor.  Shrinks
    towards few spheres, near the axis, with far lights.
    """
    if not 1 <= min_spheres <= max_spheres:
        raise ValueError(f"need 1 <= min_spheres <= max_spheres, got {min_spheres}, {max_spheres}")
    if not 0 <= min_lights <= max_lights:
        raise ValueError(f"need 0 <= min_lights <= max_lights, got {min_lights}, {max_lights}")
    k = draw(log_uniform(*scale))
    e = draw(st.floats(3.0, 8.0))
    h_over_e = 1.25 / math.sqrt(e * e - 1.0)  # the view's half-width over depth, A of radius 1
    s = draw(st.sampled_from([0.25, 0.4, 0.6]))
    # cells (i, j, m): centre (i s, j s, z0 + m s) in front of the camera plane
    cells = []
    for m in range(int((e - 1.0 - s) / s)):
        z = -1.5 + (m + 0.5) * s
        if z + s > e - 0.5:
            break
        half = h_over_e * (e - z) * 1.1
        n_side = int(half / s)
        for i in range(-n_side, n_side + 1):
            for j in range(-n_side, n_side + 1):
                c = (i * s, j * s, z)
                # the cell's cube stays off A's ball (radius 1 at the origin): its nearest point is > 1 away
                near = math.sqrt(sum(max(abs(v) - s / 2, 0.0) ** 2 for v in c))
                if near > 1.0 + 1e-3:
                    cells.append(c)
    cells.sort(key=lambda c: (abs(c[0]) + abs(c[1]), c[2], c[0], c[1]))  # shrink towards the axis
    n = draw(st.integers(min_spheres, min(max_spheres, len(cells) + 1)))
    picked = draw(st.lists(st.integers(0, len(cells) - 1), min_size=n - 1, max_size=n - 1, unique=True))
    spheres = [Sphere("A", (0.0, 0.0, 0.0), 1.0, draw(_colour()))]
    for rank, idx in enumerate(picked):
        cx, cy, cz = cells[idx]
        r = s * draw(st.floats(0.05, 0.45))
        slack = s / 2 - r
        jit = [draw(st.floats(-0.95, 0.95)) * slack for _ in range(3)]
        spheres.append(Sphere(_name(rank + 1), (cx + jit[0], cy + jit[1], cz + jit[2]), r, draw(_colour())))
    free = [c for i, c in enumerate(cells) if i not in set(picked)]
    lights = []
    for li in range(draw(st.integers(min_lights, max_lights))):
        if free and draw(st.booleans()):
            pos = free[draw(st.integers(0, len(free) - 1))]
        else:
            u = unit((draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 1.0)), draw(st.floats(0.2, 1.0))))
            dist = draw(st.floats(e + 2.0, 6.0 * e))
            pos = (dist * u[0], dist * u[1], dist * u[2])
        lights.append(Light(pos, draw(_colour()), f"L{li + 1}"))
    shading = Shading(ambient=draw(_colour()), ka=draw(st.floats(0.0, 1.0)), kd=draw(st.floats(0.0, 1.0)),
                      ks=draw(st.floats(0.0, 1.0)), shininess=draw(st.sampled_from([32.0, 1.0, 8.0, 100.0, 12.5])),
                      model=draw(st.sampled_from(["blinn", "phong"])))
    scene = Scene(e=e, spheres=tuple(spheres), lights=tuple(lights), shading=shading,
                  effects=Effects(shadows=draw(st.booleans().map(lambda b: not b))))
    return scene.scaled(k)


def _name(k: int) -> str:
    """A, B, ..., Z, then S27, S28, ...: the names the scene file format gives unnamed spheres."""
    return chr(ord("A") + k) if k < 26 else f"S{k + 1}"
