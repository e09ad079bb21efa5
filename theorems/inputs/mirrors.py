"""A camera ray's hit on sphere A and a sphere B placed along its mirror ray: Cell 8(b)'s setting.

Built directly.  A point Q on A's front (its normal u within ``MAX_TILT`` of
the direction to the camera) fixes the pixel: the camera ray through
(x, y) = (Q_x, Q_y) / t with t = (e - Q_z) / e passes through Q.  The mirror
direction at Q is R = D - 2 (D.u) u; B is placed at a distance s_B along R
(``ahead``) or against it (``behind``), offset sideways by o, so that the
mirror ray crosses B (o < r_B), misses it (o > r_B) or grazes it
(o = r_B (1 +- 10^-k), down to 1e-14).  Ahead, s_B > r_A + r_B keeps the
spheres disjoint (|C_B - C_A| >= s_B, since R.u > 0 on the front); behind,
and for the camera outside B, the draw is kept only when disjoint.

``inside`` = True puts P inside B instead (B around Q, so A and B overlap), for
the necessity search of the hypothesis "the mirror ray starts outside B".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hypothesis import assume
from hypothesis import strategies as st

from renderers.formulas import algebra

from .vectors import around, log_uniform, unit

#: the largest angle between A's normal at Q and the direction to the camera (radians, about 80 degrees)
MAX_TILT = 1.4


@dataclass(frozen=True)
class Mirror:
    """Camera distance e, pixel (x, y), sphere A (a, r_a), sphere B (b, r_b), and how B was placed."""

    e: float
    x: float
    y: float
    a: tuple[float, float, float]
    r_a: float
    b: tuple[float, float, float]
    r_b: float
    kind: str = ""


def _distance(u, v) -> float:
    return math.sqrt(sum((u[k] - v[k]) ** 2 for k in range(3)))


@st.composite
def mirrors(draw, *, inside: bool = False, min_scale: float = 1e-3, max_scale: float = 1e3) -> Mirror:
    scale = draw(log_uniform(min_scale, max_scale))
    a = tuple(scale * draw(st.floats(-0.5, 0.5)) for _ in range(3))
    r_a = scale * draw(st.floats(0.3, 1.0))
    e = a[2] + r_a + scale * draw(log_uniform(0.5, 20.0))
    to_camera = unit((-a[0], -a[1], e - a[2]))
    tilt = draw(st.floats(0.0, MAX_TILT))
    side = around(to_camera, draw(st.floats(0.0, 2.0 * math.pi)))
    u = unit(tuple(math.cos(tilt) * to_camera[k] + math.sin(tilt) * side[k] for k in range(3)))
    q = tuple(a[k] + r_a * u[k] for k in range(3))
    t = (e - q[2]) / e
    x, y = q[0] / t, q[1] / t
    d = (x, y, -e)
    du = algebra.dot(d, u)
    mirror = unit(tuple(d[k] - 2.0 * du * u[k] for k in range(3)))
    r_b = scale * draw(log_uniform(0.01, 2.0))
    if inside:
        b = tuple(q[k] + r_b * draw(st.floats(0.0, 0.9)) * side[k] for k in range(3))
        return Mirror(e, x, y, a, r_a, b, r_b, "P inside B")
    where = draw(st.sampled_from(["ahead", "ahead", "ahead", "behind"]))
    kind = draw(st.sampled_from(["crossing", "missing", "grazing"]))
    if kind == "crossing":
        o = r_b * draw(st.floats(0.0, 0.9))
    elif kind == "missing":
        o = r_b * (1.0 + draw(st.floats(0.05, 1.4)))
    else:
        o = r_b * (1.0 + draw(st.sampled_from([-1.0, 1.0])) * 10.0 ** draw(st.floats(-14.0, -2.0)))
    s_b = (r_a + r_b) * draw(log_uniform(1.05, 20.0)) * (1.0 if where == "ahead" else -1.0)
    offset = around(mirror, draw(st.floats(0.0, 2.0 * math.pi)), o)
    b = tuple(q[k] + s_b * mirror[k] + offset[k] for k in range(3))
    assume(_distance(a, b) > r_a + r_b)          # disjoint (always, ahead)
    assume(_distance((0.0, 0.0, e), b) > r_b)    # the camera outside B
    return Mirror(e, x, y, a, r_a, b, r_b, f"{kind} {where}")
