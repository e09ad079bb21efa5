"""Where chambers meet: the boundary curves as zero sets of the renderers' own quantities (Cells 5(b), 5(c)).

Every boundary between two chambers in the image plane lies on one of three
kinds of algebraic curve (the chapter's §4, "the difference canvas draws the
silhouettes and shadow boundaries"):

* ``silhouette``: Delta_k = 0, where the camera ray grazes sphere k
  (Theorem 3.4's conic);
* ``order``: t_i = t_j, where two spheres' near roots meet (Theorem 3.3 says
  that for disjoint spheres this curve never crosses a pixel both hit);
* ``shadow``: the boundary of the Shadow Predicate's region on a receiver,
  for one light and one blocker.

The shadow region {Delta_s >= 0, b2 < 0, a2 + b2 > 0} is a semialgebraic set
with three defining signs, so its boundary is the zero set of the continuous
function

    g = min(Delta_s / s^2, -b2 / s, (a2 + b2) / s),   s = |P - C|^2 + a2 + r^2,

positive exactly where the segment is blocked (each term is homogeneous of
degree 0, so g does not depend on the scene's scale).  Its zero contour is the
shadow boundary that Cell 5(c) traces: drawn from the same stable terms the
certified predicate computes (:func:`renderers.predicates.shadow.stable_terms`), at the
hit points the camera quadratic gives (:func:`renderers.predicates.visibility.near_root`).

:func:`penumbra_census` counts Cell 5(b)'s penumbra: on each surface, the
pixels lit by every light, by some (for two lights, the XOR of the lit masks)
and by none.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..formulas import algebra
from ..formulas.chambers import lit_of, surface_of
from ..frame import Frame
from ..predicates import shadow, visibility
from ..scene.camera import pixel_grid
from ..scene.model import Scene

KINDS = ("silhouette", "order", "shadow")


class Curve(NamedTuple):
    """One boundary curve: its kind, what it involves, and its defining function on the pixel grid.

    ``values`` is (H, W), NaN where the curve's function is undefined (off the
    receiver for a shadow curve, outside either sphere for an order curve); the
    curve is its zero contour.  ``spheres`` and ``light`` name what it involves
    (for a shadow curve: receiver, blocker and the light's index).
    """

    kind: str
    label: str
    spheres: tuple[int, ...]
    light: int | None
    values: np.ndarray


def _near_t(scene: Scene, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    s = scene.spheres[k]
    return visibility.near_root(scene.e, x, y, np.asarray(s.center, dtype=float), s.radius)


def silhouette(scene: Scene, k: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Delta_k at the pixel centres (x, y): the camera ray's discriminant against sphere k."""
    s = scene.spheres[k]
    return algebra.discriminant(algebra.camera_quadratic(scene.e, x, y, s.center, s.radius))


def order(scene: Scene, i: int, j: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """t_i - t_j where the camera ray hits both spheres, NaN elsewhere."""
    return _near_t(scene, i, x, y) - _near_t(scene, j, x, y)


def shadow_field(scene: Scene, receiver: int, light: int, blocker: int, x: np.ndarray, y: np.ndarray,
                 visible: np.ndarray | None = None) -> np.ndarray:
    """g = min(Delta_s / s^2, -b2 / s, (a2 + b2) / s) at the receiver's hit points: > 0 where blocked.

    NaN where the camera ray misses the receiver, or where ``visible`` (a
    boolean (H, W) mask, e.g. the frame's surface map) is False.
    """
    t = _near_t(scene, receiver, x, y)
    p = np.stack(algebra.hit_point(scene.e, x, y, t), axis=-1)
    b = scene.spheres[blocker]
    c = np.asarray(b.center, dtype=float)
    lpos = np.asarray(scene.lights[light].position, dtype=float)
    with np.errstate(invalid="ignore"):
        vals, _errs = shadow.stable_terms(np.nan_to_num(p), lpos, c, b.radius)
        f = p - c
        d = lpos - p
        s = (f * f).sum(axis=-1) + (d * d).sum(axis=-1) + b.radius * b.radius
        g = np.minimum(vals[..., 0] / (s * s), np.minimum(-vals[..., 1] / s, vals[..., 2] / s))
    g[np.isnan(t)] = np.nan
    if visible is not None:
        g[~visible] = np.nan
    return g


def curves(frame: Frame) -> list[Curve]:
    """Every boundary curve of the frame's scene on its pixel grid, shadow curves on the visible receiver only."""
    scene = frame.scene
    x, y = pixel_grid(scene, frame.width, frame.height)
    n = len(scene.spheres)
    surf = surface_of(frame.chambers, n)
    out = [Curve("silhouette", f"Delta_{scene.spheres[k].name} = 0", (k,), None, silhouette(scene, k, x, y))
           for k in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            out.append(Curve("order", f"t_{scene.spheres[i].name} = t_{scene.spheres[j].name}", (i, j), None,
                             order(scene, i, j, x, y)))
    if scene.effects.shadows:
        for l, li in enumerate(scene.lights):
            if not li.enabled:
                continue
            for k in range(n):
                for j in range(n):
                    if j != k:
                        g = shadow_field(scene, k, l, j, x, y, visible=surf == k + 1)
                        out.append(Curve("shadow", f"{scene.light_name(l)}: {scene.spheres[j].name} on "
                                         f"{scene.spheres[k].name}", (k, j), l, g))
    return out


def crosses(values: np.ndarray) -> bool:
    """Whether the function changes sign on the grid (so its zero contour is drawn)."""
    finite = values[np.isfinite(values)]
    return bool(finite.size) and float(finite.min()) < 0.0 < float(finite.max())


def penumbra_census(frame: Frame) -> list[dict]:
    """Cell 5(b): per surface, pixels lit by every light, by some (penumbra) and by none (umbra).

    Only the lights the scene enables count; for two lights "some" is the XOR
    of the two lit masks.
    """
    scene = frame.scene
    n = len(scene.spheres)
    lights = [l for l, li in enumerate(scene.lights) if li.enabled]
    surf = surface_of(frame.chambers, n)
    count = sum((lit_of(frame.chambers, n, l) for l in lights), np.zeros(frame.chambers.shape, dtype=np.int64))
    rows = []
    for k, s in enumerate(scene.spheres):
        on = surf == k + 1
        rows.append({"surface": s.name, "pixels": int(on.sum()), "lit_by_all": int((on & (count == len(lights))).sum()),
                     "penumbra": int((on & (count > 0) & (count < len(lights))).sum()),
                     "umbra": int((on & (count == 0)).sum()) if lights else 0})
    return rows
