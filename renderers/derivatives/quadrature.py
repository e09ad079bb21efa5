"""Adaptive averages over pixels of a function that is smooth inside each chamber and jumps across chambers.

One integrator, used for two integrands: the pixel average of the rendered
image (the box filter, :func:`theorems.oracles.pixel_averages`) and that of
the image's derivative (:mod:`renderers.derivatives.image`, whose smooth part is
unbounded like 1 / sqrt(distance) at a silhouette).  The function is given as
``f(x, y) -> (values (n, c), codes (n,))``: its values and the chamber of each
point, so the integrator can find where the pieces meet.

Along a line y, the chamber breakpoints are found by bisection on the codes
(from a ``search``-point scan), and each smooth piece [a, b] is integrated with
Gauss-Legendre after the substitution x = a + (b - a) (1 - cos(pi u)) / 2,
whose vanishing derivative at both ends cancels a 1 / sqrt singularity at a
breakpoint.  A piece is halved wherever orders LOW and HIGH disagree by more
than the tolerance (a singularity just beyond the piece, where no breakpoint
is, needs this).  Across lines the line integral is continuous with kinks and
square-root points, and is integrated with the same adaptive rule in y, after
splitting each box where the sequence of chambers along its lines changes
(:func:`_line_breakpoints`): a kink there, as where a curve leaves through
the box's left or right edge, is invisible to the rule when it falls between
its last node and an interval's end (both orders then integrate the smooth
continuation and agree on a wrong value: 1.5e-7 of a
pixel average at a claimed 1e-12).  Where a chamber is born inside the box (a
curve's horizontal tangent), the split is the tangency itself, and every
line samples its x, or the lines beside it would step over the sliver they
cross (4e-6 of a pixel average at a claimed 1e-9, on the chapter scene's
shadow of B from L1).  All the open intervals of one round are evaluated
together.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..machine.jit import jit

#: Gauss-Legendre orders of the adaptive rules (each one's error estimate is the difference of its two orders).
#: Along a line the rule integrates (pi / 2) sin(pi u) (the substitution's weight) even for a constant, at every
#: scale alike, so its lower order must already be exact to far below any tolerance: 10 points leave 4e-15 of it
#: (6 would leave 1e-9, and halving would never improve on that).  Across lines there is no substitution.
LOW, HIGH = 10, 20
LOW_Y, HIGH_Y = 6, 12
#: the scan that finds breakpoints, and the halvings of each bracket: to 2^-40 of a pixel, below any tolerance
SEARCH, BISECTIONS = 32, 35
#: the lines per box whose chamber sequences are compared to find where a box's line integral may kink
SEARCH_Y = 32
#: a tangency's sliver is re-centred at every halving of its bracket in y (RECENTRE_EVERY), its ends to 2^-20
#: of a scan step: a run that spans the box at first is clipped to it, and every nearer run (nested about the
#: tangent point) contains the last one's middle; every 6 halvings, or runs bounded on both sides only, lost a
#: wide chamber's tangency near the box's side under the deep profile (1e-3 off in 3.C6's check (c))
RECENTRE_EVERY, RECENTRE_BISECTIONS = 1, 20
#: the most changes found between two neighbouring scan lines (a side exit and a tangency can share a bracket:
#: a wide chamber's tangency beside the box's side, found under the deep profile)
EVENTS = 4
#: the deepest halving of a piece (2^-20 of a pixel) and of a pixel's y-range (2^-14): a singularity nearer than
#: that to a piece's end, or a chamber thinner than 1 / SEARCH of a pixel that the scan misses, costs that many
#: halvings of the one piece that holds it
DEPTH_X, DEPTH_Y = 20, 14
#: the most pieces one round of a line rule refines (with its 30 nodes and 3 channels, about 200 MB): past it the
#: open pieces are accepted as they stand, their two orders' difference in the error estimate, so that an
#: integrand the rule cannot resolve costs bounded memory and says so instead of exhausting the machine
MAX_PIECES = 1 << 18

Integrand = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
#: the integrand's chamber codes alone (what the breakpoint searches read)
Chambers = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Rounding:
    """How far the integrand's float values may be from the exact function's: ``radius(x, y, code)`` bounds it
    at each point whose exact chamber is the one its code names (inf or NaN where it cannot),
    ``certain(x0, x1, y, code)`` says whether every point of each segment [x0, x1] x {y} is in that exact
    chamber (a point where x0 = x1), and ``span`` bounds it everywhere (the values and the exact ones both lie
    in an interval that long)."""

    radius: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    certain: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    span: float

_GX, _GW = {}, {}
for _n in (LOW, HIGH, LOW_Y, HIGH_Y):
    _GX[_n], _GW[_n] = np.polynomial.legendre.leggauss(_n)


def _cosine_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in [0, 1] and weights of n-point Gauss-Legendre after x = (1 - cos(pi u)) / 2."""
    u = 0.5 * (_GX[n] + 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * u)), 0.25 * np.pi * np.sin(np.pi * u) * _GW[n]


