"""A traced curve cut at pixel edges (renderers.derivatives.image._split_at_pixel_edges), against exact rationals."""

from __future__ import annotations

import math
from fractions import Fraction
from itertools import pairwise

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from renderers.derivatives.image import _split_at_pixel_edges
from tests._budget import examples

coordinate = st.one_of(st.floats(-4.0, 12.0), st.integers(-8, 24).map(lambda k: k / 2))  # on edges and centres too
polylines = st.lists(st.tuples(coordinate, coordinate), min_size=1, max_size=8).map(np.array)


def crossings(a: np.ndarray, b: np.ndarray) -> list[tuple[int, float]]:
    """Every pixel edge the segment a -> b crosses strictly inside, as (axis, edge)."""
    return sorted((axis, k + 0.5) for axis in (0, 1) for k in range(math.ceil(min(a[axis], b[axis]) - 0.5),
                                                                     math.floor(max(a[axis], b[axis]) - 0.5) + 1)
                  if min(a[axis], b[axis]) < k + 0.5 < max(a[axis], b[axis]))


#: the free coordinate a + t (b - a), t = (edge - a) / (b - a), takes six roundings of at most u each, relative to
#: |a| + |b| at most (0 < t < 1): within 7u (|a| + |b|); 4 eps = 8u, and 1 for coordinates near 0
def slack(a: float, b: float) -> float:
    return 4 * float(np.finfo(float).eps) * (abs(a) + abs(b) + 1)


@settings(max_examples=examples(0.5))
@given(polylines)
def test_a_polyline_gains_a_vertex_exactly_on_every_pixel_edge_it_crosses_in_order_along_each_segment(pts):
    out, fixed = _split_at_pixel_edges(pts)
    assert out.shape == (len(fixed), 2) and fixed.dtype == np.int64
    assert np.array_equal(out[fixed == -1], pts), "the polyline's own vertices, in order, are all kept"
    ends = np.flatnonzero(fixed == -1)
    for s, (a, b) in enumerate(pairwise(pts)):
        added = [(int(fixed[v]), float(out[v, fixed[v]]), out[v]) for v in range(ends[s] + 1, ends[s + 1])]
        assert sorted((axis, edge) for axis, edge, _ in added) == crossings(a, b), "each edge crossed, once"
        t = [(Fraction(edge) - Fraction(a[axis])) / (Fraction(b[axis]) - Fraction(a[axis])) for axis, edge, _ in added]
        assert all(later >= earlier - Fraction(slack(0.0, 0.0)) for earlier, later in pairwise(t)), "in order"
        for (axis, _, v), tv in zip(added, t, strict=True):
            other = 1 - axis
            exact = Fraction(a[other]) + tv * (Fraction(b[other]) - Fraction(a[other]))
            assert abs(Fraction(v[other]) - exact) <= slack(a[other], b[other])
