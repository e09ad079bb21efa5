"""The report's "Live simulator" section: ``symrender serve`` started in this run, measured, and photographed.

The server answers slider steps (the blocker's b_x, 256^2) through its own
HTTP API, timed per request on the server and around the request; its
self-test runs; and Debian's Chromium, when installed, takes a screenshot of
the page headless.  Without Chromium the section says so and has no picture.
The browser's own slider-to-image time is measured by
``tests/unit/commands/test_serve.py`` (a real Chromium driven by playwright).
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

from renderers import Scene

from . import serve

#: the slider steps timed, and the resolution
STEPS, SIZE = 12, 256
#: the screenshot's window, and how long the headless page may take to load (virtual time)
WINDOW, LOAD_MS = (1500, 1250), 20000


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _get(url: str) -> tuple[dict, float]:
    t0 = time.perf_counter()
    with urllib.request.urlopen(url, timeout=120) as r:
        doc = json.loads(r.read())
    return doc, 1e3 * (time.perf_counter() - t0)


def screenshot(url: str, out: Path) -> str | None:
    """A headless Chromium's picture of the page at ``url`` into ``out``; None, or why not."""
    browser = chromium()
    if browser is None:
        return "Chromium is not installed (Debian: apt install chromium), so the report has no screenshot"
    with tempfile.TemporaryDirectory() as profile:
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
               f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--virtual-time-budget={LOAD_MS}",
               f"--user-data-dir={profile}", f"--screenshot={out}", url]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    if proc.returncode != 0 or not out.exists() or out.stat().st_size == 0:
        return f"Chromium could not take the screenshot (exit {proc.returncode}): {proc.stderr.strip()[-300:]}"
    return None


def section(fig_dir: Path, progress=lambda m: None) -> dict:
    progress("live simulator: serving, timing slider steps, screenshot")
    httpd = serve.server(Scene.default())
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        url = serve.url_of(httpd)
        base = Scene.default().spheres[1].center[0]
        server_ms, round_trip_ms = [], []
        for k in range(STEPS):
            doc, ms = _get(f"{url}api/render?size={SIZE}&x={base + 0.01 * (k + 1)}&seq={k}")
            server_ms.append(doc["times_ms"]["server"])
            round_trip_ms.append(ms)
        self_test, _ = _get(f"{url}api/selftest")
        figure = fig_dir / "simulator.png"
        why_not = screenshot(url, figure)
    finally:
        httpd.shutdown()
        httpd.server_close()
    return {"size": SIZE, "steps": STEPS,
            "server_ms": {"median": statistics.median(server_ms), "min": min(server_ms), "max": max(server_ms)},
            "round_trip_ms": {"median": statistics.median(round_trip_ms), "min": min(round_trip_ms),
                              "max": max(round_trip_ms)},
            "self_test": {k: self_test[k] for k in ("cases", "passed", "certified_agree", "naive_agree")},
            "figure": None if why_not else f"figures/{figure.name}", "note": why_not}
