"""Effects analysis: decide per scene which effects exist, and simulate only those.

Every decision is conservative: it drops an effect only when a theorem or the
scene's declarations show it cannot change a pixel.  :mod:`renderers.symbolic.tiles`
then localizes what is kept, per tile of the frame.

Declared:
    shadows = false (every lit mask is 1); a disabled light (no bit, no term);
    a light of colour (0, 0, 0) (its terms are 0; its lit bit stays, so the
    chamber map is unchanged); ks = 0 (no specular term); ka = 0 (no ambient).

Derived:
    * order: the spheres sorted by the camera's power |E - C|^2 - r^2,
      compared exactly in rationals.  By Theorem 3.3c, along any camera ray the
      first sphere in this order that the ray hits is the nearest: visibility is
      a sorted list with an early exit, never a comparison of t's.  Equal
      powers occur only for spheres no single ray meets both of (a ray meeting
      both would have met the smaller power first), so their order is free;
    * spheres in view: a sphere whose silhouette ellipse (Theorem 3.4), widened
      by the rounding of the hit test, misses the image is not a surface
      (it still casts shadows);
    * shadow (receiver R, light L, blocker B): B can shadow R only if B's cone
      of directions from L overlaps R's, *and* B comes first along those rays:
      by Theorem 3.3c seen from the light (L outside two disjoint balls), the
      first ball met is the one of smaller power |L - C|^2 - r^2.  A plain
      distance test is not enough (on the chapter scene it would miss the
      light-2 case, where the cones overlap by about 0.1 degree).

Margins: :mod:`renderers.effects.bounds`, where each is derived.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np

from ..formulas import algebra
from ..machine.memory import BYTES_PER_TRIPLE, require, rows_per_block
from ..scene.model import Scene
from .bounds import (
    ANGLE_MARGIN,
    DISTANCE_MARGIN,
    DOT_SLACK,
    POINT_SLACK,
    POWER_MARGIN,
    RELATIVE_SLACK,
    angle_between,
    cones,
    powers,
    separation,
    silhouette_boxes,
)
from .plan import Plan

#: records kept per kind in EffectsReport (the rest are counted)
DETAIL = 24


@dataclass(frozen=True)
class EffectRecord:
    kind: str            # "shadow", "order", "light", "specular", "ambient", "sphere"
    reason: str
    receiver: str | None = None
    blocker: str | None = None
    light: str | None = None

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class EffectsReport:
    """What is simulated and what is culled, with reasons; ``counts`` has every total."""

    simulated: tuple[EffectRecord, ...]
    culled: tuple[EffectRecord, ...]
    plan: Plan
    counts: dict[str, dict[str, int]]

    def describe(self) -> str:
        lines = ["simulated:"] + [f"  {describe_record(r)}" for r in self.simulated]
        lines += _more(self.counts, "simulated", self.simulated)
        lines += ["culled:"] + ([f"  {describe_record(r)}" for r in self.culled] or ["  nothing"])
        lines += _more(self.counts, "culled", self.culled)
        return "\n".join(lines)


def _more(counts: dict, side: str, shown: tuple[EffectRecord, ...]) -> list[str]:
    out = []
    for kind, c in sorted(counts.items()):
        extra = c[side] - sum(r.kind == kind for r in shown)
        if extra > 0:
            out.append(f"  ... and {extra:,} more {kind} effects {side} (in all {c[side]:,})")
    return out


def describe_record(r: EffectRecord) -> str:
    """One effect in a line: its kind, who it concerns, and why it was simulated or culled."""
    who = ", ".join(f"{k} {v}" for k, v in (("receiver", r.receiver), ("blocker", r.blocker), ("light", r.light))
                    if v is not None)
    return f"{r.kind}" + (f" ({who})" if who else "") + f": {r.reason}"


# ---------------------------------------------------------------------------------------
# Cones and powers, vectorized
# ---------------------------------------------------------------------------------------


def camera_order(scene: Scene) -> tuple[int, ...]:
    """Spheres nearest-first by the camera's power, compared exactly (Theorem 3.3c)."""
    e = Fraction(scene.e)
    eye = algebra.eye(e)

    def pw(k: int) -> Fraction:
        s = scene.spheres[k]
        return algebra.power(eye, tuple(Fraction(c) for c in s.center), Fraction(s.radius))

    return tuple(sorted(range(len(scene.spheres)), key=lambda k: (pw(k), k)))