#: points per call of the integrand (bounds its temporaries)
CHUNK = 1 << 17


def _evaluate(f: Integrand, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f at the points, CHUNK at a time."""
    if x.size <= CHUNK:
        return f(x, y)
    parts = [f(x[a:a + CHUNK], y[a:a + CHUNK]) for a in range(0, x.size, CHUNK)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


#: the most points one call of the chamber function takes in :func:`_descend`.  A call through the reference
#: backend has a fixed cost of about 1 ms, the cost of a few thousand more points, so several levels of halvings
#: in one call beat one call per level; past about a thousand points the points' own cost takes over.  Chosen by
#: measurement: 20 halvings of 2 to 32 brackets on the chapter scene took 2.6 to 4.3 times less at 1,024 than one
#: halving per call, and up to 1.6 times more at 4,096 than at 1,024 (tests/bench/test_bench_quadrature.py
#: times the two ways interleaved)
DESCENT_POINTS = 1024


def _descend(chambers: Chambers, inside: np.ndarray, outside: np.ndarray, ys: np.ndarray, code: np.ndarray,
             levels: int, budget: int = DESCENT_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Each bracket between ``inside`` (whose chamber is ``code``) and ``outside`` on its line ``ys``, halved
    ``levels`` times onto where the chamber stops being ``code``: the end of each halving whose midpoint is in
    the chamber moves to it, otherwise the other end does.

    The result is bit for bit that of one halving per call: the midpoints of several levels are evaluated in one
    call of the chamber function, each computed as 0.5 (a + b) of the same two floats the halving one at a time
    would have reached, and the chamber is a function of the point alone.  A round takes as many levels as keep
    the call within ``budget`` points (one level at the least)."""
    n = inside.size
    done = 0
    inside, outside = np.array(inside, dtype=np.float64), np.array(outside, dtype=np.float64)
    while n and done < levels:
        m = max(1, min(levels - done, int(np.log2(budget / n + 1))))
        grid = _halvings(inside, outside, m)
        inner = grid[:, 1:-1]
        same = _codes(chambers, inner.ravel(), np.repeat(ys, inner.shape[1])).reshape(inner.shape) == code[:, None]
        _follow(grid, same, m, inside, outside)
        done += m
    return inside, outside


@jit
def _halvings(inside, outside, m):
    """(n, 2^m + 1): each bracket's m levels of midpoints, from inside (column 0) to outside (column 2^m), each
    0.5 (a + b) of its two neighbours of the level before."""
    n, w = inside.shape[0], (1 << m) + 1
    grid = np.empty((n, w))
    for r in range(n):
        grid[r, 0], grid[r, w - 1] = inside[r], outside[r]
        step = w - 1
        while step > 1:
            half = step // 2
            for k in range(half, w - 1, step):
                grid[r, k] = 0.5 * (grid[r, k - half] + grid[r, k + half])
            step = half
    return grid


@jit
def _follow(grid, same, m, inside, outside):
    """The m halvings one at a time, read off the evaluated grid (``same``: whether each inner point is in the
    chamber): the end whose side the midpoint is on moves to it.  Writes the final brackets."""
    for r in range(grid.shape[0]):
        a, b = 0, 1 << m
        for _ in range(m):
            mid = (a + b) // 2
            if same[r, mid - 1]:
                a = mid
            else:
                b = mid
        inside[r], outside[r] = grid[r, a], grid[r, b]


def _codes_of(f: Integrand) -> Chambers:
    return lambda x, y: f(x, y)[1]


def _codes(chambers: Chambers, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The codes at the points, CHUNK at a time."""
    if x.size <= CHUNK:
        return chambers(x, y)
    return np.concatenate([chambers(x[a:a + CHUNK], y[a:a + CHUNK]) for a in range(0, x.size, CHUNK)])


def _scan(chambers: Chambers, x0: np.ndarray, x1: np.ndarray, ys: np.ndarray,
          extra: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each line's SEARCH evenly spaced points (both ends included) and its ``extra`` points (len(ys), k; NaN for
    none), sorted, with the chamber codes there."""
    t = np.linspace(0.0, 1.0, SEARCH)
    sx = x0[:, None] + (x1 - x0)[:, None] * t[None, :]
    if extra is not None and extra.shape[1]:
        inside = np.isfinite(extra) & (extra > x0[:, None]) & (extra < x1[:, None])
        sx = np.sort(np.concatenate([sx, np.where(inside, extra, x0[:, None])], axis=1), axis=1)
    sy = np.broadcast_to(ys[:, None], sx.shape)
    code = _codes(chambers, sx.ravel(), np.ascontiguousarray(sy).ravel()).reshape(sx.shape)
    return sx, code


def _breakpoints(chambers: Chambers, x0: np.ndarray, x1: np.ndarray, ys: np.ndarray, extra: np.ndarray | None = None):
    """Every line's pieces: (a, b, owner) with the chamber constant on each (a, b), the changes found by bisection
    between scanned points (:func:`_scan`; ``extra`` points catch a thin chamber the even scan steps over)."""
    sx, code = _scan(chambers, x0, x1, ys, extra)
    line, k = np.nonzero(code[:, 1:] != code[:, :-1])
    lo, hi = _descend(chambers, sx[line, k], sx[line, k + 1], ys[line], code[line, k], BISECTIONS)  # all at once
    cuts = 0.5 * (lo + hi)
    order = np.lexsort((cuts, line))
    line, cuts = line[order], cuts[order]
    bounds = np.searchsorted(line, np.arange(len(ys) + 1))
    a, b, owner = [], [], []
    for m in range(len(ys)):
        edges = np.concatenate([[x0[m]], cuts[bounds[m]:bounds[m + 1]], [x1[m]]])
        a.append(edges[:-1])
        b.append(edges[1:])
        owner.append(np.full(edges.size - 1, m))
    return np.concatenate(a), np.concatenate(b), np.concatenate(owner)


def _sequences(codes: np.ndarray) -> list[tuple[int, ...]]:
    """Each row's chambers in order, consecutive repeats dropped: what a line crosses, not where."""
    keep = np.ones(codes.shape, dtype=bool)
    keep[:, 1:] = codes[:, 1:] != codes[:, :-1]
    return [tuple(row[k].tolist()) for row, k in zip(codes, keep, strict=True)]


def _differing(sx_a: np.ndarray, code_a: np.ndarray, sx_b: np.ndarray, code_b: np.ndarray) -> np.ndarray:
    """For two scans of the same x points (rows), the middle of the stretch where their codes differ (NaN where
    they agree everywhere): where a chamber that one line crosses and the other does not is, within a step."""
    diff = code_a != code_b
    lo = np.where(diff.any(axis=1), np.where(diff, sx_a, np.inf).min(axis=1), np.nan)
    hi = np.where(diff.any(axis=1), np.where(diff, sx_b, -np.inf).max(axis=1), np.nan)
    return 0.5 * (lo + hi)


def _recentre(chambers: Chambers, ys: np.ndarray, sx: np.ndarray, code: np.ndarray, site: np.ndarray,
              rows: np.ndarray, poorer: list[tuple[int, ...]]) -> np.ndarray:
    """The site moved, on the given rows, to the middle of the run of a chamber the poorer line does not cross
    (the sliver; the run nearest the site), clipped to the box; the run's ends are found by bisection between
    the scan's points.  For a convex chamber the runs nearer its tangency are nested about the tangent point,
    and each one contains the last one's middle, so the site never leaves the sliver."""
    n, w = sx.shape
    idx = np.arange(n)
    here = np.argmax(sx == site[:, None], axis=1)
    # the chambers each row's poorer line misses: its sequence (never empty) as a row of a table, padded with
    # its own first chamber
    chosen = np.flatnonzero(rows)
    crossed = np.zeros((n, max((len(poorer[r]) for r in chosen), default=1)), dtype=code.dtype)
    for r in chosen:
        crossed[r] = poorer[r][0]
        crossed[r, :len(poorer[r])] = poorer[r]
    new = rows[:, None] & ~(code[:, :, None] == crossed[:, None, :]).any(axis=2)
    rows = rows & new.any(axis=1)
    cols = np.arange(w)[None, :]
    k = np.argmin(np.where(new, np.abs(cols - here[:, None]), w + 1), axis=1)  # the new chamber nearest the site
    c = code[idx, k]
    other = code != c[:, None]
    left = np.where(other & (cols < k[:, None]), cols, -1).max(axis=1)
    right = np.where(other & (cols > k[:, None]), cols, w).min(axis=1)
    ok = rows & ((left >= 0) | (right < w))
    if not ok.any():
        return site
    m = np.flatnonzero(ok)
    lm, rm = left[m], right[m]
    # beyond an unbounded side the run reaches the box's edge: the bracket collapses onto it
    out_l = np.where(lm >= 0, sx[m, np.maximum(lm, 0)], sx[m, 0])
    in_l = np.where(lm >= 0, sx[m, np.maximum(lm, 0) + 1 - (lm < 0)], sx[m, 0])
    in_r = np.where(rm < w, sx[m, np.minimum(rm, w - 1) - 1 + (rm >= w)], sx[m, w - 1])
    out_r = np.where(rm < w, sx[m, np.minimum(rm, w - 1)], sx[m, w - 1])
    inside, _ = _descend(chambers, np.concatenate([in_l, in_r]), np.concatenate([out_l, out_r]),
                         np.concatenate([ys[m], ys[m]]), np.concatenate([c[m], c[m]]), RECENTRE_BISECTIONS)
    in_l, in_r = inside[:m.size], inside[m.size:]
    out = site.copy()
    out[m] = 0.5 * (in_l + in_r)
    return out


def _bisect(chambers: Chambers, x0: np.ndarray, x1: np.ndarray, lo: np.ndarray, hi: np.ndarray,
            low: list[tuple[int, ...]], site: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each bracket [lo, hi] of lines halved BISECTIONS times onto where the chambers along the line stop being
    ``low``; the site (a sliver's middle) is sampled too and re-centred on the sliver as it narrows."""
    for step in range(BISECTIONS):  # every change at once
        mid = 0.5 * (lo + hi)
        mx, mcode = _scan(chambers, x0, x1, mid, site[:, None])
        mseq = _sequences(mcode)
        same = np.array([s == s0 for s, s0 in zip(mseq, low, strict=True)], dtype=bool)
        other = np.where(same, hi, lo)
        ex, ecode = _scan(chambers, x0, x1, other, site[:, None])
        if step % RECENTRE_EVERY == 0:  # on whichever line of the new bracket crosses more chambers
            eseq = _sequences(ecode)
            longer = np.array([len(a) - len(b) for a, b in zip(mseq, eseq, strict=True)])
            site = _recentre(chambers, mid, mx, mcode, site, longer > 0, eseq)
            site = _recentre(chambers, other, ex, ecode, site, longer < 0, mseq)
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    return lo, hi, site


def _line_breakpoints(chambers: Chambers, x0: np.ndarray, x1: np.ndarray, y0: np.ndarray,
                      y1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every box's y-pieces (a, b, box) and the x-points (per box, NaN-padded) its lines must sample.

    The box [x0, x1] x [y0, y1] is split wherever the sequence of chambers
    along a line changes between two of SEARCH_Y lines (:func:`_scan`: a
    curve leaving through the left or right edge changes it exactly there),
    each change found by bisection.  Where a chamber is born or dies inside
    the box (a curve's tangent is horizontal there), the lines near that y
    cross it in a sliver of width about sqrt(distance): the bisection follows
    the sliver by scanning at its last seen middle too, so it converges on
    the tangency itself, and that point's x is returned for every line of the
    box to sample (the sliver always contains it, its half-width sqrt(d)
    outgrowing its drift d), where the even scan would step over it.
    """
    n = len(x0)
    u = np.linspace(0.0, 1.0, SEARCH_Y)
    box = np.repeat(np.arange(n), SEARCH_Y)
    ys = (y0[:, None] + (y1 - y0)[:, None] * u[None, :]).ravel()
    sx, code = _scan(chambers, x0[box], x1[box], ys)
    seq = _sequences(code)
    change = np.array([m for m in range(ys.size - 1) if box[m] == box[m + 1] and seq[m] != seq[m + 1]],
                      dtype=np.int64)
    lo, hi, owner = ys[change], ys[change + 1], box[change]
    low = [seq[m] for m in change]
    site = _differing(sx[change], code[change], sx[change + 1], code[change + 1])
    far_y = hi.copy()
    found_cuts, found_owner, found_site = [], [], []
    for _ in range(EVENTS):  # two lines may bracket several changes: each round finds the next one
        if not lo.size:
            break
        lo, hi, site = _bisect(chambers, x0[owner], x1[owner], lo, hi, low, site)
        found_cuts.append(0.5 * (lo + hi))
        found_owner.append(owner)
        found_site.append(site)
        # what the line just past the change crosses; another change lies between it and the far line if the
        # two differ (both scanned at the site)
        beyond = _sequences(_scan(chambers, x0[owner], x1[owner], hi, site[:, None])[1])
        far = _sequences(_scan(chambers, x0[owner], x1[owner], far_y, site[:, None])[1])
        more = np.array([a != b for a, b in zip(beyond, far, strict=True)], dtype=bool)
        low = [beyond[m] for m in np.flatnonzero(more)]
        lo, hi, far_y, owner, site = hi[more], far_y[more], far_y[more], owner[more], site[more]
    cuts = np.concatenate(found_cuts) if found_cuts else np.zeros(0)
    owner = np.concatenate(found_owner) if found_owner else np.zeros(0, dtype=np.int64)
    site = np.concatenate(found_site) if found_site else np.zeros(0)
    a, b, out = [], [], []
    width = max(1, int(np.bincount(owner, minlength=n).max()) if owner.size else 1)
    sites = np.full((n, width), np.nan)
    for k in range(n):
        mine = owner == k
        edges = np.concatenate([[y0[k]], np.sort(cuts[mine]), [y1[k]]])
        a.append(edges[:-1])
        b.append(edges[1:])
        out.append(np.full(edges.size - 1, k))
        sites[k, :int(mine.sum())] = site[mine]
    return np.concatenate(a), np.concatenate(b), np.concatenate(out), sites


def _at_nodes(bound: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
              nodes: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]], pieces: np.ndarray) -> dict[int, np.ndarray]:
    """``bound`` at the nodes of both orders on those pieces: per order n, (len(pieces), n)."""
    out = {}
    for n, (px, py, codes) in nodes.items():
        at = (pieces[:, None] * n + np.arange(n)[None, :]).ravel()
        out[n] = bound(px[at], py[at], codes[at]).reshape(pieces.size, n)
    return out


def _rules_rounding(at_nodes: dict[int, np.ndarray], share: np.ndarray) -> np.ndarray:
    """(len(share),): how far the values' rounding alone can move the two rules' values on pieces of those
    shares, given a bound at their nodes (:func:`_at_nodes`): the sum over both orders of the weighted bounds
    (the weights are positive).  Each piece's sum is its own, whichever pieces share the call."""
    total = np.zeros(share.size)
    for n, values in at_nodes.items():
        total += (values * _cosine_rule(n)[1][None, :]).sum(axis=1)
    return total * share


def _explained(rounding: Rounding, nodes: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]],
               failed: np.ndarray, gap: np.ndarray, share: np.ndarray,
               pieces: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Which of the ``failed`` pieces (of ``pieces``: their ends a, b and line y) have two orders that differ
    by no more than ``gap`` (what the tolerance leaves) plus the rounding of their values, and that rounding
    (the rest: 0).

    The radius alone is tried first, as if every node's chamber were certain (cheap).  Only the pieces it would
    explain, and those whose nodes (of both orders) do not share one code (a chamber change within rounding,
    which no radius explains), are then bounded properly: a piece certified whole in its nodes' one chamber
    keeps the radius at every node; in the others each node is certified on its own, the span standing in at
    each node that is not.  The radius is evaluated once per node."""
    def radius(x, y, code):
        return np.minimum(rounding.radius(x, y, code), rounding.span)

    codes = np.concatenate([nodes[n][2].reshape(-1, n)[failed] for n in (LOW, HIGH)], axis=1)
    mixed = (codes != codes[:, :1]).any(axis=1)
    radii = _at_nodes(radius, nodes, failed)
    bound = _rules_rounding(radii, share[failed])
    hopeful = mixed | (gap <= bound)  # a NaN is not hopeful
    floor = np.zeros(failed.size)
    a, b, y = (v[failed] for v in pieces)
    whole = hopeful & ~mixed
    whole[whole] = rounding.certain(a[whole], b[whole], y[whole], codes[whole, 0])
    floor[whole] = bound[whole]
    apart = np.flatnonzero(hopeful & ~whole)
    if apart.size:
        sure = _at_nodes(lambda x, y, code: rounding.certain(x, x, y, code), nodes, failed[apart])
        floor[apart] = _rules_rounding({n: np.where(sure[n], radii[n][apart], rounding.span) for n in radii},
                                       share[failed[apart]])
    explained = hopeful & np.isfinite(floor) & (gap <= floor)
    return explained, np.where(explained, floor, 0.0)


def _unconverged(diff: np.ndarray, parent: np.ndarray | None, stopped: np.ndarray) -> np.ndarray:
    """Each piece's error estimate: its two orders' difference, and where the rule stopped it unconverged (its
    depth or its budget) no less than its parent's, the whole interval it halved.

    Near a singularity the rule cannot resolve, the two orders can agree by chance on a piece whose error is
    larger: at its depth of 6 halvings, the derivative's pixel average at a pixel where a silhouette, a shadow
    and a highlight meet differed from the value at 12 by 1.8e-3 where the pieces' differences summed to
    2.3e-4.  A halving that has not converged is taken to have gained nothing on its parent."""
    if parent is None or not stopped.any():
        return diff
    return np.where(stopped[:, None], np.maximum(diff, parent), diff)


def line_integrals(f: Integrand, x0: np.ndarray, x1: np.ndarray, ys: np.ndarray, atol: float,
                   depth_x: int = DEPTH_X, extra: np.ndarray | None = None,
                   chambers: Chambers | None = None,
                   rounding: Rounding | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(len(ys), c) twice: the average of f over [x0_m, x1_m] along each line y_m, each within about ``atol``
    unless a piece reached ``depth_x`` halvings, and the estimate of each one's error (the sum over its pieces
    of the two orders' difference).  ``extra`` (len(ys), k) are points each line's scan samples too;
    ``chambers`` gives f's codes alone, where that is cheaper than f (the breakpoints need only them).

    With ``rounding``, a piece whose two orders differ by no more than the tolerance and their own rounding is
    not halved: no halving resolves the noise of the values themselves (near a tangency the float evaluation
    of a hit point cancels, and its values step by 1e-10 where the tolerance asks 1e-11; without a rounding
    the rule halves every piece of such a sliver to the deepest level, a minute per pixel).  Its error
    estimate is then the difference and twice that rounding, a bound on its distance from the exact values'
    integral as far as the two orders estimate it.  The rounding is consulted only on a line whose open pieces
    outnumber four per piece it began with: the singular ends of its pieces keep two open per level, a kink
    inside one (a colour clipped) one or two more, and noise doubles them at every level.  Halving converges
    everywhere else, and certifying chambers costs about fifty evaluations of the integrand a point (at two per
    piece, Cell 6's ordinary cases took up to a third longer; at four they take as long as without it, and its
    grazing case evaluates 5.3 million points instead of about 4)."""
    a, b, owner = _breakpoints(chambers or _codes_of(f), x0, x1, ys, extra)
    first = np.bincount(owner, minlength=len(ys))
    depth = np.zeros(a.shape, dtype=np.int64)
    width = x1 - x0
    out: np.ndarray | None = None
    err: np.ndarray | None = None
    parent: np.ndarray | None = None  # each open piece's parent's two-order difference (after the first round)
    while a.size:
        q, nodes_of = {}, {}
        for n in (LOW, HIGH):
            nodes, weights = _cosine_rule(n)
            px = (a[:, None] + (b - a)[:, None] * nodes[None, :]).ravel()
            py = np.repeat(ys[owner], n)
            vals, codes = _evaluate(f, px, py)
            nodes_of[n] = (px, py, codes)
            vals = vals.reshape(a.size, n, -1)
            # the weighted sum over each piece's nodes, in their order (einsum: no (pieces, n, c) temporary)
            q[n] = np.einsum("knc,n->kc", vals, weights) * ((b - a) / width[owner])[:, None]
        if out is None or err is None:
            out, err = np.zeros((len(ys), q[HIGH].shape[1])), np.zeros((len(ys), q[HIGH].shape[1]))
        diff = np.abs(q[HIGH] - q[LOW])
        share = (b - a) / width[owner]
        over = diff.max(axis=1) > atol * share  # a NaN is not halved
        noise = np.zeros(a.size)
        if rounding is not None:  # only on the lines whose open pieces outnumber four per piece they began with
            crowded = np.bincount(owner[over], minlength=len(ys)) > 4 * first
            failed = np.flatnonzero(over & crowded[owner])
            if failed.size:
                gap = (diff[failed] - atol * share[failed][:, None]).max(axis=1)
                explained, noise[failed] = _explained(rounding, nodes_of, failed, gap, share, (a, b, ys[owner]))
                over[failed[explained]] = False
        done = ~over | (depth >= depth_x)
        if 2 * int((~done).sum()) > MAX_PIECES:
            done[:] = True
        np.add.at(out, owner[done], q[HIGH][done])
        np.add.at(err, owner[done], _unconverged(diff, parent, over & done)[done] + 2.0 * noise[done, None])
        parent = np.tile(diff[~done], (2, 1))
        a, b, owner, depth = a[~done], b[~done], owner[~done], depth[~done]
        mid = 0.5 * (a + b)
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
        owner, depth = np.tile(owner, 2), np.tile(depth + 1, 2)
    if out is None or err is None:
        return np.zeros((len(ys), 0)), np.zeros((len(ys), 0))
    return out, err


def box_averages(f: Integrand, x0: np.ndarray, x1: np.ndarray, y0: np.ndarray, y1: np.ndarray,
                 atol: float, depth_x: int = DEPTH_X, depth_y: int = DEPTH_Y,
                 chambers: Chambers | None = None,
                 rounding: Rounding | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(len(x0), c) twice: the average of f over each box [x0, x1] x [y0, y1], each within about ``atol``
    unless the depths were reached, and the estimate of each one's error (the rule's in y plus the lines').
    ``rounding`` bounds the values' own rounding (:func:`line_integrals`)."""
    y0, y1 = np.asarray(y0, dtype=np.float64), np.asarray(y1, dtype=np.float64)
    height = y1 - y0
    chambers = chambers or _codes_of(f)
    a, b, boxes, sites = _line_breakpoints(chambers, np.asarray(x0, dtype=np.float64),
                                           np.asarray(x1, dtype=np.float64), y0, y1)
    depth = np.zeros(len(a), np.int64)
    out: np.ndarray | None = None
    err: np.ndarray | None = None
    parent: np.ndarray | None = None
    while boxes.size:
        mid, half = 0.5 * (a + b), 0.5 * (b - a)
        ys = [(mid[:, None] + half[:, None] * _GX[n][None, :]).ravel() for n in (LOW_Y, HIGH_Y)]
        rows = np.concatenate([np.repeat(boxes, LOW_Y), np.repeat(boxes, HIGH_Y)])
        # the lines within a tenth of the tolerance, so that their own error never looks like the rule's
        vals, line_err = line_integrals(f, x0[rows], x1[rows], np.concatenate(ys), atol / 10.0, depth_x,
                                        sites[rows], chambers, rounding)
        v_lo = vals[:ys[0].size].reshape(boxes.size, LOW_Y, -1)
        v_hi = vals[ys[0].size:].reshape(boxes.size, HIGH_Y, -1)
        share = (half / height[boxes])[:, None]
        q_lo = (v_lo * _GW[LOW_Y][None, :, None]).sum(axis=1) * share
        q_hi = (v_hi * _GW[HIGH_Y][None, :, None]).sum(axis=1) * share
        e_hi = (line_err[ys[0].size:].reshape(boxes.size, HIGH_Y, -1) * _GW[HIGH_Y][None, :, None]).sum(axis=1) * share
        if out is None or err is None:
            out, err = np.zeros((len(x0), q_hi.shape[1])), np.zeros((len(x0), q_hi.shape[1]))
        diff = np.abs(q_hi - q_lo)
        over = diff.max(axis=1) > atol * 2.0 * share[:, 0]
        done = ~over | (depth >= depth_y)
        if 2 * int((~done).sum()) * (LOW_Y + HIGH_Y) * SEARCH > MAX_PIECES:  # the next round's scan, bounded
            done[:] = True
        np.add.at(out, boxes[done], q_hi[done])
        np.add.at(err, boxes[done], (_unconverged(diff, parent, over & done) + e_hi)[done])
        parent = np.tile(diff[~done], (2, 1))
        boxes, a, b, depth = boxes[~done], a[~done], b[~done], depth[~done]
        c = 0.5 * (a + b)
        boxes, a, b, depth = np.tile(boxes, 2), np.concatenate([a, c]), np.concatenate([c, b]), np.tile(depth + 1, 2)
    if out is None or err is None:
        return np.zeros((0, 0)), np.zeros((0, 0))
    return out, err
