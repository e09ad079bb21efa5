"""Every renderer at 256^2 and 1024^2 (groups "render-256", "render-1024").

The exact oracle is slow by nature (about a millisecond a pixel): it is timed
at 32^2 only.  The numeric-loop renderer runs one round at 1024^2.
"""

from __future__ import annotations

import pytest

from renderers import Scene, render

CASES = [
    ("numeric-loop", {}), ("numeric", {}), ("numeric", {"shadow": "certified"}),
    ("symbolic", {"shadow": "naive"}), ("symbolic", {}),
]


def _id(case):
    method, opts = case
    return method + "".join(f"-{v}" for v in opts.values())


@pytest.mark.parametrize("size", [256, 1024])
@pytest.mark.parametrize("case", CASES, ids=_id)
def test_render(benchmark, case, size):
    method, opts = case
    scene = Scene.default()
    render(scene, 8, method=method, **opts)  # compile outside the timing
    benchmark.group = f"render-{size}"
    if method == "numeric-loop":
        frame = benchmark.pedantic(render, args=(scene, size), kwargs={"method": method, **opts}, rounds=1,
                                   iterations=1)
    else:
        frame = benchmark(render, scene, size, method=method, **opts)
    assert frame.image.shape == (size, size, 3)


@pytest.mark.slow
def test_exact_oracle_at_32(benchmark):
    benchmark.group = "render-32"
    frame = benchmark.pedantic(render, args=(Scene.default(), 32), kwargs={"method": "exact"}, rounds=1,
                               iterations=1)
    assert frame.stats["tie_pixels"] == 0
