"""The report's performance and scale sections: pytest-benchmark runs, read by measure name, as paired ratios.

The benchmarks live in ``tests/bench`` and time what they compare interleaved
(``tests/bench/_interleave.py``).  This module runs them in a subprocess
(serially: timing under xdist would measure the neighbours), reads each
measure's round times from pytest-benchmark's JSON by the name the benchmark
gave it, and turns them into paired ratios with bootstrap intervals
(:mod:`reports.timing`).  Every sentence it writes is only as strong as its
interval.  The machine's load average is recorded before and after.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import peers, timing

ROOT = Path(__file__).resolve().parents[1]
#: the benchmarks the quick report runs (selected by test name)
#: (Mitsuba 3 at K = 4 too: skipped in a moment where the peers extra is not installed)
QUICK = ("every_formulation or chapter_scene or (against_the_number_of_spheres and ring and 4 and fused) "
         "or a_new_process or (mitsuba_on_the_same_rings and 4)")


def load() -> dict:
    one, five, fifteen = os.getloadavg()
    return {"1min": round(one, 2), "5min": round(five, 2), "15min": round(fifteen, 2)}


def busy(before: dict, after: dict, cores: int) -> bool:
    """A run is flagged busy when the 1-minute load stayed above half the cores on either side of it."""
    return max(before["1min"], after["1min"]) > 0.5 * cores + 1.0


def run_benchmarks(quick: bool, progress) -> dict:
    """{measure: extra_info} from one pytest-benchmark run of tests/bench, or {"ran": False, "reason": ...}."""
    bench_dir = ROOT / "tests" / "bench"
    if not bench_dir.is_dir():
        return {"ran": False, "reason": f"{bench_dir} not found (the report runs from a source checkout)"}
    progress("performance: pytest-benchmark (serial, interleaved)")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.json"
        cmd = [sys.executable, "-m", "pytest", str(bench_dir), "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
               "--benchmark-enable", f"--benchmark-json={out}", "-o", "addopts=", "-W", "ignore"]
        # a child pytest of its own: not an xdist worker even when the report runs inside one
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST_XDIST_", "PYTEST_CURRENT_TEST"))}
        if quick:
            cmd += ["-k", QUICK]
            env["SYMRENDER_BENCH_QUICK"] = "1"
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False, env=env)
        if proc.returncode != 0 or not out.exists():
            said = (proc.stdout.strip() + "\n" + proc.stderr.strip()).strip()[-800:] or "it printed nothing"
            return {"ran": False, "reason": f"pytest-benchmark exited {proc.returncode}: {said}"}
        try:
            data = json.loads(out.read_text())
        except json.JSONDecodeError:
            return {"ran": False, "reason": f"pytest-benchmark wrote no results: {proc.stdout[-800:]}"}
    measures = {}
    for bm in data["benchmarks"]:
        info = bm.get("extra_info", {})
        if "measure" in info:
            measures[info["measure"]] = {**info, "rounds": bm["stats"]["rounds"]}
    return {"ran": True, "machine": data.get("machine_info", {}).get("cpu", {}).get("brand_raw", ""),
            "measures": measures}


def _ratio(m: dict | None, num: str, den: str) -> dict | None:
    if not m or "seconds" not in m or num not in m["seconds"] or den not in m["seconds"]:
        return None
    return timing.paired_ratio(m["seconds"][num], m["seconds"][den])


#: the targets: certified / naive on 10^6 generic cases, numeric / fused at N = 128
PREDICATE_TARGET, SCALE_TARGET = "<= 1.1", ">= 50"
#: one thread / every core on a lattice of 128 spheres and 4 lights at 1024^2 (tests/bench/test_bench_scale.py)
THREADS_TARGET = ">= 1.8"
#: Mitsuba 3 / the fused renderer at 1024^2, per scene of tests/bench/test_bench_scale.py's PEER_SCENES
PEER_TARGETS = {"chapter": ">= 4", "grid-512": ">= 8"}


def _target(q: dict | None, target: str) -> dict:
    return {"target": target, "verdict": timing.target_verdict(q, target)}


def claims(measures: dict) -> dict:
    """Every timing claim of the report: a paired ratio, its interval, and the sentence it supports."""
    out: dict = {}
    pred = measures.get("predicate")
    q = _ratio(pred, "certified", "naive")
    out["certified_over_naive"] = {**(q or {}), **_target(q, PREDICATE_TARGET), "sentence": timing.phrase(
        q, "certified is slower than naive by", "certified is faster than naive by")}
    for size in (256, 1024):
        r = measures.get(f"renders-{size}")
        q = _ratio(r, "numeric", "symbolic [fused]")
        out[f"fused_speedup_{size}"] = {**(q or {}), "sentence": timing.phrase(
            q, f"at {size}^2 the fused symbolic renderer is faster than numeric by",
            f"at {size}^2 the fused symbolic renderer is slower than numeric by")}
    for backend in ("fused", "numpy"):
        e = measures.get(f"effects-{backend}")
        cull = _ratio(e, "full", "culled")
        shadows = timing.share(e["seconds"]["shadows-off"], e["seconds"]["full"]) if e and "seconds" in e else None
        light = _ratio(e, "full", "one-light")
        out[f"culling_{backend}"] = {
            "culled_speedup": cull,
            "culling": timing.phrase(cull, f"{backend}: culling saves", f"{backend}: culling costs"),
            "shadow_share": shadows,
            "shadows": timing.share_phrase(shadows, f"{backend}: all shadow tests"),
            "one_light_speedup": light,
            "one_light": timing.phrase(light, f"{backend}: dropping light 2 saves", f"{backend}: dropping light 2 costs"),
        }
    for n in (128, 512):
        m = measures.get(f"threads-grid-{n}")
        cores = m.get("cores") if m else None
        q = _ratio(m, "threads 1", f"threads {cores}") if cores and cores > 1 else None
        out[f"threads_grid_{n}"] = {**(q or {}), "cores": cores, **(_target(q, THREADS_TARGET) if n == 128 else {}),
                                    "sentence": timing.phrase(
            q, f"on a lattice of {n}, K = 4, 1024^2, every core is faster than one thread by",
            f"on a lattice of {n}, K = 4, 1024^2, every core is slower than one thread by")}
    for name, target in PEER_TARGETS.items():
        q = _ratio(measures.get(f"peer-1024-{name}"), "mitsuba", "fused")
        out[f"peer_1024_{name}"] = {**(q or {}), **_target(q, target), "sentence": timing.phrase(
            q, f"{name} at 1024^2: the fused renderer is faster than Mitsuba 3 by",
            f"{name} at 1024^2: the fused renderer is slower than Mitsuba 3 by")}
    t = measures.get("scale-target")
    q = _ratio(t, "numeric", "fused")
    out["scale_target"] = {**(q or {}), **_target(q, SCALE_TARGET), "sentence": timing.phrase(
        q, "at N = 128, K = 4, 1024^2 the fused renderer is faster than numeric by",
        "at N = 128, K = 4, 1024^2 the fused renderer is slower than numeric by")}
    return out


def _median_ms(seconds: list[float]) -> float:
    return float(np.median(seconds) * 1e3)


def scale(measures: dict) -> dict:
    """Cost against N per layout and K: medians, quartiles, the fitted exponent in N (with its interval)."""
    series = []
    for name, m in sorted(measures.items()):
        if not name.startswith("scale-") or name == "scale-target" or "seconds" not in m:
            continue
        _, renderer, layout, k = name.split("-")
        groups: dict[str, dict[int, list[float]]] = {}
        for key, secs in m["seconds"].items():
            who, n = (key.split() + [None])[:2] if " " in key else (renderer, key)
            groups.setdefault(who, {})[int(n)] = secs
        if renderer == "peer":  # the fused rounds there pair with the peer's: the ratio, not another series
            ratios = {n: timing.paired_ratio(groups["mitsuba"][n], groups["fused"][n]) for n in groups["mitsuba"]}
            groups = {"mitsuba": groups["mitsuba"]}
        else:
            ratios = {}
        for who, by_n in groups.items():
            ns = sorted(by_n)
            xs = [n for n in ns for _ in by_n[n]]
            ys = [s for n in ns for s in by_n[n]]
            fit = timing.growth_exponent(xs, ys) if len(ns) > 1 else None
            top = [n for n in ns if n >= 32]  # the exponent where the size, not the overhead, sets the cost
            fit_top = timing.growth_exponent([n for n in top for _ in by_n[n]],
                                             [s for n in top for s in by_n[n]]) if len(top) > 1 else None
            first = m.get("first_seconds", {})
            series.append({"renderer": who, "layout": layout, "lights": int(k), "size": m.get("size"),
                           "n": ns, "median_ms": [_median_ms(by_n[n]) for n in ns],
                           "first_ms": [1e3 * first[str(n)] if str(n) in first else None for n in ns],
                           "q1_ms": [float(np.quantile(by_n[n], 0.25) * 1e3) for n in ns],
                           "q3_ms": [float(np.quantile(by_n[n], 0.75) * 1e3) for n in ns],
                           "exponent": fit, "exponent_n_ge_32": fit_top, "peer": m.get("peer"),
                           "peer_over_fused": [ratios.get(n) for n in ns] if ratios else None})
    peer_missing = "" if any(s["renderer"] == "mitsuba" for s in series) else peers.why_not()
    return {"series": series, "peer_missing": peer_missing}


def _processes(recs: list[dict]) -> dict:
    over = [r["process_to_first_frame_s"] - r["render_s"] for r in recs]
    return {"runs": len(recs), "median_compile_s": float(np.median([r["compile_s"] for r in recs])),
            "median_to_first_frame_s": float(np.median([r["process_to_first_frame_s"] for r in recs])),
            "median_overhead_s": float(np.median(over)), "max_overhead_s": float(np.max(over)),
            "median_render_s": float(np.median([r["render_s"] for r in recs]))}


def startup(measures: dict) -> list[dict]:
    """A row per scene: its warm processes, and for the scene the cold rounds drew, the cold ones (``cold`` is
    None for the others: their warm processes loaded the cache that scene's first cold process filled)."""
    m = measures.get("startup")
    if not m:
        return []
    return [{"scene": scene, "warm": _processes(warm),
             "cold": _processes(m["records"]["cold"]) if scene == m["cold_scene"] else None}
            for scene, warm in sorted(m["records"]["warm"].items(), key=lambda kv: kv[0] != m["cold_scene"])]


def section(quick: bool, progress, cores: int) -> dict:
    before = load()
    bench = run_benchmarks(quick, progress)
    after = load()
    doc: dict = {"benchmarks": bench, "load_before": before, "load_after": after,
                 "busy": busy(before, after, cores)}
    if bench.get("ran"):
        m = bench["measures"]
        doc["claims"] = claims(m)
        doc["scale"] = scale(m)
        doc["startup"] = startup(m)
        doc["help"] = [{"command": f"symrender {v['command']}", "runs": len(v["seconds"]),
                        "median_s": float(np.median(v["seconds"])), "max_s": float(np.max(v["seconds"]))}
                       for name, v in sorted(m.items()) if name.startswith("help-")]
        doc["memory"] = m.get("memory")
    return doc


def scale_figure(sc: dict) -> bytes:
    """Median milliseconds against N, log-log, one line per renderer, layout and K (quartile bands)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    styles = {"fused": "-", "numeric": "--", "mitsuba": ":"}
    for s in sc["series"]:
        label = f"{s['renderer']} {s['layout']} K={s['lights']}"
        ax.plot(s["n"], s["median_ms"], styles.get(s["renderer"], "-"), marker="o", ms=3, label=label)
        ax.fill_between(s["n"], s["q1_ms"], s["q3_ms"], alpha=0.15)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("spheres N")
    ax.set_ylabel(f"milliseconds per frame ({sc['series'][0]['size'] if sc['series'] else '?'}^2, median)")
    title = "Cost against scene size"
    if sc.get("peer_missing"):
        title += " (Mitsuba 3 not measured)"
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()