def shadow_triples(scene: Scene, lights: tuple[int, ...], receivers: np.ndarray, *, block: int | None = None):
    """(receiver, light, blocker) rows that can shadow, and the tallies of the culled ones by reason.

    Vectorized over all pairs per light (:mod:`renderers.effects.bounds` derives the
    tests and their margins).  Two cones of half-angles a and b about unit axes
    u and w can share a direction only if u . w >= cos(a + b); with
    cos(a + b') = cos a cos b' - sin a sin b' (b' = b + ANGLE_MARGIN) the test is a
    matrix product and two outer products per light, and it keeps a pair when
    u . w >= cos(a + b') - DOT_SLACK, so rounding can only keep more.  Rows are
    sorted by receiver, light, then the blocker's power from the light.  The
    pairs are taken ``block`` receivers at a time (default
    :func:`renderers.machine.memory.rows_per_block`), so memory stays bounded whatever
    the number of spheres; the answer does not depend on the block.
    """
    c = np.array([s.center for s in scene.spheres], dtype=np.float64).reshape(-1, 3)
    r = np.array([s.radius for s in scene.spheres], dtype=np.float64)
    n = len(r)
    block = rows_per_block(n) if block is None else max(1, int(block))
    eye = np.array(scene.eye)
    slack = POINT_SLACK * np.sqrt(np.sum((c - eye) ** 2, axis=-1))
    widened = r + slack  # the receiver, as the float hit points may stray from it
    recv = np.zeros(n, dtype=bool)
    recv[receivers] = True
    per_light = []
    for l in lights:
        lp = np.asarray(scene.lights[l].position, dtype=np.float64)
        ax_r, half_r = cones(lp, c, widened)
        ax_b, half_b = cones(lp, c, r)
        pr, sr = powers(lp, c, widened)
        pb, sb = powers(lp, c, r)
        per_light.append((l, ax_r, half_r, ax_b, half_b + ANGLE_MARGIN, half_b, pr, sr, pb, sb))
    rows: list[list[np.ndarray]] = [[] for _ in lights]
    gaps: list[list[np.ndarray]] = [[] for _ in lights]
    examples: list[list[tuple]] = [[] for _ in lights]
    n_apart = n_behind = kept = 0
    for i0 in range(0, n, block):
        i1 = min(n, i0 + block)
        ri = np.arange(i0, i1)
        # disjoint (widened receiver, blocker), where the power order applies: |C_i - C_j| > r_i' + r_j, with
        # the margin that covers the rounding (renderers.effects.bounds)
        separated, scale = separation(c[i0:i1], c, widened[i0:i1], r)
        apart = separated > DISTANCE_MARGIN * scale
        del separated, scale
        pair = recv[i0:i1, None] & (ri[:, None] != np.arange(n)[None, :])
        for at, (l, ax_r, half_r, ax_b, hb, half_b, pr, sr, pb, sb) in enumerate(per_light):
            wide = (half_r[i0:i1, None] + hb[None, :]) >= np.pi
            cos_limit = np.outer(np.cos(half_r[i0:i1]), np.cos(hb)) - np.outer(np.sin(half_r[i0:i1]), np.sin(hb))
            overlap = wide | (ax_r[i0:i1] @ ax_b.T >= cos_limit - DOT_SLACK)
            del wide, cos_limit
            # the receiver (widened) comes first from the light: only where it stays disjoint from the blocker
            receiver_first = (pb[None, :] - pr[i0:i1, None] > POWER_MARGIN * (sr[i0:i1, None] + sb[None, :])) & apart
            keep = pair & overlap & ~receiver_first
            n_apart += int((pair & ~overlap).sum())
            n_behind += int((pair & overlap & receiver_first).sum())
            kr, kb = np.nonzero(keep)
            kept += kr.size
            require(kept * BYTES_PER_TRIPLE, f"the shadow cull of {n:,} spheres and {len(lights)} lights",
                    "fewer spheres, or fewer of them near one another from a light, would fit")
            kr = kr + i0
            order = np.lexsort((pb[kb], kr))
            kr, kb = kr[order], kb[order]
            rows[at].append(np.stack([kr, np.full(kr.size, l), kb], axis=-1))
            gaps[at].append(angle_between(ax_r[kr], ax_b[kb]) - half_r[kr] - half_b[kb])
            if len(examples[at]) < DETAIL:
                for i, j in zip(*np.nonzero(pair & ~keep), strict=True):
                    gap = float(angle_between(ax_r[i + i0][None], ax_b[j][None])[0] - half_r[i + i0] - half_b[j])
                    examples[at].append((i + i0, l, j, gap, bool(overlap[i, j]), float(pr[i + i0]), float(pb[j])))
                    if len(examples[at]) >= DETAIL:
                        break
    flat_rows = [b for light_rows in rows for b in light_rows]
    flat_gaps = [g for light_gaps in gaps for g in light_gaps]
    out = np.concatenate(flat_rows).astype(np.int32) if flat_rows else np.zeros((0, 3), np.int32)
    gap_out = np.concatenate(flat_gaps) if flat_gaps else np.zeros(0)
    if len(out):
        sort = np.lexsort((np.arange(len(out)), out[:, 1], out[:, 0]))
        out, gap_out = out[sort], gap_out[sort]
    first: list[tuple] = []
    for light_examples in examples:  # the first DETAIL culled pairs, light by light, as a single pass finds them
        first.extend(light_examples[:DETAIL - len(first)])
    return out, gap_out, {"apart": n_apart, "behind": n_behind}, first


