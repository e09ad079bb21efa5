"""What the symbolic renderer simulates: data, never code.

A :class:`Plan` is decided once per scene by :func:`renderers.effects.analysis.analyse`;
:class:`Tiles` once per frame size by :func:`renderers.symbolic.tiles.build`.  Both
backends of the symbolic renderer read the same plan and tiles and evaluate
the same generic, compiled-once functions over them, so nothing about a scene
(its numbers, its size, its culls) ever triggers a compile.

Indices are sphere and light indices in scene order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Plan:
    """The effects a scene calls for.

    * ``order``: every sphere, nearest-first by the camera's power
      |E - C|^2 - r^2, compared exactly (Theorem 3.3c: along any camera ray
      the first hit sphere in this order is the nearest one);
    * ``lights``: the enabled lights (each has a lit bit in the chamber code);
    * ``shaded``: the enabled lights whose colour is not (0, 0, 0);
    * ``specular``: ks != 0;
    * ``shadows``: rows (receiver, light, blocker), int32 (m, 3), sorted by
      receiver and light, the blockers of each (receiver, light) in the order a
      ray from the light meets them; a triple absent here has lit mask 1;
    * ``cull``: whether tiles keep only the surfaces and blockers that can
      matter there (False: every surface and every listed shadow in every tile).
    """

    order: tuple[int, ...]
    lights: tuple[int, ...]
    shaded: tuple[int, ...]
    specular: bool
    shadows: np.ndarray
    cull: bool = True

    def blockers(self, receiver: int, light: int) -> np.ndarray:
        """The blockers listed for (receiver, light), in order."""
        rows = self.shadows
        sel = (rows[:, 0] == receiver) & (rows[:, 1] == light)
        return rows[sel, 2]

    def with_shadows(self, rows) -> Plan:
        """The same plan with other shadow triples (for substitution experiments: [] lifts every shadow)."""
        arr = np.asarray(rows, dtype=np.int32).reshape(-1, 3)
        return Plan(self.order, self.lights, self.shaded, self.specular, arr, self.cull)


@dataclass(frozen=True, eq=False)
class Tiles:
    """Per-tile candidate lists for one frame size (compressed sparse rows).

    Tile ``t = ty * nx + tx`` covers columns ``tx * size ..`` and rows
    ``ty * size ..`` of the image.  Its candidate surfaces are
    ``surfaces[surface_ptr[t]:surface_ptr[t + 1]]``, nearest-first (a *slot*
    is a position in that array).  For slot ``s`` and the ``li``-th light of
    ``Plan.lights``, the candidate blockers are
    ``blockers[shadow_ptr[s * L + li]:shadow_ptr[s * L + li + 1]]`` with
    ``L = len(Plan.lights)``.
    """

    width: int
    height: int
    size: int
    nx: int
    ny: int
    surface_ptr: np.ndarray
    surfaces: np.ndarray
    shadow_ptr: np.ndarray
    blockers: np.ndarray

    @property
    def count(self) -> int:
        return self.nx * self.ny

    def bounds(self, t: int) -> tuple[int, int, int, int]:
        """Column and row ranges (i0, i1, j0, j1) of tile t, ends excluded."""
        tx, ty = t % self.nx, t // self.nx
        i0, j0 = tx * self.size, ty * self.size
        return i0, min(i0 + self.size, self.width), j0, min(j0 + self.size, self.height)

    def surfaces_of(self, t: int) -> np.ndarray:
        return self.surfaces[self.surface_ptr[t]:self.surface_ptr[t + 1]]
