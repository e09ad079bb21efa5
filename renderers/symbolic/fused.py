"""The fused backend: one numba kernel over the tiles, compiled once per machine.

The kernel is data-driven: the scene's numbers, the plan and the tile lists
are its arguments, so no scene, size or cull ever compiles anything.  It
calls the generated functions of ``renderers/formulas/generated.py`` (the text the
numpy reference backend evaluates on arrays) and the certified filter's
first stage :func:`renderers.predicates.shadow.stage1`, so both backends evaluate the
same operations.  A tile with no candidate surface is background, stored at once.  Per other tile:

1. every pixel tries the tile's candidate surfaces nearest-first (Theorem
   3.3c) and stops at the first hit, keeping t and sqrt(Delta);
2. per candidate surface, over the pixels it owns (gathered into contiguous
   buffers, so the loops vectorize): the hit point; per light, the product of
   the lit masks of the tile's candidate blockers, each the chosen shadow
   test: the branch-free first stage of the certified Shadow Predicate, or
   the naive, stable or roots formulation as the reference backend evaluates
   it (the same generated text, or :func:`renderers.predicates.shadow.roots_blocked`);
   the light terms;
3. the pixels are clamped and stored.

A pixel the certified test's first stage cannot decide is flagged; the caller re-renders it
with the reference backend, which decides it exactly.  The kernel releases the
GIL; chunks of tiles run on a thread per core.  Its machine code is cached on
disk (:mod:`renderers.machine.jit`): a new process loads it in well under a second.

A second kernel runs steps 1 and 2 at any list of points instead of a grid
(:func:`points`): what the derivative's quadrature and the pixel-average
oracle evaluate thousands of times per frame, through
:func:`renderers.symbolic.renderer.shade_points`, which decides the pairs its first
stage leaves open exactly.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from itertools import pairwise
from typing import Any

import numpy as np

from ..effects.plan import Plan, Tiles
from ..formulas import algebra
from ..formulas import generated as gen
from ..machine.jit import jit
from ..predicates.shadow import roots_blocked, stage1


@jit(inline="always")
def _powers(n_own, cosines, spec, ns):
    """spec[b] = algebra.specular_power(cosines[b], ns): the same multiplications, pixels innermost."""
    if ns == int(ns) and 0 <= ns < algebra.SQUARING_LIMIT:
        for b in range(n_own):
            cosines[b] = (cosines[b] > 0) * cosines[b]
            spec[b] = 1.0
        k = int(ns)
        while k:
            if k & 1:
                for b in range(n_own):
                    spec[b] = spec[b] * cosines[b]
            for b in range(n_own):
                cosines[b] = cosines[b] * cosines[b]
            k >>= 1
    else:
        for b in range(n_own):
            spec[b] = algebra.specular_power(cosines[b], ns)


#: which light terms :func:`_terms` evaluates: the shading model's (mu, specular cosine), or mu alone
BLINN, PHONG, MU_ONLY = 0, 1, 2


@jit(inline="always")
def _terms(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, which, mu, cosines):
    """One light's generated terms at the owned points: (mu, cosine) by ``light_terms_blinn`` or
    ``light_terms_phong``, or mu alone by ``light_mu`` (``cosines`` untouched)."""
    if which == BLINN:
        for b in range(n_own):
            mu[b], cosines[b] = gen.light_terms_blinn(gx[b], gy[b], e, gt[b], gq[b], cx, cy, cz, r, lx, ly, lz)
    elif which == PHONG:
        for b in range(n_own):
            mu[b], cosines[b] = gen.light_terms_phong(gx[b], gy[b], e, gt[b], gq[b], cx, cy, cz, r, lx, ly, lz)
    else:
        for b in range(n_own):
            mu[b] = gen.light_mu(gx[b], gy[b], e, gt[b], cx, cy, cz, r, lx, ly, lz)


@jit(inline="always")
def _add_light(n_own, lit, km0, km1, km2, lc0, lc1, lc2, ks, mu, spec, c0, c1, c2):
    """c += lit ? c_l ((kd m) max(0, mu) + ks spec) : 0, branch-free."""
    # a channel a loop: a loop that writes one array and reads three vectorizes after fewer overlap checks
    for b in range(n_own):
        c0[b] = c0[b] + (lc0 * (km0 * np.maximum(0.0, mu[b]) + ks * spec[b]) if lit[b] else 0.0)
    for b in range(n_own):
        c1[b] = c1[b] + (lc1 * (km1 * np.maximum(0.0, mu[b]) + ks * spec[b]) if lit[b] else 0.0)
    for b in range(n_own):
        c2[b] = c2[b] + (lc2 * (km2 * np.maximum(0.0, mu[b]) + ks * spec[b]) if lit[b] else 0.0)


@jit(inline="always")
def _light_pass(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, specular, model, ns, lit, km0, km1, km2,
                lc0, lc1, lc2, ks, mu, cosines, spec, c0, c1, c2):
    """Add one light's terms where it is lit (:func:`_add_light`): the shading model's where the plan is specular,
    mu alone elsewhere."""
    if specular:
        _terms(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, model, mu, cosines)
        _powers(n_own, cosines, spec, ns)
    else:
        _terms(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, MU_ONLY, mu, cosines)
        for b in range(n_own):
            spec[b] = 0.0
    _add_light(n_own, lit, km0, km1, km2, lc0, lc1, lc2, ks, mu, spec, c0, c1, c2)


@jit(inline="always")
def _first_hits(x, y, n, e, s0, s1, surfaces, centers, radii, slot_of, tt, qq):
    """Nearest-first (Theorem 3.3c): each point's first surface hit among the slots ``s0 .. s1 - 1`` owns it, with
    its t and sqrt(Delta); branch-free over the points, stopping once every point is owned.  The hit tests run."""
    tests = 0
    for s in range(s0, s1):
        k = surfaces[s]
        cx, cy, cz, r = centers[k, 0], centers[k, 1], centers[k, 2], radii[k]
        tests += n
        left = 0
        for a in range(n):
            delta, tv, qv = gen.camera_hit(x[a], y[a], e, cx, cy, cz, r)
            take = (slot_of[a] < 0) & (delta >= 0.0)
            slot_of[a] = s if take else slot_of[a]
            tt[a] = tv if take else tt[a]
            qq[a] = qv if take else qq[a]
            left += slot_of[a] < 0
        if left == 0:
            break
    return tests


@jit(inline="always")
def _owners(slot_of, n, s, own):
    """The points slot ``s`` owns, listed in ``own``; how many."""
    n_own = 0
    for a in range(n):
        if slot_of[a] == s:
            own[n_own] = a
            n_own += 1
    return n_own


@jit(inline="always")
def _gather(own, n_own, x, y, tt, qq, e, amb, gx, gy, gt, gq, ppx, ppy, ppz, c0, c1, c2):
    """The owned points' coordinates, t and sqrt(Delta) into contiguous buffers, their hit points, and their
    colours started at the ambient term."""
    for b in range(n_own):
        a = own[b]
        gx[b], gy[b], gt[b], gq[b] = x[a], y[a], tt[a], qq[a]
    for b in range(n_own):
        ppx[b], ppy[b], ppz[b] = gen.hit_point(gx[b], gy[b], e, gt[b])
        c0[b], c1[b], c2[b] = amb[0], amb[1], amb[2]


@jit(inline="always")
def _stage1_pass(n_own, ppx, ppy, ppz, lx, ly, lz, bx, by, bz, br, lit, undecided):
    """One blocker's first stage of the certified predicate at the owned points: lit &= not blocked, undecided |=
    not decided."""
    for b in range(n_own):
        decided, blocked = stage1(ppx[b], ppy[b], ppz[b], lx, ly, lz, bx, by, bz, br)
        lit[b] = lit[b] & (not blocked)
        undecided[b] = undecided[b] | (not decided)


#: the shadow tests the kernel runs, by the code it takes (renderers.predicates.shadow.METHODS)
PREDICATES = {"certified": 0, "naive": 1, "stable": 2, "roots": 3}


@jit
def _kernel(t0, t1, predicate, xs, ys, size, nx, surface_ptr, surfaces, shadow_ptr, blockers, plan_lights, shaded, specular,
            model, e, ns, centers, radii, materials, light_pos, light_col, amb, kd, ks, surface_bits, image, code,
            flag, counts):
    width, height = xs.shape[0], ys.shape[0]
    cap = size * size
    px, py, tt, qq = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    slot_of = np.empty(cap, np.int64)
    own = np.empty(cap, np.int64)
    r0, r1, r2 = np.empty(cap), np.empty(cap), np.empty(cap)
    cd = np.empty(cap, np.int64)
    und = np.empty(cap, np.bool_)
    # per-slot contiguous buffers, indexed by the owned pixel's rank b
    gx, gy, gt, gq = np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap)
    ppx, ppy, ppz = np.empty(cap), np.empty(cap), np.empty(cap)
    lit = np.empty(cap, np.bool_)
    undb = np.empty(cap, np.bool_)
    c0, c1, c2 = np.empty(cap), np.empty(cap), np.empty(cap)
    mu, cosines, spec = np.empty(cap), np.empty(cap), np.empty(cap)
    n_lights = plan_lights.shape[0]
    hit_tests = 0
    shadow_tests = 0
    flagged = 0
    for t in range(t0, t1):
        tx, ty = t % nx, t // nx
        i0, j0 = tx * size, ty * size
        w, h = min(i0 + size, width) - i0, min(j0 + size, height) - j0
        npx = w * h
        if surface_ptr[t] == surface_ptr[t + 1]:  # no candidate surface: every pixel is background
            for jj in range(h):
                row_i, row_c, row_f = image[j0 + jj, i0:i0 + w], code[j0 + jj, i0:i0 + w], flag[j0 + jj, i0:i0 + w]
                for ii in range(w):
                    row_i[ii, 0] = 0.0
                    row_i[ii, 1] = 0.0
                    row_i[ii, 2] = 0.0
                    row_c[ii] = 0
                    row_f[ii] = False
            continue
        for jj in range(h):
            for ii in range(w):
                a = jj * w + ii
                px[a] = xs[i0 + ii]
                py[a] = ys[j0 + jj]
        for a in range(npx):
            slot_of[a] = -1
            r0[a] = 0.0
            r1[a] = 0.0
            r2[a] = 0.0
            cd[a] = 0
            und[a] = False
        # 1. nearest-first: the first candidate hit owns the pixel (branch-free over the tile, so it vectorizes)
        hit_tests += _first_hits(px, py, npx, e, surface_ptr[t], surface_ptr[t + 1], surfaces, centers, radii, slot_of,
                                 tt, qq)
        # 2. each candidate surface over the pixels it owns
        for s in range(surface_ptr[t], surface_ptr[t + 1]):
            n_own = _owners(slot_of, npx, s, own)
            if n_own == 0:
                continue
            k = surfaces[s]
            cx, cy, cz, r = centers[k, 0], centers[k, 1], centers[k, 2], radii[k]
            km0, km1, km2 = kd * materials[k, 0], kd * materials[k, 1], kd * materials[k, 2]
            _gather(own, n_own, px, py, tt, qq, e, amb, gx, gy, gt, gq, ppx, ppy, ppz, c0, c1, c2)
            for b in range(n_own):
                undb[b] = False
            bits = np.int64(k + 1)
            for li in range(n_lights):
                l = plan_lights[li]
                lx, ly, lz = light_pos[l, 0], light_pos[l, 1], light_pos[l, 2]
                for b in range(n_own):
                    lit[b] = True
                pair = s * n_lights + li
                for q_ in range(shadow_ptr[pair], shadow_ptr[pair + 1]):
                    bk = blockers[q_]
                    bx, by, bz, br = centers[bk, 0], centers[bk, 1], centers[bk, 2], radii[bk]
                    shadow_tests += n_own
                    if predicate == 0:  # certified: its first stage here, the undecided flagged for the exact one
                        _stage1_pass(n_own, ppx, ppy, ppz, lx, ly, lz, bx, by, bz, br, lit, undb)
                    elif predicate == 1:
                        for b in range(n_own):
                            lit[b] = lit[b] & (not gen.shadowed_naive(ppx[b], ppy[b], ppz[b], lx, ly, lz, bx, by, bz,
                                                                      br))
                    elif predicate == 2:
                        for b in range(n_own):
                            lit[b] = lit[b] & (not gen.shadowed_stable(ppx[b], ppy[b], ppz[b], lx, ly, lz, bx, by,
                                                                       bz, br))
                    else:
                        for b in range(n_own):
                            q = algebra.segment_quadratic((ppx[b], ppy[b], ppz[b]), (lx, ly, lz), (bx, by, bz), br)
                            lit[b] = lit[b] & (not roots_blocked(q))
                bit = np.int64(1) << np.int64(surface_bits + l)
                for b in range(n_own):
                    cd[own[b]] |= bit if lit[b] else np.int64(0)
                if shaded[li]:
                    _light_pass(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, specular, model, ns, lit,
                                km0, km1, km2, light_col[l, 0], light_col[l, 1], light_col[l, 2], ks, mu, cosines,
                                spec, c0, c1, c2)
            for b in range(n_own):
                a = own[b]
                r0[a], r1[a], r2[a] = c0[b], c1[b], c2[b]
                cd[a] |= bits
                und[a] = undb[b]
                flagged += undb[b]
        # 3. store, a row of the tile at a time (views of the frame's rows: no index arithmetic per pixel)
        for jj in range(h):
            row_i, row_c, row_f = image[j0 + jj, i0:i0 + w], code[j0 + jj, i0:i0 + w], flag[j0 + jj, i0:i0 + w]
            base = jj * w
            for ii in range(w):
                a = base + ii
                row_i[ii, 0] = min(max(r0[a], 0.0), 1.0)
                row_i[ii, 1] = min(max(r1[a], 0.0), 1.0)
                row_i[ii, 2] = min(max(r2[a], 0.0), 1.0)
                row_c[ii] = cd[a]
                row_f[ii] = und[a]
    counts[0] += hit_tests
    counts[1] += shadow_tests
    counts[2] += flagged


@jit
def _point_kernel(x, y, s0, s1, surfaces, shadow_ptr, blockers, plan_lights, shaded, specular, model, e, ns, centers,
                  radii, materials, light_pos, light_col, amb, kd, ks, surface_bits, colour, code, slot_of, hit, lit,
                  pending, unsure, mu, cosine):
    """Steps 1 and 2 of the tile kernel at any points, every one in the tile whose slots are ``s0 .. s1 - 1``.

    Per point: the slot of its first surface hit (-1: background), the hit point, the unclipped colour and the
    chamber code, with stage 1's lit masks, and ``unsure`` where any light is pending.  Per plan light: the lit
    mask, ``pending`` where stage 1 left a blocker undecided and none that it decided blocks (there the mask and
    so the code and colour are stage 1's guess: the caller decides them exactly), and at shaded lights the light
    terms: ``mu`` the one the plan shades with (:func:`renderers.symbolic.renderer.light_terms`' choice) and
    ``cosine`` the shading model's specular cosine and mu (``light_terms_*``).  The points' lists are walked as the
    tile kernel walks a tile's pixels (each step over contiguous buffers of the points a surface owns, so the loops
    vectorize), with the same operations per value; the caller's arrays are written only where a point is owned
    (colour, code and ``unsure`` everywhere)."""
    n = x.shape[0]
    n_lights = plan_lights.shape[0]
    tt, qq = np.zeros(n), np.zeros(n)
    for a in range(n):
        slot_of[a] = -1
        colour[a, 0], colour[a, 1], colour[a, 2] = 0.0, 0.0, 0.0
        code[a] = 0
        unsure[a] = False
    _first_hits(x, y, n, e, s0, s1, surfaces, centers, radii, slot_of, tt, qq)  # 1. nearest-first
    own = np.empty(n, np.int64)
    gx, gy, gt, gq = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ppx, ppy, ppz = np.empty(n), np.empty(n), np.empty(n)
    on, open_ = np.empty(n, np.bool_), np.empty(n, np.bool_)
    c0, c1, c2 = np.empty(n), np.empty(n), np.empty(n)
    tm, tc, spec = np.empty(n), np.empty(n), np.empty(n)
    cd = np.empty(n, np.int64)
    # 2. each surface over the points it owns
    for s in range(s0, s1):
        n_own = _owners(slot_of, n, s, own)
        if n_own == 0:
            continue
        k = surfaces[s]
        cx, cy, cz, r = centers[k, 0], centers[k, 1], centers[k, 2], radii[k]
        km0, km1, km2 = kd * materials[k, 0], kd * materials[k, 1], kd * materials[k, 2]
        _gather(own, n_own, x, y, tt, qq, e, amb, gx, gy, gt, gq, ppx, ppy, ppz, c0, c1, c2)
        for b in range(n_own):
            cd[b] = np.int64(k + 1)
        for li in range(n_lights):
            l = plan_lights[li]
            lx, ly, lz = light_pos[l, 0], light_pos[l, 1], light_pos[l, 2]
            for b in range(n_own):
                on[b] = True
                open_[b] = False
            pair = s * n_lights + li
            for q_ in range(shadow_ptr[pair], shadow_ptr[pair + 1]):
                bk = blockers[q_]
                _stage1_pass(n_own, ppx, ppy, ppz, lx, ly, lz, centers[bk, 0], centers[bk, 1], centers[bk, 2],
                             radii[bk], on, open_)
            bit = np.int64(1) << np.int64(surface_bits + l)
            for b in range(n_own):
                a = own[b]
                lit[a, li] = on[b]
                pending[a, li] = on[b] & open_[b]
                unsure[a] |= on[b] & open_[b]
                cd[b] |= bit if on[b] else np.int64(0)
            if not shaded[li]:
                continue
            _terms(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, model, tm, tc)  # the model's, always
            for b in range(n_own):
                a = own[b]
                cosine[a, li, 0], cosine[a, li, 1] = tc[b], tm[b]
            if specular:
                _powers(n_own, tc, spec, ns)  # spec = algebra.specular_power(tc, ns); tc is spent
            else:
                _terms(n_own, gx, gy, gt, gq, e, cx, cy, cz, r, lx, ly, lz, MU_ONLY, tm, tc)
                for b in range(n_own):
                    spec[b] = 0.0
            for b in range(n_own):
                mu[own[b], li] = tm[b]
            _add_light(n_own, on, km0, km1, km2, light_col[l, 0], light_col[l, 1], light_col[l, 2], ks, tm, spec,
                       c0, c1, c2)
        for b in range(n_own):
            a = own[b]
            hit[a, 0], hit[a, 1], hit[a, 2] = ppx[b], ppy[b], ppz[b]
            colour[a, 0], colour[a, 1], colour[a, 2] = c0[b], c1[b], c2[b]
            code[a] = cd[b]


def points(arr, plan: Plan, tiles: Tiles, x: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`_point_kernel` at the points (float64, one dimension), in the first tile of ``tiles`` (for a
    full-form tile list, every surface and blocker): ``colour`` (n, 3), ``code``, ``slot`` (n,), ``hit``
    (n, 3), ``unsure`` (n,) (a light is pending), and per plan light ``lit``, ``pending`` (n, L), ``mu`` (n, L) and
    ``cosine`` (n, L, 2)."""
    n, n_l = x.shape[0], len(plan.lights)
    out = {"colour": np.empty((n, 3)), "code": np.empty(n, np.int64), "slot": np.empty(n, np.int64),
           "hit": np.zeros((n, 3)), "lit": np.zeros((n, n_l), np.bool_), "pending": np.zeros((n, n_l), np.bool_),
           "unsure": np.empty(n, np.bool_),
           "mu": np.zeros((n, n_l)), "cosine": np.zeros((n, n_l, 2))}
    lights = np.asarray(plan.lights, dtype=np.int64)
    shaded = np.array([l in plan.shaded for l in plan.lights], dtype=np.bool_)
    _point_kernel(x, y, tiles.surface_ptr[0], tiles.surface_ptr[1], tiles.surfaces, tiles.shadow_ptr, tiles.blockers,
                  lights, shaded, bool(plan.specular), np.int64(arr.model), arr.e, arr.shininess, arr.centers,
                  arr.radii, arr.materials, arr.light_pos, arr.light_col, arr.ambient, arr.kd, arr.ks,
                  np.int64(arr.surface_bits), out["colour"], out["code"], out["slot"], out["hit"], out["lit"],
                  out["pending"], out["unsure"], out["mu"], out["cosine"])
    return out


@lru_cache(maxsize=4)
def _pool(threads: int) -> ThreadPoolExecutor:
    """Threads for the kernel, which releases the GIL (``nogil``): one pool per thread count asked for."""
    return ThreadPoolExecutor(max_workers=threads, thread_name_prefix="symrender-fused")


def _arguments(arr, plan: Plan, tiles: Tiles, xs, ys) -> tuple:
    lights = np.asarray(plan.lights, dtype=np.int64)
    shaded = np.array([l in plan.shaded for l in plan.lights], dtype=np.bool_)
    return (np.ascontiguousarray(xs, dtype=np.float64), np.ascontiguousarray(ys, dtype=np.float64),
            np.int64(tiles.size), np.int64(tiles.nx), tiles.surface_ptr, tiles.surfaces, tiles.shadow_ptr,
            tiles.blockers, lights, shaded, bool(plan.specular), np.int64(arr.model), arr.e, arr.shininess,
            arr.centers, arr.radii, arr.materials, arr.light_pos, arr.light_col, arr.ambient, arr.kd, arr.ks,
            np.int64(arr.surface_bits))


def compiled() -> bool:
    """Whether the kernel is loaded in this process (from the disk cache or compiled)."""
    return bool(_kernel.signatures)  # type: ignore[attr-defined]  # numba's Dispatcher, typed as the function


def render(arr, plan: Plan, tiles: Tiles, xs: np.ndarray, ys: np.ndarray, shadow: str = "certified",
           threads: int = 1) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Image, chamber codes and stats (``flagged``: flat indices the certified test's first stage left undecided;
    the other tests decide every pair in floating point, as their reference does).

    With ``threads`` above 1 the tiles are shared out, in chunks, over that many threads.  Each tile writes only
    its own pixels and each chunk its own counts, so the image, the codes and the stats are the same bit for bit
    whatever the number of threads; ``threads=1``, or a frame of one chunk, runs in the calling thread, in order."""
    predicate = np.int64(PREDICATES[shadow])
    height, width = ys.shape[0], xs.shape[0]
    image = np.empty((height, width, 3))
    code = np.empty((height, width), dtype=np.int64)
    flag = np.zeros((height, width), dtype=np.bool_)
    args = _arguments(arr, plan, tiles, xs, ys)
    t0 = time.perf_counter()
    compile_s = 0.0
    if not compiled():  # load or compile once, on a frame of one pixel with the argument types of the real call
        _kernel(0, 0, predicate, *args, np.empty((1, 1, 3)), np.empty((1, 1), np.int64), np.empty((1, 1), np.bool_),
                np.zeros(3, np.int64))
        compile_s = time.perf_counter() - t0
    n = tiles.count
    pieces = 1 if threads <= 1 else min(n, 16 * threads)  # many chunks a thread: the tiles' costs differ
    chunks = np.linspace(0, n, pieces + 1).astype(np.int64) if n else np.zeros(1, np.int64)
    jobs = [(int(a), int(b)) for a, b in pairwise(chunks) if b > a]
    counts = np.zeros((max(len(jobs), 1), 3), dtype=np.int64)  # hit tests, shadow tests, pixels flagged

    def run(job):
        i, (a, b) = job
        _kernel(a, b, predicate, *args, image, code, flag, counts[i])

    if threads <= 1 or len(jobs) <= 1:  # one chunk: no thread to hand it to
        for job in enumerate(jobs):
            run(job)
    else:
        list(_pool(threads).map(run, enumerate(jobs)))
    total = counts.sum(axis=0)
    flagged = np.flatnonzero(flag.ravel()) if total[2] else np.zeros(0, dtype=np.intp)  # no scan of a frame none has
    return image, code, {"compile_seconds": compile_s, "surface_tests": int(total[0]),
                         "shadow_tests": int(total[1]), "flagged": flagged}
