"""A new process's first frame: a cold kernel cache (compiles) and a warm one (loads), whole processes (measure "startup").

Each round is a fresh ``python`` process that imports the package and draws
one frame of a scene; the process reports its own import, first-frame and
render seconds (``extra_info``).  The cold rounds give each process an empty
``SYMRENDER_CACHE`` and draw the chapter scene; the warm ones, one per scene,
share the cache the first cold round filled.  The kernel is data-driven (its
argument types are the same for every scene), so a cold process compiles the
same machine code whichever scene it draws: the cold rounds time it once, and
the other scenes' warm processes show that a cache filled by one scene serves
them all, adding nothing to it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from tests.bench.conftest import rounds

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
import json, time
t0 = time.perf_counter()
from renderers import Scene, render
from renderers.scene import layouts
t1 = time.perf_counter()
scene = {scene}
t2 = time.perf_counter()
frame = render(scene, {size}, method="symbolic")
t3 = time.perf_counter()
again = time.perf_counter(); render(scene, {size}, method="symbolic"); render_s = time.perf_counter() - again
print(json.dumps({{"import_s": t1 - t0, "first_frame_s": t3 - t2, "compile_s": frame.stats["compile_seconds"],
                  "render_s": render_s, "process_to_first_frame_s": t3 - t0}}))
"""
SCENES = {"chapter": "Scene.default()", "field-512-16": "layouts.field(512, 16)"}


def _run(scene: str, cache: str, size: int = 256) -> dict:
    env = {**os.environ, "SYMRENDER_CACHE": cache}
    proc = subprocess.run([sys.executable, "-c", SCRIPT.format(scene=SCENES[scene], size=size)], cwd=ROOT, env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _entries(cache: Path) -> set[tuple[str, int, int]]:
    """Every file of a kernel cache, with its size and modification time."""
    return {(str(p.relative_to(cache)), p.stat().st_size, p.stat().st_mtime_ns)
            for p in cache.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_a_new_process_compiles_the_kernel_once_and_every_scene_loads_it(benchmark, tmp_path):
    cold_scene, others = "chapter", sorted(set(SCENES) - {"chapter"})
    records: dict = {"cold": [], "warm": {scene: [] for scene in SCENES}}
    warm = tmp_path / "warm"  # the cache the first cold process fills, and every warm one loads
    filled: set[tuple[str, int, int]] = set()

    def cold():
        if not warm.exists():
            records["cold"].append(_run(cold_scene, str(warm)))
            filled.update(_entries(warm))
            return
        with tempfile.TemporaryDirectory(dir=tmp_path) as fresh:
            records["cold"].append(_run(cold_scene, fresh))

    def warm_run(scene):
        return lambda: records["warm"][scene].append(_run(scene, str(warm)))

    steps = [cold, warm_run(cold_scene), *(warm_run(scene) for scene in others)]
    if benchmark.disabled:  # one round, through the fixture, as a smoke test
        benchmark.pedantic(lambda: [step() for step in steps])
    else:
        plan = iter(steps * rounds(4))
        benchmark.pedantic(lambda: next(plan)(), rounds=len(steps) * rounds(4), iterations=1)
        benchmark.extra_info.update(measure="startup", cold_scene=cold_scene, records=records)
    assert filled and _entries(warm) == filled, "a warm process compiled what the cold one had not"
    first_compile = records["cold"][0]["compile_s"]
    assert all(r["compile_s"] < first_compile for runs in records["warm"].values() for r in runs)


@pytest.mark.parametrize("argv", [["--help"], ["render", "--help"]])
def test_a_new_process_answers_help(benchmark, argv):
    """Whole processes of ``python -m reports ...``: what a user waits for before the first line of help."""
    cmd = [sys.executable, "-m", "reports", *argv]

    def answer():
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
        assert "usage: symrender" in proc.stdout

    if benchmark.disabled:
        benchmark.pedantic(answer)
        return
    benchmark.pedantic(answer, rounds=rounds(12), iterations=1, warmup_rounds=1)
    benchmark.extra_info.update(measure=f"help-{'-'.join(a.strip('-') for a in argv)}", command=" ".join(argv),
                                seconds=list(benchmark.stats.stats.data))
