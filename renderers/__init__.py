"""The runtime: scene -> renderer -> Frame -> census.

Public surface::

    from renderers import Scene, render, SceneError
    frame = render(Scene.default(), 256, method="numeric")
"""

from . import exact as _exact
from . import numeric as _numeric
from . import symbolic as _symbolic
from ._render import methods, register_method, render
from .camera import pixel_centres, pixel_grid
from .census import Census, OracleComparison, against_oracle, boundary_label, census
from .chambers import PALETTE_2x2, chamber_colours, light_bit, lit_of, surface_bits, surface_of
from .frame import Frame
from .scene import Effects, Light, Scene, SceneError, Shading, Sphere, Violation, check_assumptions

register_method("numeric-loop")(_numeric.render_loop)
register_method("numeric", ("shadow",))(_numeric.render_vectorized)
register_method("symbolic", ("assembly", "shadow", "plan", "cull", "backend"))(_symbolic.render_symbolic)
register_method("exact", ("progress",))(_exact.render_exact)

__all__ = [
    "Census",
    "Effects",
    "Frame",
    "Light",
    "OracleComparison",
    "PALETTE_2x2",
    "Scene",
    "SceneError",
    "Shading",
    "Sphere",
    "Violation",
    "against_oracle",
    "boundary_label",
    "census",
    "chamber_colours",
    "check_assumptions",
    "light_bit",
    "lit_of",
    "methods",
    "pixel_centres",
    "pixel_grid",
    "register_method",
    "render",
    "surface_bits",
    "surface_of",
]
