"""The symbolic chamber renderer (seed §3 "The chamber system", Cells 3 and 7).

The image is a disjoint union of chambers, surface x lit-masks plus the
background, and every value is one of a handful of generic expressions derived
once in sympy (:mod:`renderers.formulas.expressions`) and printed once into
``renderers/formulas/generated.py``:

    I = sum_k on_k * I_k,
    I_k = ka*ambient + sum_l lambda_kl * c_l * (kd*m_k*max(0, mu_kl) + ks*spec_kl),
    lambda_kl = prod_{j != k} (1 - shadowed_klj)           (the for-all is a product)

What the scene calls for is data: the :class:`~renderers.effects.plan.Plan` of
:func:`renderers.effects.analysis.analyse` and the per-tile lists of
:func:`renderers.symbolic.tiles.build`.  Per pixel, the candidate surfaces of its tile
are tried nearest-first (Theorem 3.3c: the first one hit is the nearest, so
no t is compared), and for each light only the tile's candidate blockers are
tested: the lit mask is the product over that list.  A new scene, a moved
sphere or another cull never compiles anything.

Backends (option ``backend``):

* ``"fused"``: one numba kernel over the tiles (:mod:`renderers.symbolic.fused`),
  compiled once per machine; select assembly and the certified shadow test;
* ``"numpy"``: the reference, the same generated functions on arrays;
* ``"auto"`` (default): fused where the options allow it, numpy otherwise.

Both evaluate the same generated text on the same lists, so their chambers
are identical and their images differ at most by the rounding of ``pow``.

Assembly modes (option ``assembly``):

* ``"select"`` (default): each pixel evaluates its own surface only;
* ``"regularized"``: the seed's total form, every sphere in view evaluated at
  every pixel with sqrt(max(v, 0)), selected by multiplying by 0/1 masks;
* ``"raw"``: the total form with the raw sqrt: reproduces seed Cell 7a, where
  0 * NaN from the other surface's expression poisons pixels this surface
  owns.  The NaNs are kept in the image and counted in ``Frame.stats``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..effects.analysis import EffectsReport, analyse
from ..effects.plan import Plan, Tiles
from ..errors import InvalidArgument
from ..formulas import algebra
from ..formulas import generated as gen
from ..formulas.chambers import surface_bits
from ..frame import Frame
from ..machine.cores import usable_cores
from ..predicates import shadow as _shadow
from ..scene.camera import pixel_centres, tiles_by_area
from ..scene.model import Scene
from .tiles import build

ASSEMBLIES = ("select", "regularized", "raw")
SHADOW_TESTS = _shadow.METHODS
BACKENDS = ("auto", "numpy", "fused")
MODELS = ("blinn", "phong")
#: the most threads a render may ask for
MAX_THREADS = 1024


@dataclass(frozen=True, eq=False)
class SceneArrays:
    """The scene's numbers as the kernels take them: float64 arrays, every sphere and light."""

    e: float
    shininess: float
    centers: np.ndarray     # (N, 3)
    radii: np.ndarray       # (N,)
    materials: np.ndarray   # (N, 3)
    light_pos: np.ndarray   # (K, 3), at least one row
    light_col: np.ndarray   # (K, 3)
    ambient: np.ndarray     # ka * ambient, (3,)
    kd: float
    ks: float
    model: int              # 0 blinn, 1 phong
    surface_bits: int

    @classmethod
    def of(cls, scene: Scene) -> SceneArrays:
        sh = scene.shading
        f64 = np.float64
        lights = scene.lights
        return cls(float(scene.e), float(sh.shininess),
                   np.array([s.center for s in scene.spheres], dtype=f64).reshape(-1, 3),
                   np.array([s.radius for s in scene.spheres], dtype=f64),
                   np.array([s.material for s in scene.spheres], dtype=f64).reshape(-1, 3),
                   np.array([li.position for li in lights] or [(0.0, 0.0, 0.0)], dtype=f64).reshape(-1, 3),
                   np.array([li.color for li in lights] or [(0.0, 0.0, 0.0)], dtype=f64).reshape(-1, 3),
                   np.array([sh.ka * a for a in sh.ambient], dtype=f64), float(sh.kd), float(sh.ks),
                   MODELS.index(sh.model), surface_bits(len(scene.spheres)))

    def sphere(self, k) -> tuple[Any, Any, Any, Any]:
        c = self.centers[k]
        return c[..., 0], c[..., 1], c[..., 2], self.radii[k]

    def light(self, l: int) -> tuple[float, float, float]:
        p = self.light_pos[l]
        return float(p[0]), float(p[1]), float(p[2])


