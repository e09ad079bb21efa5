"""The pinhole camera and the pixel grid (seed Cell 1).

The camera sits at E = (0, 0, e) and looks down -z.  Pixel (x, y) lies on the
plane z = 0 and its ray is E + t D with D = (x, y, -e).  The half-width of the
image plane is h = 1.25 e R / sqrt(e^2 - R^2), R the first sphere's radius, so
that sphere A's silhouette fills 80% of the frame when it sits at the origin.
Pixel centres:

    x_i = h (2 (i + 1/2) / W - 1),   y_j = h (1 - 2 (j + 1/2) / H),

row j = 0 at the top.  Every renderer takes its pixel centres from here, in
this exact floating-point order, so that their comparison is about shading and
visibility, never about where a pixel is.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidArgument
from .model import Scene


def pixel_x(h: float, i: int | np.ndarray, width: int) -> float | np.ndarray:
    return h * (2.0 * (i + 0.5) / width - 1.0)


def pixel_y(h: float, j: int | np.ndarray, height: int) -> float | np.ndarray:
    return h * (1.0 - 2.0 * (j + 0.5) / height)


def check_size(width: object, height: object) -> tuple[int, int]:
    """Validate an image size; raise :class:`InvalidArgument` naming the problem."""
    for label, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise InvalidArgument(f"image {label} must be a whole number of pixels, not {v!r}")
        if v <= 0:
            raise InvalidArgument(f"image {label} must be positive, not {v}")
    return int(width), int(height)  # type: ignore[call-overload]


def pixel_centres(scene: Scene, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """1-D arrays ``xs`` (length W) and ``ys`` (length H) of pixel centres."""
    h = scene.half_width
    xs = pixel_x(h, np.arange(width, dtype=np.float64), width)
    ys = pixel_y(h, np.arange(height, dtype=np.float64), height)
    return np.asarray(xs), np.asarray(ys)


def pixel_grid(scene: Scene, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """2-D arrays ``X, Y`` of shape (H, W)."""
    xs, ys = pixel_centres(scene, width, height)
    return np.meshgrid(xs, ys)


#: pixels per tile of the array renderers: bounds their temporaries (about 100 arrays of a tile each)
TILE_PIXELS = 1 << 18


def tiles_by_area(width: int, height: int, pixels: int = TILE_PIXELS):
    """Rectangles (j0, j1, i0, i1) covering the image, each of at most ``pixels`` pixels.

    Tiled by area, not by rows: a frame 30,000,000 pixels wide and 1 high is
    cut along its width too, so no temporary ever exceeds ``pixels`` elements.
    """
    side = max(1, int(pixels**0.5))
    cols = min(width, max(side, pixels // max(min(height, side), 1)))
    rows = max(1, pixels // cols)
    for j0 in range(0, height, rows):
        for i0 in range(0, width, cols):
            yield j0, min(height, j0 + rows), i0, min(width, i0 + cols)
