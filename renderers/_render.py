"""``render(scene, width, height, method=...)``: one entry point for every renderer."""

from __future__ import annotations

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
    return _METHODS[method](scene, width, height, **options)
