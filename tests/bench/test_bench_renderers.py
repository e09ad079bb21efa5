"""Every renderer on the chapter scene, interleaved per size (measures "renders-256", "renders-1024").

The exact oracle is slow by nature (about a millisecond a pixel): it is timed at
32^2 only.  The per-pixel loop runs at 256^2 only.
"""

from __future__ import annotations

from functools import partial

import pytest

from renderers import Scene, render
from tests.bench._interleave import interleaved
from tests.bench.conftest import rounds

CASES = {
    "numeric": {"method": "numeric"},
    "numeric [certified]": {"method": "numeric", "shadow": "certified"},
    "symbolic [fused]": {"method": "symbolic"},
    "symbolic [numpy]": {"method": "symbolic", "backend": "numpy"},
    "symbolic [naive, numpy]": {"method": "symbolic", "shadow": "naive", "backend": "numpy"},
    "symbolic [naive, fused]": {"method": "symbolic", "shadow": "naive", "backend": "fused"},
}


@pytest.mark.parametrize("size", [256, 1024])
def test_every_renderer_on_the_chapter_scene(benchmark, size):
    scene = Scene.default()
    cases = dict(CASES)
    if size == 256:
        cases["numeric-loop"] = {"method": "numeric-loop"}
    variants = {name: partial(render, scene, size, **opts) for name, opts in cases.items()}
    interleaved(benchmark, variants, rounds=rounds(3 if size == 256 else 8), measure=f"renders-{size}",
                baseline="numeric", size=size)
    frame = variants["symbolic [fused]"]()
    assert frame.image.shape == (size, size, 3) and frame.backend == "fused"


@pytest.mark.slow
def test_the_exact_oracle_at_32(benchmark):
    frame = benchmark.pedantic(render, args=(Scene.default(), 32), kwargs={"method": "exact"}, rounds=1,
                               iterations=1)
    benchmark.extra_info["measure"] = "oracle-32"
    assert frame.stats["tie_pixels"] == 0
