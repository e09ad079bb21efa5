"""The report's pictures (matplotlib, Agg): renders, differences, chambers, flips, masks, conics."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from renderers import Frame, Scene
from renderers.audit import boundaries
from renderers.formulas import expressions as ex
from renderers.formulas.chambers import chamber_colours, lit_of, surface_of
from renderers.scene.camera import pixel_grid

#: one colour per kind of boundary curve (renderers.audit.boundaries.KINDS)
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
    pixels are black.  The boundary curves (:mod:`renderers.audit.boundaries`), the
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
    """Cell 5(c): the shadow boundary as the zero contour of g (renderers.audit.boundaries), over the image."""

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


# ---------------------------------------------------------------------------------------
# Cell 6: derivatives
# ---------------------------------------------------------------------------------------


def _luminance(rgb: np.ndarray) -> np.ndarray:
    """The channels' sum: one signed number per pixel or point for a diverging colour scale."""
    return np.asarray(rgb).sum(axis=-1)


def _symmetric(values: np.ndarray) -> float:
    """A diverging scale's half-range: the 99th percentile of |values| (a few silhouette pixels, where the smooth
    part is unbounded like 1 / sqrt(distance), would otherwise wash out the rest), at least the smallest normal."""
    finite = np.abs(values[np.isfinite(values)])
    return float(max(np.percentile(finite, 99), np.finfo(np.float64).tiny)) if finite.size else 1.0


def derivative(d, title: str | None = None) -> bytes:
    """Cell 6's figure: the smooth part (sum of channels) on a diverging scale, and the boundary curves over the
    render, coloured by (I_+ - I_-) G_theta / |grad G| (the Dirac part's density along them)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(7.6, 3.7), dpi=100)
    smooth = _luminance(d.smooth)
    top = _symmetric(smooth)
    im = left.imshow(smooth, cmap="RdBu_r", vmin=-top, vmax=top, interpolation="nearest")
    fig.colorbar(im, ax=left, fraction=0.046, pad=0.03).ax.tick_params(labelsize=7)
    left.set_title(f"smooth part d I / d {d.parameter}", fontsize=9)
    right.imshow(np.nan_to_num(d.frame.image).mean(axis=-1), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    density = [_luminance(c.weight) for c in d.curves]
    peak = _symmetric(np.concatenate(density)) if density else 1.0
    from matplotlib.collections import LineCollection

    line = None
    for c, w in zip(d.curves, density, strict=True):
        segments = np.stack([c.points[:-1], c.points[1:]], axis=1)
        near = np.hypot(*(c.points[1:] - c.points[:-1]).T) < 2.0  # not across a gap where the curve was cut
        line = LineCollection(segments[near], cmap="PuOr_r", norm=plt.Normalize(-peak, peak), linewidths=2.0)
        line.set_array(0.5 * (w[:-1] + w[1:])[near])
        right.add_collection(line)
    if line is not None:
        fig.colorbar(line, ax=right, fraction=0.046, pad=0.03).ax.tick_params(labelsize=7)
    right.set_xlim(-0.5, d.frame.width - 0.5)
    right.set_ylim(d.frame.height - 0.5, -0.5)
    right.set_title("boundary curves, coloured by [I] v_n", fontsize=9)
    for ax in (left, right):
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=9)
    return _png(fig)


def swept(d, h: float, exact: np.ndarray | None = None) -> bytes:
    """Cell 6(b): the pixels whose chamber changes between theta and theta + h, predicted to first order (and,
    given, where the exact oracle's changes differ from the prediction)."""
    predicted = d.swept(h)
    img = np.nan_to_num(d.frame.image).mean(axis=-1)[..., None].repeat(3, axis=-1) * 0.6
    img[predicted] = (1.0, 0.55, 0.0)
    if exact is not None:
        img[exact & ~predicted] = (0.0, 0.8, 1.0)
        img[predicted & ~exact] = (1.0, 0.0, 1.0)
    return _show(img, f"swept pixels for {d.parameter} + {h:.3g} (orange)", None)


def transport_check(rows: list[dict]) -> bytes:
    """Check (c) on a window of boundary pixels: the derivative of the box-filtered image by finite differences
    of independently integrated pixel averages, against ``total``, and the point-sampled differences that miss
    the boundary part."""
    fig, ax = plt.subplots(figsize=(6.4, 3.4), dpi=100)
    n = np.arange(len(rows))
    ax.bar(n - 0.27, [r["fd_averages"] for r in rows], 0.27, label="FD of pixel averages (independent)",
           color="#4c72b0")
    ax.bar(n, [r["total"] for r in rows], 0.27, label="total = smooth average + boundary", color="#55a868")
    ax.bar(n + 0.27, [r["fd_points"] for r in rows], 0.27, label="FD of point samples", color="#c44e52")
    ax.axhline(0.0, color="black", lw=0.5)
    ax.set_xticks(n, [f"({r['pixel'][0]}, {r['pixel'][1]})" for r in rows], fontsize=7)
    ax.set_xlabel("pixel (row, column)", fontsize=8)
    ax.set_ylabel("d I / d theta, sum of channels", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, frameon=False)
    ax.set_title("check (c): the box-filtered image's derivative on the boundary window", fontsize=9)
    return _png(fig)


def overview(a: Frame, b: Frame) -> bytes:
    """One picture of the chapter's argument: the symbolic render, its chambers with the boundary curves they meet
    on, and where the numeric render differs (rounding inside, flips only on the curves)."""
    n, k = len(b.scene.spheres), len(b.scene.lights)
    d = ulps(a.image, b.image)
    flip = a.chambers != b.chambers
    fig, axes = plt.subplots(1, 3, figsize=(10.2, 3.6), dpi=100)
    axes[0].imshow(np.nan_to_num(b.image), interpolation="nearest")
    axes[0].set_title("symbolic render (certified shadows)", fontsize=9)
    axes[1].imshow(chamber_colours(b.chambers, n, k), interpolation="nearest")
    drawn = _draw_curves(axes[1], b, lw=0.7, colour="black")
    axes[1].set_title(f"chambers and their {len(drawn)} boundary curves", fontsize=9)
    shown = np.where(flip, np.nan, np.log2(np.maximum(d, 1.0)))
    axes[2].imshow(shown, cmap=plt.get_cmap("inferno").with_extremes(bad="white"), vmin=0.0, vmax=53.0,
                   interpolation="nearest")
    axes[2].set_title(f"|numeric - symbolic|: log2 ulps, flips white ({int(flip.sum())})", fontsize=9)
    for ax in axes:
        ax.axis("off")
    return _png(fig)


if __name__ == "__main__":  # python -m reports.figures docs/overview.png: the README's picture, from the renderers
    import sys
    from pathlib import Path

    from renderers import render

    size = 256
    Path(sys.argv[1]).write_bytes(overview(render(Scene.default(), size, method="numeric", shadow="roots"),
                                           render(Scene.default(), size)))
