"""Per-tile culling: which surfaces and which blockers each tile of a frame can need.

The frame is cut into tiles of ``TILE`` x ``TILE`` pixels.  For each tile the
symbolic renderer tries only the candidate surfaces, nearest-first, and for
each (tile, surface, light) only the candidate blockers.  Every cull is
conservative: a culled surface cannot own a pixel of the tile, a culled
blocker cannot shadow a point the tile shows, whatever the rounding.

Surfaces (Theorem 3.4).  Sphere k's silhouette is the ellipse Delta_k(x, y) >= 0
in the image plane.  With f = E - C = (f_x, f_y, f_z), c = |f|^2 - r^2 and
w = f_z^2 - r^2 > 0 (the sphere in front), its centre, its value there and its
half-widths are, in closed form (no cancellation: every term is positive)::

    x_c = -f_x f_z e / w,   y_c = -f_y f_z e / w,   Delta_c = e^2 r^2 c / w,
    h_x^2 = (Delta_c + rho) (f_x^2 + f_z^2 - r^2) / (c w),
    h_y^2 = (Delta_c + rho) (f_y^2 + f_z^2 - r^2) / (c w),

where rho widens the ellipse to {Delta >= -rho}: a pixel outside it has
Delta < -rho, so no float evaluation of Delta can find it >= 0 there.  rho is
twice the rounding radius of the hit test over the whole image
(:func:`renderers.rounding.delta_radius_over_image`), which covers the
renderer's Delta and this module's own evaluation.  A tile inside the box is
then tested exactly as a concave quadratic over the rectangle of its pixel
centres: its maximum is Delta_c if the centre lies in the rectangle, else the
largest of the four edge maxima; the tile keeps the surface when that maximum,
evaluated by the renderers' own formula (:func:`renderers.algebra.camera_quadratic`),
is >= -rho.

Blockers (cones from the light).  The points sphere k shows through a tile
lie on the tile's rays at distances from E between |E - C| - r and the tangent
length sqrt(|E - C|^2 - r^2), widened by the float hit point's slack
(:data:`renderers.bounds.POINT_SLACK` |E - C|).  For rays within an angle
beta of the tile's central ray u_c and distances rho in [rho_0, rho_1], the
point E + rho_m u_c with rho_m = (rho_0 + rho_1) cos(beta) / 2 is within
R = max over rho in {rho_0, rho_1} of sqrt(rho^2 + rho_m^2 - 2 rho rho_m cos(beta))
of every such point (the distance is convex in rho).  That ball (or sphere k
itself, widened, if smaller) bounds what the tile shows; a blocker whose cone
from the light misses the ball's cone by ``ANGLE_MARGIN`` cannot shadow it.
The scene-wide culls of :mod:`renderers.effects` (Theorem 3.3c from the
light) have already been applied.
"""

from __future__ import annotations

import numpy as np

from .bounds import ANGLE_MARGIN, POINT_SLACK, angle_between, cones, max_over_rectangles, silhouette_boxes, spheres
from .camera import pixel_centres
from .plan import Plan, Tiles
from .rounding import delta_radius_over_image
from .scene import Scene

TILE = 16


def _tile_rectangles(xs, ys, size, nx, ny):
    """Per tile (ty * nx + tx): the rectangle of its pixel centres [x0, x1] x [y0, y1]."""
    w, h = xs.size, ys.size
    i0 = np.arange(nx) * size
    i1 = np.minimum(i0 + size, w) - 1
    j0 = np.arange(ny) * size
    j1 = np.minimum(j0 + size, h) - 1
    x0, x1 = np.tile(xs[i0], ny), np.tile(xs[i1], ny)
    y1, y0 = np.repeat(ys[j0], nx), np.repeat(ys[j1], nx)  # ys decrease down the image
    return x0, x1, y0, y1


