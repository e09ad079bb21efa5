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
hard families on their own population: fast methods are called
repeatedly until a batch lasts at least ``MIN_BATCH_SECONDS`` and the best of
three batches is kept (the machine is shared; the minimum is the least noisy
estimate); the slow arithmetics are timed once.  On a hard family the
certified method's time includes its exact fallbacks: that is its real cost
there.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mpmath
import numpy as np

from renderers import Scene, against_oracle, render, shadow
from theorems.inputs import families as fam

MIN_BATCH_SECONDS = 0.05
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
            P = [mpf(float(v)) for v in p[i]]
            L = [mpf(float(v)) for v in l[i]]
            C = [mpf(float(v)) for v in c[i]]
            d = [L[k] - P[k] for k in range(3)]
            f = [P[k] - C[k] for k in range(3)]
            a2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            b2 = f[0] * d[0] + f[1] * d[1] + f[2] * d[2]
            c2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - mpf(float(r[i])) ** 2
            out[i] = (b2 * b2 - a2 * c2 >= 0) and (b2 < 0) and (a2 + b2 > 0)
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


def _time(fn: Callable[[], object], repeats: int) -> float:
    """Best of ``repeats`` single calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _time_per_call(fn: Callable[[], object]) -> float:
    """Best of three batches, each of enough calls to last MIN_BATCH_SECONDS."""
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-7)
    calls = max(1, int(MIN_BATCH_SECONDS / once))
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def _table(methods: dict, family_names: list[str], truth_fn: Callable[[fam.Batch], np.ndarray], cfg: Config,
           progress) -> list[dict]:
    rows = []
    for family in family_names:
        batch = fam.population(family, cfg.population, seed=0)
        truth = truth_fn(batch)
        # the generic population is timed at GENERIC_TIMED elements (per-call overhead amortized);
        # hard families on their own population, so certified's time includes its exact fallbacks there
        timed = _tile(batch, GENERIC_TIMED) if family in ("generic", "camera-generic") else batch
        f32 = fam.Batch(*_f32(timed))
        for name, (speed, fn) in methods.items():
            progress(f"{family}: {name}")
            got = fn(fam.Batch(*_f32(batch)) if name.startswith("float32") else batch)
            inputs = f32 if name.startswith("float32") else timed  # converted outside the timing
            if speed == "fast":
                seconds = _time_per_call(lambda fn=fn, b=inputs: fn(b)) / len(inputs)
            else:
                seconds = _time(lambda fn=fn, b=batch: fn(b), 1) / len(batch)
            row = {"family": family, "method": name, "n": len(batch), "wrong": int((got != truth).sum()),
                   "seconds_per_million": seconds * 1e6}
            rows.append(row)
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


RENDER_METHODS = (
    ("numeric", {"shadow": "roots"}), ("numeric", {"shadow": "naive"}), ("numeric", {"shadow": "stable"}),
    ("numeric", {"shadow": "certified"}), ("symbolic", {"shadow": "naive"}), ("symbolic", {"shadow": "stable"}),
    ("symbolic", {"shadow": "certified"}), ("symbolic", {"shadow": "certified", "backend": "fused"}),
)


def _render_table(scenes: list[tuple[str, Scene]], cfg: Config, progress) -> list[dict]:
    rows = []
    for label, scene in scenes:
        progress(f"oracle for {label} at {cfg.oracle_size}^2")
        oracle = render(scene, cfg.oracle_size, method="exact", progress=False)
        for method, opts in RENDER_METHODS:
            name = f"{method} [{', '.join(opts.values())}]"
            progress(f"{label}: {name}")
            frame = render(scene, cfg.oracle_size, method=method, **opts)
            cmp = against_oracle(frame, oracle)
            render(scene, 16, method=method, **opts)  # compile outside the timing
            seconds = _time(lambda m=method, o=opts, s=scene: render(s, cfg.timing_size, method=m, **o), 2)
            rows.append({"scene": label, "method": name, "oracle_size": cfg.oracle_size,
                         "wrong_chambers": cmp.wrong_chambers, "ties": cmp.ties, "max_error_eps": cmp.max_error_eps,
                         "timing_size": cfg.timing_size,
                         "seconds_per_megapixel": seconds / (cfg.timing_size**2) * 1e6})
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
    """Per method: seconds per million (generic population) and wrong answers over every hard family."""
    out: dict[str, dict] = {}
    for row in doc["predicate"]:
        m = out.setdefault(row["method"], {"wrong": 0, "n": 0, "seconds_per_million": None})
        if row["family"] == "generic":
            m["seconds_per_million"] = row["seconds_per_million"]
        else:
            m["wrong"] += row["wrong"]
            m["n"] += row["n"]
    return out


def format_tables(doc: dict) -> str:
    lines = []
    for key, title in (("predicate", "Shadow Predicate"), ("hit_test", "camera hit test (sign of Delta)")):
        rows = doc[key]
        fams = sorted({r["family"] for r in rows})
        methods = list(dict.fromkeys(r["method"] for r in rows))
        lines.append(f"{title}: wrong answers against exact rationals (of {rows[0]['n']} per family) "
                     "and seconds per million evaluations")
        lines.append(f"  {'method':<19}" + "".join(f"{f[:14]:>15}" for f in fams) + f"{'s / 1e6':>11}")
        for m in methods:
            cells = {r["family"]: r for r in rows if r["method"] == m}
            generic = cells.get("generic") or cells.get("camera-generic")
            lines.append(f"  {m:<19}" + "".join(f"{cells[f]['wrong']:>15}" for f in fams)
                         + f"{generic['seconds_per_million']:>11.3g}")
        fb = {r["family"]: r.get("exact_fallbacks") for r in rows if r["method"] == "float64 certified"}
        lines.append("  exact fallbacks of certified: " + ", ".join(f"{k} {v}" for k, v in fb.items()))
        lines.append("")
    lines.append(f"renders: wrong chambers and max |dI| against the exact oracle at {doc['config']['oracle_size']}^2; "
                 f"seconds per megapixel at {doc['config']['timing_size']}^2")
    lines.append(f"  {'scene':<24} {'method':<28} {'wrong':>6} {'ties':>5} {'max |dI| / eps':>15} {'s / Mpx':>9}")
    for r in doc["renders"]:
        lines.append(f"  {r['scene']:<24} {r['method']:<28} {r['wrong_chambers']:>6} {r['ties']:>5} "
                     f"{r['max_error_eps']:>15.1f} {r['seconds_per_megapixel']:>9.3f}")
    return "\n".join(lines)


def plot(doc: dict) -> bytes:
    """Accuracy against time, log-log: one point per predicate method (hard families pooled)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summary(doc)
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    floor = 0.5 / max(v["n"] for v in s.values())
    for name, v in s.items():
        rate = v["wrong"] / v["n"]
        y = rate if rate > 0 else floor
        marker = "o" if rate > 0 else "v"
        ax.scatter(v["seconds_per_million"], y, s=60, marker=marker, zorder=3)
        ax.annotate(name, (v["seconds_per_million"], y), textcoords="offset points", xytext=(6, 4), fontsize=8)
    ax.axhline(floor, color="0.7", lw=0.8, ls="--")
    x_min = min(v["seconds_per_million"] for v in s.values())
    ax.text(x_min, floor * 1.25, "triangles: never wrong (drawn at half of one case in all)", fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("seconds per million evaluations (generic inputs)")
    ax.set_ylabel("wrong-answer rate on the hard families")
    ax.set_title("What accuracy costs: the Shadow Predicate's formulations")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def default_scenes(root: Path | None = None) -> list[tuple[str, Scene]]:
    """The chapter scene and the hard scenes shipped in ``scenes/`` (those that exist)."""
    out = [("chapter3", Scene.default())]
    base = root or Path(__file__).resolve().parents[1] / "scenes"
    for name in ("grazing_shadow", "far_tiny_blocker", "chapter3_scaled_1e6", "nearly_touching"):
        path = base / f"{name}.toml"
        if path.exists():
            out.append((name, Scene.from_toml(path)))
    return out