def light_terms(arr: SceneArrays, specular: bool, x, y, t, q, sphere, light):
    """(mu, spec) by the generated function the plan calls for; the fused kernel makes the same choice."""
    cx, cy, cz, r = sphere
    lx, ly, lz = light
    if not specular:
        return gen.light_mu(x, y, arr.e, t, cx, cy, cz, r, lx, ly, lz), 0.0
    fn = gen.light_terms_blinn if arr.model == 0 else gen.light_terms_phong
    mu, cos = fn(x, y, arr.e, t, q, cx, cy, cz, r, lx, ly, lz)
    return mu, algebra.specular_power(cos, arr.shininess)


def shade_term(arr: SceneArrays, l: int, k, mu, spec) -> np.ndarray:
    """c_l * ((kd * m_k) * max(0, mu) + ks * spec) per channel, in the fused kernel's order of operations."""
    dif = np.maximum(0.0, mu)
    km = arr.kd * arr.materials[k]
    col = arr.light_col[l]
    return np.stack([col[c] * (km[..., c] * dif + arr.ks * spec) for c in range(3)], axis=-1)


def owners(arr: SceneArrays, tiles: Tiles, x, y, tile) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Per pixel: the slot of its tile's first candidate surface hit (-1: background), t, sqrt(Delta).

    The last value counts the hit tests evaluated: each pixel stops at its first hit.
    """
    n = x.shape[0]
    slot_of = np.full(n, -1, dtype=np.int64)
    t_hit = np.zeros(n)
    q_hit = np.zeros(n)
    start = tiles.surface_ptr[tile]
    count = tiles.surface_ptr[tile + 1] - start
    pending = np.arange(n)
    position = tests = 0
    with np.errstate(invalid="ignore", divide="ignore"):
        while pending.size:
            pending = pending[count[pending] > position]
            if not pending.size:
                break
            slot = start[pending] + position
            k = tiles.surfaces[slot]
            tests += pending.size
            delta, t, q = gen.camera_hit(x[pending], y[pending], arr.e, *arr.sphere(k))
            hit = delta >= 0.0
            slot_of[pending[hit]] = slot[hit]
            t_hit[pending[hit]] = t[hit]
            q_hit[pending[hit]] = q[hit]
            pending = pending[~hit]
            position += 1
    return slot_of, t_hit, q_hit, tests


def lit_masks(arr: SceneArrays, plan: Plan, tiles: Tiles, slots: np.ndarray, p: tuple, shadow: str,
              stats: dict) -> list[np.ndarray]:
    """Per plan light: the lit mask of each point, Cell 8(a)'s product over its slot's candidate blockers.

    The points whose slots list the same blockers are evaluated together by
    :func:`renderers.predicates.shadow.lit` (certified), or by the generated signs (naive,
    stable) or the explicit roots (roots) multiplied in the same way.
    """
    n_l = len(plan.lights)
    pt = np.stack(p, axis=-1) if slots.size else np.zeros((0, 3))
    out = []
    for li, l in enumerate(plan.lights):
        lit = np.ones(slots.shape[0], dtype=bool)
        lp = arr.light_pos[l]
        groups: dict[tuple[int, ...], list[int]] = {}
        for s in np.unique(slots):
            lst = tuple(tiles.blockers[tiles.shadow_ptr[s * n_l + li]:tiles.shadow_ptr[s * n_l + li + 1]].tolist())
            if lst:
                groups.setdefault(lst, []).append(int(s))
        for blockers, group in groups.items():
            sel = np.flatnonzero(np.isin(slots, group))
            b = np.asarray(blockers, dtype=np.int64)
            if shadow == "certified":
                lit[sel] = _shadow.lit(pt[sel], lp, arr.centers[b], arr.radii[b], stats=stats)
            elif shadow == "roots":
                for k in b:
                    lit[sel] &= ~_shadow.blocked(pt[sel], lp, arr.centers[k], arr.radii[k], method="roots")
                stats["evaluated"] = stats.get("evaluated", 0) + int(sel.size * b.size)
            else:
                fn: Callable[..., Any] = gen.shadowed_naive if shadow == "naive" else gen.shadowed_stable
                for k in b:
                    lit[sel] &= ~np.asarray(fn(*(pt[sel, m] for m in range(3)), *lp, *arr.sphere(k)), dtype=bool)
                stats["evaluated"] = stats.get("evaluated", 0) + int(sel.size * b.size)
        out.append(lit)
    return out


def evaluate(arr: SceneArrays, plan: Plan, tiles: Tiles, xs: np.ndarray, ys: np.ndarray, cols: np.ndarray,
             rows: np.ndarray, assembly: str = "select",
             shadow: str = "certified") -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """The reference backend on the listed pixels (columns ``cols``, rows ``rows``): colours, codes, stats."""
    tile = (rows // tiles.size) * tiles.nx + cols // tiles.size
    return evaluate_points(arr, plan, tiles, xs[cols], ys[rows], tile, assembly, shadow)


def evaluate_points(arr: SceneArrays, plan: Plan, tiles: Tiles, x: np.ndarray, y: np.ndarray, tile: np.ndarray,
                    assembly: str = "select",
                    shadow: str = "certified") -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """The reference backend at image-plane points (x, y), each in the given tile: colours, codes, stats."""
    slot_of, t_hit, q_hit, tests = owners(arr, tiles, x, y, tile)
    stats: dict[str, int] = {"surface_tests": tests}
    owned = np.flatnonzero(slot_of >= 0)
    sphere = np.full(slot_of.shape, -1, dtype=np.int64)  # the background, where no tile lists a surface at all
    sphere[owned] = tiles.surfaces[slot_of[owned]]
    code = np.where(sphere >= 0, sphere + 1, 0).astype(np.int64)
    filt: dict[str, int] = {}
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        k = sphere[owned]
        p = gen.hit_point(x[owned], y[owned], arr.e, t_hit[owned])
        lits = lit_masks(arr, plan, tiles, slot_of[owned], p, shadow, filt)
        for l, lit in zip(plan.lights, lits, strict=True):
            code[owned[lit]] |= np.int64(1) << np.int64(arr.surface_bits + l)
        if assembly == "select":
            image = np.zeros((x.shape[0], 3))
            colour = np.broadcast_to(arr.ambient, (owned.size, 3)).copy()
            for l, lit in zip(plan.lights, lits, strict=True):
                if l in plan.shaded:
                    mu, spec = light_terms(arr, plan.specular, x[owned], y[owned], t_hit[owned], q_hit[owned],
                                           arr.sphere(k), arr.light(l))
                    colour += np.where(lit[:, None], shade_term(arr, l, k, mu, spec), 0.0)
            image[owned] = colour
        else:
            image = _total(arr, plan, x, y, sphere, owned, lits, assembly)
    stats["shadow_tests"] = filt.get("evaluated", 0)
    stats["exact_fallbacks"] = filt.get("exact_fallbacks", 0)
    return image, code, stats


def _total(arr: SceneArrays, plan: Plan, x, y, sphere, owned, lits, assembly) -> np.ndarray:
    """The seed's total form: every sphere in view evaluated at every pixel, selected by 0/1 masks."""
    hit_fn = gen.camera_hit_regularized if assembly == "regularized" else gen.camera_hit
    image = np.zeros((x.shape[0], 3))
    in_view = np.unique(sphere[sphere >= 0]) if plan.cull else np.arange(arr.radii.shape[0])
    for k in in_view:
        _delta, t, q = hit_fn(x, y, arr.e, *arr.sphere(k))
        colour = np.broadcast_to(arr.ambient, (x.shape[0], 3)).copy()
        mine = sphere[owned] == k
        for l, lit_owned in zip(plan.lights, lits, strict=True):
            if l not in plan.shaded:
                continue
            lit = np.ones(x.shape[0])
            lit[owned[mine]] = lit_owned[mine]  # the lit mask matters only where the sphere is seen
            mu, spec = light_terms(arr, plan.specular, x, y, t, q, arr.sphere(k), arr.light(l))
            colour += lit[:, None] * shade_term(arr, l, k, mu, spec)
        image += (sphere == k).astype(np.float64)[:, None] * colour
    return image


