"""``render(scene, width, height, method=...)``: one entry point for every renderer."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from importlib import import_module
from pathlib import Path
from typing import Any

from .camera import check_size
from .errors import InvalidArgument
from .frame import Frame
from .scene import Scene

#: the built-in methods: name -> (module, function, the options it takes).  A module is imported on the
#: method's first render, so asking what the methods are costs no numba, sympy or mpmath.
BUILTIN = {
    "numeric-loop": ("numeric", "render_loop", ()),
    "numeric": ("numeric", "render_vectorized", ("shadow",)),
    "symbolic": ("symbolic", "render_symbolic", ("assembly", "shadow", "plan", "cull", "backend")),
    "exact": ("exact", "render_exact", ("progress",)),
}
#: the method ``render`` uses when none is named: the fused kernel where numba is present, certified shadows
DEFAULT_METHOD = "symbolic"
_METHODS: dict[str, Callable[..., Frame]] = {}
_OPTIONS: dict[str, frozenset[str]] = {name: frozenset(opts) for name, (_, _, opts) in BUILTIN.items()}


def register_method(name: str, options: tuple[str, ...] = ()) -> Callable[[Callable[..., Frame]], Callable[..., Frame]]:
    def deco(fn: Callable[..., Frame]) -> Callable[..., Frame]:
        _METHODS[name] = fn
        _OPTIONS[name] = frozenset(options)
        return fn

    return deco


def methods() -> tuple[str, ...]:
    """The renderer names ``render`` accepts."""
    return tuple(_OPTIONS)


def method_options(method: str) -> frozenset[str]:
    """The options a method takes."""
    return _OPTIONS[method]


def _renderer(method: str) -> Callable[..., Frame]:
    if method not in _METHODS:
        module, function, _ = BUILTIN[method]
        _METHODS[method] = getattr(import_module(f"{__package__}.{module}"), function)
    return _METHODS[method]


def render(scene: Scene, width: int, height: int | None = None, *, method: str = DEFAULT_METHOD,
           **options: Any) -> Frame:
    """Render ``scene`` at ``width`` x ``height`` (square when height is None).

    Raises :class:`~renderers.errors.SceneError` for a scene that breaks a
    standing assumption and :class:`~renderers.errors.InvalidArgument` for a
    bad size, an unknown method, an option the method does not take, or a
    frame that cannot fit in memory.
    """
    if not isinstance(scene, Scene):
        raise InvalidArgument(f"render needs a renderers.Scene, not {type(scene).__name__}")
    width, height = check_size(width, width if height is None else height)
    if not isinstance(method, str) or method not in _OPTIONS:
        raise InvalidArgument(f"unknown render method {method!r}; choose one of {', '.join(_OPTIONS)}")
    unknown = set(options) - _OPTIONS[method]
    if unknown:
        allowed = ", ".join(sorted(_OPTIONS[method])) or "none"
        raise InvalidArgument(f"method {method!r} takes no option {', '.join(sorted(unknown))} (its options: {allowed})")
    scene.check()
    check_memory(width, height)
    frame = _renderer(method)(scene.normalized(), width, height, **options)
    return replace(frame, scene=scene)  # rendered at the exact power-of-two scale, reported as given


#: bytes per pixel of a frame: the float64 image (24), the int64 chamber map (8), the fused kernel's flag (1)
FRAME_BYTES_PER_PIXEL = 33
#: working memory beyond the frame: tiles of the array renderers, the tile lists, the interpreter
WORKING_BYTES = 512 << 20


def cgroup_limit(proc: Path = Path("/proc/self/cgroup"), root: Path = Path("/sys/fs/cgroup")) -> int | None:
    """The memory this process's control group may still use (cgroup v2, else v1), or None for no limit."""
    try:
        line = proc.read_text().splitlines()
    except OSError:
        return None
    for entry in line:
        parts = entry.split(":", 2)
        if len(parts) != 3:
            continue
        rel = parts[2].lstrip("/")
        if parts[1] == "":  # v2
            base = root / rel
            limit, used = base / "memory.max", base / "memory.current"
        elif "memory" in parts[1].split(","):  # v1
            base = root / "memory" / rel
            limit, used = base / "memory.limit_in_bytes", base / "memory.usage_in_bytes"
        else:
            continue
        try:
            raw = limit.read_text().strip()
            if raw == "max":
                return None
            cap = int(raw)
            now = int(used.read_text().strip()) if used.exists() else 0
        except (OSError, ValueError):
            continue
        if cap >= 1 << 60:  # v1 writes "no limit" as a huge number
            return None
        return max(cap - now, 0)
    return None


def available_memory() -> int:
    """Bytes this process can get now: the machine's MemAvailable, within its control group's limit."""
    have = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    have = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if have is None:
        try:
            have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            have = 1 << 62
    limit = cgroup_limit()
    return have if limit is None else min(have, limit)


def check_memory(width: int, height: int) -> None:
    """Refuse, before any work, a frame that cannot fit in memory."""
    need = width * height * FRAME_BYTES_PER_PIXEL + WORKING_BYTES
    have = available_memory()
    if need > have:
        raise InvalidArgument(f"a {width} x {height} frame needs about {need / 2**30:.1f} GiB "
                              f"({FRAME_BYTES_PER_PIXEL} bytes a pixel plus working memory) but only "
                              f"{have / 2**30:.1f} GiB is available to this process")
