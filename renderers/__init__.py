"""The runtime: scene -> effects -> plan -> renderer -> Frame -> census.

Public surface::

    from renderers import Scene, render, census, derivative
    frame = render(Scene.default(), 256)                        # symbolic: the fused backend, certified shadows
    frame.image, frame.chambers, frame.backend, frame.effects.describe()
    ledger = census(render(Scene.default(), 256, method="numeric"), frame)
    d = derivative(Scene.default(), "B.center.x", 128)          # Cell 6: d.smooth, d.boundary, d.total, d.swept(h)

The stages, each a subpackage, in the order a frame passes them (each imports only those above it):

* :mod:`renderers.formulas`: each formula of the chapter once, for any arithmetic, and float64's error model;
* :mod:`renderers.machine`: what this machine gives a render: memory, cores, the compiled-kernel cache;
* :mod:`renderers.scene`: the scene model, its standing assumptions, the camera and the scale layouts;
* :mod:`renderers.effects`: which effects a scene calls for, the plan, the cull bounds and rounding radii;
* :mod:`renderers.predicates`: the shadow and camera-ray tests, and the exact oracle renderer;
* :mod:`renderers.numeric` and :mod:`renderers.symbolic`: the renderers, each giving a :class:`Frame`;
* :mod:`renderers.audit`: a frame against the exact oracle (the census) and the chamber boundaries;
* :mod:`renderers.derivatives`: Cell 6, the image's derivatives with visibility, and their quadrature.

``render`` (``renderers/_render.py``) is the pipeline read top-down: check the scene, check the memory,
normalize, and hand it to the method's renderer.  Theorem modules and tools import the building blocks
from their stage (``docs/extending.md``, ``docs/architecture.md``).

The names below are loaded on first use (PEP 562): ``import renderers`` and
``methods()`` cost no numba, sympy or mpmath, so the command line starts at once.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

#: each public name -> the module that defines it
_HOME = {
    "methods": "_render", "render": "_render",
    "Census": "audit.census", "census": "audit.census",
    "Derivative": "derivatives.image", "derivative": "derivatives.image",
    "InvalidArgument": "errors", "SceneError": "errors",
    "Frame": "frame",
    "Light": "scene.model", "Scene": "scene.model", "Sphere": "scene.model",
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
    from ._render import methods, render
    from .audit.census import Census, census
    from .derivatives.image import Derivative, derivative
    from .errors import InvalidArgument, SceneError
    from .frame import Frame
    from .scene.model import Light, Scene, Sphere

__all__ = ["Census", "Derivative", "Frame", "InvalidArgument", "Light", "Scene", "SceneError", "Sphere", "census",
           "derivative", "methods", "render"]
