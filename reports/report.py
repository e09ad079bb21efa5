"""``symrender report``: the chapter's evidence as JSON, Markdown and an HTML page with figures.

Every number is computed in the run that writes it, from the scenes given and
the fixed seeds of the suite.  The report is built in a temporary folder next
to the output and swapped in only when complete, so an interrupted or failed
run leaves the previous report whole.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from renderers import Scene, census, render

from . import figures
from .verify import verify_failed, verify_theorems

SCHEMA_VERSION = 1
ROOT = Path(__file__).resolve().parents[1]

#: what the seed claims, quoted so the report can set the measurements beside them
SEED_CLAIMS = {
    "interior_max": "~1e-15 (§1, §6, Cells 3 and 7)",
    "flips": "a few dozen flip pixels on the chapter scene (Cell 7)",
    "raw_nan": "reported after nan_to_num, i.e. hidden (Cell 7)",
    "cell2_skipped": "Cell 2 skips degenerate/marginal cases (about 1.7% of 200,000)",
}


@dataclass(frozen=True)
class Settings:
    quick: bool
    sizes: tuple[int, ...]
    figure_size: int
    profile: str

    @classmethod
    def make(cls, quick: bool) -> Settings:
        if quick:
            return cls(True, (64, 128), 128, "ci")
        return cls(False, (128, 256, 512, 1024), 512, "ci")


# ---------------------------------------------------------------------------------------
# Sections
# ---------------------------------------------------------------------------------------


def theorems_section(plan: Settings, progress) -> dict:
    progress("theorems: proofs, property checks, necessity")
    doc = verify_theorems(None, plan.profile, progress=False)
    doc["failures"] = verify_failed(doc)
    return doc


def scene_section(label: str, scene: Scene, plan: Settings, fig_dir: Path, progress) -> dict:
    rows = []
    for n in plan.sizes:
        progress(f"{label}: census at {n}^2")
        a = render(scene, n, method="numeric")
        b = render(scene, n, method="symbolic")
        row = census(a, b, arbiter="exact").as_dict()
        raw = render(scene, n, method="symbolic", assembly="raw")
        row["raw_assembly"] = dict(raw.stats)
        rows.append(row)
    progress(f"{label}: figures at {plan.figure_size}^2")
    n = plan.figure_size
    a = render(scene, n, method="numeric")
    b = render(scene, n, method="symbolic")
    raw = render(scene, n, method="symbolic", assembly="raw")
    pictures = {
        "numeric": figures.image(a, "numeric (explicit roots)"),
        "symbolic": figures.image(b, "symbolic (chambers, certified signs)"),
        "difference": figures.difference(a, b),
        "chambers": figures.chambers(b),
        "flips": figures.flips(a, b),
        "penumbra": figures.penumbra(b),
        "silhouettes": figures.silhouettes(b),
        "raw_nan": figures.nan_support(raw),
    }
    names = {}
    for key, data in pictures.items():
        name = f"{label}_{key}.png"
        (fig_dir / name).write_bytes(data)
        names[key] = f"figures/{name}"
    present = sorted({int(c) for c in np.unique(b.chambers)})
    return {"scene": label, "spheres": len(scene.spheres), "lights": len(scene.lights), "census": rows,
            "figures": names, "chambers_present": present}


def effects_section(scenes: list[tuple[str, Scene]]) -> list[dict]:
    from renderers.effects import analyse

    out = []
    for label, scene in scenes:
        eff = analyse(scene)
        out.append({"scene": label, "simulated": [r.as_dict() for r in eff.simulated],
                    "culled": [r.as_dict() for r in eff.culled]})
    return out


def accuracy_section(plan: Settings, fig_dir: Path, scenes, progress) -> dict:
    from . import accuracy

    cfg = accuracy.Config.quick() if plan.quick else accuracy.Config()
    doc = accuracy.measure(scenes if not plan.quick else scenes[:2], cfg, lambda m: progress(f"accuracy: {m}"))
    (fig_dir / "accuracy.png").write_bytes(accuracy.plot(doc))
    doc["figure"] = "figures/accuracy.png"
    doc["summary"] = accuracy.summary(doc)
    return doc


def _bench(plan: Settings, progress) -> dict:
    bench_dir = ROOT / "tests" / "bench"
    if not bench_dir.is_dir():
        return {"ran": False, "reason": f"{bench_dir} not found (the report runs from a source checkout)"}
    progress("performance: pytest-benchmark")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.json"
        cmd = [sys.executable, "-m", "pytest", str(bench_dir), "-q", "-p", "no:cacheprovider", "--benchmark-enable",
               f"--benchmark-json={out}", "-o", "addopts=", "-W", "ignore"]
        if plan.quick:
            cmd += ["-k", "predicate or (render and 256) or fused or (cull and fused)", "--benchmark-max-time=0.2",
                    "--benchmark-min-rounds=3"]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            return {"ran": False, "reason": f"pytest-benchmark exited {proc.returncode}: {proc.stdout[-800:]}"}
        data = json.loads(out.read_text())
    rows = []
    for bm in data["benchmarks"]:
        rows.append({"name": bm["name"], "group": bm["group"], "min_s": bm["stats"]["min"],
                     "median_s": bm["stats"]["median"], "rounds": bm["stats"]["rounds"]})
    # ratios within one run (pytest-benchmark has no baseline ratio: computed here)
    by_name = {r["name"]: r for r in rows}
    for r in rows:
        if r["group"] == "predicate":
            base = by_name.get("test_predicate_on_a_million_generic_cases[naive]")
            r["baseline"] = "naive"
        elif r["group"].startswith("cull-"):
            base = by_name.get(r["name"].replace("-culled-", "-full-"))
            r["baseline"] = "the same render without culling"
        elif r["group"] == "fused-1024":
            base = by_name.get("test_fused_against_numeric_at_1024[numeric]")
            r["baseline"] = "numeric (vectorized, explicit roots)"
        else:
            size = r["group"].split("-")[-1]
            base = by_name.get(f"test_render[numeric-{size}]")
            r["baseline"] = "numeric (vectorized, explicit roots)"
        r["ratio_to_baseline"] = r["min_s"] / base["min_s"] if base else None
    cert = by_name.get("test_predicate_on_a_million_generic_cases[certified]")
    naive = by_name.get("test_predicate_on_a_million_generic_cases[naive]")
    fused = by_name.get("test_fused_against_numeric_at_1024[symbolic-fused]")
    numeric = by_name.get("test_fused_against_numeric_at_1024[numeric]")

    def ratio(a, b):
        return b["min_s"] / a["min_s"] if a and b else None

    def cull(backend, cull, scene):
        return by_name.get(f"test_culled_against_full[{backend}-{cull}-{scene}]")

    culling = {}
    for backend in ("fused", "numpy"):
        full, off = cull(backend, "full", "chapter3"), cull(backend, "full", "shadows-off")
        culling[backend] = {
            "culled_speedup_over_full": ratio(cull(backend, "culled", "chapter3"), full),
            # what the effects cost: the same scene with shadows declared off, or its first light only
            "shadows_off_speedup": ratio(cull(backend, "culled", "shadows-off"), cull(backend, "culled", "chapter3")),
            "one_light_speedup": ratio(cull(backend, "culled", "one-light"), cull(backend, "culled", "chapter3")),
            # the culled effects on this scene are shadow tests (and the per-pixel order), so culling can save
            # at most the share of the full render that all shadow tests take
            "shadow_share_of_full": 1.0 - off["min_s"] / full["min_s"] if full and off else None,
        }
    return {"ran": True, "machine": data.get("machine_info", {}).get("cpu", {}).get("brand_raw", ""),
            "rows": rows, "certified_over_naive": cert["min_s"] / naive["min_s"] if cert and naive else None,
            "fused_speedup_over_numeric_1024": ratio(fused, numeric),
            "culled_speedup_over_full_1024": culling["fused"]["culled_speedup_over_full"], "culling": culling}


def _subprocess_measure(code: str) -> dict:
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        return {"error": proc.stderr[-500:]}
    return json.loads(proc.stdout.strip().splitlines()[-1])


MEASURE = """
import json, resource, time
t0 = time.perf_counter()
from renderers import Scene, render
t_import = time.perf_counter() - t0
s = Scene.default()
t0 = time.perf_counter(); f = render(s, 8, method="{method}"); t_first = time.perf_counter() - t0
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter(); render(s, {size}, method="{method}"); t_render = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"import_s": t_import, "first_frame_s": t_first,
                  "kernel_compile_or_load_s": f.stats.get("compile_seconds", 0.0),
                  "render_s": t_render, "peak_rss_mib": peak / 1024, "rss_before_render_mib": before / 1024}}))
