"""The chapter's live simulator (§4), computed: one state of the page's controls in, everything it shows out.

The page (``reports/static/simulator.*``, served by :mod:`reports.serve`)
draws nothing itself except the conic overlay, which it strokes from the
ellipse this module derives from Theorem 3.4's quadratic form.  Every image,
number and verdict comes from the package:

* both renders (``numeric``: explicit-root shadow rays; ``symbolic``: the
  chamber expression with the certified Shadow Predicate, fused backend, so a
  moved slider never compiles anything);
* the census of the two, its flips arbitrated by the exact oracle;
* the effects analysis (the order decided once, Theorem 3.3c; what is
  simulated and culled, with reasons);
* the probe: one pixel's decision quantities, how the certified test decided
  each shadow, and the exact oracle's verdict;
* the self-test: Theorem 3.1 on 200 random segments against exact arithmetic.

A :class:`State` is validated before anything is computed
(:func:`parse_state`: a bad parameter is an :class:`InvalidArgument` naming
it); a state whose scene breaks a standing assumption is answered with the
validator's messages and no render (:func:`render_state`).
"""

from __future__ import annotations

import base64
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import cache
from typing import Any

import numpy as np
import sympy as sp

from renderers import InvalidArgument, Scene, census, render
from renderers.effects.analysis import EffectRecord, EffectsReport, camera_order, describe_record
from renderers.formulas import algebra
from renderers.formulas import expressions as ex
from renderers.formulas import generated as gen
from renderers.formulas.chambers import chamber_colours, lit_of, surface_of
from renderers.frame import Frame
from renderers.predicates import shadow as sh
from renderers.predicates.exact import Oracle

from ._files import png_bytes, to_uint8
from .figures import ULPS_TOP, ulps

#: the controls' choices
MODELS = ("blinn", "phong")
ASSEMBLIES = ("select", "regularized", "raw")
VIEWS = ("image", "chambers", "ulps")
#: the resolutions the page offers (square), and the default
MIN_SIZE, MAX_SIZE, DEFAULT_SIZE = 64, 512, 256
#: the most flips the exact oracle arbitrates per render (each is a decision in Q(sqrt(Delta)), about 2 ms);
#: past it the census is shown without arbitration, and says so
MAX_ARBITRATED = 400
#: a coordinate or radius the API takes: finite and within this many of the scene's lengths of the origin
MAX_EXTENT = 1e6
#: the self-test's size and seed (the same 200 cases at every load)
SELF_TEST_CASES, SELF_TEST_SEED = 200, 31


@dataclass(frozen=True)
class State:
    """What the page's controls say: the sphere the sliders move and its centre and radius, the shading model,
    the resolution, cast shadows and each light on or off, the assembly and the view."""

    sphere: int
    center: tuple[float, float, float]
    radius: float
    model: str
    size: int
    shadows: bool
    lights: tuple[bool, ...]
    assembly: str
    view: str


def default_state(base: Scene) -> State:
    """The page's first state: the scene as given, its last sphere under the sliders (the chapter's blocker B)."""
    k = len(base.spheres) - 1
    s = base.spheres[k]
    return State(k, (s.center[0], s.center[1], s.center[2]), s.radius, base.shading.model, DEFAULT_SIZE, base.effects.shadows,
                 tuple(li.enabled for li in base.lights), "select", "image")


PARAMETERS = ("sphere", "x", "y", "z", "r", "model", "size", "shadows", "lights", "assembly", "view")


def _one(query: Mapping[str, list[str]], name: str) -> str | None:
    values = query.get(name)
    if values is None:
        return None
    if len(values) != 1:
        raise InvalidArgument(f"parameter {name!r} is given {len(values)} times; give it once")
    return values[0]


def _number(query, name: str, default: float, scale: float) -> float:
    text = _one(query, name)
    if text is None:
        return default
    try:
        v = float(text)
    except ValueError:
        raise InvalidArgument(f"parameter {name!r} must be a number, not {text[:40]!r}") from None
    if not math.isfinite(v) or abs(v) > MAX_EXTENT * scale:
        raise InvalidArgument(f"parameter {name!r} must be finite and at most {MAX_EXTENT * scale:g} in size, "
                              f"not {text[:40]!r}")
    return v


def _choice(query, name: str, default: str, choices: tuple[str, ...]) -> str:
    text = _one(query, name)
    if text is None:
        return default
    if text not in choices:
        raise InvalidArgument(f"parameter {name!r} must be one of {', '.join(choices)}, not {text[:40]!r}")
    return text


