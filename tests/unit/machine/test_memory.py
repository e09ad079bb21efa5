"""Memory is counted before any work: a job that cannot fit is refused with the size that would, never killed.

The pairwise analyses run in blocks, so their peak stays within the bound the
estimate counts (measured here with tracemalloc, which sees numpy's buffers);
the frame's bytes per pixel are measured in tests/bench/test_bench_memory.py.
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import renderers.machine.memory as memory
from renderers import InvalidArgument, Scene, render
from renderers.effects import analysis as effects
from renderers.scene import assumptions, layouts
from tests._budget import examples
from theorems.inputs.scenes import scenes

ROOT = Path(__file__).resolve().parents[3]


def _peak(fn) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("n", [1025, 4001], ids=["a thousand spheres", "four thousand spheres"])
def test_the_pairwise_analyses_stay_within_the_block_bound_the_estimate_counts(n):
    scene = layouts.grid(n, 1)
    bound = memory.PAIRS_PER_BLOCK * memory.BYTES_PER_PAIR
    everyone = np.arange(len(scene.spheres))
    cull = _peak(lambda: effects.shadow_triples(scene, (0,), everyone))
    check = _peak(lambda: assumptions.disjoint(scene))
    assert cull <= bound and check <= bound, f"peaks {cull >> 20} and {check >> 20} MiB, bound {bound >> 20} MiB"
    assert memory.job_bytes(n, 1, 0, 0)["pairwise blocks"] == min(n * n, memory.PAIRS_PER_BLOCK) * \
        memory.BYTES_PER_PAIR


@settings(max_examples=examples(0.05), deadline=None)
@given(scenes(min_spheres=2, max_spheres=6, min_lights=1, max_lights=3), st.integers(1, 6))
def test_the_shadow_cull_gives_the_same_triples_whatever_its_block(scene, block):
    lights = tuple(range(len(scene.lights)))
    everyone = np.arange(len(scene.spheres))
    whole = effects.shadow_triples(scene, lights, everyone, block=len(scene.spheres))
    blocked = effects.shadow_triples(scene, lights, everyone, block=block)
    np.testing.assert_array_equal(whole[0], blocked[0])
    np.testing.assert_array_equal(whole[1], blocked[1])
    assert whole[2:] == blocked[2:]


def test_a_render_that_cannot_fit_is_refused_before_any_work_with_the_square_that_fits(monkeypatch):
    monkeypatch.setattr(memory, "available_memory", lambda: 2 << 30)
    with pytest.raises(InvalidArgument) as caught:
        render(Scene.default(), 12000)
    text = str(caught.value)
    side = int(re.search(r"largest square frame that fits is ([\d,]+) x", text).group(1).replace(",", ""))
    assert "frame" in text and "available to this process" in text
    assert sum(memory.job_bytes(2, 2, side, side).values()) <= 2 << 30 < \
        sum(memory.job_bytes(2, 2, side + 1, side + 1).values())
    render(Scene.default(), min(side, 64))  # what it names does fit


def test_culling_off_counts_every_shadow_triple_before_any_work(monkeypatch):
    monkeypatch.setattr(memory, "available_memory", lambda: 1 << 30)
    scene = layouts.grid(2000, 4)
    with pytest.raises(InvalidArgument, match="leave culling on"):
        render(scene, 8, method="symbolic", cull=False)


def test_a_shadow_cull_whose_triples_outgrow_the_memory_stops_cleanly(monkeypatch):
    scene = Scene.default()
    kept = len(effects.shadow_triples(scene, (0, 1), np.arange(2))[0])
    assert kept, "the chapter scene has triples to keep"
    monkeypatch.setattr(memory, "available_memory", lambda: memory.BYTES_PER_TRIPLE * kept - 1)
    with pytest.raises(InvalidArgument, match="shadow cull of 2 spheres"):
        effects.shadow_triples(scene, (0, 1), np.arange(2))


def test_rlimit_as_counts_as_a_limit():
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    left = memory.address_space_left()
    assert (left is None) == (soft == resource.RLIM_INFINITY)


def _capped(limit: int):
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return cap


def test_under_an_address_space_limit_the_command_refuses_with_exit_2_and_writes_nothing(tmp_path):
    out = tmp_path / "big.png"
    proc = subprocess.run([sys.executable, "-m", "reports", "render", "--size", "9000", "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, preexec_fn=_capped(3 << 30), timeout=120,
                          env={**os.environ, "NUMBA_NUM_THREADS": "1"})
    assert proc.returncode == 2, proc.stderr[-800:]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert "largest square frame that fits is" in proc.stderr and "available to this process" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and list(tmp_path.iterdir()) == []


@settings(max_examples=examples(0.2), deadline=None)
@given(st.integers(1, 1 << 36), st.integers(1, 1 << 17), st.integers(1, 1 << 17), st.integers(1, 20_000),
       st.integers(0, 60), st.booleans())
def test_the_memory_check_refuses_exactly_what_exceeds_and_names_a_square_that_fits(have, width, height, spheres,
                                                                                     lights, cull):
    from types import SimpleNamespace

    from renderers.machine.memory import check_memory, job_bytes

    scene = SimpleNamespace(spheres=[None] * spheres, lights=[None] * lights)
    need = sum(job_bytes(spheres, lights, width, height, cull=cull).values())
    real = memory.available_memory
    try:
        memory.available_memory = lambda: have
        try:
            check_memory(scene, width, height, cull=cull)
            text = None
        except InvalidArgument as exc:
            text = str(exc)
    finally:
        memory.available_memory = real
    assert (text is None) == (need <= have), (need, have, text)
    if text is not None:
        found = re.search(r"largest square frame that fits is ([\d,]+) x", text)
        if found:
            side = int(found.group(1).replace(",", ""))
            assert sum(job_bytes(spheres, lights, side, side, cull=cull).values()) <= have
            assert sum(job_bytes(spheres, lights, side + 1, side + 1, cull=cull).values()) > have
        elif "leave culling on" in text:
            assert not cull and need - job_bytes(spheres, lights, width, height, cull=False)["every shadow triple"] <= have
        else:
            assert "no frame of this scene fits" in text
            assert sum(job_bytes(spheres, lights, 1, 1, cull=cull).values()) > have


def test_the_cores_a_render_uses_honour_a_cgroup_v2_cpu_quota(tmp_path, monkeypatch):
    import renderers.machine.cores as cores

    (tmp_path / "cgroup").write_text("0::/job\n")
    job = tmp_path / "fs" / "job"
    job.mkdir(parents=True)
    (job / "cpu.max").write_text("150000 100000\n")
    assert cores.cpu_quota(tmp_path / "cgroup", tmp_path / "fs") == 1.5
    (job / "cpu.max").write_text("max 100000\n")
    assert cores.cpu_quota(tmp_path / "cgroup", tmp_path / "fs") is None
    monkeypatch.setattr(cores, "cpu_quota", lambda: 1.5)  # one and a half CPUs' time: two threads
    assert cores.usable_cores() == min(2, len(os.sched_getaffinity(0)))


def test_the_cores_a_render_uses_honour_a_cgroup_v1_cpu_quota(tmp_path):
    import renderers.machine.cores as cores

    (tmp_path / "cgroup").write_text("5:cpu,cpuacct:/job\n")
    job = tmp_path / "fs" / "cpu,cpuacct" / "job"
    job.mkdir(parents=True)
    (job / "cpu.cfs_quota_us").write_text("50000\n")
    (job / "cpu.cfs_period_us").write_text("100000\n")
    assert cores.cpu_quota(tmp_path / "cgroup", tmp_path / "fs") == 0.5
    (job / "cpu.cfs_quota_us").write_text("-1\n")
    assert cores.cpu_quota(tmp_path / "cgroup", tmp_path / "fs") is None
