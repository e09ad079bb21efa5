"""``render(scene, width, height, method=...)``: one entry point for every renderer."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from importlib import import_module
from typing import Any

from .errors import InvalidArgument
from .frame import Frame
from .machine.memory import check_memory
from .scene.camera import check_size
from .scene.model import Scene

#: the built-in methods: name -> (module, function, the options it takes).  A module is imported on the
#: method's first render, so asking what the methods are costs no numba, sympy or mpmath.
BUILTIN = {
    "numeric-loop": ("numeric.baseline", "render_loop", ()),
    "numeric": ("numeric.baseline", "render_vectorized", ("shadow",)),
    "symbolic": ("symbolic.renderer", "render_symbolic", ("assembly", "shadow", "plan", "cull", "backend", "threads")),
    "exact": ("predicates.exact", "render_exact", ("progress",)),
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
    check_memory(scene, width, height, cull=options.get("cull", True) is not False)
    frame = _renderer(method)(scene.normalized(), width, height, **options)
    return replace(frame, scene=scene)  # rendered at the exact power-of-two scale, reported as given


