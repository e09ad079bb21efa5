"""A receiver point, a light and blocker spheres: one (:class:`Segment`, Theorems 3.1 and 3.2) or k, the setting of
the lit mask (Cell 8(a), :class:`Configuration`).

Built directly, never filtered.  The segment P -> L is drawn first; each
blocker sits at a fraction s_j of the way along it, offset sideways by o_j,
with a radius below a third of its distance to the nearer end, so that P and L
stay outside it (|C - P| >= s_j |L - P| - o_j > r_j and likewise for L).  A
blocker crosses the segment (o < r), misses it (o > r) or grazes it
(o = r (1 +- 10^-k), down to 1e-14); the shrinker simplifies towards crossing
blockers on the axis.  ``light`` or ``receiver`` "inside" puts the light or the
receiver inside one of the blockers instead (for the necessity searches).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hypothesis import strategies as st

from renderers.scene.model import vec3

from .vectors import log_uniform, orthonormal, unit_vectors


@dataclass(frozen=True)
class Segment:
    """A point P, a light L and a sphere (C, r): the segment P -> L against the sphere. ``kind`` names the family
    the case was drawn from (``generic`` unless it is a hard one)."""

    p: tuple[float, float, float]
    l: tuple[float, float, float]
    c: tuple[float, float, float]
    r: float
    kind: str = "generic"


@dataclass(frozen=True)
class Configuration:
    """P, L and the blockers ((C_j, r_j), ...)."""

    p: tuple[float, float, float]
    l: tuple[float, float, float]
    blockers: tuple[tuple[tuple[float, float, float], float], ...]
    kinds: tuple[str, ...] = ()


@st.composite
def receivers_with_blockers(draw, *, min_blockers: int = 1, max_blockers: int = 6, receiver: str = "outside",
                            light: str = "outside", min_scale: float = 1e-4, max_scale: float = 1e4) -> Configuration:
    if not 0 <= min_blockers <= max_blockers:
        raise ValueError(f"need 0 <= min_blockers <= max_blockers, got {min_blockers}, {max_blockers}")
    if receiver not in ("outside", "inside") or light not in ("outside", "inside"):
        raise ValueError("receiver and light are 'outside' or 'inside'")
    scale = draw(log_uniform(min_scale, max_scale))
    p = tuple(draw(st.floats(-1.0, 1.0)) * scale for _ in range(3))
    u = draw(unit_vectors())
    length = scale * draw(log_uniform(0.1, 10.0))
    l = tuple(p[k] + length * u[k] for k in range(3))
    e1, e2 = orthonormal(u)
    blockers, kinds = [], []
    for _ in range(draw(st.integers(min_blockers, max_blockers))):
        s = draw(st.floats(0.05, 0.95))
        r = min(s, 1.0 - s) * length * draw(st.floats(0.02, 0.32))
        kind = draw(st.sampled_from(["crossing", "missing", "grazing"]))
        if kind == "crossing":
            o = r * draw(st.floats(0.0, 0.9))
        elif kind == "missing":
            o = r * (1.0 + draw(st.floats(0.05, 1.4)))
        else:
            o = r * (1.0 + draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-14.0, -2.0)))
        phi = draw(st.floats(0.0, 2.0 * math.pi))
        side = tuple(o * (math.cos(phi) * e1[k] + math.sin(phi) * e2[k]) for k in range(3))
        c = tuple(p[k] + s * length * u[k] + side[k] for k in range(3))
        blockers.append((c, r))
        kinds.append(kind)
    for end, where in ((p, receiver), (l, light)):
        if where == "inside":  # one more blocker around this end
            r = length * draw(st.floats(0.05, 0.3))
            c = tuple(end[k] + r * draw(st.floats(0.0, 0.5)) * e1[k] for k in range(3))
            blockers.append((c, r))
            kinds.append("around the " + ("receiver" if end is p else "light"))
    return Configuration(vec3(p), vec3(l), tuple((vec3(c), float(r)) for c, r in blockers), tuple(kinds))