"""


FUSED_MEASURE = """
import json, resource, time
from renderers import Scene, render
s = Scene.default()
t0 = time.perf_counter(); f = render(s, 8, method="symbolic", backend="fused"); t_first = time.perf_counter() - t0
t0 = time.perf_counter(); render(s, {size}, method="symbolic", backend="fused"); t_render = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"kernel_compile_or_load_s": f.stats["compile_seconds"], "first_call_s": t_first,
                  "render_s": t_render, "peak_rss_mib": peak / 1024, "image_mib": {size} * {size} * 24 / 2**20}}))
"""


def performance_section(plan: Settings, progress) -> dict:
    bench = _bench(plan, progress)
    size = 512 if plan.quick else 1024
    progress("performance: compile times and peak memory")
    memory = {m: _subprocess_measure(MEASURE.format(size=size, method=m)) for m in ("numeric", "symbolic")}
    big = 4096 if plan.quick else 8192
    progress(f"performance: peak memory of a fused {big}^2 render")
    memory[f"symbolic fused {big}^2"] = _subprocess_measure(FUSED_MEASURE.format(size=big))
    return {"benchmarks": bench, "compile_and_memory": {"size": size, "by_method": memory}}


def pitfalls_section(scene_rows: list[dict]) -> dict:
    from .seed_checks import cell2_skipped

    chapter = next((s for s in scene_rows if s["scene"] == "chapter3"), scene_rows[0])
    largest = chapter["census"][-1]
    return {
        "raw_nan": [{"scene": s["scene"], "size": r["size"][0], **r["raw_assembly"]}
                    for s in scene_rows for r in s["census"]],
        "seed_vs_measured": [
            {"claim": SEED_CLAIMS["interior_max"], "measured": f"{largest['interior_max']:.3e} at "
             f"{largest['size'][0]}^2 ({largest['interior_max_eps']:.0f} eps)"},
            {"claim": SEED_CLAIMS["flips"], "measured": f"{largest['flips']} flips at {largest['size'][0]}^2"},
            {"claim": SEED_CLAIMS["raw_nan"], "measured": f"{largest['raw_assembly']['nan_pixels']} NaN pixels, "
             f"{largest['raw_assembly']['nan_on_surface']} on a sphere, at {largest['size'][0]}^2"},
        ],
        "cell2": cell2_skipped(),
    }


def environment_section(plan: Settings, started: float) -> dict:
    import hypothesis
    import mpmath
    import numba
    import sympy
    import z3

    return {
        "python": sys.version.split()[0], "platform": platform.platform(), "machine": platform.machine(),
        "cpus": os.cpu_count(), "numpy": np.__version__, "sympy": sympy.__version__, "mpmath": mpmath.__version__,
        "hypothesis": hypothesis.__version__, "numba": numba.__version__, "z3": z3.get_version_string(),
        "hypothesis_profile": plan.profile, "quick": plan.quick,
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "seconds": round(time.perf_counter() - started, 1),
    }


# ---------------------------------------------------------------------------------------
# The whole report
# ---------------------------------------------------------------------------------------


def build(scenes: list[tuple[str, Scene]], plan: Settings, work: Path, progress=lambda m: None) -> dict:
    started = time.perf_counter()
    fig_dir = work / "figures"
    fig_dir.mkdir(parents=True)
    doc: dict = {"schema_version": SCHEMA_VERSION}
    doc["theorems"] = theorems_section(plan, progress)
    doc["scenes"] = [scene_section(label, s, plan, fig_dir, progress) for label, s in scenes]
    doc["effects"] = effects_section(scenes)
    doc["accuracy"] = accuracy_section(plan, fig_dir, scenes, progress)
    doc["performance"] = performance_section(plan, progress)
    doc["pitfalls"] = pitfalls_section(doc["scenes"])
    doc["environment"] = environment_section(plan, started)
    from .render_doc import to_html, to_markdown

    (work / "report.json").write_text(json.dumps(doc, indent=2, default=_json_default) + "\n")
    (work / "report.md").write_text(to_markdown(doc))
    (work / "index.html").write_text(to_html(doc))
    return doc


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    return str(o)


def write(scenes: list[tuple[str, Scene]], out: Path, *, quick: bool, progress=lambda m: None) -> dict:
    """Build in a sibling temporary folder, then swap it in atomically."""
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    try:
        doc = build(scenes, Settings.make(quick), work, progress)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=parent))
            old.rmdir()
            os.replace(out, old)
        os.replace(work, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return doc
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise

