"""The report's pictures (matplotlib, Agg): renders, differences, chambers, flips, masks, conics."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from renderers import Frame, Scene, boundaries, chamber_colours, lit_of, surface_of
from renderers import expressions as ex
from renderers.camera import pixel_grid

#: one colour per kind of boundary curve (renderers.boundaries.KINDS)
CURVE_COLOURS = {"silhouette": "#9ecae1", "order": "#fdae6b", "shadow": "#a1d99b"}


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


def ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in units in the last place of the larger magnitude, the worst channel per pixel (NaN as 0)."""
    a, b = np.nan_to_num(a), np.nan_to_num(b)
    scale = np.spacing(np.maximum(np.maximum(np.abs(a), np.abs(b)), np.finfo(np.float64).tiny))
    return (np.abs(a - b) / scale).max(axis=-1)


#: the colour scale's top: a difference of the full intensity range at 1, 2^53 ulps
ULPS_TOP = 2.0**53


def _draw_curves(ax, frame: Frame, kinds=boundaries.KINDS, lw: float = 0.6, colour: str | None = None) -> list[str]:
    """The frame's boundary curves of the given kinds as zero contours; returns the labels drawn."""
    drawn = []
    for curve in boundaries.curves(frame):
        if curve.kind in kinds and boundaries.crosses(curve.values):
            ax.contour(np.ma.masked_invalid(curve.values), levels=[0.0], colors=colour or CURVE_COLOURS[curve.kind],
                       linewidths=lw)
            drawn.append(curve.label)
    return drawn


def difference(a: Frame, b: Frame) -> bytes:
    """|I_a - I_b| in ulps on a log scale (1 to 2^53) with its colour bar, flips in white.

    Where the chambers agree the renderers evaluate one expression two ways,
    so the difference is rounding: a few to a few hundred ulps, the dark end
    of the scale; a pixel whose chamber differs is painted white.  Identical
    pixels are black.  The boundary curves (:mod:`renderers.boundaries`), the
    only places where flips can happen, are drawn as thin white lines: the
    chapter's "black interior, white curves", traced from the zero sets rather
    than found by an edge detector.
    """
    from matplotlib.colors import LogNorm

    d = ulps(a.image, b.image)
    flip = a.chambers != b.chambers
    agree = ~flip
    shown = np.ma.masked_where(flip | (d < 1.0), np.maximum(d, 1.0))
    cmap = plt.get_cmap("inferno").with_extremes(bad="black")
    fig, ax = plt.subplots(figsize=(4.3, 3.6), dpi=100)
    ax.set_facecolor("black")
    im = ax.imshow(shown, cmap=cmap, norm=LogNorm(vmin=1.0, vmax=ULPS_TOP), interpolation="nearest")
    white = np.zeros(flip.shape + (4,))
    white[flip] = (1.0, 1.0, 1.0, 1.0)
    ax.imshow(white, interpolation="nearest")
    _draw_curves(ax, b, lw=0.5, colour="white")
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    bar.set_label("ulps (log)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    worst = float(d[agree].max()) if agree.any() else 0.0
    ax.set_title(f"|numeric - symbolic| in ulps; white: boundary curves, flips ({int(flip.sum())} px)\n"
                 f"where chambers agree: median {float(np.median(d[agree])) if agree.any() else 0:.0f}, "
                 f"max {worst:.0f} ulps", fontsize=8)
    ax.axis("off")
    return _png(fig)


def chambers(frame: Frame) -> bytes:
    n, k = len(frame.scene.spheres), len(frame.scene.lights)
    return _show(chamber_colours(frame.chambers, n, k), "chamber map")


def flips(a: Frame, b: Frame) -> bytes:
    img = np.nan_to_num(b.image).copy()
    mask = a.chambers != b.chambers
    img[mask] = 1.0
    return _show(img, f"flips in white ({int(mask.sum())})")


def penumbra(frame: Frame) -> bytes:
    """Cell 5(b): lit by every light / by some (penumbra, the XOR for two lights) / by none, with pixel counts."""
    n = len(frame.scene.spheres)
    lights = [l for l, li in enumerate(frame.scene.lights) if li.enabled]
    surf = surface_of(frame.chambers, n) > 0
    count = sum((lit_of(frame.chambers, n, l) for l in lights), np.zeros(frame.chambers.shape, dtype=np.int64))
    out = np.zeros(frame.chambers.shape + (3,), dtype=np.uint8)
    out[surf & (count == len(lights))] = (217, 77, 66)
    out[surf & (count > 0) & (count < len(lights))] = (184, 134, 11)
    out[surf & (count == 0)] = (31, 58, 95)
    rows = boundaries.penumbra_census(frame)
    counts = "; ".join(f"{r['surface']}: {r['lit_by_all']} lit, {r['penumbra']} penumbra, {r['umbra']} umbra"
                       for r in rows)
    return _show(out, f"lit / penumbra (XOR) / umbra, pixels\n{counts}")


def shadow_boundary(frame: Frame) -> bytes:
    """Cell 5(c): the shadow boundary as the zero contour of g (renderers.boundaries), over the image."""

    def overlay(ax):
        drawn = _draw_curves(ax, frame, kinds=("shadow",), lw=1.0)
        ax.text(2, frame.height - 3, "\n".join(drawn) or "no shadow boundary", color="white", fontsize=6,
                va="bottom")

    return _show(np.nan_to_num(frame.image), "shadow boundary: zero contour of g (Cell 5c)", overlay)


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