def whole(query, name: str, default: int, lo: int, hi: int) -> int:
    text = _one(query, name)
    if text is None:
        return default
    if not (text.isascii() and text.isdigit() and len(text) <= 9) or not lo <= int(text) <= hi:
        raise InvalidArgument(f"parameter {name!r} must be a whole number from {lo} to {hi}, not {text[:40]!r}")
    return int(text)


def scale_of(base: Scene) -> float:
    """The scene's length scale: its first sphere's radius (which fixes the field of view)."""
    return base.spheres[0].radius


def parse_state(base: Scene, query: Mapping[str, list[str]], extra: tuple[str, ...] = ()) -> State:
    """The state a request's parameters give (each defaults to :func:`default_state`'s), or
    :class:`InvalidArgument` naming the first bad or unknown one.  ``extra`` names parameters the caller reads."""
    unknown = sorted(set(query) - set(PARAMETERS) - set(extra))
    if unknown:
        raise InvalidArgument(f"unknown parameter {unknown[0][:40]!r}; the parameters are {', '.join(PARAMETERS)}")
    start = default_state(base)
    k = whole(query, "sphere", start.sphere, 0, len(base.spheres) - 1)
    s = base.spheres[k]
    scale = max(scale_of(base), max(abs(v) for v in s.center), s.radius)
    center = tuple(_number(query, axis, s.center[i], scale) for i, axis in enumerate("xyz"))
    radius = _number(query, "r", s.radius, scale)
    if not radius > 0:
        raise InvalidArgument(f"parameter 'r' must be positive, not {radius!r}")
    flags = _one(query, "lights")
    n = len(base.lights)
    if flags is None:
        lights = start.lights
    elif len(flags) != n or set(flags) - {"0", "1"}:
        raise InvalidArgument(f"parameter 'lights' must be {n} digits 0 or 1, one per light "
                              f"({', '.join(base.light_name(i) for i in range(n))}), not {flags[:40]!r}")
    else:
        lights = tuple(c == "1" for c in flags)
    shadows = _choice(query, "shadows", "1" if start.shadows else "0", ("0", "1")) == "1"
    return State(k, (center[0], center[1], center[2]), radius, _choice(query, "model", start.model, MODELS),
                 whole(query, "size", start.size, MIN_SIZE, MAX_SIZE), shadows, lights,
                 _choice(query, "assembly", start.assembly, ASSEMBLIES), _choice(query, "view", start.view, VIEWS))


def scene_for(base: Scene, state: State) -> Scene:
    """The scene the state describes (not yet checked against the standing assumptions)."""
    moved = replace(base.spheres[state.sphere], center=state.center, radius=state.radius)
    spheres = base.spheres[:state.sphere] + (moved,) + base.spheres[state.sphere + 1:]
    lights = tuple(replace(li, enabled=on) for li, on in zip(base.lights, state.lights, strict=True))
    return replace(base, spheres=spheres, lights=lights, shading=replace(base.shading, model=state.model),
                   effects=replace(base.effects, shadows=state.shadows))


# ---------------------------------------------------------------------------------------
# Pictures
# ---------------------------------------------------------------------------------------

FLIP_COLOUR = (255, 255, 255)


def data_uri(rgb: np.ndarray) -> str:
    """An (H, W, 3) uint8 picture as a PNG data URI (zlib level 1: a live page favours speed over size)."""
    return "data:image/png;base64," + base64.b64encode(png_bytes(rgb, level=1)).decode("ascii")


def ulps_picture(a: Frame, b: Frame, flips: np.ndarray) -> np.ndarray:
    """|a - b| in ulps on a log scale (black at 0 ulps, white-hot at 2^53), flips in white."""
    import matplotlib

    u = ulps(a.image, b.image)
    level = np.log2(1.0 + u) / math.log2(1.0 + ULPS_TOP)
    rgb = (matplotlib.colormaps["inferno"](np.clip(level, 0.0, 1.0))[..., :3] * 255.0).astype(np.uint8)
    rgb[flips] = FLIP_COLOUR
    return rgb


def chambers_picture(frame: Frame, flips: np.ndarray) -> np.ndarray:
    scene = frame.scene
    rgb = chamber_colours(frame.chambers, len(scene.spheres), len(scene.lights))
    rgb[flips] = FLIP_COLOUR
    return rgb


def chamber_label(scene: Scene, code: int) -> str:
    """A chamber code in words: "background", or the surface and the lights that reach it."""
    n = len(scene.spheres)
    k = int(surface_of(code, n))
    if k == 0:
        return "background"
    lit = [scene.light_name(l) for l in range(len(scene.lights)) if lit_of(code, n, l)]
    return f"{scene.spheres[k - 1].name}, " + (f"lit by {'+'.join(lit)}" if lit else "no light reaches it")