def _surface_lists(scene: Scene, plan: Plan, xs, ys, size, nx, ny):
    """CSR (ptr, surfaces) of the candidate surfaces per tile, in the plan's order."""
    n_tiles = nx * ny
    order = np.asarray(plan.order, dtype=np.int64)
    if not plan.cull:
        return (np.arange(n_tiles + 1, dtype=np.int64) * len(order)).astype(np.int64), np.tile(order, n_tiles)
    x0, x1, y0, y1 = _tile_rectangles(xs, ys, size, nx, ny)
    box = silhouette_boxes(scene)
    c, r = spheres(scene)
    rho = 2.0 * delta_radius_over_image(scene)
    tiles_l, rank_l = [], []
    nys = -ys
    for rank, k in enumerate(order):
        bx0, bx1, by0, by1 = box[k]
        ia = int(np.searchsorted(xs, bx0, "left"))
        ib = int(np.searchsorted(xs, bx1, "right")) - 1
        ja = int(np.searchsorted(nys, -by1, "left"))
        jb = int(np.searchsorted(nys, -by0, "right")) - 1
        if ia > ib or ja > jb:
            continue
        tx = np.arange(ia // size, ib // size + 1)
        ty = np.arange(ja // size, jb // size + 1)
        t = (ty[:, None] * nx + tx[None, :]).ravel()
        tiles_l.append(t)
        rank_l.append(np.full(t.size, rank))
    if not tiles_l:
        return np.zeros(n_tiles + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    t = np.concatenate(tiles_l)
    rank = np.concatenate(rank_l)
    k = order[rank]
    m = max_over_rectangles(float(scene.e), c[k], r[k], x0[t], x1[t], y0[t], y1[t])
    keep = m >= -rho[k]
    t, rank = t[keep], rank[keep]
    srt = np.lexsort((rank, t))
    t, rank = t[srt], rank[srt]
    ptr = np.zeros(n_tiles + 1, dtype=np.int64)
    np.add.at(ptr, t + 1, 1)
    return np.cumsum(ptr), order[rank]


def _visible_balls(scene: Scene, xs, ys, size, nx, ny, slot_tile, slot_surface):
    """Per slot: a ball containing every point its surface shows through its tile (module docstring)."""
    e = float(scene.e)
    c, r = spheres(scene)
    x0, x1, y0, y1 = (a[slot_tile] for a in _tile_rectangles(xs, ys, size, nx, ny))
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    uc = np.stack([xm, ym, np.full_like(xm, -e)], axis=-1)
    uc /= np.linalg.norm(uc, axis=-1, keepdims=True)
    beta = np.zeros(len(slot_tile))
    for cx, cy in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
        u = np.stack([cx, cy, np.full_like(cx, -e)], axis=-1)
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        beta = np.maximum(beta, angle_between(uc, u))
    beta = beta * (1.0 + 1e-9) + 1e-12
    ck, rk = c[slot_surface], r[slot_surface]
    eye = np.array([0.0, 0.0, e])
    dist = np.linalg.norm(ck - eye, axis=-1)
    slack = POINT_SLACK * dist
    rho0 = np.maximum(dist - rk - slack, 0.0)
    rho1 = np.sqrt(np.maximum(dist * dist - rk * rk, 0.0)) + slack
    cb = np.cos(beta)
    rho_m = 0.5 * (rho0 + rho1) * cb
    rad = np.sqrt(np.maximum(rho0 * rho0 + rho_m * rho_m - 2 * rho0 * rho_m * cb,
                             rho1 * rho1 + rho_m * rho_m - 2 * rho1 * rho_m * cb)) * (1.0 + 1e-9)
    centre = eye + rho_m[:, None] * uc
    own = rk + slack < rad  # the sphere itself is the smaller ball
    centre = np.where(own[:, None], ck, centre)
    rad = np.where(own, (rk + slack) * (1.0 + 1e-9), rad)
    return centre, rad


def _shadow_lists(scene: Scene, plan: Plan, xs, ys, size, nx, ny, surface_ptr, surfaces):
    """CSR (ptr, blockers) per (slot, light index)."""
    n_slots, n_lights = len(surfaces), len(plan.lights)
    rows = plan.shadows
    n = len(scene.spheres)
    # the plan's blockers of (receiver k, light index li): rows[start[k, li]:start[k, li] + count[k, li]]
    li_of = {l: i for i, l in enumerate(plan.lights)}
    count = np.zeros((n, max(n_lights, 1)), dtype=np.int64)
    if len(rows):
        np.add.at(count, (rows[:, 0], np.array([li_of[int(l)] for l in rows[:, 1]])), 1)
    start = (np.cumsum(count.ravel()) - count.ravel()).reshape(count.shape)
    if n_slots == 0 or n_lights == 0:
        return np.zeros(n_slots * n_lights + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    per = count[surfaces]                      # (slots, lights)
    st = start[surfaces]
    total = int(per.sum())
    offs = np.repeat(st.ravel() - (np.cumsum(per.ravel()) - per.ravel()), per.ravel()) + np.arange(total)
    blocker = rows[offs, 2].astype(np.int64) if total else np.zeros(0, dtype=np.int64)
    pair = np.repeat(np.arange(n_slots * n_lights), per.ravel())
    if plan.cull and total:
        slot_tile = np.repeat(np.arange(nx * ny), np.diff(surface_ptr))
        centre, rad = _visible_balls(scene, xs, ys, size, nx, ny, slot_tile, surfaces)
        slot, li = pair // n_lights, pair % n_lights
        c, r = spheres(scene)
        keep = np.ones(total, dtype=bool)
        for i, l in enumerate(plan.lights):
            sel = np.flatnonzero(li == i)
            if not sel.size:
                continue
            lp = np.asarray(scene.lights[l].position, dtype=np.float64)
            s = slot[sel]
            v = centre[s] - lp
            d = np.linalg.norm(v, axis=-1)
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = rad[s] / d
                half_s = np.where(ratio <= 1.0 - 1e-6, np.arcsin(np.minimum(ratio, 1.0)), np.pi)
                axis_s = np.nan_to_num(v / d[:, None])
            axis_b, half_b = cones(lp, c, r)
            ang = angle_between(axis_s, axis_b[blocker[sel]])
            keep[sel] = ang - half_s - half_b[blocker[sel]] < ANGLE_MARGIN
        pair, blocker = pair[keep], blocker[keep]
    ptr = np.zeros(n_slots * n_lights + 1, dtype=np.int64)
    np.add.at(ptr, pair + 1, 1)
    return np.cumsum(ptr), blocker


def build(scene: Scene, plan: Plan, width: int, height: int, size: int = TILE) -> Tiles:
    """The candidate lists of every tile of a ``width`` x ``height`` frame."""
    xs, ys = pixel_centres(scene, width, height)
    nx, ny = -(-width // size), -(-height // size)
    surface_ptr, surfaces = _surface_lists(scene, plan, xs, ys, size, nx, ny)
    shadow_ptr, blockers = _shadow_lists(scene, plan, xs, ys, size, nx, ny, surface_ptr, surfaces)
    return Tiles(width, height, size, nx, ny, surface_ptr.astype(np.int64), surfaces.astype(np.int64),
                 shadow_ptr.astype(np.int64), blockers.astype(np.int64))
