"""The report's pictures (matplotlib, Agg): renders, differences, chambers, flips, masks, conics."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from renderers import Frame, Scene, chamber_colours, lit_of, surface_of
from renderers import expressions as ex
from renderers.camera import pixel_grid


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight", pad_inches=0.05)
    plt.close(fig)
    return buf.getvalue()


def _show(img: np.ndarray, title: str, overlay=None) -> bytes:
    fig, ax = plt.subplots(figsize=(3.6, 3.6), dpi=100)
    ax.imshow(img, interpolation="nearest")
    if overlay is not None:
        overlay(ax)
    ax.set_title(title, fontsize=9)
    ax.axis("off")
    return _png(fig)


def image(frame: Frame, title: str) -> bytes:
    return _show(np.nan_to_num(frame.image), title)


def difference(a: Frame, b: Frame) -> bytes:
    """|I_a - I_b| x 1e15, clipped to [0, 1]: black interior, bright boundary curves."""
    d = np.abs(np.nan_to_num(a.image) - np.nan_to_num(b.image)).max(axis=-1) * 1e15
    return _show(np.clip(d, 0.0, 1.0), "|numeric - symbolic| x 1e15", None)


def chambers(frame: Frame) -> bytes:
    n, k = len(frame.scene.spheres), len(frame.scene.lights)
    return _show(chamber_colours(frame.chambers, n, k), "chamber map")


def flips(a: Frame, b: Frame) -> bytes:
    img = np.nan_to_num(b.image).copy()
    mask = a.chambers != b.chambers
    img[mask] = 1.0
    return _show(img, f"flips in white ({int(mask.sum())})")


def penumbra(frame: Frame) -> bytes:
    """Lit by every light / by some (penumbra, the XOR for two lights) / by none (umbra)."""
    n, k = len(frame.scene.spheres), len(frame.scene.lights)
    surf = surface_of(frame.chambers, n) > 0
    count = sum(lit_of(frame.chambers, n, l) for l in range(k)) if k else np.zeros(frame.chambers.shape, int)
    out = np.zeros(frame.chambers.shape + (3,), dtype=np.uint8)
    out[surf & (count == k)] = (217, 77, 66)
    out[surf & (count > 0) & (count < k)] = (184, 134, 11)
    out[surf & (count == 0)] = (31, 58, 95)
    return _show(out, "lit / penumbra / umbra")


def conic_values(scene: Scene, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Delta_k on a grid, from the renderer's sympy expression (Theorem 3.4's conic)."""
    s = ex.sphere(k)
    delta = ex.camera_hit(s).delta
    f = sp.lambdify((ex.x, ex.y, ex.e, *s.params), delta, modules="numpy")
    sph = scene.spheres[k]
    return f(x, y, scene.e, *sph.center, sph.radius)


def silhouettes(frame: Frame) -> bytes:
    scene = frame.scene
    h, w = frame.chambers.shape
    x, y = pixel_grid(scene, w, h)

    def overlay(ax):
        colours = ["white", "yellow", "cyan", "lime", "magenta"]
        for k in range(len(scene.spheres)):
            vals = conic_values(scene, k, x, y)
            if np.nanmin(vals) < 0 < np.nanmax(vals):
                ax.contour(vals, levels=[0.0], colors=colours[k % len(colours)], linewidths=0.9)

    return _show(np.nan_to_num(frame.image), "silhouette conics Delta_k = 0 (Thm 3.4)", overlay)


def nan_support(frame: Frame) -> bytes:
    nan = np.isnan(frame.image).any(axis=-1)
    return _show(nan.astype(float), f"raw assembly: NaN support ({int(nan.sum())} px)")
