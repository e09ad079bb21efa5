"""The fused backend: one compiled kernel, generated from the specialized sympy plan.

The numpy/lambdify path (:mod:`renderers.symbolic`) evaluates each compiled
function on whole frames, one temporary per subexpression.  Here the same
staged sympy expressions of the same :class:`~renderers.symbolic.Plan` (so
culled effects are absent from the code) are printed as scalar Python and
compiled with numba (``nogil``), bands of rows on a thread per core; the
only temporaries are a few row buffers.  Each group of expressions is CSE'd
exactly as ``lambdify(cse=True)`` groups them in the reference path, so the
two evaluate the same operations and the chambers agree bit for bit.

Per row: a hit pass finds each pixel's owner and keeps t and sqrt(Delta);
then each surface is evaluated over the span of the row it owns, in a loop
with no branches and no negative indices, which LLVM vectorizes (AVX2 lanes
here); a last pass clamps and stores the pixels.

The Shadow Predicate runs the certified filter's first, branch-free stage
(:func:`renderers.shadow.stage1`, called, not copied) on the staged hit
point; a pixel it cannot decide is flagged and re-rendered by the reference
path (exact there), so the result is the certified one.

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
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from itertools import pairwise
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


def _shadow_module_digest() -> str:
    """The SHA-256 of renderers/shadow.py: generated kernels call its ``stage1``, so it is part of their key."""
    from . import shadow

    return hashlib.sha256(Path(shadow.__file__).read_bytes()).hexdigest()[:24]


def _constants(plan: Plan) -> list[str]:
    """Scene constants read once, before the pixel loops (so nothing in them loads from an array)."""
    L = [f"    amb_{c} = amb[{c}]" for c in range(3)]
    for k in sorted(plan.surfaces):
        L += [f"    km_{k}_{c} = kd * mat[{k}, {c}]" for c in range(3)]
    for l in sorted(plan.shaded_lights):
        L += [f"    col_{l}_{c} = col[{l}, {c}]" for c in range(3)]
    return L


def _hit_pass(plan: Plan, exprs: dict) -> list[str]:
    """Pass 1 over a row: every visible sphere's hit stage, kept for the surface passes, and the owner."""
    visible = sorted(plan.surfaces)
    ind = " " * 12
    L = ["        for i in range(w):", "            x = xs[i]", "            owner = -1", "            best = math.inf"]
    for k in visible:
        L += _block([exprs[f"delta_{k}"], exprs[f"t_{k}"], exprs[f"q_{k}"]], [f"delta_{k}", f"t_{k}", f"q_{k}"],
                    ind, f"h{k}")
    if plan.order is not None:  # the constant order of Theorem 3.3: the first hit sphere, nearest first
        for k in reversed(plan.order):
            if k in visible:
                L += [f"{ind}if delta_{k} >= 0.0:", f"{ind}    owner = {k}"]
    else:  # nearest hit; the first listed sphere wins ties, as in the reference path
        for k in visible:
            L += [f"{ind}if delta_{k} >= 0.0 and t_{k} < best:", f"{ind}    owner = {k}", f"{ind}    best = t_{k}"]
    L.append(f"{ind}own[i] = owner")
    for k in visible:
        L += [f"{ind}tb_{k}[i] = t_{k}", f"{ind}qb_{k}[i] = q_{k}"]
    # each surface's span of the row, in a loop of its own so that the pass above vectorizes
    L += ["        for i in range(w):", f"{ind}o = own[i]"]
    for k in visible:
        L += [f"{ind}if o == {k}:", f"{ind}    hi_{k} = i", f"{ind}    lo_{k} = min(lo_{k}, i)"]
    return L


def _surface_pass(plan: Plan, exprs: dict, k: int) -> list[str]:
    """Pass 2 for surface k over its span of the row: branch-free, so numba/LLVM vectorizes it.

    Every pixel of the span is evaluated and only those surface k owns are
    stored, which is what the reference path's where-selection computes.
    """
    n = plan.n_spheres
    bits = max(1, n.bit_length())
    lights = sorted(plan.lights)
    shaded = sorted(plan.shaded_lights)
    ind = " " * 12
    # views of the span, indexed from 0: numba then emits no negative-index wraparound and LLVM vectorizes
    span = f"[lo_{k}:lo_{k} + m_{k}]"
    views = ("xs", f"tb_{k}", f"qb_{k}", "own", "R0", "R1", "R2", "CD", "FL")
    L = [f"        lo_{k} = max(lo_{k}, 0)", f"        m_{k} = max(hi_{k} + 1 - lo_{k}, 0)",
         *[f"        v_{a} = {a}{span}" for a in views],
         f"        for i in range(m_{k}):", f"{ind}x = v_xs[i]", f"{ind}t_{k} = v_tb_{k}[i]",
         f"{ind}q_{k} = v_qb_{k}[i]", f"{ind}undecided = False"]
    tests = [(l, b) for l in lights for b in range(n) if (k, l, b) in plan.shadow_tests]
    if tests:
        L += _block(list(exprs[f"point_{k}"]), ["px", "py", "pz"], ind, f"p{k}")
    cd = [f"{k + 1}"]
    for l in lights:
        L.append(f"{ind}lit_{l} = True")
        lx, ly, lz = (sym.name for sym in ex.light(l).params)
        for ll, b in tests:
            if ll != l:
                continue
            cx, cy, cz, r = (sym.name for sym in ex.sphere(b).params)
            L += [f"{ind}blocked, lit = stage1(px, py, pz, {lx}, {ly}, {lz}, {cx}, {cy}, {cz}, {r}, g, tiny_d, tiny_b)",
                  f"{ind}undecided = undecided | ((blocked | lit) ^ True)",
                  f"{ind}lit_{l} = lit_{l} & lit"]
        cd.append(f"({1 << (bits + l)} if lit_{l} else 0)")
    L += [f"{ind}r{c} = amb_{c}" for c in range(3)]
    if shaded:
        outs, names = [], []
        for l in shaded:
            outs += [exprs[f"mu_{k}_{l}"], exprs[f"spec_{k}_{l}"]]
            names += [f"mu_{l}", f"spec_{l}"]
        L += _block(outs, names, ind, f"t{k}")
        for l in shaded:
            L.append(f"{ind}dif = max(0.0, mu_{l})")
            L += [f"{ind}r{c} = r{c} + (col_{l}_{c} * (km_{k}_{c} * dif + ks * spec_{l}) if lit_{l} else 0.0)"
                  for c in range(3)]
    L += [f"{ind}mine = v_own[i] == {k}",
          *[f"{ind}v_R{c}[i] = r{c} if mine else v_R{c}[i]" for c in range(3)],
          f"{ind}v_CD[i] = ({' + '.join(cd)}) if mine else v_CD[i]",
          f"{ind}v_FL[i] = undecided if mine else v_FL[i]"]
    return L