POINT_BACKENDS = ("fused", "numpy")


def shade_points(scene: Scene, x: np.ndarray, y: np.ndarray, *, backend: str = "fused",
                 cosines: bool = False) -> tuple[np.ndarray, ...]:
    """Colour (n, 3), unclipped, and chamber code (n,) at any image-plane points of a checked scene.

    The full form (``cull=False``: one tile that lists every surface and every
    blocker, so no cull depends on where a point is), select assembly and
    certified shadows; the points are in the scene's own units (render the
    normalized scene's points for bit-identity with :func:`renderers.render`).
    ``backend="numpy"`` is the reference backend; ``"fused"`` (default) runs
    the fused kernel's first two steps at the points
    (:func:`renderers.symbolic.fused.points`), decides exactly, by the reference's own
    certified lit masks, only the points its first stage leaves open, and
    assembles their colour (and every colour, where the specular exponent is
    not a whole number) with the reference's own functions: the same values
    bit for bit (tests/property/symbolic/test_symbolic_agreement.py), at a fraction of
    the reference's cost per call.

    With ``cosines``, a third array (n, L, 2): per plan light, the shading model's specular cosine and mu
    (``light_terms_*``) at the lit points of shaded lights (0 elsewhere), the signs the derivative's pieces
    split at (:func:`renderers.derivatives.image.piece_codes`); fused only.
    """
    if backend not in POINT_BACKENDS:
        raise InvalidArgument(f"unknown backend {backend!r}; choose one of {', '.join(POINT_BACKENDS)}")
    tiles = _tiles(scene, False, 1, 1)
    x = np.ascontiguousarray(x, dtype=np.float64).ravel()
    y = np.ascontiguousarray(y, dtype=np.float64).ravel()
    arr, plan = _full_form(scene)
    if backend == "numpy":
        if cosines:
            raise InvalidArgument("cosines come from the fused backend's point kernel only")
        image, code, _stats = evaluate_points(arr, plan, tiles, x, y, np.zeros(x.shape, dtype=np.int64))
        return image, code
    from . import fused

    raw = fused.points(arr, plan, tiles, x, y)
    image, code, lit = raw["colour"], raw["code"], raw["lit"]
    open_ = np.flatnonzero(raw["unsure"])
    if open_.size:  # what stage 1 left open, decided by the reference's own certified lit masks
        masks = lit_masks(arr, plan, tiles, raw["slot"][open_], tuple(raw["hit"][open_, m] for m in range(3)),
                          "certified", {})
        for li, mask in enumerate(masks):
            lit[open_, li] = mask
    # the kernel's colour is the reference's where the specular power is a whole exponent's (the same
    # multiplications, algebra.specular_power); elsewhere pow is rounded differently by numpy and libm
    whole = not plan.specular or algebra.whole_exponent(arr.shininess)
    again = open_ if whole else np.flatnonzero(raw["slot"] >= 0)
    if again.size:  # code and colour assembled as the reference assembles them
        k = tiles.surfaces[raw["slot"][again]]
        code[again] = k + 1
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            colour = np.broadcast_to(arr.ambient, (again.size, 3)).copy()
            for li, l in enumerate(plan.lights):
                code[again[lit[again, li]]] |= np.int64(1) << np.int64(arr.surface_bits + l)
                if l in plan.shaded:
                    spec = algebra.specular_power(raw["cosine"][again, li, 0], arr.shininess) if plan.specular else 0.0
                    colour += np.where(lit[again, li, None], shade_term(arr, l, k, raw["mu"][again, li], spec), 0.0)
        image[again] = colour
    if not cosines:
        return image, code
    return image, code, np.where(lit[..., None], raw["cosine"], 0.0)


