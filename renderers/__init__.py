"""The runtime: scene -> effects -> plan -> renderer -> Frame -> census.

Public surface::

    from renderers import Scene, render, census
    frame = render(Scene.default(), 256)                        # symbolic: the fused backend, certified shadows
    frame.image, frame.chambers, frame.backend, frame.effects.describe()
    ledger = census(render(Scene.default(), 256, method="numeric"), frame)
    d = derivative(Scene.default(), "B.center.x", 128)          # Cell 6: d.smooth, d.boundary, d.total, d.swept(h)

Building blocks for theorem modules and tools live in the submodules named in
``docs/extending.md`` (``renderers.algebra``, ``renderers.expressions``,
``renderers.shadow``, ``renderers.exact``, ...).

The names below are loaded on first use (PEP 562): ``import renderers`` and
``methods()`` cost no numba, sympy or mpmath, so the command line starts at once.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

#: each public name -> the submodule that defines it
_HOME = {
    "cache_problem": "_cache", "cache_root": "_cache",
    "DEFAULT_METHOD": "_render", "method_options": "_render", "methods": "_render", "register_method": "_render", "render": "_render",
    "Census": "_census", "OracleComparison": "_census", "against_oracle": "_census", "census": "_census",
    "PALETTE_2x2": "chambers", "chamber_colours": "chambers", "light_bit": "chambers", "lit_of": "chambers",
    "surface_of": "chambers",
    "Derivative": "derivatives", "derivative": "derivatives", "parameters": "derivatives",
    "InvalidArgument": "errors", "SceneError": "errors", "Violation": "errors",
    "Frame": "frame",
    "Effects": "scene", "Light": "scene", "Scene": "scene", "Shading": "scene", "Sphere": "scene",
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:
    from ._cache import cache_problem, cache_root
    from ._census import Census, OracleComparison, against_oracle, census
    from ._render import DEFAULT_METHOD, method_options, methods, register_method, render
    from .chambers import PALETTE_2x2, chamber_colours, light_bit, lit_of, surface_of
    from .derivatives import Derivative, derivative, parameters
    from .errors import InvalidArgument, SceneError, Violation
    from .frame import Frame
    from .scene import Effects, Light, Scene, Shading, Sphere

__all__ = [
    "DEFAULT_METHOD",
    "Census",
    "Derivative",
    "Effects",
    "Frame",
    "InvalidArgument",
    "Light",
    "OracleComparison",
    "PALETTE_2x2",
    "Scene",
    "SceneError",
    "Shading",
    "Sphere",
    "Violation",
    "against_oracle",
    "cache_problem",
    "cache_root",
    "census",
    "chamber_colours",
    "derivative",
    "light_bit",
    "lit_of",
    "method_options",
    "methods",
    "parameters",
    "register_method",
    "render",
    "surface_of",
]
