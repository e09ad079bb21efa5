"""The fused backend and the effects culling, timed in one run (groups "fused-1024", "cull-1024").

Ratios (fused / numeric, culled / full, shadows off / on, one light / two) are
computed from these timings by ``symrender report``; none is asserted.
Compilation happens before the timing: its cost is reported on its own.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from renderers import Effects, Scene, render

SCENES = {
    "chapter3": Scene.default(),
    "shadows-off": replace(Scene.default(), effects=Effects(shadows=False)),
    "one-light": replace(Scene.default(), lights=Scene.default().lights[:1]),
}


@pytest.mark.parametrize("method, opts", [("numeric", {}), ("symbolic", {"backend": "fused"})],
                         ids=["numeric", "symbolic-fused"])
def test_fused_against_numeric_at_1024(benchmark, method, opts):
    scene = Scene.default()
    render(scene, 8, method=method, **opts)
    benchmark.group = "fused-1024"
    frame = benchmark(render, scene, 1024, method=method, **opts)
    assert frame.chambers.shape == (1024, 1024)


@pytest.mark.parametrize("scene_name", sorted(SCENES))
@pytest.mark.parametrize("cull", [True, False], ids=["culled", "full"])
@pytest.mark.parametrize("backend", ["numpy", "fused"])
def test_culled_against_full(benchmark, scene_name, cull, backend):
    scene = SCENES[scene_name]
    render(scene, 8, method="symbolic", cull=cull, backend=backend)
    benchmark.group = f"cull-{backend}-1024"
    frame = benchmark(render, scene, 1024, method="symbolic", cull=cull, backend=backend)
    assert frame.chambers.shape == (1024, 1024)