# ---------------------------------------------------------------------------------------
# Theorem 3.4's conic, as an ellipse in pixels
# ---------------------------------------------------------------------------------------


@cache
def _conic_functions():
    s = ex.sphere(1)
    q = _theorem_conic()
    args = (*s.params, ex.e)
    return {name: sp.lambdify(args, q[name], modules=[{}, "math"]) for name in ("qxx", "qyy", "qxy", "lx", "ly", "k")}


def _theorem_conic() -> dict[str, sp.Expr]:
    """Theorem 3.4's coefficients of the renderer's Delta (theorems.conic_silhouette.conic)."""
    from theorems.conic_silhouette import conic

    return conic()


def ellipse(scene: Scene, k: int, width: int, height: int) -> dict[str, Any]:
    """Sphere k's silhouette Delta_k = 0 as the page draws it: centre, semi-axes (pixels) and angle (radians,
    clockwise on the screen), with the determinant Q_xx Q_yy - Q_xy^2 and Theorem 3.4's factored form of it,
    both computed exactly (rationals) and rounded once."""
    s = scene.spheres[k]
    args = [Fraction(v) for v in (*s.center, s.radius, scene.e)]
    q = {name: Fraction(fn(*args)) for name, fn in _conic_functions().items()}
    det = q["qxx"] * q["qyy"] - q["qxy"] ** 2
    cx, cy, cz, r, e = args
    factored = (cx * cx + cy * cy + (e - cz) ** 2 - r * r) * ((e - cz) ** 2 - r * r)
    out: dict[str, Any] = {"sphere": s.name, "det": float(det), "factored": float(factored),
                           "identity": det == factored, "ellipse": bool(q["qxx"] < 0 and det > 0)}
    if not out["ellipse"]:
        return out
    x0 = (q["qxy"] * q["ly"] - q["qyy"] * q["lx"]) / det  # the centre: Q (x0, y0) = -(lx, ly)
    y0 = (q["qxy"] * q["lx"] - q["qxx"] * q["ly"]) / det
    level = -(q["k"] + q["lx"] * x0 + q["ly"] * y0)  # (p - c)^T Q (p - c) = level at the conic
    m = np.array([[float(q["qxx"]), float(q["qxy"])], [float(q["qxy"]), float(q["qyy"])]])
    lam, vec = np.linalg.eigh(m)
    h = scene.half_width
    px = width / (2.0 * h)  # pixels per unit of the image plane (square pixels: the same in y)
    axes = [math.sqrt(float(level) / lv) * px if float(level) / lv > 0 else 0.0 for lv in lam]
    angle = -math.atan2(vec[1, 0], vec[0, 0])  # the screen's y points down
    out.update(centre=[(float(x0) / h + 1.0) * width / 2.0, (1.0 - float(y0) / h) * height / 2.0],
               axes=axes, angle=angle)
    return out


# ---------------------------------------------------------------------------------------
# One render of the page
# ---------------------------------------------------------------------------------------


def _records(records: tuple[EffectRecord, ...]) -> list[str]:
    return [describe_record(r) for r in records]


def effects_summary(scene: Scene, report: EffectsReport | None) -> dict[str, Any]:
    order = [scene.spheres[k].name for k in camera_order(scene)]
    if report is None:
        return {"order": order, "simulated": [], "culled": []}
    return {"order": order, "simulated": _records(report.simulated), "culled": _records(report.culled),
            "counts": report.counts}


def shadow_centroid(frame: Frame) -> list[float] | None:
    """The centre (column, row) of the pixels some enabled light does not reach though they are on a surface."""
    scene = frame.scene
    n = len(scene.spheres)
    on = surface_of(frame.chambers, n) > 0
    dark = np.zeros(on.shape, dtype=bool)
    for l, li in enumerate(scene.lights):
        if li.enabled:
            dark |= on & (lit_of(frame.chambers, n, l) == 0)
    if not scene.effects.shadows or not dark.any():
        return None
    rows, cols = np.nonzero(dark)
    return [float(cols.mean() + 0.5), float(rows.mean() + 0.5)]


@dataclass(frozen=True, eq=False)
class Rendered:
    """A state's two frames and the page's answer for it."""

    state: State
    scene: Scene
    numeric: Frame | None
    symbolic: Frame | None
    answer: dict[str, Any]