def _full_form(scene: Scene) -> tuple[SceneArrays, Plan]:
    """The scene's arrays and its full-form plan (no cull), once per scene: a quadrature calls
    :func:`shade_points` thousands of times on one scene."""
    try:
        return _cached_full_form(scene)
    except TypeError:  # an unhashable scene
        return SceneArrays.of(scene), analyse(scene, cull=False).plan


@lru_cache(maxsize=16)
def _cached_full_form(scene: Scene) -> tuple[SceneArrays, Plan]:
    return _arrays(scene), analyse(scene, cull=False).plan


def _arrays(scene: Scene) -> SceneArrays:
    """The scene's arrays, once per scene (about 0.15 ms at 128 spheres): the frames and point calls of one scene
    share them, and the kernels and the reference only read them."""
    try:
        return _cached_arrays(scene)
    except TypeError:  # an unhashable scene
        return SceneArrays.of(scene)


@lru_cache(maxsize=16)
def _cached_arrays(scene: Scene) -> SceneArrays:
    return SceneArrays.of(scene)


def _tiles(scene: Scene, cull: bool, width: int, height: int) -> Tiles:
    """The tile lists of the scene's own plan, cached per (scene, cull, size): frames of one scene pay them once."""
    try:
        return _cached_tiles(scene, cull, width, height)
    except TypeError:  # an unhashable scene
        return build(scene, analyse(scene, cull=cull).plan, width, height)


