"""Where the kernel cache lives, and why it cannot be used: no numba here, so the command line can ask at once."""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "SYMRENDER_CACHE"


def cache_root() -> Path:
    base = os.environ.get(CACHE_ENV) or os.path.join(os.path.expanduser("~"), ".cache", "symbolic-rendering")
    return Path(base)


def cache_problem() -> str | None:
    """Why the kernel cache cannot be used, or None."""
    root = cache_root()
    probe = root
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        return f"the kernel cache {str(root)!r} ({CACHE_ENV}) lies under {str(probe)!r}, which is a file, not a folder"
    if probe.is_dir() and not os.access(probe, os.W_OK | os.X_OK):
        return f"the kernel cache {str(root)!r} ({CACHE_ENV}) cannot be created: {str(probe)!r} is not writable"
    return None


def threads_problem() -> str | None:
    """Why numba would refuse the thread count the environment sets (NUMBA_NUM_THREADS), or None."""
    raw = os.environ.get("NUMBA_NUM_THREADS")
    if raw is None:
        return None
    try:
        ok = int(raw) > 0
    except ValueError:
        ok = False
    return None if ok else f"NUMBA_NUM_THREADS must be a whole number of threads above 0, not {raw!r}"