def render_state(base: Scene, state: State, threads: int | None = None) -> Rendered:
    """Both renders of the state, their census, pictures and readouts; or, for a scene that breaks a standing
    assumption, the validator's messages and nothing rendered."""
    scene = scene_for(base, state)
    problems = scene.violations()
    if problems:
        return Rendered(state, scene, None, None, {"diagnostics": [str(v) for v in problems]})
    n = state.size
    t0 = time.perf_counter()
    numeric = render(scene, n, method="numeric", shadow="roots")  # the chapter's baseline
    t1 = time.perf_counter()
    symbolic = render(scene, n, method="symbolic", assembly=state.assembly, threads=threads)
    t2 = time.perf_counter()
    flips = numeric.chambers != symbolic.chambers
    arbitrated = int(flips.sum()) <= MAX_ARBITRATED
    ledger = census(numeric, symbolic, arbiter="exact" if arbitrated else None)
    t3 = time.perf_counter()
    main = {"image": lambda: to_uint8(symbolic.image)[0], "chambers": lambda: chambers_picture(symbolic, flips),
            "ulps": lambda: ulps_picture(numeric, symbolic, flips)}[state.view]()
    codes, counts = np.unique(symbolic.chambers, return_counts=True)
    times = {"numeric": 1e3 * (t1 - t0), "symbolic": 1e3 * (t2 - t1), "census": 1e3 * (t3 - t2)}
    answer: dict[str, Any] = {
        "numeric": data_uri(to_uint8(numeric.image)[0]),
        "main": data_uri(main),
        "ledger": {**ledger.as_dict(), "arbitrated": arbitrated, "max_arbitrated": MAX_ARBITRATED,
                   "nan_pixels": int(symbolic.stats.get("nan_pixels", 0)), "assembly": state.assembly},
        "times_ms": times,
        "backend": symbolic.backend,
        "compile_seconds": float(symbolic.stats.get("compile_seconds", 0.0)),
        "effects": effects_summary(scene, symbolic.effects),
        "conic": ellipse(scene, state.sphere, n, n),
        "chambers": [{"code": int(c), "label": chamber_label(scene, int(c)), "pixels": int(m)}
                     for c, m in zip(codes, counts, strict=True)],
        "shadow_centroid": shadow_centroid(symbolic),
        "size": n,
    }
    times["server"] = 1e3 * (time.perf_counter() - t0)
    return Rendered(state, scene, numeric, symbolic, answer)


# ---------------------------------------------------------------------------------------
# The probe
# ---------------------------------------------------------------------------------------


def _sign(v: float) -> int:
    return (v > 0) - (v < 0)


def _certified_route(p, l, c, r) -> tuple[bool, str]:
    """The certified test on one segment: its answer and which stage decided it."""
    stats: dict[str, int] = {}
    blocked = bool(sh.certified(np.asarray([p]), np.asarray(l), np.asarray(c), np.asarray(r), stats=stats)[0])
    if stats.get("exact_fallbacks", 0):
        return blocked, "fell back to exact arithmetic"
    if stats.get("refined", 0):
        return blocked, "decided by stage 2 (the refined bound)"
    return blocked, "decided by stage 1 (the float filter)"


