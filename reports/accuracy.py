"""What accuracy costs in time: every formulation on the same inputs, measured in one run.

Three tables, every number computed here from fixed, seeded inputs:

* **predicate**: the Shadow Predicate on each family of
  :mod:`theorems.inputs.families` (a generic population and the hard ones), for
  float32 naive, float64 naive / roots / stable / certified, the naive signs in
  mpmath at 30 and 60 digits, and exact rationals: seconds per million
  evaluations and wrong answers against exact rationals;
* **hit test**: the camera ray's sign(Delta) on the camera families, the same way;
* **renders**: each renderer and formulation on the chapter scene and the hard
  scenes: seconds per megapixel, wrong chambers against the exact oracle, and
  max |dI| against it in units of float64 epsilon.

The generic populations are timed tiled to ``GENERIC_TIMED`` elements, the
hard families on their own population.  Every time is the median of
``BATCHES`` samples with its bootstrap interval (:func:`reports.timing.median_interval`):
a fast method's sample is one batch of calls lasting at least
``MIN_BATCH_SECONDS``, and the batches of all the fast methods of a family are
interleaved (A, B, C, A, B, C, ...) so that drift hits them alike; a slow
arithmetic's sample is one of ``BATCHES`` equal slices of the population, so it
is timed once over all.  On a hard family the certified method's time
includes its exact fallbacks: that is its real cost there.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mpmath
import numpy as np

from renderers import Scene, render
from renderers.audit.census import against_oracle
from renderers.formulas import algebra
from renderers.predicates import shadow
from theorems.inputs import families as fam

from . import timing

MIN_BATCH_SECONDS = 0.05
#: timing samples per method and family (fast: interleaved batches; slow: slices of the population)
BATCHES = 7
#: interleaved rounds of whole renders per scene (each renderer once per round)
RENDER_ROUNDS = 5
GENERIC_TIMED = 1_000_000


def _tile(b: fam.Batch, n: int) -> fam.Batch:
    reps = max(1, -(-n // len(b)))
    return fam.Batch(np.tile(b.p, (reps, 1)), np.tile(b.l, (reps, 1)), np.tile(b.c, (reps, 1)), np.tile(b.r, reps))


@dataclass(frozen=True)
class Config:
    population: int = 4000
    oracle_size: int = 64
    timing_size: int = 512

    @classmethod
    def quick(cls) -> Config:
        return cls(population=800, oracle_size=32, timing_size=192)


def _mp_naive(p, l, c, r, digits: int) -> np.ndarray:
    out = np.empty(len(r), dtype=bool)
    with mpmath.workdps(digits):
        mpf = mpmath.mpf
        for i in range(len(r)):
            q = algebra.segment_quadratic([mpf(float(v)) for v in p[i]], [mpf(float(v)) for v in l[i]],
                                          [mpf(float(v)) for v in c[i]], mpf(float(r[i])))
            out[i] = (algebra.discriminant(q) >= 0) and (q.b < 0) and (q.a + q.b > 0)
    return out


def _mp_delta_sign(p, l, c, r, digits: int) -> np.ndarray:
    out = np.empty(len(r), dtype=np.int8)
    with mpmath.workdps(digits):
        mpf = mpmath.mpf
        for i in range(len(r)):
            d = [mpf(float(l[i, k])) - mpf(float(p[i, k])) for k in range(3)]
            f = [mpf(float(p[i, k])) - mpf(float(c[i, k])) for k in range(3)]
            v = (sum(f[k] * d[k] for k in range(3)) ** 2
                 - sum(x * x for x in d) * (sum(x * x for x in f) - mpf(float(r[i])) ** 2))
            out[i] = (v > 0) - (v < 0)
    return out


def _exact_all(fn: Callable, b: fam.Batch, dtype) -> np.ndarray:
    return np.array([fn(*b.row(i)) for i in range(len(b))], dtype=dtype)


def _f32(b: fam.Batch) -> tuple:
    return tuple(np.asarray(a, dtype=np.float32) for a in (b.p, b.l, b.c, b.r))


PREDICATE_METHODS: dict[str, tuple[str, Callable[[fam.Batch], np.ndarray]]] = {
    "float32 naive": ("fast", lambda b: shadow.blocked(*_f32(b), method="naive")),
    "float64 naive": ("fast", lambda b: shadow.blocked(b.p, b.l, b.c, b.r, method="naive")),
    "float64 roots": ("fast", lambda b: shadow.blocked(b.p, b.l, b.c, b.r, method="roots")),
    "float64 stable": ("fast", lambda b: shadow.blocked(b.p, b.l, b.c, b.r, method="stable")),
    "float64 certified": ("fast", lambda b: shadow.blocked(b.p, b.l, b.c, b.r, method="certified")),
    "mpmath 30 digits": ("slow", lambda b: _mp_naive(b.p, b.l, b.c, b.r, 30)),
    "mpmath 60 digits": ("slow", lambda b: _mp_naive(b.p, b.l, b.c, b.r, 60)),
    "exact rationals": ("slow", lambda b: _exact_all(shadow.exact_blocked, b, bool)),
}

HIT_METHODS: dict[str, tuple[str, Callable[[fam.Batch], np.ndarray]]] = {
    "float32 naive": ("fast", lambda b: shadow.delta_sign(*_f32(b), method="naive")),
    "float64 naive": ("fast", lambda b: shadow.delta_sign(b.p, b.l, b.c, b.r, method="naive")),
    "float32 stable": ("fast", lambda b: shadow.delta_sign(*_f32(b), method="stable")),
    "float64 stable": ("fast", lambda b: shadow.delta_sign(b.p, b.l, b.c, b.r, method="stable")),
    "float64 certified": ("fast", lambda b: shadow.delta_sign(b.p, b.l, b.c, b.r, method="certified")),
    "mpmath 30 digits": ("slow", lambda b: _mp_delta_sign(b.p, b.l, b.c, b.r, 30)),
    "mpmath 60 digits": ("slow", lambda b: _mp_delta_sign(b.p, b.l, b.c, b.r, 60)),
    "exact rationals": ("slow", lambda b: _exact_all(shadow.exact_delta_sign, b, np.int8)),
}


def _interleaved(fns: dict[str, Callable[[], object]], per_call: int) -> dict[str, list[float]]:
    """Seconds per element of each fast method: BATCHES rounds, each method once per round, in turn."""
    calls = {}
    for name, fn in fns.items():
        t0 = time.perf_counter()
        fn()
        calls[name] = max(1, int(MIN_BATCH_SECONDS / max(time.perf_counter() - t0, 1e-7)))
    out: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(BATCHES):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(calls[name]):
                fn()
            out[name].append((time.perf_counter() - t0) / calls[name] / per_call)
    return out


def _sliced(fn: Callable[[fam.Batch], np.ndarray], batch: fam.Batch) -> tuple[np.ndarray, list[float]]:
    """A slow method's answers on the whole population, and seconds per element of each of BATCHES slices."""
    parts, samples = [], []
    for idx in np.array_split(np.arange(len(batch)), BATCHES):
        piece = fam.Batch(batch.p[idx], batch.l[idx], batch.c[idx], batch.r[idx])
        t0 = time.perf_counter()
        parts.append(fn(piece))
        samples.append((time.perf_counter() - t0) / max(len(idx), 1))
    return np.concatenate(parts), samples


