"""Hard-case families: configurations where the shadow and hit tests are hard to get right.

Each family is a deterministic map from a row of uniform parameters
u in [0, 1]^k to one configuration, written once with numpy and used twice:

* :func:`population` draws ``n`` rows from a seeded numpy generator: the
  fixed inputs of the accuracy-cost table (``symrender accuracy``);
* :func:`shadow_cases` and :func:`camera_cases` draw rows with Hypothesis,
  so properties shrink towards u = 0 (simple, axis-aligned cases) and
  ``hypothesis.target`` can steer them towards the worst error.

Every shadow family satisfies Theorem 3.1's hypotheses by construction
(receiver outside or on the blocker, light strictly outside), up to the
rounding of the float inputs, which the exact oracle takes as they are.

Shadow families (segment P -> L, blocker (C, r)):

``generic``         blocker radius 0.2 .. 1.5 near the origin, P and L outside at random;
``grazing``         the segment tangent to the blocker, tilted by a relative 1e-16 .. 1e-1
                    either way; radii 1e-6 .. 1 at distances up to 1e6;
``tiny-distant``    a unit blocker 10 .. 1e6 away (with the Ray Tracing Gems distances
                    100, 200, 2000, 4100 among them), the segment passing within 3 radii;
``receiver-skin``   P within 1e-16 .. 1e-8 relative of the blocker's skin (c2 near 0);
``light-skin``      L within 1e-16 .. 1e-8 relative of the skin (f(1) near 0);
``tangent-end``     b2 near 0 (the segment leaves P tangentially) or a2 + b2 near 0 (at L);
``extreme-scale``   ``generic`` scaled by 2^-60 .. 2^60 or by 10^-18 .. 10^18;
``nearly-touching`` P on a unit sphere A, the blocker touching A to within 1e-15 .. 1e-6.

Camera families (camera at (0, 0, e), pixel (x, y), sphere (C, r)); a camera ray
is the segment from E to (x, y, 0), so its hit test is sign(Delta_s) of that segment:

``camera-generic``   rays into the view of a unit sphere at the origin;
``silhouette``       rays within 1e-16 .. 1e-2 relative of a sphere's silhouette (Delta near 0);
``camera-tiny-far``  a unit sphere 100 .. 1e6 away on the ray (Ray Tracing Gems distances pinned).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

RTG_DISTANCES = (100.0, 200.0, 2000.0, 4100.0)


@dataclass(frozen=True, eq=False)
class Batch:
    """Segments P -> L against blockers (C, r): arrays (n, 3), (n, 3), (n, 3), (n,)."""

    p: np.ndarray
    l: np.ndarray
    c: np.ndarray
    r: np.ndarray

    def __len__(self) -> int:
        return int(self.r.shape[0])

    def row(self, i: int) -> tuple:
        return self.p[i], self.l[i], self.c[i], float(self.r[i])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _direction(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Uniform on the sphere from two uniforms; u = 0 gives +z."""
    z = 1.0 - 2.0 * a
    phi = 2.0 * np.pi * b
    s = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)


