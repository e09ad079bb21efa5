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
from typing import Any

import hypothesis
import mpmath
import numba
import numpy as np
import sympy
import z3

import theorems
from renderers import Scene, census, render
from renderers.audit import boundaries
from renderers.effects.analysis import analyse

from . import accuracy, derivatives, figures, live, peers, performance, summary, verify
from ._files import replace_folder
from ._signals import spawning, worker_start
from .render_doc import to_html, to_markdown
from .seed_checks import cell2_skipped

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


def theorem_entry(theorem_id: str, plan: Settings) -> dict:
    """One theorem's proof, property check, necessity searches and controls, as the ``verify`` document holds it."""
    verify.use_profile(plan.profile)
    return verify.verify_one(theorems.get(theorem_id), plan.profile, slow=not plan.quick)


def theorems_section(entries: list[dict], plan: Settings) -> dict:
    doc = {"profile": plan.profile, "theorems": entries}
    doc["failures"] = verify.verify_failed(doc)
    return doc


def scene_section(label: str, scene: Scene, plan: Settings, fig_dir: Path, progress) -> dict:
    rows = []
    for n in plan.sizes:
        progress(f"{label}: census at {n}^2")
        a = render(scene, n, method="numeric", shadow="roots")  # the chapter's baseline
        b = render(scene, n, method="symbolic")
        row = census(a, b, arbiter="exact").as_dict()
        raw = render(scene, n, method="symbolic", assembly="raw", cull=False)  # the seed: every chamber everywhere
        row["raw_assembly"] = dict(raw.stats)
        rows.append(row)
    progress(f"{label}: figures at {plan.figure_size}^2")
    n = plan.figure_size
    a = render(scene, n, method="numeric", shadow="roots")  # the chapter's baseline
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


#: the frame size at which each scene is rendered culled and in full, to count the work the cull removes
EFFECTS_SIZE = 64


def effects_section(scenes: list[tuple[str, Scene]]) -> list[dict]:
    """Per scene: what the analysis simulates and culls, and the hit and shadow tests of a culled frame against
    the full form's, with whether the two frames are the same bit for bit."""
    out = []
    for label, scene in scenes:
        eff = analyse(scene)
        culled = render(scene, EFFECTS_SIZE, method="symbolic")
        full = render(scene, EFFECTS_SIZE, method="symbolic", cull=False)
        work: dict[str, Any] = {"size": EFFECTS_SIZE, "identical": bool(np.array_equal(culled.chambers, full.chambers)
                                                        and np.array_equal(culled.image, full.image))}
        for key in ("surface_tests", "shadow_tests"):
            work[key] = {"culled": int(culled.stats[key]), "full": int(full.stats[key])}
        out.append({"scene": label, "simulated": [r.as_dict() for r in eff.simulated],
                    "culled": [r.as_dict() for r in eff.culled], "work": work})
    return out


def accuracy_section(plan: Settings, fig_dir: Path, scenes, progress) -> dict:
    cfg = accuracy.Config.quick() if plan.quick else accuracy.Config()
    doc = accuracy.measure(scenes[:2] if plan.quick else scenes, cfg, lambda m: progress(f"accuracy: {m}"))
    (fig_dir / "accuracy.png").write_bytes(accuracy.plot(doc))
    doc["figure"] = "figures/accuracy.png"
    doc["summary"] = accuracy.summary(doc)
    return doc


def performance_section(plan: Settings, fig_dir: Path, progress) -> dict:
    doc = performance.section(plan.quick, progress, cores())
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
        "busy": performance.busy(load_at_start, end, cores()),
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


def cores() -> int:
    """The cores this process may run on (its CPU affinity, not the machine's count), within its CPU quota."""
    from renderers.machine.cores import usable_cores

    return usable_cores()


def _task(name: str, fn, *args) -> tuple[str, float, Any]:
    """Run one section's work in a pool worker (or in this process): its name, its seconds, its result."""
    t0 = time.perf_counter()
    value = fn(*args)
    return name, time.perf_counter() - t0, value


def side_by_side_tasks(scenes: list[tuple[str, Scene]], plan: Settings, fig_dir: Path) -> list[tuple]:
    """The independent sections that publish no timing: each theorem on its own, each scene, the derivatives,
    the effects ledger.  The long ones go first, so that none is started last: the theorems whose every example
    is costly (``examples_for`` below the profile's count), then the derivatives (whole frames differentiated)."""
    costly = [t for t in theorems.registry() if t.examples_for(1000) < 1000]
    others = [t for t in theorems.registry() if t not in costly]
    return ([(f"theorem {t.id}", theorem_entry, t.id, plan) for t in costly]
            + [("derivatives", derivatives.section, 64 if plan.quick else 128, fig_dir, _silent)]
            + [(f"theorem {t.id}", theorem_entry, t.id, plan) for t in others]
            + [(f"scene {label}", scene_section, label, s, plan, fig_dir, _silent) for label, s in scenes]
            + [("effects", effects_section, scenes)])


def progress_steps(scenes: list[tuple[str, Scene]], plan: Settings) -> int:
    """How many progress steps :func:`build` reports: one per side-by-side task, then the timed sections'."""
    accuracy_scenes = scenes[:2] if plan.quick else scenes
    return len(side_by_side_tasks(scenes, plan, Path("."))) + 1 + accuracy.steps(accuracy_scenes) + 1


