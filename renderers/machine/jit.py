"""numba for the runtime: one decorator, and a disk cache that can never go stale.

numba caches a compiled function by its own source file only: a kernel that
inlines a function from another file keeps its old machine code when that
file changes (numba's documented limitation; numba PR #8396 never merged).
Here every kernel of the runtime is cached in a folder named by the SHA-256
of all of ``renderers/**/*.py``, so any change to the runtime's sources moves
the cache and nothing stale is ever loaded.  The folder is
``$SYMRENDER_CACHE/numba/<digest>`` (default ``~/.cache/symbolic-rendering``).
The field-agnostic formulas of :mod:`renderers.formulas.algebra` and the generated
functions of ``renderers/formulas/generated.py`` are registered with numba
(``register_jitable``), so kernels call the very functions every other
arithmetic calls.  The cache folder is set only while this module's decorator runs, so other
libraries' numba caches are left where they are.

If the cache folder cannot be created (a read-only home, ``SYMRENDER_CACHE``
naming a file), kernels are compiled without a disk cache; the command line
refuses such a ``SYMRENDER_CACHE`` with a message (:func:`cache_problem`).  A
folder that exists but cannot be written (a shared, read-only cache) is read:
the kernels it holds are loaded, the others compiled in memory, with one
warning line.  Kernels are cached in that folder or nowhere: never in numba's
fallbacks, such as the package's own ``__pycache__``.

The cache is not trusted.  Every file this module writes there (numba's index
and data files) starts with the SHA-256 of the rest, written in one atomic
replace; a file that is truncated, overwritten or has a flipped bit fails the
check, and one that passes it but cannot be unpickled or rebuilt fails too.
Either is a miss: the kernel is compiled again and its entry rewritten, with
one warning line on stderr per file.  Machine code is only ever loaded from a
file whose checksum holds.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import pickle
import sys
from collections.abc import Callable, Iterator
from functools import cache
from pathlib import Path

import numba
from numba.core import config
from numba.core.caching import CompileResultCacheImpl, FunctionCache, IndexDataCacheFile, UserProvidedCacheLocator
from numba.extending import register_jitable

from ..formulas import algebra, generated
from .cache import cache_problem, cache_root

#: IEEE division and NaN as numpy does them; no fast-math, so nothing is contracted or reordered
OPTIONS = dict(nogil=True, error_model="numpy")


@cache
def source_digest() -> str:
    """The SHA-256 of every ``renderers/**/*.py``: the cache key of every kernel."""
    h = hashlib.sha256()
    package = Path(__file__).resolve().parents[1]
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode())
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


class Untrusted(OSError):
    """A cache file that fails its checksum, or cannot be read back: a miss (numba treats OSError on load so)."""


#: the files already warned about in this process: one line each
_WARNED: set[str] = set()


def _distrust(path: str, why: object) -> None:
    if path not in _WARNED:
        _WARNED.add(path)
        print(f"symrender: warning: the kernel cache entry {path} cannot be used ({why}); compiling it again",
              file=sys.stderr, flush=True)


def _unsaved(path: str, why: OSError) -> None:
    folder = os.path.dirname(path)
    if folder not in _WARNED:
        _WARNED.add(folder)
        print(f"symrender: warning: the kernel cache folder {folder} cannot be written ({why.strerror or why}); "
              "kernels it lacks are compiled in every process", file=sys.stderr, flush=True)


class _CheckedFile(IndexDataCacheFile):
    """numba's index and data files, each behind the SHA-256 of its bytes (see the module docstring)."""

    @contextlib.contextmanager
    def _open_for_write(self, filepath: str) -> Iterator[io.BytesIO]:
        buf = io.BytesIO()
        yield buf
        payload = buf.getvalue()
        try:
            with super()._open_for_write(filepath) as f:  # numba's own: a temporary file, then one atomic replace
                f.write(hashlib.sha256(payload).digest() + payload)
        except OSError as exc:  # a read-only cache: what it holds is still loaded, nothing new is kept
            _unsaved(filepath, exc)

    @staticmethod
    def _checked(path: str) -> bytes:
        with open(path, "rb") as f:
            raw = f.read()
        if len(raw) < 32 or hashlib.sha256(raw[32:]).digest() != raw[:32]:
            raise Untrusted(f"its checksum does not match its {len(raw)} bytes")
        return raw[32:]

    def _load_index(self) -> dict:
        try:
            f = io.BytesIO(self._checked(self._index_path))
            if pickle.load(f) != self._version:
                return {}
            stamp, overloads = pickle.loads(f.read())
        except FileNotFoundError:
            return {}
        except Exception as exc:  # damaged: any failure to read it back is a miss
            _distrust(self._index_path, exc)
            return {}
        return overloads if stamp == self._source_stamp else {}

    def _load_data(self, name: str):
        path = self._data_path(name)
        try:
            return pickle.loads(self._checked(path))
        except FileNotFoundError:
            raise
        except Exception as exc:
            _distrust(path, exc)
            raise Untrusted(str(exc)) from exc


class _OurFolder(UserProvidedCacheLocator):
    """The folder this module chose, and nothing else: never numba's fallbacks, such as the package's own
    ``__pycache__`` (keyed by one file's stamp, so stale after a change elsewhere, and inside the installation).
    A folder that exists but cannot be written is still read."""

    def ensure_cache_path(self) -> None:
        os.makedirs(self.get_cache_path(), exist_ok=True)


class _OurFolderOnly(CompileResultCacheImpl):
    _locator_classes = [_OurFolder]


class _CheckedCache(FunctionCache):
    """numba's per-function cache on :class:`_CheckedFile`, in our folder only; an entry that cannot be rebuilt
    is a miss too."""

    _impl_class = _OurFolderOnly

    def __init__(self, py_func: Callable) -> None:
        super().__init__(py_func)
        plain = self._cache_file
        self._cache_file = _CheckedFile(plain._cache_path, plain._index_name.removesuffix(".nbi"),
                                        plain._source_stamp)

    def _load_overload(self, sig, target_context):
        try:
            return super()._load_overload(sig, target_context)
        except Exception as exc:
            _distrust(self._cache_path, exc)
            return None


def jit(fn: Callable | None = None, **options) -> Callable:
    """``numba.njit`` with the runtime's options and its own disk cache (see the module docstring)."""

    def decorate(f: Callable) -> Callable:
        folder = _numba_cache_dir()
        saved = config.CACHE_DIR  # type: ignore[attr-defined]  # numba.config sets its attributes at import
        try:
            config.CACHE_DIR = folder or ""  # type: ignore[attr-defined]
            kernel = numba.njit(f, cache=False, **{**OPTIONS, **options})  # numba's own cache would fall back
            if folder is not None:
                try:
                    kernel._cache = _CheckedCache(kernel.py_func)  # type: ignore[attr-defined]  # numba's own slot
                except RuntimeError:  # no source file to key a cache on (a function typed at a prompt)
                    pass
            return kernel
        finally:
            config.CACHE_DIR = saved  # type: ignore[attr-defined]

    return decorate if fn is None else decorate(fn)
