"""``symrender report``: the chapter's evidence as JSON, Markdown and an HTML page with figures.

Every number is computed in the run that writes it, from the scenes given and
the fixed seeds of the suite.  The report is built in a staging folder next
to the output and swapped in only when complete, so an interrupted or failed
run leaves the previous report whole; a folder a report did not write is
never replaced (:func:`reports._files.replace_folder`).
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import hypothesis
import mpmath
import numba
import numpy as np
import sympy
import z3

from renderers import Scene, boundaries, census, render
from renderers.effects import analyse

from . import accuracy, derivatives, figures, live, peers, performance
from ._files import replace_folder
from .render_doc import to_html, to_markdown
from .seed_checks import cell2_skipped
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
    doc = verify_theorems(None, plan.profile, progress=False, slow=not plan.quick)
    doc["failures"] = verify_failed(doc)
    return doc


def scene_section(label: str, scene: Scene, plan: Settings, fig_dir: Path, progress) -> dict:
    rows = []
    for n in plan.sizes:
        progress(f"{label}: census at {n}^2")
        a = render(scene, n, method="numeric")
        b = render(scene, n, method="symbolic")
        row = census(a, b, arbiter="exact").as_dict()
        raw = render(scene, n, method="symbolic", assembly="raw", cull=False)  # the seed: every chamber everywhere
        row["raw_assembly"] = dict(raw.stats)
        rows.append(row)
    progress(f"{label}: figures at {plan.figure_size}^2")
    n = plan.figure_size
    a = render(scene, n, method="numeric")
    b = render(scene, n, method="symbolic")
    raw = render(scene, n, method="symbolic", assembly="raw", cull=False)  # the seed: every chamber everywhere
    pictures = {
        "numeric": figures.image(a, "numeric (explicit roots)"),
        "symbolic": figures.image(b, "symbolic (chambers, certified signs)"),
        "difference": figures.difference(a, b),
        "chambers": figures.chambers(b),
        "flips": figures.flips(a, b),
        "penumbra": figures.penumbra(b),
        "shadow_boundary": figures.shadow_boundary(b),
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
            "figures": names, "chambers_present": present, "penumbra": boundaries.penumbra_census(b)}


def effects_section(scenes: list[tuple[str, Scene]]) -> list[dict]:
    out = []
    for label, scene in scenes:
        eff = analyse(scene)
        out.append({"scene": label, "simulated": [r.as_dict() for r in eff.simulated],
                    "culled": [r.as_dict() for r in eff.culled]})
    return out


def accuracy_section(plan: Settings, fig_dir: Path, scenes, progress) -> dict:
    cfg = accuracy.Config.quick() if plan.quick else accuracy.Config()
    doc = accuracy.measure(scenes if not plan.quick else scenes[:2], cfg, lambda m: progress(f"accuracy: {m}"))
    (fig_dir / "accuracy.png").write_bytes(accuracy.plot(doc))
    doc["figure"] = "figures/accuracy.png"
    doc["summary"] = accuracy.summary(doc)
    return doc


def performance_section(plan: Settings, fig_dir: Path, progress) -> dict:
    doc = performance.section(plan.quick, progress, os.cpu_count() or 1)
    if doc.get("scale", {}).get("series"):
        (fig_dir / "scale.png").write_bytes(performance.scale_figure(doc["scale"]))
        doc["scale"]["figure"] = "figures/scale.png"
    return doc


def pitfalls_section(scene_rows: list[dict]) -> dict:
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


def environment_section(plan: Settings, started: float, load_at_start: dict) -> dict:
    end = performance.load()
    return {
        "load_average_at_start": load_at_start, "load_average_at_end": end,
        "busy": performance.busy(load_at_start, end, os.cpu_count() or 1),
        "peer": peers.mitsuba_version() or peers.why_not(),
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
    load_at_start = performance.load()
    fig_dir = work / "figures"
    fig_dir.mkdir(parents=True)
    doc: dict = {"schema_version": SCHEMA_VERSION}
    doc["theorems"] = theorems_section(plan, progress)
    doc["scenes"] = [scene_section(label, s, plan, fig_dir, progress) for label, s in scenes]
    doc["derivatives"] = derivatives.section(64 if plan.quick else 128, fig_dir, progress)
    doc["simulator"] = live.section(fig_dir, progress)
    doc["effects"] = effects_section(scenes)
    doc["accuracy"] = accuracy_section(plan, fig_dir, scenes, progress)
    doc["performance"] = performance_section(plan, fig_dir, progress)
    doc["pitfalls"] = pitfalls_section(doc["scenes"])
    doc["environment"] = environment_section(plan, started, load_at_start)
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
    """Build in a staging folder beside ``out`` and swap it in whole (reports._files.replace_folder)."""
    with replace_folder(Path(out)) as work:
        return build(scenes, Settings.make(quick), work, progress)
