"""The fused renderer in parallel: the image, the chamber codes and the census are the same for any thread count."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from renderers import InvalidArgument, Scene, census, render
from renderers.scene import layouts
from tests._budget import examples
from theorems.inputs.scenes import scenes


def _same(a, b) -> None:
    assert a.image.tobytes() == b.image.tobytes()
    np.testing.assert_array_equal(a.chambers, b.chambers)
    keep = {k: v for k, v in a.stats.items() if k != "compile_seconds"}
    assert keep == {k: v for k, v in b.stats.items() if k != "compile_seconds"}


@settings(max_examples=examples(0.05), deadline=None)
@given(scenes(max_spheres=5, max_lights=3), st.sampled_from(["certified", "naive", "stable", "roots"]),
       st.integers(8, 40))
@example(Scene.default(), "certified", 37)
@example(layouts.grid(64, 4), "certified", 40).via("more tiles than chunks")
def test_one_two_and_three_threads_render_the_same_frame_bit_for_bit(scene, shadow, size):
    frames = [render(scene, size, method="symbolic", backend="fused", shadow=shadow, threads=t) for t in (1, 2, 3)]
    for other in frames[1:]:
        _same(frames[0], other)
    reference = render(scene, size, method="numeric", shadow=shadow)
    ledgers = [census(reference, f).as_dict() for f in frames]
    assert ledgers[1:] == ledgers[:1] * 2


def test_the_default_thread_count_renders_the_single_thread_frame():
    scene = layouts.ring(32, 4)
    _same(render(scene, 64, threads=1), render(scene, 64))


@pytest.mark.parametrize("threads", [0, -1, 1.5, True, "2", 1025])
def test_a_thread_count_that_is_not_a_whole_number_from_1_to_1024_is_refused(threads):
    with pytest.raises(InvalidArgument, match="threads must be a whole number from 1 to 1024"):
        render(Scene.default(), 8, threads=threads)
