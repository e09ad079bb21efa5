"""Helpers shared by the renderer tests: the interior tolerance, per pixel."""

from __future__ import annotations

import numpy as np

from renderers import Frame
from renderers.effects.rounding import shading_radius
from renderers.formulas.chambers import lit_of, surface_of
from renderers.scene.camera import pixel_grid


def interior_tolerance(frame: Frame) -> np.ndarray:
    """Per-pixel bound on |I - I_exact| for ``frame``'s own chambers (renderers.effects.rounding)."""
    scene = frame.scene
    n, k = len(scene.spheres), len(scene.lights)
    x, y = pixel_grid(scene, frame.width, frame.height)
    owner = surface_of(frame.chambers, n) - 1
    lit = np.stack([lit_of(frame.chambers, n, l) for l in range(k)], axis=-1).astype(bool) if k else \
        np.zeros(frame.chambers.shape + (0,), dtype=bool)
    return shading_radius(scene, x, y, owner, lit)


def decode(scene, code: int) -> str:
    """A chamber code in words: 'A lit by L1, L2' or 'background'."""
    n = len(scene.spheres)
    k = int(surface_of(code, n))
    if k == 0:
        return "background"
    lights = [scene.light_name(l) for l in range(len(scene.lights)) if lit_of(code, n, l)]
    return f"{scene.spheres[k - 1].name} lit by {', '.join(lights) or 'no light'}"


def describe_pixels(a: Frame, b: Frame, mask: np.ndarray, limit: int = 5) -> str:
    """The count and the first few pixels of a mask, with both frames' chambers decoded and their |dI|."""
    rows, cols = np.nonzero(mask)
    lines = [f"{rows.size} pixel(s); first {min(limit, rows.size)}:"]
    diff = np.abs(a.image - b.image).max(axis=-1)
    for j, i in list(zip(rows, cols, strict=True))[:limit]:
        lines.append(f"  (row {j}, col {i}): {a.method} {int(a.chambers[j, i])} = {decode(a.scene, a.chambers[j, i])}"
                     f"; {b.method} {int(b.chambers[j, i])} = {decode(b.scene, b.chambers[j, i])}; "
                     f"|dI| = {diff[j, i]:.3e}")
    return "\n".join(lines)


def assert_interior_agreement(a: Frame, b: Frame) -> float:
    """|I_a - I_b| <= rho_a + rho_b wherever the chambers agree; returns the worst ratio."""
    same = a.chambers == b.chambers
    diff = np.abs(a.image - b.image).max(axis=-1)
    tol = interior_tolerance(a) + interior_tolerance(b)
    bad = same & ~(diff <= tol)
    assert not bad.any(), ("interior pixels disagree beyond the rounding radius rho_a + rho_b: "
                           + describe_pixels(a, b, bad) + f"; tolerance there {tol[bad][0]:.3e}")
    ratio = diff[same] / np.maximum(tol[same], np.finfo(float).tiny)
    return float(ratio.max()) if ratio.size else 0.0


#: ulps between two pow() results: numpy's SIMD power is tested to 2 ulp (numpy's test_umath_accuracy),
#: glibc documents pow within 1 ulp on x86-64; their results differ by at most the sum
POW_ULPS = 3


def pow_tolerance(scene) -> float:
    """A bound on |I_a - I_b| for two renderers that perform the same operations but two different pow()s.

    Each specular term spec_l <= 1 may differ by POW_ULPS ulp(1), times ks c_l; each of the
    K + 1 additions into the colour may then round the two partial sums apart by one more
    ulp of the colour, which is at most ka max(ambient) + sum_l max(c_l) (kd max(m) + ks).
    """
    sh = scene.shading
    u = 2.0**-52
    lights = [li for li in scene.lights if li.enabled]
    m = max((max(s.material) for s in scene.spheres), default=0.0)
    colour = sh.ka * max(sh.ambient) + sum(max(li.color) * (sh.kd * m + sh.ks) for li in lights)
    return u * (POW_ULPS * sh.ks * sum(max(li.color) for li in lights) + (len(lights) + 1) * max(colour, 1.0))