def _timed_row(family: str, method: str, n: int, wrong: int, samples: list[float]) -> dict:
    t = timing.median_interval(samples)
    return {"family": family, "method": method, "n": n, "wrong": wrong,
            "seconds_per_million": t["value"] * 1e6, "seconds_per_million_low": t["low"] * 1e6,
            "seconds_per_million_high": t["high"] * 1e6, "samples": t["n"]}


def _table(methods: dict[str, tuple[str, Callable[[fam.Batch], np.ndarray]]], family_names: list[str], truth_fn: Callable[[fam.Batch], np.ndarray], cfg: Config,
           progress) -> list[dict]:
    rows = []
    for family in family_names:
        batch = fam.population(family, cfg.population, seed=0)
        truth = truth_fn(batch)
        # the generic population is timed at GENERIC_TIMED elements (per-call overhead amortized);
        # hard families on their own population, so certified's time includes its exact fallbacks there
        timed = _tile(batch, GENERIC_TIMED) if family in ("generic", "camera-generic") else batch
        f32 = fam.Batch(*_f32(timed))
        fast: dict[str, Callable[[], object]] = {}
        wrong: dict[str, int] = {}
        for name, (speed, fn) in methods.items():
            progress(f"{family}: {name}")
            if speed == "fast":
                got = fn(fam.Batch(*_f32(batch)) if name.startswith("float32") else batch)
                inputs = f32 if name.startswith("float32") else timed  # converted outside the timing
                fast[name] = functools.partial(fn, inputs)
                wrong[name] = int((got != truth).sum())
            else:
                got, samples = _sliced(fn, batch)
                rows.append(_timed_row(family, name, len(batch), int((got != truth).sum()), samples))
        for name, samples in _interleaved(fast, len(timed)).items():
            rows.append(_timed_row(family, name, len(batch), wrong[name], samples))
        order = list(methods)
        rows.sort(key=lambda r: (family_names.index(r["family"]), order.index(r["method"])))
        stats: dict = {}
        if "certified" in " ".join(methods):
            if family in fam.SHADOW_FAMILIES:
                shadow.certified(batch.p, batch.l, batch.c, batch.r, stats=stats)
            else:
                shadow.delta_sign(batch.p, batch.l, batch.c, batch.r, stats=stats)
            for row in rows:
                if row["family"] == family and row["method"] == "float64 certified":
                    row["exact_fallbacks"] = stats["exact_fallbacks"]
    return rows