def silhouette_in_view(scene: Scene) -> np.ndarray:
    """Whether each sphere's widened silhouette box (renderers.symbolic.tiles) meets the image square [-h, h]^2."""
    box = silhouette_boxes(scene)
    h = scene.half_width * (1.0 + RELATIVE_SLACK)
    return (box[:, 0] <= h) & (box[:, 1] >= -h) & (box[:, 2] <= h) & (box[:, 3] >= -h)


# ---------------------------------------------------------------------------------------
# The analysis
# ---------------------------------------------------------------------------------------


class _Ledger:
    def __init__(self) -> None:
        self.sim: list[EffectRecord] = []
        self.cul: list[EffectRecord] = []
        self.counts: dict[str, dict[str, int]] = {}

    def add(self, simulated: bool, rec: EffectRecord, count: int = 1) -> None:
        c = self.counts.setdefault(rec.kind, {"simulated": 0, "culled": 0})
        c["simulated" if simulated else "culled"] += count
        self.note(simulated, rec)

    def note(self, simulated: bool, rec: EffectRecord) -> None:
        """Keep ``rec`` as one of its kind's first DETAIL examples on its side, counting nothing."""
        side = self.sim if simulated else self.cul
        if sum(r.kind == rec.kind for r in side) < DETAIL:
            side.append(rec)


def analyse(scene: Scene, *, cull: bool = True) -> EffectsReport:
    """The effects the scene calls for, the ones it does not, and why; with the plan.

    With ``cull=False`` the plan keeps every shadow triple and every sphere
    (declared effects still apply: a disabled light has no bit).  The analysis
    is a function of the (immutable) scene: it is cached per scene, so frames
    of an unchanged scene pay it once.
    """
    try:
        return _cached(scene, cull)
    except TypeError:  # an unhashable scene (lists inside): no cache
        return _analyse(scene, cull)


@lru_cache(maxsize=32)
def _cached(scene: Scene, cull: bool) -> EffectsReport:
    return _analyse(scene, cull)


