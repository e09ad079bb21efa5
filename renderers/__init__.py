"""The runtime: scene -> effects -> plan -> renderer -> Frame -> census.

Public surface::

    from renderers import Scene, render, census
    frame = render(Scene.default(), 256, method="symbolic")     # the fused backend, certified shadows
    frame.image, frame.chambers, frame.backend, frame.effects.describe()
    ledger = census(render(Scene.default(), 256, method="numeric"), frame)
    d = derivative(Scene.default(), "B.center.x", 128)          # Cell 6: d.smooth, d.boundary, d.total, d.swept(h)

Building blocks for theorem modules and tools live in the submodules named in
``docs/extending.md`` (``renderers.algebra``, ``renderers.expressions``,
``renderers.shadow``, ``renderers.exact``, ...).
"""

from . import exact as _exact
from . import numeric as _numeric
from . import symbolic as _symbolic
from ._jit import cache_problem, cache_root
from ._render import method_options, methods, register_method, render
from .census import Census, OracleComparison, against_oracle, census
from .chambers import PALETTE_2x2, chamber_colours, light_bit, lit_of, surface_of
from .derivatives import Derivative, derivative, parameters
from .errors import InvalidArgument, SceneError, Violation
from .frame import Frame
from .scene import Effects, Light, Scene, Shading, Sphere

register_method("numeric-loop")(_numeric.render_loop)
register_method("numeric", ("shadow",))(_numeric.render_vectorized)
register_method("symbolic", ("assembly", "shadow", "plan", "cull", "backend"))(_symbolic.render_symbolic)
register_method("exact", ("progress",))(_exact.render_exact)

__all__ = [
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
