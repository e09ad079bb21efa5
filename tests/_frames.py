"""Helpers shared by the renderer tests: the interior tolerance, per pixel."""

from __future__ import annotations

import numpy as np

from renderers import Frame, lit_of, surface_of
from renderers.camera import pixel_grid
from renderers.rounding import shading_radius


def interior_tolerance(frame: Frame) -> np.ndarray:
    """Per-pixel bound on |I - I_exact| for ``frame``'s own chambers (renderers.rounding)."""
    scene = frame.scene
    n, k = len(scene.spheres), len(scene.lights)
    x, y = pixel_grid(scene, frame.width, frame.height)
    owner = surface_of(frame.chambers, n) - 1
    lit = np.stack([lit_of(frame.chambers, n, l) for l in range(k)], axis=-1).astype(bool) if k else \
        np.zeros(frame.chambers.shape + (0,), dtype=bool)
    return shading_radius(scene, x, y, owner, lit)


def assert_interior_agreement(a: Frame, b: Frame) -> float:
    """|I_a - I_b| <= rho_a + rho_b wherever the chambers agree; returns the worst ratio."""
    same = a.chambers == b.chambers
    diff = np.abs(a.image - b.image).max(axis=-1)
    tol = 2.0 * interior_tolerance(a)
    bad = same & ~(diff <= tol)
    assert not bad.any(), (
        f"{int(bad.sum())} interior pixels disagree beyond the rounding radius; worst |dI| = "
        f"{diff[bad].max():.3e} against tolerance {tol[bad][np.argmax(diff[bad])]:.3e}")
    ratio = diff[same] / np.maximum(tol[same], np.finfo(float).tiny)
    return float(ratio.max()) if ratio.size else 0.0