def _analyse(scene: Scene, cull: bool) -> EffectsReport:
    led = _Ledger()
    names = [s.name for s in scene.spheres]
    n = len(names)
    sh = scene.shading
    # -- declared -------------------------------------------------------------------------
    lights, shaded = [], []
    for l, li in enumerate(scene.lights):
        nm = scene.light_name(l)
        if not li.enabled:
            led.add(False, EffectRecord("light", "disabled in the scene file", light=nm))
            continue
        lights.append(l)
        if max(li.color) == 0.0:
            led.add(False, EffectRecord("light", "colour (0, 0, 0): its terms are 0 (its lit bit is kept)", light=nm))
        else:
            shaded.append(l)
            led.add(True, EffectRecord("light", f"enabled, colour {list(li.color)}", light=nm))
    specular = sh.ks != 0.0
    led.add(specular, EffectRecord("specular", f"ks = {sh.ks}"))
    led.add(sh.ka != 0.0 and max(sh.ambient) > 0, EffectRecord("ambient", f"ka = {sh.ka}, ambient = {list(sh.ambient)}"))
    # -- spheres in view and the order ----------------------------------------------------
    in_view = silhouette_in_view(scene) if cull else np.ones(n, dtype=bool)
    for k in range(n):
        if in_view[k]:
            led.add(True, EffectRecord("sphere", "its silhouette meets the view", receiver=names[k]))
        else:
            led.add(False, EffectRecord("sphere", "its silhouette ellipse (Thm 3.4) misses the view (it still casts "
                                        "shadows)", receiver=names[k]))
    order = camera_order(scene)
    nearest = [names[k] for k in order[:8]]
    led.add(True, EffectRecord("order", "nearest-first by the camera's power, compared exactly (Thm 3.3c): "
                               + ", ".join(nearest) + (" ..." if n > 8 else "")))
    # -- shadows ----------------------------------------------------------------------------
    if not scene.effects.shadows:
        led.add(False, EffectRecord("shadow", "shadows = false in the scene: every lit mask is 1"),
                count=n * max(n - 1, 0) * len(lights))
        rows = np.zeros((0, 3), np.int32)
    elif not cull:
        rr, ll, bb = np.meshgrid(np.arange(n), np.asarray(lights, dtype=np.int64), np.arange(n), indexing="ij")
        rows = np.stack([rr.ravel(), ll.ravel(), bb.ravel()], axis=-1).astype(np.int32)
        rows = rows[rows[:, 0] != rows[:, 2]]
        led.add(True, EffectRecord("shadow", "every (receiver, light, blocker) triple: cull = False"), count=len(rows))
    else:
        rows, gaps, tally, examples = shadow_triples(scene, tuple(lights), np.flatnonzero(in_view))
        _shadow_records(scene, led, rows, gaps, tally, examples)
    plan = Plan(order, tuple(lights), tuple(shaded), specular, rows, cull)
    return EffectsReport(tuple(led.sim), tuple(led.cul), plan, led.counts)


def _shadow_records(scene: Scene, led: _Ledger, rows: np.ndarray, gaps: np.ndarray, tally: dict,
                    examples: list) -> None:
    names = [s.name for s in scene.spheres]
    # the counts are the triples kept and the tally of those culled; the records are examples of each
    led.counts["shadow"] = {"simulated": len(rows), "culled": tally["apart"] + tally["behind"]}
    for (rr, l, b), gap in zip(rows[:DETAIL], gaps[:DETAIL], strict=True):
        led.note(True, EffectRecord("shadow", f"cones from the light overlap by {np.degrees(-gap):.3g} deg and the "
                                    "blocker comes first (Thm 3.3c)", receiver=names[rr], blocker=names[b],
                                    light=scene.light_name(l)))
    for i, l, j, cone_gap, overlap, pr, pb in examples:
        who = dict(receiver=names[i], blocker=names[j], light=scene.light_name(l))
        if not overlap:
            led.note(False, EffectRecord("shadow", f"cones from the light apart by {np.degrees(cone_gap):.3g} deg",
                                         **who))
        else:
            led.note(False, EffectRecord("shadow", f"cones overlap by {np.degrees(-cone_gap):.3g} deg but the "
                                         f"receiver comes first from the light (power {pr:.6g} < {pb:.6g}, Thm 3.3c)",
                                         **who))
