"""A new process's first frame: a cold kernel cache (compiles) and a warm one (loads), whole processes (measure "startup").

Each round is a fresh ``python`` process that imports the package and draws
one frame of a scene; the process reports its own import, first-frame and
render seconds (``extra_info``).  The cold rounds give each process an empty
``SYMRENDER_CACHE``; the warm ones share the one the first cold round filled.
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


@pytest.mark.slow
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_a_new_process_draws_its_first_frame(benchmark, scene, tmp_path):
    records: dict[str, list[dict]] = {"cold": [], "warm": []}
    warm = tmp_path / "warm"  # the cache the first cold process fills, and every warm one loads

    def cold():
        if not warm.exists():
            records["cold"].append(_run(scene, str(warm)))
            return
        with tempfile.TemporaryDirectory(dir=tmp_path) as fresh:
            records["cold"].append(_run(scene, fresh))

    def warm_run():
        records["warm"].append(_run(scene, str(warm)))

    if benchmark.disabled:  # one of each, through the fixture, as a smoke test
        benchmark.pedantic(lambda: (cold(), warm_run()))
    else:
        plan = iter(["cold", "warm"] * rounds(4))
        benchmark.pedantic(lambda: (cold if next(plan) == "cold" else warm_run)(), rounds=2 * rounds(4),
                           iterations=1)
        benchmark.extra_info.update(measure=f"startup-{scene}", records=records)
    assert records["cold"][0]["compile_s"] > 0 and records["warm"][-1]["compile_s"] < records["cold"][0]["compile_s"]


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
