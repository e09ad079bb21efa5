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
