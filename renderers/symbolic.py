"""The symbolic chamber renderer (seed §3 "The chamber system", Cells 3 and 7).

The image is a disjoint union of chambers, surface x lit-masks plus the
background, and the renderer never branches per pixel:

    I = sum_k on_k * I_k,
    I_k = ka*ambient + sum_l lambda_kl * c_l * (kd*m_k*max(0, mu_kl) + ks*spec_kl),
    lambda_kl = prod_{j != k} (1 - shadowed_klj)           (the for-all is a product)

``on_k`` is a sign condition on Delta_k and the t's (nearest hit, first listed
wins ties) and ``shadowed_klj`` is the Shadow Predicate's three signs.  Every
expression comes from :mod:`renderers.expressions`, compiled with sympy's
``lambdify(..., cse=True)`` following the seed's advice "compile the chamber
decomposition, not the monolith": per sphere one function for the camera hit
(Delta, the near root t and sqrt(Delta)), per surface one for its masks and one
for its ungated per-light terms, both staged on that t and sqrt(Delta) so each
pixel's root is taken once; the assembly is numpy.  Compiled functions are cached per scene *structure*
(number of spheres and lights, shading model, which terms exist), so a new
frame or a moved sphere reuses them: scene numbers are arguments.

Assembly modes (option ``assembly``):

* ``"select"`` (default): where-semantics, ``np.where(on_k, I_k, ...)``; the
  unselected expression may be NaN and is discarded;
* ``"regularized"``: every sqrt is sqrt(max(v, 0)) and chambers are selected by
  multiplying by 0/1 masks: total and NaN-free;
* ``"raw"``: raw sqrt and multiply-by-mask: reproduces seed Cell 7a, where
  0 * NaN from the other surface's expression poisons pixels this surface
  owns.  The NaNs are kept in the image and counted in ``Frame.stats``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from . import expressions as ex
from .camera import pixel_centres, tiles
from .chambers import light_bit
from .frame import Frame
from .scene import Scene, SceneError

ASSEMBLIES = ("select", "regularized", "raw")
SHADOW_TESTS = ("naive", "stable", "certified")


@dataclass(frozen=True)
class Plan:
    """What the compiled code simulates: the structure a cache entry is keyed by.

    ``shadow_tests`` lists the (receiver, light, blocker) triples whose Shadow
    Predicate is evaluated; a triple absent from it has lit mask 1.
    ``lights`` are the lights whose terms exist.  ``order`` is ``None`` (decide
    the nearest surface per pixel) or a tuple of sphere indices nearest-first
    fixed for the frame.
    """

    n_spheres: int
    n_lights: int
    model: str
    lights: frozenset[int]
    shadow_tests: frozenset[tuple[int, int, int]]
    specular: bool = True
    order: tuple[int, ...] | None = None
    shaded: frozenset[int] | None = None   # lights whose terms are compiled (default: all of ``lights``)
    visible: frozenset[int] | None = None  # spheres evaluated as surfaces (default: all)

    @classmethod
    def full(cls, scene: Scene) -> Plan:
        n, k = len(scene.spheres), len(scene.lights)
        lights = frozenset(l for l, li in enumerate(scene.lights) if li.enabled)
        tests = frozenset(
            (r, l, b) for r in range(n) for l in lights for b in range(n) if b != r and scene.effects.shadows
        )
        return cls(n, k, scene.shading.model, lights, tests)

    @property
    def shaded_lights(self) -> frozenset[int]:
        return self.lights if self.shaded is None else self.shaded

    @property
    def surfaces(self) -> frozenset[int]:
        return frozenset(range(self.n_spheres)) if self.visible is None else self.visible


def parameters(n_spheres: int, n_lights: int) -> tuple[sp.Symbol, ...]:
    """The argument order of every compiled function after (x, y)."""
    out: list[sp.Symbol] = [ex.e, ex.shininess]
    for k in range(n_spheres):
        out += ex.sphere(k).params
    for l in range(n_lights):
        out += ex.light(l).params
    return tuple(out)


def parameter_values(scene: Scene) -> tuple[float, ...]:
    out = [scene.e, scene.shading.shininess]
    for s in scene.spheres:
        out += [*s.center, s.radius]
    for li in scene.lights:
        out += list(li.position)
    return tuple(float(v) for v in out)


@dataclass(frozen=True)
class Compiled:
    """The compiled chamber decomposition of one :class:`Plan`."""

    plan: Plan
    hit: tuple[Callable[..., Any] | None, ...]   # per sphere (x, y, *params): (delta, t, q); None when not visible
    # the rest take (x, y, t_k, q_k, *params): the hit stage's near root and sqrt(Delta) of surface k
    masks: tuple[Callable[..., Any] | None, ...]  # per surface: [shadowed for each listed test]
    points: tuple[Callable[..., Any] | None, ...]  # per surface: the hit point (for the certified test)
    mask_index: tuple[tuple[tuple[int, int], ...], ...]  # per surface: (light, blocker) of each output
    terms: tuple[Callable[..., Any] | None, ...]  # per surface: [mu_l, spec_l for each light]
    term_lights: tuple[int, ...]                 # the shaded lights, in the order of ``terms``
    expressions: dict[str, Any]


def derive(plan: Plan, root: ex.Root, shadow_test: str = "naive") -> dict[str, Any]:
    """The sympy expressions the plan needs, by name (for inspection and tests).

    Staged, as the compiled code evaluates them: the hit stage gives
    ``delta_k``, ``t_k`` (the near root) and ``q_k`` (the root of Delta); the
    point, the masks and the light terms of surface k are expressions in the
    symbols t_k and q_k (:func:`renderers.expressions.staged_hit`), so each
    pixel's square root is taken once.
    """
    out: dict[str, Any] = {}
    lights = sorted(plan.lights)
    for k in sorted(plan.surfaces):
        full = ex.camera_hit(ex.sphere(k), root)
        out[f"delta_{k}"], out[f"t_{k}"] = full.delta, full.t
        out[f"q_{k}"] = root(full.delta)
        hit = ex.staged_hit(ex.sphere(k), *ex.stage_symbols(k))
        out[f"point_{k}"] = list(hit.point)
        for l in lights:
            if l in plan.shaded_lights:
                lt = ex.light_terms(hit, ex.light(l).position, plan.model)
                out[f"mu_{k}_{l}"] = lt.mu
                out[f"spec_{k}_{l}"] = lt.spec if plan.specular else sp.Integer(0)
            for j in range(plan.n_spheres):
                if (k, l, j) in plan.shadow_tests:
                    blocker = ex.sphere(j)
                    lpos = ex.light(l).position
                    if shadow_test == "stable":
                        pred = ex.shadow_predicate_stable(hit.point, lpos, blocker.center, blocker.radius)
                    else:
                        pred = ex.shadow_predicate(ex.shadow_quadratic(hit.point, lpos, blocker.center, blocker.radius))
                    out[f"shadowed_{k}_{l}_{j}"] = pred
    return out


@lru_cache(maxsize=64)
def compile_plan(plan: Plan, root_name: str, shadow_test: str = "naive") -> Compiled:
    """lambdify the plan's chamber decomposition (cached per structure).

    ``shadow_test`` "naive" and "stable" compile the predicate's signs;
    "certified" compiles only the hit points and leaves the signs to
    :func:`renderers.shadow.certified`.
    """
    root = ex.regularized_root if root_name == "regularized" else ex.raw_root
    exprs = derive(plan, root, "stable" if shadow_test == "stable" else "naive")
    params = parameters(plan.n_spheres, plan.n_lights)
    lights = tuple(sorted(plan.lights))

    def lam(outputs: Sequence[Any], k: int | None = None) -> Callable[..., Any]:
        staged = () if k is None else ex.stage_symbols(k)
        return sp.lambdify((ex.x, ex.y, *staged, *params), list(outputs), modules="numpy", cse=True)

    visible = plan.surfaces
    hit = tuple(lam([exprs[f"delta_{k}"], exprs[f"t_{k}"], exprs[f"q_{k}"]]) if k in visible else None
                for k in range(plan.n_spheres))
    shaded = tuple(sorted(plan.shaded_lights))
    masks, index, terms = [], [], []
    for k in range(plan.n_spheres):
        if k not in visible:
            masks.append(None)
            index.append(())
            terms.append(None)
            continue
        idx = tuple((l, j) for l in lights for j in range(plan.n_spheres) if (k, l, j) in plan.shadow_tests)
        index.append(idx)
        if shadow_test == "certified":
            masks.append(None)
        else:
            masks.append(lam([exprs[f"shadowed_{k}_{l}_{j}"] for l, j in idx], k) if idx else None)
        outs = []
        for l in shaded:
            outs += [exprs[f"mu_{k}_{l}"], exprs[f"spec_{k}_{l}"]]
        terms.append(lam(outs, k) if outs else None)
    points = tuple(lam(exprs[f"point_{k}"], k) if k in visible else None for k in range(plan.n_spheres))
    return Compiled(plan, hit, tuple(masks), points, tuple(index), tuple(terms), shaded, exprs)


def _owner(deltas: list[np.ndarray], ts: list[np.ndarray], order: tuple[int, ...] | None) -> np.ndarray:
    """Nearest hit; the first listed sphere wins ties (the seed's t_A <= t_B)."""
    owner = np.full(deltas[0].shape, -1, dtype=np.int32)
    if order is not None:  # a constant order, nearest first: the first hit sphere owns the pixel
        for k in reversed(order):
            owner[deltas[k] >= 0] = k
        return owner
    best = np.full(deltas[0].shape, np.inf)
    for k, (d, t) in enumerate(zip(deltas, ts, strict=True)):
        take = (d >= 0) & (t < best)
        owner[take] = k
        best[take] = t[take]
    return owner


def _certified_masks(scene: Scene, compiled: Compiled, k: int, x: np.ndarray, y: np.ndarray,
                     staged: tuple[np.ndarray, np.ndarray], params: tuple[float, ...], on: np.ndarray,
                     stats: dict) -> list[np.ndarray]:
    """The certified Shadow Predicate on the compiled hit points of surface k (its own pixels)."""
    from .shadow import certified

    out = []
    sel = on
    t, q = (v[sel] for v in staged)
    point = compiled.points[k](x[sel], y[sel], t, q, *params)
    p = np.stack([np.broadcast_to(np.asarray(v, dtype=np.float64), t.shape) for v in point], axis=-1)
    for l, j in compiled.mask_index[k]:
        blocked = np.zeros(x.shape, dtype=bool)
        blocker = scene.spheres[j]
        if p.size:
            blocked[sel] = certified(p, np.asarray(scene.lights[l].position), np.asarray(blocker.center),
                                     blocker.radius, stats=stats)
        out.append(blocked)
    return out


def assemble(scene: Scene, compiled: Compiled, x: np.ndarray, y: np.ndarray,
             assembly: str, shadow_test: str = "naive") -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Evaluate the compiled chambers on pixel arrays and assemble image and codes."""
    plan = compiled.plan
    sh = scene.shading
    params = parameter_values(scene)
    n = plan.n_spheres
    filter_stats: dict[str, int] = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        missed = np.full(x.shape, -np.inf)
        hits = [f(x, y, *params) if f is not None else (missed, missed, missed) for f in compiled.hit]
        deltas = [np.broadcast_to(np.asarray(h[0], dtype=np.float64), x.shape) for h in hits]
        ts = [np.broadcast_to(np.asarray(h[1], dtype=np.float64), x.shape) for h in hits]
        qs = [np.broadcast_to(np.asarray(h[2], dtype=np.float64), x.shape) for h in hits]
        owner = _owner(deltas, ts, plan.order)
        code = np.where(owner >= 0, owner + 1, 0).astype(np.int32)
        image = np.zeros(x.shape + (3,))
        ambient = sh.ka * np.asarray(sh.ambient)
        for k, sphere in enumerate(scene.spheres):
            if compiled.hit[k] is None:
                continue
            on = owner == k
            staged = (ts[k], qs[k])
            lit = {l: np.ones(x.shape, dtype=bool) for l in sorted(plan.lights)}
            if compiled.mask_index[k]:
                if shadow_test == "certified":
                    masks = _certified_masks(scene, compiled, k, x, y, staged, params, on, filter_stats)
                else:
                    masks = compiled.masks[k](x, y, *staged, *params)
                for (l, _j), shadowed in zip(compiled.mask_index[k], masks, strict=True):
                    lit[l] = lit[l] & ~np.asarray(shadowed, dtype=bool)
            colour = np.broadcast_to(ambient, x.shape + (3,)).copy()
            if compiled.terms[k] is not None:
                vals = compiled.terms[k](x, y, *staged, *params)
                mat = np.asarray(sphere.material)
                for i, l in enumerate(compiled.term_lights):
                    mu = np.asarray(vals[2 * i], dtype=np.float64)
                    spec = np.asarray(vals[2 * i + 1], dtype=np.float64)
                    term = np.asarray(scene.lights[l].color) * (
                        sh.kd * mat * np.maximum(0.0, mu)[..., None] + sh.ks * np.broadcast_to(spec, x.shape)[..., None])
                    if assembly == "select":
                        colour += np.where(lit[l][..., None], term, 0.0)
                    else:
                        colour += lit[l].astype(np.float64)[..., None] * term
            for l, mask in lit.items():
                code[on & mask] |= light_bit(n, l)
            if assembly == "select":
                image = np.where(on[..., None], colour, image)
            else:
                image += on.astype(np.float64)[..., None] * colour
    nan_px = np.isnan(image).any(axis=-1)
    stats = {"nan_pixels": int(nan_px.sum()), "nan_on_surface": int((nan_px & (owner >= 0)).sum())}
    if filter_stats:
        stats["shadow_tests"] = filter_stats.get("evaluated", 0)
        stats["exact_fallbacks"] = filter_stats.get("exact_fallbacks", 0)
    return image, code, stats


def render_symbolic(scene: Scene, width: int, height: int, *, assembly: str = "select",
                    shadow: str = "certified", plan: Plan | None = None, cull: bool = True,
                    backend: str = "numpy") -> Frame:
    """The chamber renderer: see the module docstring.

    ``shadow`` chooses the Shadow Predicate's formulation (renderers.shadow):
    "naive" (the seed's signs, compiled), "stable" (Lagrange's forms, compiled)
    or "certified" (the default: exact for the computed hit points, and measured
    no slower than the compiled signs, since it runs only on each surface's own
    pixels; see ``symrender accuracy``).

    ``cull`` (default) runs the effects analysis (:mod:`renderers.effects`) and
    compiles only what it simulates; ``cull=False`` compiles everything.

    ``backend``: "numpy" (lambdify, the reference) or "fused" (one numba pass
    per pixel, :mod:`renderers.fused`; select assembly and the certified test).
    """
    if backend not in ("numpy", "fused"):
        raise SceneError(f"unknown backend {backend!r}; choose 'numpy' or 'fused'")
    if backend == "fused" and (assembly != "select" or shadow != "certified"):
        raise SceneError("the fused backend implements select assembly with the certified shadow test only")
    if assembly not in ASSEMBLIES:
        raise SceneError(f"unknown assembly {assembly!r}; choose one of {', '.join(ASSEMBLIES)}")
    if shadow not in SHADOW_TESTS:
        raise SceneError(f"unknown shadow test {shadow!r}; choose one of {', '.join(SHADOW_TESTS)}")
    effects = None
    if plan is None and cull:
        from .effects import analyse

        effects = analyse(scene)
        plan = effects.plan
    plan = plan or Plan.full(scene)
    root = "regularized" if assembly == "regularized" else "raw"
    xs, ys = pixel_centres(scene, width, height)
    if backend == "fused":
        from . import fused

        image = np.empty((height, width, 3))
        code = np.empty((height, width), dtype=np.int32)
        flag = np.empty((height, width), dtype=np.bool_)
        compile_s = fused.run(scene, plan, xs, ys, image, code, flag)
        jj, ii = np.nonzero(flag) if flag.any() else (np.empty(0, np.intp), np.empty(0, np.intp))
        if jj.size:  # the certified filter could not decide: the reference path decides exactly
            compiled = compile_plan(plan, root, shadow)
            img_f, code_f, _st = assemble(scene, compiled, xs[ii], ys[jj], "select", "certified")
            image[jj, ii] = np.clip(img_f, 0.0, 1.0)
            code[jj, ii] = code_f
        stats = {"nan_pixels": 0, "nan_on_surface": 0, "compile_seconds": compile_s, "reference_pixels": int(jj.size)}
        return Frame(image, code, scene, "symbolic", {"assembly": assembly, "shadow": shadow, "cull": cull,
                                                      "backend": backend}, stats, effects)
    compiled = compile_plan(plan, root, shadow)
    image = np.empty((height, width, 3))
    code = np.empty((height, width), dtype=np.int32)
    stats: dict[str, Any] = {}
    for j0, j1 in tiles(width, height):
        x, y = np.meshgrid(xs, ys[j0:j1])
        image[j0:j1], code[j0:j1], st = assemble(scene, compiled, x, y, assembly, shadow)
        for key, value in st.items():
            stats[key] = stats.get(key, 0) + value
    with np.errstate(invalid="ignore"):
        np.clip(image, 0.0, 1.0, out=image)
    return Frame(image, code, scene, "symbolic", {"assembly": assembly, "shadow": shadow, "cull": cull}, stats,
                 effects)
