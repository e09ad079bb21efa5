"""The integrator's breakpoint search on the chapter scene, interleaved (measure "quadrature-descent").

What :data:`renderers.derivatives.quadrature.DESCENT_POINTS` rests on: one call of the reference backend's chamber function on
8 points against one on DESCENT_POINTS points (its fixed cost against its cost per point), and 20 halvings
(``RECENTRE_BISECTIONS``, a tangency's) on 8 lines, one call per halving against the many-level descent that
gives the same brackets bit for bit.  Timings are never asserted.
"""

from __future__ import annotations

import numpy as np

from renderers import Scene
from renderers.derivatives import quadrature
from renderers.symbolic.renderer import shade_points
from tests._bisection import halving_one_per_call
from tests.bench._interleave import interleaved
from tests.bench.conftest import rounds


def test_the_breakpoint_search_one_halving_per_call_against_the_many_level_descent(benchmark):
    scene = Scene.default().normalized()

    def chambers(x, y):
        return shade_points(scene, x, y)[1]

    # brackets across sphere A's silhouette on 8 lines through it: x from its centre's column to past its edge
    ys = np.linspace(-0.05, 0.05, 8)
    inside, outside = np.full(8, 0.0), np.full(8, 0.9)
    code = chambers(inside, ys)
    rng = np.random.default_rng(0)
    few, many = rng.uniform(-0.6, 0.6, (2, 8)), rng.uniform(-0.6, 0.6, (2, quadrature.DESCENT_POINTS))
    levels = quadrature.RECENTRE_BISECTIONS
    variants = {
        "8 points": lambda: chambers(*few),
        f"{quadrature.DESCENT_POINTS} points": lambda: chambers(*many),
        "halving per call": lambda: halving_one_per_call(chambers, inside, outside, ys, code, levels),
        "descent": lambda: quadrature._descend(chambers, inside, outside, ys, code, levels),
    }
    interleaved(benchmark, variants, rounds=rounds(20), measure="quadrature-descent", baseline="halving per call")
    got, want = variants["descent"](), variants["halving per call"]()
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