def _silent(_message: str) -> None:
    """A pool worker's progress: the parent reports each section as it ends."""


def _run_side_by_side(tasks: list[tuple], workers: int, progress) -> dict[str, tuple[float, Any]]:
    """Every task's (seconds, result), on ``workers`` processes side by side (1: in this process, in order).

    The workers are spawned, not forked: the parent already runs numba's and the fused renderer's threads, which
    a fork would copy mid-state.  Each result is the same as the task run alone (every section is deterministic,
    its inputs read-only, its figures written under its own names).  The workers are started with signals held
    (:func:`~reports._signals.spawning`) and ignore SIGINT; on any exception in the parent (SIGINT or SIGTERM
    included) or in a task, every worker is terminated before it propagates, so that an interrupted report ends
    at once, prints its one line and leaves no process behind."""
    done: dict[str, tuple[float, Any]] = {}
    if workers <= 1:
        for name, fn, *args in tasks:
            _, seconds, value = _task(name, fn, *args)
            done[name] = (seconds, value)
            progress(f"{name}: {seconds:.0f} s")
        return done
    import multiprocessing
    from multiprocessing import resource_tracker

    pool = None
    try:
        resource_tracker.ensure_running()  # the pool's helper process, started first: its start ends any signal mask
        with spawning():  # a signal meanwhile is raised as the block ends, with ``pool`` set
            pool = multiprocessing.get_context("spawn").Pool(processes=workers, initializer=worker_start)
        for name, seconds, value in pool.imap_unordered(_task_of, tasks):
            done[name] = (seconds, value)
            progress(f"{name}: {seconds:.0f} s")
        pool.close()
    except BaseException:
        if pool is not None:
            pool.terminate()
        raise
    finally:
        if pool is not None:
            pool.join()
    return {name: done[name] for name, *_ in tasks}  # in the tasks' order, whichever ended first


def _task_of(task: tuple) -> tuple[str, float, Any]:
    return _task(*task)


def build(scenes: list[tuple[str, Scene]], plan: Settings, work: Path, progress=lambda m: None,
          workers: int | None = None) -> dict:
    """The report's document, its figures written under ``work``.  The sections that publish no timing run on
    ``workers`` processes (default: every core this process may use); then the timed ones, one at a time."""
    started = time.perf_counter()
    load_at_start = performance.load()
    fig_dir = work / "figures"
    fig_dir.mkdir(parents=True)
    workers = cores() if workers is None else workers
    pool_started = time.perf_counter()
    done = _run_side_by_side(side_by_side_tasks(scenes, plan, fig_dir), workers, progress)
    pool_seconds = time.perf_counter() - pool_started
    doc: dict = {"schema_version": SCHEMA_VERSION}
    doc["theorems"] = theorems_section([done[f"theorem {t.id}"][1] for t in theorems.registry()], plan)
    doc["scenes"] = [done[f"scene {label}"][1] for label, _ in scenes]
    doc["derivatives"] = done["derivatives"][1]
    doc["simulator"] = doc["effects"] = doc["accuracy"] = doc["performance"] = None  # the sections' order
    timed: dict[str, float] = {}
    # the sections that publish timings, one at a time after the others: no neighbour's load is in them
    for name, fn in (("simulator", lambda: live.section(fig_dir, progress)),
                     ("accuracy", lambda: accuracy_section(plan, fig_dir, scenes, progress)),
                     ("performance", lambda: performance_section(plan, fig_dir, progress))):
        t0 = time.perf_counter()
        doc[name] = fn()
        timed[name] = time.perf_counter() - t0
    doc["effects"] = done["effects"][1]
    doc["pitfalls"] = pitfalls_section(doc["scenes"])
    doc["environment"] = environment_section(plan, started, load_at_start)
    doc["environment"]["sections"] = sections_record(done, timed, pool_seconds, workers)
    doc = {"schema_version": doc["schema_version"], "summary": summary.summary(doc), **doc}  # the answer first
    (work / "report.json").write_text(json.dumps(doc, indent=2, default=_json_default) + "\n")
    (work / "report.md").write_text(to_markdown(doc))
    (work / "index.html").write_text(to_html(doc))
    return doc


def sections_record(done: dict[str, tuple[float, Any]], timed: dict[str, float], pool_seconds: float,
                    workers: int) -> dict:
    """Where the run's time went: each section's seconds (a theorem's by part), the side-by-side phase's wall
    seconds and its processes, and the timed sections' seconds (run one at a time after it)."""
    by_theorem = {}
    for name, (seconds, value) in done.items():
        if name.startswith("theorem "):
            by_theorem[value["id"]] = {"seconds": round(seconds, 2), **value["seconds"]}
    side_by_side = {name: round(seconds, 2) for name, (seconds, _) in done.items() if not name.startswith("theorem ")}
    return {
        "side_by_side": {"wall_seconds": round(pool_seconds, 2), "processes": workers,
                         "busy_seconds": round(sum(s for s, _ in done.values()), 2),
                         "theorems": by_theorem, "sections": side_by_side},
        "one_at_a_time": {name: round(seconds, 2) for name, seconds in timed.items()},
    }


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