def probe(rendered: Rendered, i: int, j: int) -> dict[str, Any]:
    """Pixel (column i, row j) of a rendered state: the image-plane point, each sphere's Delta and t, both
    renderers' chambers and colours, the exact oracle's chamber and colour, and for each enabled light and each
    blocker of the surface hit: Delta_s, b2 and a2 + b2 with their signs (float64 at the symbolic renderer's hit
    point), how the certified test decided, and the exact signs and verdict at the exact hit point."""
    scene = rendered.scene
    assert rendered.numeric is not None and rendered.symbolic is not None
    n = rendered.state.size
    oracle = Oracle(scene)
    fx, fy = oracle.pixel_centre(i, j, n, n)  # exactly; the float path below reads it as the renderers' floats
    x, y = float(fx), float(fy)
    decision = oracle.decide(fx, fy)
    exact_colour = oracle.shade(fx, fy, decision)
    spheres = []
    for s in scene.spheres:
        q = algebra.camera_quadratic(scene.e, x, y, s.center, s.radius)
        delta = algebra.discriminant(q)
        t = (-q.b - math.sqrt(delta)) / q.a if delta >= 0 else None
        spheres.append({"name": s.name, "delta": delta, "t": t})
    shadows = []
    if decision.owner >= 0 and scene.effects.shadows:
        k = decision.owner
        s = scene.spheres[k]
        t = float(np.asarray(gen.camera_hit(x, y, scene.e, *s.center, s.radius)[1]))
        p = algebra.hit_point(scene.e, x, y, t)
        assert decision.t is not None
        exact_p = algebra.hit_point(oracle.e, fx, fy, decision.t)
        for l, li in enumerate(scene.lights):
            if not li.enabled:
                continue
            for b, blocker in enumerate(scene.spheres):
                if b == k:
                    continue
                quad = algebra.segment_quadratic(p, li.position, blocker.center, blocker.radius)
                values = {"delta_s": algebra.discriminant(quad), "b2": quad.b, "ab": quad.a + quad.b}
                blocked, route = _certified_route(p, li.position, blocker.center, blocker.radius)
                signs = oracle.shadow_signs(exact_p, l, b)
                shadows.append({"light": scene.light_name(l), "blocker": blocker.name,
                                "values": values, "signs": {n_: _sign(v) for n_, v in values.items()},
                                "certified": {"blocked": blocked, "route": route},
                                "exact": {"signs": dict(zip(("delta_s", "b2", "ab"), signs, strict=True)),
                                          "blocked": signs[0] >= 0 and signs[1] < 0 and signs[2] > 0}})
    codes = {"numeric": int(rendered.numeric.chambers[j, i]), "symbolic": int(rendered.symbolic.chambers[j, i]),
             "exact": int(decision.code)}
    return {
        "pixel": [i, j], "point": [x, y], "spheres": spheres,
        "chambers": {who: {"code": c, "label": chamber_label(scene, c)} for who, c in codes.items()},
        "tie": bool(decision.tie),
        "colour": {"numeric": [float(v) for v in rendered.numeric.image[j, i]],
                   "symbolic": [float(v) for v in rendered.symbolic.image[j, i]],
                   "exact": [float(v) for v in exact_colour]},
        "shadows": shadows,
    }


# ---------------------------------------------------------------------------------------
# The self-test: Theorem 3.1 on random segments against exact arithmetic
# ---------------------------------------------------------------------------------------


def self_test_cases(count: int = SELF_TEST_CASES, seed: int = SELF_TEST_SEED):
    """(P, L, C, r) rows with P and L outside the sphere (the theorem's non-containment): half drawn freely, half
    with the segment passing within 1e-12 of the sphere's skin (where a float formula's signs are marginal)."""
    rng = np.random.default_rng(seed)
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray, float]] = []
    while len(rows) < count:
        c = rng.uniform(-1.0, 1.0, 3)
        r = float(rng.uniform(0.1, 1.0))
        p = c + _unit(rng) * r * float(rng.uniform(1.0, 3.0))
        if len(rows) % 2 == 0:
            l = c + _unit(rng) * r * float(rng.uniform(1.0, 3.0))
        else:  # aim past the sphere at distance r (1 +- 1e-12): the tangent case
            d = _unit(rng)
            d -= d.dot(c - p) / (c - p).dot(c - p) * (c - p)
            d /= np.linalg.norm(d)
            closest = c + d * r * (1.0 + float(rng.uniform(-1e-12, 1e-12)))
            l = p + (closest - p) * float(rng.uniform(1.2, 3.0))
        if algebra.power(tuple(p), tuple(c), r) > 0 and algebra.power(tuple(l), tuple(c), r) > 0:
            rows.append((p, l, c, r))
    return rows


def _unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def self_test(count: int = SELF_TEST_CASES, seed: int = SELF_TEST_SEED) -> dict[str, Any]:
    """Theorem 3.1 checked on the cases: the certified predicate the renderer runs, and the chapter's float
    formula (naive), each against the exact answer (rational arithmetic)."""
    t0 = time.perf_counter()
    rows = self_test_cases(count, seed)
    p, l, c = (np.array([row[m] for row in rows]) for m in range(3))
    r = np.array([row[3] for row in rows])
    exact = np.array([sh.exact_blocked(*row) for row in rows])
    certified = np.array([bool(sh.blocked(p[m], l[m], c[m], r[m], method="certified")) for m in range(len(rows))])
    naive = np.array([bool(sh.blocked(p[m], l[m], c[m], r[m], method="naive")) for m in range(len(rows))])
    wrong = np.flatnonzero(certified != exact)
    return {"cases": len(rows), "seed": seed, "blocked": int(exact.sum()),
            "certified_agree": int((certified == exact).sum()), "naive_agree": int((naive == exact).sum()),
            "passed": bool(wrong.size == 0),
            "first_disagreement": None if not wrong.size else {
                "P": p[wrong[0]].tolist(), "L": l[wrong[0]].tolist(), "C": c[wrong[0]].tolist(),
                "r": float(r[wrong[0]])},
            "ms": 1e3 * (time.perf_counter() - t0)}
