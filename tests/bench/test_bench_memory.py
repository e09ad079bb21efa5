"""Peak memory of a large fused frame, in a process of its own (measure "memory").

The bound: the frame itself (24 bytes a pixel of image, 8 of chamber code, 1 of
flag) plus working memory, well under what the memory check reserves
(renderers.machine.memory.FRAME_BYTES_PER_PIXEL, WORKING_BYTES).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
import json, resource, time
from renderers import Scene, render
render(Scene.default(), 8, method="symbolic")
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter(); f = render(Scene.default(), {size}, method="symbolic"); seconds = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"size": {size}, "seconds": seconds, "peak_rss_mib": peak / 1024, "before_mib": before / 1024,
                  "frame_mib": f.image.nbytes / 2**20 + f.chambers.nbytes / 2**20}}))
"""


@pytest.mark.slow
def test_peak_memory_of_a_large_fused_frame(benchmark):
    size = 4096 if os.environ.get("SYMRENDER_BENCH_QUICK") else 8192

    def run():
        proc = subprocess.run([sys.executable, "-c", SCRIPT.format(size=size if not benchmark.disabled else 512)],
                              cwd=ROOT, capture_output=True, text=True, check=True)
        return json.loads(proc.stdout.strip().splitlines()[-1])

    record = benchmark.pedantic(run, rounds=1, iterations=1)
    benchmark.extra_info.update(measure="memory", **record)
    from renderers.machine.memory import FRAME_BYTES_PER_PIXEL, WORKING_BYTES

    budget = (record["size"] ** 2 * FRAME_BYTES_PER_PIXEL + WORKING_BYTES) / 2**20
    assert record["peak_rss_mib"] < budget + record["before_mib"]