#: the renderers' backends, each run with every shadow test: like is compared with like along a row
RENDER_BACKENDS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("numeric", {"method": "numeric"}),
    ("symbolic, numpy reference", {"method": "symbolic", "backend": "numpy"}),
    ("symbolic, fused kernel", {"method": "symbolic", "backend": "fused"}),
)
RENDER_METHODS: tuple[tuple[str, str, dict[str, Any]], ...] = tuple(
    (backend, test, {**opts, "shadow": test}) for backend, opts in RENDER_BACKENDS for test in shadow.METHODS)


def _render_table(scenes: list[tuple[str, Scene]], cfg: Config, progress) -> list[dict]:
    """Per scene: each renderer against the oracle, then all of them timed interleaved, RENDER_ROUNDS rounds."""
    rows = []
    for label, scene in scenes:
        progress(f"oracle for {label} at {cfg.oracle_size}^2")
        oracle = render(scene, cfg.oracle_size, method="exact", progress=False)
        timed: dict[str, Callable[[], object]] = {}
        for backend, test, opts in RENDER_METHODS:
            name = f"{backend} [{test}]"
            progress(f"{label}: {name}")
            cmp = against_oracle(render(scene, cfg.oracle_size, **opts), oracle)
            render(scene, 16, **opts)  # compile outside the timing
            timed[name] = functools.partial(render, scene, cfg.timing_size, **opts)
            rows.append({"scene": label, "method": name, "backend": backend, "shadow": test,
                         "oracle_size": cfg.oracle_size, "wrong_chambers": cmp.wrong_chambers, "ties": cmp.ties,
                         "max_error_eps": cmp.max_error_eps, "timing_size": cfg.timing_size})
        samples: dict[str, list[float]] = {name: [] for name in timed}
        for _ in range(RENDER_ROUNDS):
            for name, fn in timed.items():
                t0 = time.perf_counter()
                fn()
                samples[name].append((time.perf_counter() - t0) / cfg.timing_size**2 * 1e6)
        for row in rows[-len(timed):]:
            t = timing.median_interval(samples[str(row["method"])])
            row.update(seconds_per_megapixel=t["value"], seconds_per_megapixel_low=t["low"],
                       seconds_per_megapixel_high=t["high"], samples=t["n"])
    return rows


def steps(scenes: list) -> int:
    """How many progress steps :func:`measure` reports."""
    return (len(fam.SHADOW_FAMILIES) * len(PREDICATE_METHODS) + len(fam.CAMERA_FAMILIES) * len(HIT_METHODS)
            + len(scenes) * (1 + len(RENDER_METHODS)))