def source(plan: Plan, shininess: float | None = None) -> str:
    """The kernel's Python source for a plan.

    Per row (bands of rows run on threads): a first pass takes every visible sphere's hit
    stage and the pixel's owner; then, per surface, a branch-free pass over
    the span of the row it owns evaluates the staged point, the Shadow
    Predicates and the light terms (the same CSE'd blocks as the reference
    path); a last pass clamps and stores.  An integral ``shininess`` is
    substituted before code generation, so the specular power compiles to
    multiplications instead of a pow() call.
    """
    exprs = derive(plan, ex.raw_root, "naive")
    if shininess is not None and float(shininess).is_integer() and 0 <= shininess <= 1024:
        n_s = sp.Integer(int(shininess))
        exprs = {k: (v.subs(ex.shininess, n_s) if hasattr(v, "subs") else v) for k, v in exprs.items()}
    params = [p.name for p in parameters(plan.n_spheres, plan.n_lights)]
    visible = sorted(plan.surfaces)
    head = ", ".join(["j0", "j1", "xs", "ys", *params, "mat", "col", "amb", "kd", "ks", "g", "tiny_d", "tiny_b",
                      "image", "code", "flag"])
    L = [f"# generated by renderers.fused; renderers/shadow.py {_shadow_module_digest()}",
         "import math", "import numba", "import numpy as np", "from renderers.shadow import stage1", "",
         "@numba.njit(nogil=True, cache=True, error_model='numpy')",
         f"def kernel({head}):", "    w = xs.shape[0]", *_constants(plan),
         "    for j in range(j0, j1):", "        y = ys[j]", "        own = np.empty(w, np.int32)",
         *[f"        R{c} = np.zeros(w)" for c in range(3)],
         "        CD = np.zeros(w, np.int32)", "        FL = np.zeros(w, np.bool_)"]
    for k in visible:
        L += [f"        tb_{k} = np.empty(w)", f"        qb_{k} = np.empty(w)", f"        lo_{k} = w",
              f"        hi_{k} = -1"]
    L += _hit_pass(plan, exprs)
    for k in visible:
        L += _surface_pass(plan, exprs, k)
    L += ["        for i in range(w):",
          *[f"            image[j, i, {c}] = min(max(R{c}[i], 0.0), 1.0)" for c in range(3)],
          "            code[j, i] = CD[i]", "            flag[j, i] = FL[i]", ""]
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
    amb = sh.ka * np.asarray(sh.ambient, dtype=np.float64)
    fixed = (*parameter_values(scene), mat, col, amb, float(sh.kd), float(sh.ks), FILTER_GAMMA, TINY_DELTA, TINY_DOT)
    compile_s = 0.0
    if not kernel.signatures:  # compile (or load) on one pixel, with the argument types of the real call
        kernel(0, 1, xs[:1].copy(), ys[:1].copy(), *fixed, np.empty((1, 1, 3)), np.empty((1, 1), np.int32),
               np.empty((1, 1), np.bool_))
        compile_s = time.perf_counter() - t0
    # the kernel releases the GIL: row bands run on a thread per core, several bands per thread because
    # the rows through the spheres cost more than the background rows
    height = ys.shape[0]
    bands = np.linspace(0, height, min(height, 8 * WORKERS) + 1).astype(int)
    jobs = [(int(a), int(b)) for a, b in pairwise(bands) if b > a]
    list(_pool().map(lambda band: kernel(*band, xs, ys, *fixed, image, code, flag), jobs))
    return compile_s


#: threads for the fused kernel: the cores this process may run on
WORKERS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@lru_cache(maxsize=1)
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=WORKERS, thread_name_prefix="symrender-fused")
