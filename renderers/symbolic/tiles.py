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
(:func:`renderers.effects.rounding.delta_radius_over_image`), which covers the
renderer's Delta and this module's own evaluation.  A tile inside the box is
then tested exactly as a concave quadratic over the rectangle of its pixel
centres: its maximum is Delta_c if the centre lies in the rectangle, else the
largest of the four edge maxima; the tile keeps the surface when that maximum,
evaluated by the renderers' own formula (:func:`renderers.formulas.algebra.camera_quadratic`),
is >= -rho.

Blockers (cones from the light).  Along a direction at angle theta from the
axis E -> C, sphere k's near point lies at the distance
rho(theta) = |E - C| cos(theta) - sqrt(r^2 - |E - C|^2 sin^2(theta)) from E, which
increases with theta up to the tangent length at the cone's half-angle.  So the
points sphere k shows through a tile whose rays lie within beta of its central
ray u_c (at theta_c from the axis) lie at distances between rho(theta_c - beta)
and rho(theta_c + beta), widened by the float hit point's slack
(:data:`renderers.effects.bounds.POINT_SLACK` |E - C|).  For rays within an angle
beta of the tile's central ray u_c and distances rho in [rho_0, rho_1], the
point E + rho_m u_c with rho_m = (rho_0 + rho_1) cos(beta) / 2 is within
R = max over rho in {rho_0, rho_1} of sqrt(rho^2 + rho_m^2 - 2 rho rho_m cos(beta))
of every such point (the distance is convex in rho).  That ball (or sphere k
itself, widened, if smaller) bounds what the tile shows; a blocker whose cone
from the light misses the ball's cone by ``ANGLE_MARGIN`` cannot shadow it.
The scene-wide culls of :mod:`renderers.effects.analysis` (Theorem 3.3c from the
light) have already been applied.
"""

from __future__ import annotations

import numpy as np

from ..effects.bounds import (
    ANGLE_MARGIN,
    ANGLE_SLACK,
    DOT_SLACK,
    POINT_SLACK,
    RELATIVE_SLACK,
    WIDE_CONE,
    angle_between,
    cones,
    max_over_rectangles,
    silhouette_boxes,
    spheres,
)
from ..effects.plan import Plan, Tiles
from ..effects.rounding import delta_radius_over_image
from ..scene.camera import pixel_centres
from ..scene.model import Scene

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
    ranks = np.concatenate(rank_l)
    surface = order[ranks]
    m = max_over_rectangles(float(scene.e), c[surface], r[surface], x0[t], x1[t], y0[t], y1[t])
    keep = m >= -rho[surface]
    t, ranks = t[keep], ranks[keep]
    srt = np.lexsort((ranks, t))
    t, ranks = t[srt], ranks[srt]
    ptr = np.zeros(n_tiles + 1, dtype=np.int64)
    np.add.at(ptr, t + 1, 1)
    return np.cumsum(ptr), order[ranks]


def _rect_balls(scene: Scene, rects, surface):
    """Per region (a rectangle of pixel centres and a surface): a ball containing every point it shows there."""
    e = float(scene.e)
    c, r = spheres(scene)
    x0, x1, y0, y1 = rects
    xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    uc = np.stack([xm, ym, np.full_like(xm, -e)], axis=-1)
    uc /= np.linalg.norm(uc, axis=-1, keepdims=True)
    beta = np.zeros(len(x0))
    for cx, cy in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
        u = np.stack([cx, cy, np.full_like(cx, -e)], axis=-1)
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        beta = np.maximum(beta, angle_between(uc, u))
    beta = beta * (1.0 + RELATIVE_SLACK) + ANGLE_SLACK
    ck, rk = c[surface], r[surface]
    eye = np.array([0.0, 0.0, e])
    to_c = ck - eye
    dist = np.linalg.norm(to_c, axis=-1)
    slack = POINT_SLACK * dist
    # along a direction at angle theta from the axis E -> C the near hit is at
    # rho(theta) = |EC| cos(theta) - sqrt(r^2 - |EC|^2 sin^2(theta)), increasing in theta up to the cone's
    # half-angle alpha: the region's rays, within beta of u_c, see only theta in [theta_c - beta, theta_c + beta]
    alpha = np.arcsin(np.minimum(rk / dist, 1.0))
    theta_c = angle_between(uc, to_c / dist[:, None])
    # theta_c is an angle_between too: ANGLE_MARGIN covers its rounding a thousand times over
    lo = np.clip(theta_c - beta - ANGLE_MARGIN, 0.0, alpha)
    hi = np.clip(theta_c + beta + ANGLE_MARGIN, 0.0, alpha)

    def near(theta):
        return dist * np.cos(theta) - np.sqrt(np.maximum(rk * rk - (dist * np.sin(theta)) ** 2, 0.0))

    rho0 = np.maximum(near(lo) - slack, 0.0)
    rho1 = near(hi) + slack
    cb = np.cos(beta)
    rho_m = 0.5 * (rho0 + rho1) * cb
    rad = np.sqrt(np.maximum(rho0 * rho0 + rho_m * rho_m - 2 * rho0 * rho_m * cb,
                             rho1 * rho1 + rho_m * rho_m - 2 * rho1 * rho_m * cb)) * (1.0 + RELATIVE_SLACK)
    centre = eye + rho_m[:, None] * uc
    own = rk + slack < rad  # the sphere itself is the smaller ball
    centre = np.where(own[:, None], ck, centre)
    rad = np.where(own, (rk + slack) * (1.0 + RELATIVE_SLACK), rad)
    return centre, rad


#: tiles per side of the blocks the blocker lists are first culled over
BLOCK = 4


def _expand(ptr: np.ndarray, values: np.ndarray, rows: np.ndarray):
    """For each row index, its CSR entries: (owner row of each entry, the entries)."""
    start, count = ptr[rows], ptr[rows + 1] - ptr[rows]
    total = int(count.sum())
    owner = np.repeat(np.arange(rows.size), count)
    offs = np.repeat(start - (np.cumsum(count) - count), count) + np.arange(total)
    return owner, values[offs]


def _filter(scene: Scene, plan: Plan, centre, rad, pair, blocker):
    """Keep the (region, light index, blocker) rows whose blocker's cone from the light can meet the region's ball.

    Cones of half-angles a and b about unit axes u and w share a direction only if
    u . w >= cos(a + b); the test keeps a row when u . w >= cos(a + b + ANGLE_MARGIN) - DOT_SLACK,
    so the rounding of the unit vectors and of the dot product can only keep more.
    """
    c, r = spheres(scene)
    n_lights = len(plan.lights)
    region, li = pair // n_lights, pair % n_lights
    keep = np.ones(pair.size, dtype=bool)
    for i, l in enumerate(plan.lights):
        sel = np.flatnonzero(li == i)
        if not sel.size:
            continue
        lp = np.asarray(scene.lights[l].position, dtype=np.float64)
        axis_b, half_b = cones(lp, c, r)
        reg = region[sel]
        uniq, inv = np.unique(reg, return_inverse=True)
        v = centre[uniq] - lp
        d = np.linalg.norm(v, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = rad[uniq] / d
            half_s = np.where(ratio <= WIDE_CONE, np.arcsin(np.minimum(ratio, 1.0)), np.pi)[inv]
            axis_s = np.nan_to_num(v / d[:, None])[inv]
        b = blocker[sel]
        gamma = half_s + half_b[b] + ANGLE_MARGIN
        dot = np.sum(axis_s * axis_b[b], axis=-1)
        keep[sel] = (gamma >= np.pi) | (dot >= np.cos(np.minimum(gamma, np.pi)) - DOT_SLACK)
    return pair[keep], blocker[keep]


def _csr(pair: np.ndarray, values: np.ndarray, n: int):
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(ptr, pair + 1, 1)
    return np.cumsum(ptr), values


def _shadow_lists(scene: Scene, plan: Plan, xs, ys, size, nx, ny, surface_ptr, surfaces):
    """CSR (ptr, blockers) per (slot, light index): the plan's lists, culled over blocks of tiles, then tiles."""
    n_slots, n_lights = len(surfaces), len(plan.lights)
    rows = plan.shadows
    n = len(scene.spheres)
    if n_slots == 0 or n_lights == 0 or not len(rows):
        return np.zeros(n_slots * n_lights + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    li_of = np.full(len(scene.lights), -1, dtype=np.int64)
    li_of[list(plan.lights)] = np.arange(n_lights)
    # level 0: the plan's lists per (receiver, light index), as CSR over k * L + li
    scene_ptr, scene_blk = _csr(rows[:, 0].astype(np.int64) * n_lights + li_of[rows[:, 1]],
                                rows[:, 2].astype(np.int64), n * n_lights)
    slot_tile = np.repeat(np.arange(nx * ny), np.diff(surface_ptr))
    x0, x1, y0, y1 = _tile_rectangles(xs, ys, size, nx, ny)
    if not plan.cull:
        pair_rows = surfaces[:, None] * n_lights + np.arange(n_lights)[None, :]
        owner, blk = _expand(scene_ptr, scene_blk, pair_rows.ravel())
        return _csr(owner, blk, n_slots * n_lights)
    # level 1: blocks of BLOCK x BLOCK tiles, one region per (block, surface) that occurs
    nbx = -(-nx // BLOCK)
    block_of_slot = ((slot_tile // nx) // BLOCK) * nbx + (slot_tile % nx) // BLOCK
    key = block_of_slot * n + surfaces
    regions, slot_region = np.unique(key, return_inverse=True)
    r_block, r_surface = regions // n, regions % n
    bx, by = r_block % nbx, r_block // nbx
    tx0, tx1 = bx * BLOCK, np.minimum(bx * BLOCK + BLOCK, nx) - 1
    ty0, ty1 = by * BLOCK, np.minimum(by * BLOCK + BLOCK, ny) - 1
    rect1 = (x0[tx0], x1[tx1], y0[ty1 * nx], y1[ty0 * nx])
    centre1, rad1 = _rect_balls(scene, rect1, r_surface)
    pair_rows = r_surface[:, None] * n_lights + np.arange(n_lights)[None, :]
    owner, blk = _expand(scene_ptr, scene_blk, pair_rows.ravel())
    pair1, blk1 = _filter(scene, plan, centre1, rad1, owner, blk)  # owner = region * L + li
    ptr1, blk1 = _csr(pair1, blk1, len(regions) * n_lights)
    # level 2: each slot tests what its block kept
    pair_rows = slot_region[:, None] * n_lights + np.arange(n_lights)[None, :]
    owner, blk = _expand(ptr1, blk1, pair_rows.ravel())
    centre2, rad2 = _rect_balls(scene, (x0[slot_tile], x1[slot_tile], y0[slot_tile], y1[slot_tile]), surfaces)
    pair2, blk2 = _filter(scene, plan, centre2, rad2, owner, blk)
    return _csr(pair2, blk2, n_slots * n_lights)


def build(scene: Scene, plan: Plan, width: int, height: int, size: int = TILE) -> Tiles:
    """The candidate lists of every tile of a ``width`` x ``height`` frame."""
    xs, ys = pixel_centres(scene, width, height)
    nx, ny = -(-width // size), -(-height // size)
    surface_ptr, surfaces = _surface_lists(scene, plan, xs, ys, size, nx, ny)
    shadow_ptr, blockers = _shadow_lists(scene, plan, xs, ys, size, nx, ny, surface_ptr, surfaces)
    return Tiles(width, height, size, nx, ny, surface_ptr.astype(np.int64), surfaces.astype(np.int64),
                 shadow_ptr.astype(np.int64), blockers.astype(np.int64))
