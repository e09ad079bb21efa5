"""The fused backend: one compiled pass per pixel, generated from the specialized sympy plan.

The numpy/lambdify path (:mod:`renderers.symbolic`) evaluates each compiled
function on whole frames, one temporary per subexpression.  Here the same
sympy expressions of the same :class:`~renderers.symbolic.Plan` (so culled
effects are absent from the code) are printed as scalar Python, wrapped in a
loop over rows (``numba.prange``, parallel) and columns, and compiled with
numba.  Each group of expressions is CSE'd exactly as ``lambdify(cse=True)``
groups them in the reference path, so the two evaluate the same operations.

The Shadow Predicate runs the certified filter's first, branch-free stage on
the computed hit point; a pixel it cannot decide is flagged and re-rendered
by the reference path (exact there), so the result is the certified one.

Generated sources are cached on disk under ``$SYMRENDER_CACHE`` (default
``~/.cache/symbolic-rendering/kernels``), keyed by the SHA-256 of the source,
with numba's own cache beside them: a second process reuses the machine code.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from . import expressions as ex
from .symbolic import Plan, derive, parameters

CACHE_ENV = "SYMRENDER_CACHE"


def cache_dir() -> Path:
    base = os.environ.get(CACHE_ENV) or os.path.join(os.path.expanduser("~"), ".cache", "symbolic-rendering")
    path = Path(base) / "kernels"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _block(outputs: list, names: list[str], indent: str, tag: str) -> list[str]:
    """CSE'd scalar assignments computing ``outputs`` into ``names`` (as lambdify(cse=True) groups them)."""
    repl, reduced = sp.cse(outputs)
    lines = []
    sub = {}
    for sym, expr in repl:
        new = sp.Symbol(f"{tag}_{sym.name}")
        sub[sym] = new
        lines.append(f"{indent}{new.name} = {sp.pycode(expr.xreplace(sub), fully_qualified_modules=True)}")
    for name, expr in zip(names, reduced, strict=True):
        lines.append(f"{indent}{name} = {sp.pycode(expr.xreplace(sub), fully_qualified_modules=True)}")
    return lines


SHADOW_SOURCE = [
    "@numba.njit(cache=True, error_model='numpy', inline='always')",
    "def _shadow(px, py, pz, lx, ly, lz, cx, cy, cz, r, g, tiny_d, tiny_b):",
    "    # the certified filter's first stage (renderers.shadow._filter_kernel): 1 blocked, 0 lit, -1 undecided",
    "    dx, dy, dz = lx - px, ly - py, lz - pz",
    "    fx, fy, fz = px - cx, py - cy, pz - cz",
    "    rr = r * r",
    "    a2 = dx * dx + dy * dy + dz * dz",
    "    ff = fx * fx + fy * fy + fz * fz",
    "    p0, p1, p2 = fx * dx, fy * dy, fz * dz",
    "    b2 = p0 + p1 + p2",
    "    e_b = g * (abs(p0) + abs(p1) + abs(p2)) + tiny_b",
    "    ab = a2 + b2",
    "    e_ab = e_b + g * a2",
    "    qx, qy, qz = fy * dz - fz * dy, fz * dx - fx * dz, fx * dy - fy * dx",
    "    ra = rr * a2",
    "    delta = ra - (qx * qx + qy * qy + qz * qz)",
    "    e_d = g * (ra + 2.0 * ff * a2) + tiny_d",
    "    if max(max(ff, a2), rr) > 2.0 ** 500:",
    "        return -1",
    "    if delta > e_d and b2 < -e_b and ab > e_ab:",
    "        return 1",
    "    if delta < -e_d or b2 > e_b or ab < -e_ab:",
    "        return 0",
    "    return -1",
]


