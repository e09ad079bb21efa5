"""The report's "Derivatives" section: Cell 6 on the chapter scene, with its checks measured in this run.

* the smooth part against central differences of the numeric renderer at interior pixels (the target,
  "about 1e-6 relative", measured);
* the swept pixels for a step, against the exact oracle's chamber changes (Cell 6(b));
* on the window of pixels with the largest boundary part: theorem 3.C6's check (c), ``total`` against
  differences of the pixel averages integrated independently, within its a posteriori tolerance, and what
  differences of point samples give there instead (they see the boundary part only through a flip, as
  [I] / (2 h), or not at all).
"""

from __future__ import annotations

import numpy as np

from renderers import Scene, render
from renderers.derivatives import image as dv
from theorems import oracles
from theorems.boundary_transport import AVERAGE_STEP, Case, fd_step, interior_pixels, transport_reference

from . import figures

#: the parameter differentiated (the chapter's Cell 6: the blocker's x)
PARAMETER = "B.center.x"
#: the sweep's step, in the parameter's units: a few pixels' motion at the report's sizes
SWEEP = 0.02
#: boundary pixels in the window of check (c)
WINDOW = 6


def smooth_against_numeric(scene: Scene, d: dv.Derivative) -> dict:
    """Relative error of ``smooth`` against central differences of ``render(method="numeric")``."""
    n = d.frame.width
    v = dv.value_of(scene, PARAMETER)
    h = fd_step(scene, PARAMETER)
    frames = [render(dv.moved(scene, PARAMETER, v + s * h), n, method="numeric") for s in (1, -1)]
    fd = (frames[0].image - frames[1].image) / (2 * h)
    inside = interior_pixels([d.frame.chambers] + [f.chambers for f in frames])
    # relative to each pixel's largest channel where that is at least 1% of the frame's largest
    scale = np.abs(fd).max(axis=-1)
    big = inside & (scale >= 0.01 * scale[inside].max(initial=0.0)) & (scale > 0)
    rel = np.abs(d.smooth - fd).max(axis=-1)[big] / scale[big]
    return {"pixels": int(rel.size), "step": h, "median_relative": float(np.median(rel)) if rel.size else None,
            "max_relative": float(rel.max()) if rel.size else None}


def swept_against_exact(scene: Scene, d: dv.Derivative) -> tuple[dict, np.ndarray]:
    n = d.frame.width
    later = dv.moved(scene, PARAMETER, dv.value_of(scene, PARAMETER) + SWEEP)
    before, after = oracles.chambers(scene, n, n), oracles.chambers(later, n, n)
    exact = before.codes != after.codes
    predicted = d.swept(SWEEP)
    unsure = dv.ambiguous(scene, PARAMETER, n, n, SWEEP)
    left = int(before.exact.sum() + after.exact.sum())
    return {"step": SWEEP, "predicted": int(predicted.sum()), "exact": int(exact.sum()),
            "decided_by": {oracles.INTERVAL_STAGE: 2 * n * n - left, oracles.EXACT_STAGE: left},
            "disagree": int((predicted != exact).sum()), "disagree_outside_ambiguous": int(((predicted != exact)
                                                                                            & ~unsure).sum()),
            "ambiguous": int(unsure.sum())}, exact


def transport_window(scene: Scene, d: dv.Derivative) -> list[dict]:
    """Check (c) of theorem 3.C6 on the frame's WINDOW pixels with the largest boundary part, with its own
    reference and a posteriori tolerance, and the point-sampled differences beside them."""
    n = d.frame.width
    size = np.abs(d.boundary).sum(axis=-1)
    order = np.argsort(size.ravel())[::-1][:WINDOW]
    pixels = [(int(k // n), int(k % n)) for k in order if size.ravel()[k] > 0]
    reference, tol = transport_reference(Case(scene, PARAMETER), d, pixels)
    v = dv.value_of(scene, PARAMETER)
    h = fd_step(scene, PARAMETER, AVERAGE_STEP)  # transport_reference's
    points = (render(dv.moved(scene, PARAMETER, v + h), n, method="symbolic").image
              - render(dv.moved(scene, PARAMETER, v - h), n, method="symbolic").image) / (2 * h)
    rows = []
    for (j, i), ref, t in zip(pixels, reference, tol, strict=True):
        total = d.total[j, i]
        rows.append({"pixel": [j, i], "fd_averages": float(ref.sum()), "total": float(total.sum()),
                     "boundary": float(d.boundary[j, i].sum()), "fd_points": float(points[j, i].sum()),
                     "total_error": float(np.abs(total - ref).max()), "tolerance": float(t[np.argmax(np.abs(total - ref))]),
                     "within": bool((np.abs(total - ref) <= t).all()),
                     "points_error": float(np.abs(points[j, i] - ref).max())})
    return rows


def section(size: int, fig_dir, progress) -> dict:
    scene = Scene.default()
    progress(f"derivatives: d/d {PARAMETER} at {size}^2")
    d = dv.derivative(scene, PARAMETER, size)
    progress("derivatives: checks against finite differences and the exact oracle")
    smooth = smooth_against_numeric(scene, d)
    sweep, exact = swept_against_exact(scene, d)
    window = transport_window(scene, d)
    names = {"derivative": "derivative.png", "swept": "derivative_swept.png", "transport": "derivative_check.png"}
    (fig_dir / names["derivative"]).write_bytes(figures.derivative(d))
    (fig_dir / names["swept"]).write_bytes(figures.swept(d, SWEEP, exact))
    (fig_dir / names["transport"]).write_bytes(figures.transport_check(window))
    kinds: dict[str, int] = {}
    for c in d.curves:
        kinds[c.kind] = kinds.get(c.kind, 0) + 1
    return {"parameter": PARAMETER, "size": size, "curves": kinds, "smooth_vs_numeric": smooth, "swept": sweep,
            "window": window, "figures": {k: f"figures/{v}" for k, v in names.items()}}
