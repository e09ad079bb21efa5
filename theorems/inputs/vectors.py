"""Magnitudes and directions for strategies: drawn log-uniformly, shrinking towards the simple case."""

from __future__ import annotations

import math

from hypothesis import strategies as st

from renderers.formulas import algebra


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats spread evenly in log10 between ``lo`` and ``hi`` (both > 0).

    Shrinks towards the geometric middle of the range.
    """
    if not 0 < lo <= hi:
        raise ValueError(f"log_uniform needs 0 < lo <= hi, got {lo}, {hi}")
    a, b = math.log10(lo), math.log10(hi)
    mid = 0.5 * (a + b)
    # one draw in [-1, 1] that shrinks to 0, mapped onto [a, b] around the middle
    return st.floats(-1.0, 1.0, allow_nan=False).map(lambda u: 10.0 ** (mid + u * 0.5 * (b - a)))


def unit(v) -> tuple[float, float, float]:
    """``v`` scaled to length 1, as a tuple of floats."""
    n = math.sqrt(sum(float(c) * float(c) for c in v))
    return (float(v[0]) / n, float(v[1]) / n, float(v[2]) / n)


def orthonormal(d) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Two unit vectors u, v with (d/|d|, u, v) an orthonormal basis."""
    dn = unit(d)
    helper = (1.0, 0.0, 0.0) if abs(dn[0]) < 0.9 else (0.0, 1.0, 0.0)
    u = unit(algebra.cross(dn, helper))
    return u, algebra.cross(dn, u)


def around(d, angle: float, length: float = 1.0) -> tuple[float, float, float]:
    """A vector of the given length perpendicular to d, at ``angle`` about it."""
    u, v = orthonormal(d)
    return tuple(length * (math.cos(angle) * u[k] + math.sin(angle) * v[k]) for k in range(3))  # type: ignore[return-value]


_COMPONENT = st.floats(-1.0, 1.0, allow_nan=False)
_DIRECTIONS = st.tuples(_COMPONENT, _COMPONENT, _COMPONENT.map(lambda z: 1.0 - 2.0 * abs(z) + 1e-3)).map(unit)


def unit_vectors() -> st.SearchStrategy[tuple[float, float, float]]:
    """Unit vectors over the whole sphere of directions; shrink towards +z."""
    return _DIRECTIONS
