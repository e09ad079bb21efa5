"""``render(scene, width, height, method=...)``: one entry point for every renderer."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from .camera import check_size
from .frame import Frame
from .scene import Scene, SceneError

_METHODS: dict[str, Callable[..., Frame]] = {}
_OPTIONS: dict[str, frozenset[str]] = {}


def register_method(name: str, options: tuple[str, ...] = ()) -> Callable[[Callable[..., Frame]], Callable[..., Frame]]:
    def deco(fn: Callable[..., Frame]) -> Callable[..., Frame]:
        _METHODS[name] = fn
        _OPTIONS[name] = frozenset(options)
        return fn

    return deco


def methods() -> tuple[str, ...]:
    """The renderer names ``render`` accepts."""
    return tuple(_METHODS)


def render(scene: Scene, width: int, height: int | None = None, *, method: str = "numeric",
           **options: Any) -> Frame:
    """Render ``scene`` at ``width`` x ``height`` (square when height is None).

    Raises :class:`SceneError` for a scene that breaks a standing assumption,
    a bad size, an unknown method or an option the method does not take.
    """
    if not isinstance(scene, Scene):
        raise SceneError(f"render needs a Scene, not {type(scene).__name__}")
    width, height = check_size(width, width if height is None else height)
    if method not in _METHODS:
        raise SceneError(f"unknown render method {method!r}; choose one of {', '.join(_METHODS)}")
    unknown = set(options) - _OPTIONS[method]
    if unknown:
        allowed = ", ".join(sorted(_OPTIONS[method])) or "none"
        raise SceneError(f"method {method!r} takes no option {', '.join(sorted(unknown))} (its options: {allowed})")
    scene.check()
    check_memory(width, height)
    return _METHODS[method](scene, width, height, **options)


#: bytes per pixel of a frame: the float64 image (24) and the int32 chamber map (4)
FRAME_BYTES_PER_PIXEL = 28
#: working memory beyond the frame: tiles of the array renderers, the fused kernel's flags, the interpreter
WORKING_BYTES = 512 << 20


def available_memory() -> int:
    """Bytes the machine can give now (MemAvailable), or its physical memory where that is unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def check_memory(width: int, height: int) -> None:
    """Refuse, before any work, a frame that cannot fit in memory."""
    need = width * height * FRAME_BYTES_PER_PIXEL + WORKING_BYTES
    have = available_memory()
    if need > have:
        raise SceneError(f"a {width} x {height} frame needs about {need / 2**30:.1f} GiB "
                         f"({FRAME_BYTES_PER_PIXEL} bytes a pixel plus working memory) but only "
                         f"{have / 2**30:.1f} GiB is available")
