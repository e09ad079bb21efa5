"""Cost against scene size: N spheres and K lights, the fused renderer, numpy numeric and Mitsuba 3 (measure "scale").

* the fused renderer on the ring and the field layouts (renderers.scene.layouts) for
  N in 2, 8, 32, 128, 512 and K in 1, 4, 16 at 256^2, interleaved across N so the
  fitted growth exponent in N is not a drift of the machine;
* numpy numeric on the ring where it finishes in reasonable time (N <= 128, K <= 4);
* the scale target, fused against numeric at N = 128, K = 4 and 1024^2 (measure "scale-target");
* Mitsuba 3 on the same rings when it is installed (the extra ``peers``), and against the fused renderer at
  1024^2 on the chapter scene and a lattice of 512 spheres (measure "peer-1024-<scene>");
* one thread against every core on lattices of 128 and 512 spheres at 1024^2 (measure "threads-grid-<n>").
"""

from __future__ import annotations

from functools import partial

import pytest

from renderers import Scene, render
from renderers.scene import layouts
from reports import peers
from tests.bench._interleave import interleaved
from tests.bench.conftest import rounds

NS = (2, 8, 32, 128, 512)
KS = (1, 4, 16)
SIZE = 256


@pytest.mark.parametrize("k", KS)
@pytest.mark.parametrize("layout", ["ring", "field"])
def test_the_fused_renderer_against_the_number_of_spheres(benchmark, layout, k):
    make = getattr(layouts, layout)
    variants = {str(n): partial(render, make(n, k), SIZE, method="symbolic") for n in NS}
    interleaved(benchmark, variants, rounds=rounds(8), measure=f"scale-fused-{layout}-{k}", layout=layout,
                lights=k, spheres=list(NS), size=SIZE)
    frame = variants[str(NS[-1])]()
    assert frame.backend == "fused" and frame.stats["surface_tests"] < SIZE * SIZE * 16


@pytest.mark.parametrize("k", [1, 4])
def test_numpy_numeric_against_the_number_of_spheres(benchmark, k):
    ns = [n for n in NS if n <= 128]
    variants = {str(n): partial(render, layouts.ring(n, k), SIZE, method="numeric") for n in ns}
    interleaved(benchmark, variants, rounds=rounds(3), measure=f"scale-numeric-ring-{k}", layout="ring", lights=k,
                spheres=ns, size=SIZE)


def test_fused_against_numeric_at_128_spheres_4_lights_1024(benchmark):
    scene = layouts.ring(128, 4)
    variants = {"fused": partial(render, scene, 1024, method="symbolic"),
                "numeric": partial(render, scene, 1024, method="numeric")}
    interleaved(benchmark, variants, rounds=rounds(4), measure="scale-target", spheres=128, lights=4, size=1024)


@pytest.mark.parametrize("k", [1, 4, 16])
def test_mitsuba_on_the_same_rings(benchmark, k):
    if peers.mitsuba() is None:
        pytest.skip(peers.why_not())
    variants = {}
    for n in NS:
        variants[f"fused {n}"] = partial(render, layouts.ring(n, k), SIZE, method="symbolic")
        variants[f"mitsuba {n}"] = peers.renderer(layouts.ring(n, k), SIZE)
    interleaved(benchmark, variants, rounds=rounds(8), measure=f"scale-peer-ring-{k}", layout="ring", lights=k,
                spheres=list(NS), size=SIZE, peer=f"Mitsuba 3 ({peers.VARIANT})")


#: the scenes the fused renderer is timed against Mitsuba 3 on at 1024^2 (measure "peer-1024-<name>")
PEER_SCENES = {"chapter": Scene.default, "grid-512": partial(layouts.grid, 512, 4)}


@pytest.mark.parametrize("name", PEER_SCENES)
def test_mitsuba_against_the_fused_renderer_at_1024(benchmark, name):
    if peers.mitsuba() is None:
        pytest.skip(peers.why_not())
    scene = PEER_SCENES[name]()
    variants = {"mitsuba": peers.renderer(scene, 1024),
                "fused": partial(render, scene, 1024, method="symbolic")}
    interleaved(benchmark, variants, rounds=rounds(7), measure=f"peer-1024-{name}", size=1024,
                peer=f"Mitsuba 3 ({peers.VARIANT})")
    # like for like: both drew the whole 1024^2 frame of the scene
    assert tuple(variants["mitsuba"]().shape)[:2] == (1024, 1024)
    assert variants["fused"]().image.shape == (1024, 1024, 3)


@pytest.mark.parametrize("layout, n", [("grid", 128), ("grid", 512)])
def test_one_thread_against_every_core_on_a_lattice_at_1024(benchmark, layout, n):
    from renderers.machine.cores import usable_cores

    scene = getattr(layouts, layout)(n, 4)
    cores = usable_cores()
    variants = {"threads 1": partial(render, scene, 1024, method="symbolic", threads=1),
                f"threads {cores}": partial(render, scene, 1024, method="symbolic")}
    interleaved(benchmark, variants, rounds=rounds(5), measure=f"threads-{layout}-{n}", spheres=n, lights=4,
                size=1024, cores=cores)
