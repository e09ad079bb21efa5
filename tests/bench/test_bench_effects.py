"""What the effects cost and what culling saves on the chapter scene, interleaved (measure "effects-<backend>")."""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import pytest

from renderers import Scene, render
from renderers.scene.model import Effects
from tests.bench._interleave import interleaved
from tests.bench.conftest import rounds

SCENES = {
    "chapter3": Scene.default(),
    "shadows-off": replace(Scene.default(), effects=Effects(shadows=False)),
    "one-light": replace(Scene.default(), lights=Scene.default().lights[:1]),
}


@pytest.mark.parametrize("backend", ["fused", "numpy"])
def test_culling_and_declared_effects_on_the_chapter_scene(benchmark, backend):
    size = 1024 if backend == "fused" else 512
    variants = {"culled": partial(render, SCENES["chapter3"], size, method="symbolic", backend=backend),
                "full": partial(render, SCENES["chapter3"], size, method="symbolic", backend=backend, cull=False),
                "shadows-off": partial(render, SCENES["shadows-off"], size, method="symbolic", backend=backend),
                "one-light": partial(render, SCENES["one-light"], size, method="symbolic", backend=backend)}
    interleaved(benchmark, variants, rounds=rounds(24 if backend == "fused" else 6), measure=f"effects-{backend}",
                baseline="full", size=size)
    assert variants["culled"]().chambers.shape == (size, size)