def measure(scenes: list[tuple[str, Scene]], cfg: Config, progress=lambda msg: None) -> dict:
    """Run every table; returns the JSON document."""
    predicate = _table(PREDICATE_METHODS, sorted(fam.SHADOW_FAMILIES),
                       lambda b: _exact_all(shadow.exact_blocked, b, bool), cfg, progress)
    hit = _table(HIT_METHODS, sorted(fam.CAMERA_FAMILIES),
                 lambda b: _exact_all(shadow.exact_delta_sign, b, np.int8), cfg, progress)
    renders = _render_table(scenes, cfg, progress)
    return {"config": {"population": cfg.population, "oracle_size": cfg.oracle_size,
                       "timing_size": cfg.timing_size, "min_batch_seconds": MIN_BATCH_SECONDS},
            "predicate": predicate, "hit_test": hit, "renders": renders}


def summary(doc: dict) -> dict[str, dict]:
    """Per method: seconds per million on the generic population (with its interval) and wrong answers
    over every hard family."""
    out: dict[str, dict] = {}
    for row in doc["predicate"]:
        m = out.setdefault(row["method"], {"wrong": 0, "n": 0, "seconds_per_million": None})
        if row["family"] == "generic":
            for key in ("seconds_per_million", "seconds_per_million_low", "seconds_per_million_high"):
                m[key] = row[key]
        else:
            m["wrong"] += row["wrong"]
            m["n"] += row["n"]
    return out


def seconds_cell(row: dict | None) -> str:
    """A time per million with its interval (a dash where no row was timed)."""
    if row is None:
        return "-"
    return timing.interval_cell(row["seconds_per_million"], row["seconds_per_million_low"],
                                row["seconds_per_million_high"])


def render_grid(doc: dict) -> tuple[list[str], list[list[str]]]:
    """A1 like for like: one row per scene and backend, one column per shadow test, each cell the wrong chambers
    against the exact oracle and the seconds per megapixel with its interval."""
    tests = list(dict.fromkeys(r["shadow"] for r in doc["renders"]))
    head = ["scene", "backend"] + [f"{t}: wrong, s / Mpx [95%]" for t in tests]
    rows = []
    for scene in dict.fromkeys(r["scene"] for r in doc["renders"]):
        for backend in dict.fromkeys(r["backend"] for r in doc["renders"]):
            cells = {r["shadow"]: r for r in doc["renders"] if r["scene"] == scene and r["backend"] == backend}
            rows.append([scene, backend] + [
                f"{c['wrong_chambers']}, " + timing.interval_cell(c["seconds_per_megapixel"],
                                                                 c["seconds_per_megapixel_low"],
                                                                 c["seconds_per_megapixel_high"])
                if (c := cells.get(t)) else "-" for t in tests])
    return head, rows


def format_tables(doc: dict) -> str:
    lines = []
    for key, title in (("predicate", "Shadow Predicate"), ("hit_test", "camera hit test (sign of Delta)")):
        rows = doc[key]
        fams = sorted({r["family"] for r in rows})
        methods = list(dict.fromkeys(r["method"] for r in rows))
        lines.append(f"{title}: wrong answers against exact rationals (of {rows[0]['n']} per family) "
                     "and seconds per million evaluations (median of generic timings, 95% interval)")
        lines.append(f"  {'method':<19}" + "".join(f"{f[:14]:>15}" for f in fams) + f"  {'s / 1e6 [interval]'}")
        for m in methods:
            cells = {r["family"]: r for r in rows if r["method"] == m}
            generic = cells.get("generic") or cells.get("camera-generic")
            lines.append(f"  {m:<19}" + "".join(f"{cells[f]['wrong']:>15}" for f in fams)
                         + f"  {seconds_cell(generic)}")
        fb = {r["family"]: r.get("exact_fallbacks") for r in rows if r["method"] == "float64 certified"}
        lines.append("  exact fallbacks of certified: " + ", ".join(f"{k} {v}" for k, v in fb.items()))
        lines.append("")
    lines.append(f"renders: wrong chambers and max |dI| against the exact oracle at {doc['config']['oracle_size']}^2; "
                 f"seconds per megapixel at {doc['config']['timing_size']}^2")
    head, rows = render_grid(doc)
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=True)]
    for row in [head, *rows]:
        lines.append("  " + "  ".join(f"{x!s:<{w}}" for x, w in zip(row, widths, strict=True)))
    lines.append("  (each cell: wrong chambers, then the median of interleaved rounds with its 95% interval)")
    return "\n".join(lines)


