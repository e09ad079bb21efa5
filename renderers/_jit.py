"""numba for the runtime: one decorator, and a disk cache that can never go stale.

numba caches a compiled function by its own source file only: a kernel that
inlines a function from another file keeps its old machine code when that
file changes (numba's documented limitation; numba PR #8396 never merged).
Here every kernel of the runtime is cached in a folder named by the SHA-256
of all of ``renderers/*.py``, so any change to the runtime's sources moves
the cache and nothing stale is ever loaded.  The folder is
``$SYMRENDER_CACHE/numba/<digest>`` (default ``~/.cache/symbolic-rendering``).
The field-agnostic formulas of :mod:`renderers.algebra` and the generated
functions of ``renderers/generated.py`` are registered with numba
(``register_jitable``), so kernels call the very functions every other
arithmetic calls.  The cache folder is set only while this module's decorator runs, so other
libraries' numba caches are left where they are.

If the cache folder cannot be created (a read-only home, ``SYMRENDER_CACHE``
naming a file), kernels are compiled without a disk cache; the command line
refuses such a ``SYMRENDER_CACHE`` with a message (:func:`cache_problem`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from functools import cache
from pathlib import Path

import numba
from numba.core import config
from numba.extending import register_jitable

from . import algebra, generated
from ._cache import cache_problem, cache_root

#: IEEE division and NaN as numpy does them; no fast-math, so nothing is contracted or reordered
OPTIONS = dict(nogil=True, error_model="numpy")


@cache
def source_digest() -> str:
    """The SHA-256 of every ``renderers/*.py``: the cache key of every kernel."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:20]


@cache
def _numba_cache_dir() -> str | None:
    if cache_problem() is not None:
        return None
    path = cache_root() / "numba" / source_digest()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return str(path)


def _register(module) -> None:
    """Let jitted code call the module's functions, which stay plain Python for every other arithmetic."""
    for name in getattr(module, "JITABLE", ()):
        register_jitable(getattr(module, name))


_register(algebra)
_register(generated)


def jit(fn: Callable | None = None, **options) -> Callable:
    """``numba.njit`` with the runtime's options and its own disk cache (see the module docstring)."""

    def decorate(f: Callable) -> Callable:
        folder = _numba_cache_dir()
        saved = config.CACHE_DIR  # type: ignore[attr-defined]  # numba.config sets its attributes at import
        try:
            config.CACHE_DIR = folder or ""  # type: ignore[attr-defined]
            try:
                return numba.njit(f, cache=folder is not None, **{**OPTIONS, **options})
            except RuntimeError:  # no source file to key a cache on (a function typed at a prompt)
                return numba.njit(f, cache=False, **{**OPTIONS, **options})
        finally:
            config.CACHE_DIR = saved  # type: ignore[attr-defined]

    return decorate if fn is None else decorate(fn)