def source(plan: Plan, shininess: float | None = None) -> str:
    """The kernel's Python source for a plan.

    An integral ``shininess`` is substituted before code generation, so the
    specular power compiles to multiplications instead of a pow() call.
    """
    exprs = derive(plan, ex.raw_root, "naive")
    if shininess is not None and float(shininess).is_integer() and 0 <= shininess <= 1024:
        n = sp.Integer(int(shininess))
        exprs = {k: (v.subs(ex.shininess, n) if hasattr(v, "subs") else v) for k, v in exprs.items()}
    params = [p.name for p in parameters(plan.n_spheres, plan.n_lights)]
    visible = sorted(plan.surfaces)
    lights = sorted(plan.lights)
    shaded = sorted(plan.shaded_lights)
    n = plan.n_spheres
    bits = max(1, n.bit_length())
    head = ", ".join(["xs", "ys", *params, "mat", "col", "amb", "kd", "ks", "centers", "radii", "lpos", "g",
                      "tiny_d", "tiny_b", "image", "code", "flag"])
    L = ["import math", "import numba", "from numba import prange", "", *SHADOW_SOURCE, "",
         "@numba.njit(parallel=True, cache=True, error_model='numpy')",
         f"def kernel({head}):",
         "    for j in prange(ys.shape[0]):",
         "        y = ys[j]",
         "        for i in range(xs.shape[0]):",
         "            x = xs[i]",
         "            owner = -1",
         "            best = math.inf"]
    for k in visible:
        L += _block([exprs[f"delta_{k}"], exprs[f"t_{k}"]], [f"delta_{k}", f"t_{k}"], "            ", f"h{k}")
    if plan.order is not None:
        for k in reversed(plan.order):
            if k in visible:
                L.append(f"            if delta_{k} >= 0.0:")
                L.append(f"                owner = {k}")
    else:
        for k in visible:
            L.append(f"            if delta_{k} >= 0.0 and t_{k} < best:")
            L.append(f"                owner = {k}")
            L.append(f"                best = t_{k}")
    L += ["            r0 = 0.0", "            r1 = 0.0", "            r2 = 0.0", "            cd = 0",
          "            undecided = False"]
    for k in visible:
        L.append(f"            if owner == {k}:")
        ind = "                "
        L.append(f"{ind}cd = {k + 1}")
        L.append(f"{ind}r0 = amb[0]")
        L.append(f"{ind}r1 = amb[1]")
        L.append(f"{ind}r2 = amb[2]")
        tests = [(l, b) for l in lights for b in range(n) if (k, l, b) in plan.shadow_tests]
        if tests:
            L += _block(list(exprs[f"point_{k}"]), ["px", "py", "pz"], ind, f"p{k}")
        for l in lights:
            L.append(f"{ind}lit_{l} = True")
            for (ll, b) in tests:
                if ll != l:
                    continue
                L.append(f"{ind}s = _shadow(px, py, pz, lpos[{l}, 0], lpos[{l}, 1], lpos[{l}, 2], "
                         f"centers[{b}, 0], centers[{b}, 1], centers[{b}, 2], radii[{b}], g, tiny_d, tiny_b)")
                L.append(f"{ind}if s < 0:")
                L.append(f"{ind}    undecided = True")
                L.append(f"{ind}lit_{l} = lit_{l} and s == 0")
            L.append(f"{ind}if lit_{l}:")
            L.append(f"{ind}    cd |= {1 << (bits + l)}")
        if shaded:
            outs, names = [], []
            for l in shaded:
                outs += [exprs[f"mu_{k}_{l}"], exprs[f"spec_{k}_{l}"]]
                names += [f"mu_{l}", f"spec_{l}"]
            L += _block(outs, names, ind, f"t{k}")
            for l in shaded:
                L.append(f"{ind}if lit_{l}:")
                L.append(f"{ind}    dif = max(0.0, mu_{l})")
                for c in range(3):
                    L.append(f"{ind}    r{c} += col[{l}, {c}] * (kd * mat[{k}, {c}] * dif + ks * spec_{l})")
    L += ["            image[j, i, 0] = min(max(r0, 0.0), 1.0)",
          "            image[j, i, 1] = min(max(r1, 0.0), 1.0)",
          "            image[j, i, 2] = min(max(r2, 0.0), 1.0)",
          "            code[j, i] = cd",
          "            flag[j, i] = undecided", ""]
    return "\n".join(L)


@lru_cache(maxsize=32)
def load(plan: Plan, shininess: float | None = None):
    """The compiled kernel for a plan, from the disk cache when present, and its cache key."""
    src = source(plan, shininess)
    key = hashlib.sha256(src.encode()).hexdigest()[:24]
    path = cache_dir() / f"k_{key}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    # imported by name from the cache folder, so numba's disk cache can find the module again in a new process
    folder = str(path.parent)
    if folder not in sys.path:
        sys.path.append(folder)
    module = importlib.import_module(path.stem)
    return module.kernel, key


def run(scene, plan: Plan, xs: np.ndarray, ys: np.ndarray, image: np.ndarray, code: np.ndarray,
        flag: np.ndarray) -> float:
    """Fill ``image``, ``code``, ``flag`` for rows ``ys`` and columns ``xs``.

    Returns the seconds spent loading and compiling the kernel (0 when it was
    ready): a first call on one pixel compiles it, apart from the render.
    """
    from .shadow import FILTER_GAMMA, TINY_DELTA, TINY_DOT
    from .symbolic import parameter_values

    t0 = time.perf_counter()
    kernel, _key = load(plan, float(scene.shading.shininess))
    sh = scene.shading
    mat = np.array([s.material for s in scene.spheres], dtype=np.float64)
    col = np.array([li.color for li in scene.lights] or [(0.0, 0.0, 0.0)], dtype=np.float64)
    lpos = np.array([li.position for li in scene.lights] or [(0.0, 0.0, 0.0)], dtype=np.float64)
    centers = np.array([s.center for s in scene.spheres], dtype=np.float64)
    radii = np.array([s.radius for s in scene.spheres], dtype=np.float64)
    amb = sh.ka * np.asarray(sh.ambient, dtype=np.float64)
    fixed = (*parameter_values(scene), mat, col, amb, float(sh.kd), float(sh.ks), centers, radii, lpos,
             FILTER_GAMMA, TINY_DELTA, TINY_DOT)
    compile_s = 0.0
    if not kernel.signatures:
        kernel(xs[:1], ys[:1], *fixed, image[:1, :1], code[:1, :1], flag[:1, :1])
        compile_s = time.perf_counter() - t0
    kernel(xs, ys, *fixed, image, code, flag)
    return compile_s