@lru_cache(maxsize=16)
def _cached_tiles(scene: Scene, cull: bool, width: int, height: int) -> Tiles:
    return build(scene, analyse(scene, cull=cull).plan, width, height)


def _check(assembly: str, shadow: str, backend: str) -> str:
    if assembly not in ASSEMBLIES:
        raise InvalidArgument(f"unknown assembly {assembly!r}; choose one of {', '.join(ASSEMBLIES)}")
    if shadow not in SHADOW_TESTS:
        raise InvalidArgument(f"unknown shadow test {shadow!r}; choose one of {', '.join(SHADOW_TESTS)}")
    if backend not in BACKENDS:
        raise InvalidArgument(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    fusable = assembly == "select"
    if backend == "fused" and not fusable:
        raise InvalidArgument(f"the fused backend implements select assembly only (asked: {assembly!r}); use "
                              "backend 'numpy' or 'auto'")
    if backend == "auto":
        return "fused" if fusable else "numpy"
    return backend


def render_symbolic(scene: Scene, width: int, height: int, *, assembly: str = "select",
                    shadow: str = "certified", plan: Plan | None = None, cull: bool = True,
                    backend: str = "auto", threads: int | None = None) -> Frame:
    """The chamber renderer: see the module docstring.

    ``shadow`` chooses the Shadow Predicate's formulation (renderers.predicates.shadow):
    "naive" (the seed's signs), "stable" (Lagrange's forms) or "certified"
    (the default: exact for the computed hit points).  ``cull`` (default) keeps
    only what the effects analysis and the tiles call for; ``cull=False``
    evaluates every surface and every shadow test in every tile.  ``plan``
    overrides the analysis (for substitution experiments).  ``threads``: the
    fused kernel's threads (default: every core this process may use, within
    its CPU quota; the frame is the same bit for bit for any count; the numpy
    reference runs in one).
    """
    if not isinstance(cull, bool):
        raise InvalidArgument(f"cull must be True or False, not {cull!r}")
    if threads is None:
        threads = usable_cores()
    elif isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= MAX_THREADS:
        raise InvalidArgument(f"threads must be a whole number from 1 to {MAX_THREADS}, not {threads!r}")
    if plan is not None and not isinstance(plan, Plan):
        raise InvalidArgument(f"plan must be a renderers.effects.plan.Plan, not {type(plan).__name__}")
    chosen = _check(assembly, shadow, backend)
    effects: EffectsReport | None = None
    if plan is None:
        effects = analyse(scene, cull=cull)
        plan = effects.plan
        tiles = _tiles(scene, cull, width, height)
    else:
        tiles = build(scene, plan, width, height)
    arr = _arrays(scene)
    xs, ys = pixel_centres(scene, width, height)
    options = {"assembly": assembly, "shadow": shadow, "cull": cull, "backend": chosen}
    if chosen == "fused":
        from . import fused

        image, code, stats = fused.render(arr, plan, tiles, xs, ys, shadow, int(threads))
        flag = stats.pop("flagged")
        if flag.size:  # the first stage could not decide these: the reference path decides exactly
            jj, ii = np.divmod(flag, width)
            img_f, code_f, _st = evaluate(arr, plan, tiles, xs, ys, ii, jj)
            image[jj, ii] = np.clip(img_f, 0.0, 1.0)
            code[jj, ii] = code_f
        stats.update(nan_pixels=0, nan_on_surface=0, reference_pixels=int(flag.size))
        return Frame(image, code, scene, "symbolic", options, stats, effects)
    image = np.empty((height, width, 3))
    code = np.empty((height, width), dtype=np.int64)
    stats = {}
    for j0, j1, i0, i1 in tiles_by_area(width, height):
        jj, ii = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1), indexing="ij")
        img, cd, st = evaluate(arr, plan, tiles, xs, ys, ii.ravel(), jj.ravel(), assembly, shadow)
        image[j0:j1, i0:i1] = img.reshape(j1 - j0, i1 - i0, 3)
        code[j0:j1, i0:i1] = cd.reshape(j1 - j0, i1 - i0)
        for key, value in st.items():
            stats[key] = stats.get(key, 0) + value
    nan_px = np.isnan(image).any(axis=-1)
    stats["nan_pixels"] = int(nan_px.sum())
    stats["nan_on_surface"] = int((nan_px & (code > 0)).sum())
    with np.errstate(invalid="ignore"):
        np.clip(image, 0.0, 1.0, out=image)
    return Frame(image, code, scene, "symbolic", options, stats, effects)