#: label positions tried in turn, in points from the marker: right, left, then further above and below
_OFFSETS = tuple((dx, dy) for dy in (4, -12, 16, -24, 28, -36, 40, -48) for dx in (7, -7))


def _place_labels(ax, points: list[tuple[float, float, str]]) -> None:
    """Label every point where its text overlaps no other label, no marker and stays inside the axes.

    Greedy, in display coordinates: each label takes the first offset of
    ``_OFFSETS`` that is free (with a thin leader line when it sits away
    from its marker); if none is, the last one.
    """
    from matplotlib.text import Text

    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = []
    for x, y, _ in points:  # the markers themselves, 8 points across
        cx, cy = ax.transData.transform((x, y))
        half = 4 * fig.dpi / 72
        taken.append(matplotlib_bbox(cx - half, cy - half, cx + half, cy + half))
    for x, y, name in points:
        for k, (dx, dy) in enumerate(_OFFSETS):
            text = ax.annotate(name, (x, y), textcoords="offset points", xytext=(dx, dy), fontsize=8,
                               ha="left" if dx > 0 else "right", va="bottom",
                               arrowprops=dict(arrowstyle="-", lw=0.5, color="0.5", shrinkA=0, shrinkB=4)
                               if abs(dy) > 12 else None)
            text.update_positions(renderer)
            box = Text.get_window_extent(text, renderer).expanded(1.04, 1.15)  # the words, not the leader
            free = not any(box.overlaps(t) for t in taken)
            inside = frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1)
            if (free and inside) or k == len(_OFFSETS) - 1:
                taken.append(box)
                break
            text.remove()


def matplotlib_bbox(x0: float, y0: float, x1: float, y1: float):
    from matplotlib.transforms import Bbox

    return Bbox([[x0, y0], [x1, y1]])


def plot(doc: dict) -> bytes:
    """The accuracy-versus-time figure (:func:`figure`) as PNG bytes."""
    import io

    import matplotlib.pyplot as plt

    fig = figure(doc)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def figure(doc: dict):
    """Accuracy against time, log-log: one point per predicate method (hard families pooled).

    Each point carries its timing interval as a horizontal bar; methods never
    wrong are drawn as triangles on a floor line at half of one case.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summary(doc)
    fig, ax = plt.subplots(figsize=(8.0, 5.2), dpi=110)
    floor = 0.5 / max(v["n"] for v in s.values())
    points = []
    for name, v in s.items():
        rate = v["wrong"] / v["n"]
        y = rate if rate > 0 else floor
        x = v["seconds_per_million"]
        err = [[x - v["seconds_per_million_low"]], [v["seconds_per_million_high"] - x]]
        ax.errorbar(x, y, xerr=err, fmt="o" if rate > 0 else "v", ms=7, capsize=3, zorder=3)
        points.append((x, y, name))
    ax.axhline(floor, color="0.7", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_yscale("log")
    xs = [p[0] for p in points]
    ax.set_xlim(min(xs) / 4, max(xs) * 4)  # room for labels on either side
    ys = [p[1] for p in points]
    ax.set_ylim(floor / 20, max(max(ys), floor) * 8)
    ax.text(min(xs) / 3.5, floor / 1.6, "triangles: never wrong (drawn at half of one case in all)", fontsize=7,
            color="0.4", va="top")
    ax.set_xlabel("seconds per million evaluations (generic inputs; bars: 95% interval)")
    ax.set_ylabel("wrong-answer rate on the hard families")
    ax.set_title("What accuracy costs: the Shadow Predicate's formulations")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    _place_labels(ax, sorted(points))
    return fig


def default_scenes(root: Path | None = None) -> list[tuple[str, Scene]]:
    """The chapter scene and the hard scenes shipped in ``scenes/`` (those that exist)."""
    out = [("chapter3", Scene.default())]
    base = root or Path(__file__).resolve().parents[1] / "scenes"
    for name in ("grazing_shadow", "far_tiny_blocker", "chapter3_scaled_1e6", "nearly_touching"):
        path = base / f"{name}.toml"
        if path.exists():
            out.append((name, Scene.from_toml(path)))
    return out