def _perpendicular(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit v, at the given angle about it."""
    helper = np.where(np.abs(v[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = _unit(np.cross(v, helper))
    e2 = np.cross(v, e1)
    return np.cos(angle)[:, None] * e1 + np.sin(angle)[:, None] * e2


def _log(u: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return 10.0 ** (np.log10(lo) + u * (np.log10(hi) - np.log10(lo)))


def _signed(u: np.ndarray) -> np.ndarray:
    return np.where(u < 0.5, -1.0, 1.0)


def _tangent_segment(p, c, r, tilt, beyond, angle):
    """L on the tangent from P to the blocker, its angle scaled by (1 + tilt), `beyond` times as far."""
    f = c - p
    dist = np.linalg.norm(f, axis=-1)
    m = f / dist[:, None]
    k = _perpendicular(m, angle)
    alpha = np.arcsin(np.clip(r / dist, 0.0, 1.0)) * (1.0 + tilt)
    tau = np.cos(alpha)[:, None] * m + np.sin(alpha)[:, None] * k
    return p + (dist * beyond)[:, None] * tau


# -- shadow families ------------------------------------------------------------------------


def _generic(u: np.ndarray) -> Batch:
    c = (u[:, 0:3] - 0.5) * 4.0
    r = 0.2 + 1.3 * u[:, 3]
    p = c + (r * (1.0 + 4.0 * u[:, 4]))[:, None] * _direction(u[:, 5], u[:, 6])
    l = c + (r * (1.0 + 20.0 * u[:, 7]))[:, None] * _direction(u[:, 8], u[:, 9])
    return Batch(p, l, c, r)


def _grazing(u: np.ndarray) -> Batch:
    r = _log(u[:, 0], 1e-6, 1.0)
    dist = np.maximum(_log(u[:, 1], 1.0, 1e6), 2.0 * r)
    p = (u[:, 2:5] - 0.5) * 2.0
    c = p + dist[:, None] * _direction(u[:, 5], u[:, 6])
    tilt = _signed(u[:, 7]) * _log(u[:, 8], 1e-16, 1e-1)
    l = _tangent_segment(p, c, r, tilt, 1.5 + 10.0 * u[:, 9], 2.0 * np.pi * u[:, 3])
    return Batch(p, l, c, r)


def _tiny_distant(u: np.ndarray) -> Batch:
    pick = np.floor(u[:, 0] * (len(RTG_DISTANCES) + 1)).astype(int)
    dist = np.where(pick < len(RTG_DISTANCES), np.take(RTG_DISTANCES, np.minimum(pick, 3)), _log(u[:, 1], 10, 1e6))
    r = np.ones(len(u))
    p = (u[:, 2:5] - 0.5) * 2.0
    m = _direction(u[:, 5], u[:, 6])
    offset = 3.0 * u[:, 7]
    c = p + dist[:, None] * m + offset[:, None] * _perpendicular(m, 2.0 * np.pi * u[:, 8])
    l = p + (2.0 * dist * (1.0 + u[:, 9]))[:, None] * m
    return Batch(p, l, c, r)


def _receiver_skin(u: np.ndarray) -> Batch:
    c = (u[:, 0:3] - 0.5) * 2.0
    r = 0.2 + 1.3 * u[:, 3]
    g = _log(u[:, 4], 1e-16, 1e-8)
    p = c + (r * (1.0 + g))[:, None] * _direction(u[:, 5], u[:, 6])
    l = c + (r * (1.5 + 20.0 * u[:, 7]))[:, None] * _direction(u[:, 8], u[:, 9])
    return Batch(p, l, c, r)


def _light_skin(u: np.ndarray) -> Batch:
    b = _receiver_skin(u)
    return Batch(b.l, b.p, b.c, b.r)


def _tangent_end(u: np.ndarray) -> Batch:
    c = (u[:, 0:3] - 0.5) * 2.0
    r = 0.2 + 1.3 * u[:, 3]
    a = c + (r * (1.0 + 4.0 * u[:, 4]))[:, None] * _direction(u[:, 5], u[:, 6])
    fa = _unit(a - c)
    eta = _signed(u[:, 7]) * _log(u[:, 8], 1e-16, 1e-1)
    t = _perpendicular(fa, 2.0 * np.pi * u[:, 9])
    other = a + (r * 3.0)[:, None] * _unit(t + eta[:, None] * fa)
    at_light = u[:, 3] > 0.5  # the tangent end is L: a2 + b2 = (L - C).(L - P) near 0
    p = np.where(at_light[:, None], other, a)
    l = np.where(at_light[:, None], a, other)
    return Batch(p, l, c, r)


def _extreme_scale(u: np.ndarray) -> Batch:
    b = _generic(u)
    k = np.round(-60 + 120 * u[:, 0])
    power_of_two = u[:, 1] < 0.5
    factor = np.where(power_of_two, 2.0**k, 10.0 ** (-18 + 36 * u[:, 2]))
    return Batch(b.p * factor[:, None], b.l * factor[:, None], b.c * factor[:, None], b.r * factor)


def _nearly_touching(u: np.ndarray) -> Batch:
    rb = 0.1 + 0.9 * u[:, 0]
    gap = _log(u[:, 1], 1e-15, 1e-6)
    m = _direction(u[:, 2] * 0.5, u[:, 3])
    c = (1.0 + rb + gap)[:, None] * m
    # P on A (unit, at the origin) near the contact point
    p = _unit(m + (0.2 * u[:, 4])[:, None] * _perpendicular(m, 2.0 * np.pi * u[:, 5]))
    l = _tangent_segment(p, c, rb, _signed(u[:, 6]) * _log(u[:, 7], 1e-16, 1e-1), 2.0 + 5.0 * u[:, 8],
                         2.0 * np.pi * u[:, 9])
    return Batch(p, l, c, rb)


# -- camera families ------------------------------------------------------------------------


def _camera(e: np.ndarray, x: np.ndarray, y: np.ndarray, c: np.ndarray, r: np.ndarray) -> Batch:
    n = len(e)
    p = np.stack([np.zeros(n), np.zeros(n), e], axis=-1)
    l = np.stack([x, y, np.zeros(n)], axis=-1)
    return Batch(p, l, c, r)


def _camera_generic(u: np.ndarray) -> Batch:
    e = 2.0 + 8.0 * u[:, 0]
    h = 1.25 * e / np.sqrt(e * e - 1.0)
    return _camera(e, h * (2 * u[:, 1] - 1), h * (2 * u[:, 2] - 1), np.zeros((len(u), 3)), np.ones(len(u)))


def _silhouette(u: np.ndarray) -> Batch:
    e = 2.0 + 8.0 * u[:, 0]
    x, y = (u[:, 1] - 0.5) * 2.0, (u[:, 2] - 0.5) * 2.0
    d = np.stack([x, y, -e], axis=-1)
    dn = _unit(d)
    t0 = 0.3 + 0.4 * u[:, 3]
    rho = 0.05 + 0.25 * u[:, 4]
    q = np.stack([t0 * x, t0 * y, e - t0 * e], axis=-1)
    c = q + rho[:, None] * _perpendicular(dn, 2.0 * np.pi * u[:, 5])
    eta = _signed(u[:, 6]) * _log(u[:, 7], 1e-16, 1e-2)
    f = c - np.stack([np.zeros(len(u)), np.zeros(len(u)), e], axis=-1)
    dist = np.linalg.norm(np.cross(f, d), axis=-1) / np.linalg.norm(d, axis=-1)
    return _camera(e, x, y, c, dist * (1.0 + eta))


def _camera_tiny_far(u: np.ndarray) -> Batch:
    pick = np.floor(u[:, 0] * (len(RTG_DISTANCES) + 1)).astype(int)
    dist = np.where(pick < len(RTG_DISTANCES), np.take(RTG_DISTANCES, np.minimum(pick, 3)), _log(u[:, 1], 100, 1e6))
    e = np.full(len(u), 4.0)
    x, y = (u[:, 2] - 0.5) * 0.5, (u[:, 3] - 0.5) * 0.5
    d = _unit(np.stack([x, y, -e], axis=-1))
    # the sphere on the ray, offset up to 2 radii across it: some rays hit, some miss
    c = np.stack([np.zeros(len(u)), np.zeros(len(u)), e], axis=-1) + dist[:, None] * d \
        + (2.0 * u[:, 4])[:, None] * _perpendicular(d, 2.0 * np.pi * u[:, 5])
    return _camera(e, x, y, c, np.ones(len(u)))


SHADOW_FAMILIES: dict[str, Callable[[np.ndarray], Batch]] = {
    "generic": _generic, "grazing": _grazing, "tiny-distant": _tiny_distant, "receiver-skin": _receiver_skin,
    "light-skin": _light_skin, "tangent-end": _tangent_end, "extreme-scale": _extreme_scale,
    "nearly-touching": _nearly_touching,
}
CAMERA_FAMILIES: dict[str, Callable[[np.ndarray], Batch]] = {
    "camera-generic": _camera_generic, "silhouette": _silhouette, "camera-tiny-far": _camera_tiny_far,
}
FAMILIES = {**SHADOW_FAMILIES, **CAMERA_FAMILIES}
#: parameters per row (the widest family needs 10)
K = 10


def build(family: str, u: np.ndarray) -> Batch:
    if family not in FAMILIES:
        raise KeyError(f"unknown family {family!r}; choose one of {', '.join(FAMILIES)}")
    u = np.atleast_2d(np.asarray(u, dtype=np.float64))
    with np.errstate(invalid="ignore", divide="ignore"):
        return FAMILIES[family](u)


def population(family: str, n: int, seed: int = 0) -> Batch:
    """``n`` configurations of a family from a seeded generator: the same inputs every run."""
    rng = np.random.default_rng([seed, sorted(FAMILIES).index(family)])
    return build(family, rng.random((n, K)))


def _rows() -> st.SearchStrategy[np.ndarray]:
    unit = st.floats(0.0, 1.0, exclude_max=True, allow_nan=False)
    return st.lists(unit, min_size=K, max_size=K).map(lambda v: np.array([v]))


def shadow_cases(family: str) -> st.SearchStrategy[tuple]:
    """One configuration (P, L, C, r) of a family, drawn by Hypothesis."""
    if family not in FAMILIES:
        raise KeyError(f"unknown family {family!r}; choose one of {', '.join(FAMILIES)}")
    return _rows().map(lambda u: build(family, u).row(0))


camera_cases = shadow_cases
