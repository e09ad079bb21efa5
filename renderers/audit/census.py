"""The honest ledger: interior agreement, the flip census, and arbitration.

With branches, a single max |dI| lies by construction: its maximum sits on a
boundary pixel where the renderers chose different chambers.  The ledger is
therefore two numbers (seed §7, pitfall 1):

* ``interior_max``: max |dI| over the pixels whose chambers agree;
* ``flips``: how many pixels the two renderers put in different chambers.

Each flip is labelled by the boundary it lies on, read from which chamber bits
differ: a sphere's silhouette (surface vs background), the ordering curve
t_i = t_j (two surfaces), or the shadow curve of a (surface, light) pair.  With
an arbiter, the exact oracle (:mod:`renderers.predicates.exact`) decides each flip:
``a_right``, ``b_right``, ``neither`` or ``tie`` (a deciding sign is exactly zero,
so the chamber is a convention, not a fact).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..effects.rounding import SAFETY, camera_radii, hit_point_radius, shadow_radii
from ..errors import InvalidArgument
from ..formulas.chambers import light_bit, surface_of
from ..frame import Frame
from ..predicates.exact import Oracle, oracle_pixels
from ..scene.camera import pixel_x, pixel_y
from ..scene.model import Scene

FLOAT64_EPS = float(np.finfo(np.float64).eps)


def boundary_label(scene: Scene, code_a: int, code_b: int) -> str:
    """Which boundary a flip between two chamber codes lies on."""
    n = len(scene.spheres)
    sa, sb = int(surface_of(code_a, n)), int(surface_of(code_b, n))
    if sa != sb:
        if sa == 0 or sb == 0:
            return f"silhouette {scene.spheres[max(sa, sb) - 1].name}"
        a, b = sorted((scene.spheres[sa - 1].name, scene.spheres[sb - 1].name))
        return f"order {a}|{b}"
    lights = [scene.light_name(l) for l in range(len(scene.lights))
              if (code_a ^ code_b) & light_bit(n, l)]
    return f"shadow on {scene.spheres[sa - 1].name} from {'+'.join(lights)}"


@dataclass(frozen=True, eq=False)
class Census:
    """Two renderers compared pixel by pixel (see the module docstring)."""

    method_a: str
    method_b: str
    width: int
    height: int
    interior_pixels: int
    interior_max: float
    interior_nan: int
    flips: int
    flip_mask: np.ndarray
    flips_by_boundary: dict[str, int]
    arbitration: dict[str, int] | None = None
    flip_verdicts: dict[str, list[tuple[int, int]]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "methods": [self.method_a, self.method_b],
            "size": [self.width, self.height],
            "interior_pixels": self.interior_pixels,
            "interior_max": self.interior_max,
            "interior_max_eps": self.interior_max / FLOAT64_EPS,
            "interior_nan": self.interior_nan,
            "flips": self.flips,
            "flips_by_boundary": dict(sorted(self.flips_by_boundary.items())),
            "arbitration": self.arbitration,
        }


def _same_frame(a: Frame, b: Frame) -> None:
    for label, f in (("first", a), ("second", b)):
        if not isinstance(f, Frame):
            raise InvalidArgument(f"the {label} argument must be a renderers.Frame (from render), not "
                                  f"{type(f).__name__}")
    if a.chambers.shape != b.chambers.shape:
        raise InvalidArgument(f"cannot compare frames of shapes {a.chambers.shape} and {b.chambers.shape}")
    if a.scene != b.scene:
        raise InvalidArgument("cannot compare frames of different scenes")


def census(a: Frame, b: Frame, *, arbiter: str | None = "exact", progress: bool | None = None) -> Census:
    """Compare frames ``a`` and ``b``; with ``arbiter="exact"`` arbitrate each flip."""
    _same_frame(a, b)
    if arbiter not in ("exact", None):
        raise InvalidArgument(f"unknown arbiter {arbiter!r}; use 'exact' or None")
    same = a.chambers == b.chambers
    with np.errstate(invalid="ignore"):
        diff = np.abs(a.image - b.image).max(axis=-1)
    interior = diff[same]
    nan = int(np.isnan(interior).sum())
    finite = interior[~np.isnan(interior)]
    interior_max = float(finite.max()) if finite.size else 0.0
    flip_mask = ~same
    rows, cols = np.nonzero(flip_mask)
    labels = Counter(boundary_label(a.scene, int(a.chambers[j, i]), int(b.chambers[j, i]))
                     for j, i in zip(rows, cols, strict=True))
    arbitration = None
    verdicts: dict[str, list[tuple[int, int]]] = {}
    if arbiter == "exact":
        arbitration = {"a_right": 0, "b_right": 0, "neither": 0, "tie": 0}
        pixels = list(zip(rows.tolist(), cols.tolist(), strict=True))
        codes, ties, _ = oracle_pixels(a.scene, a.width, a.height, pixels, progress=progress)
        for (j, i), code, tie in zip(pixels, codes, ties, strict=True):
            if tie:
                verdict = "tie"
            elif a.chambers[j, i] == code:
                verdict = "a_right"
            elif b.chambers[j, i] == code:
                verdict = "b_right"
            else:
                verdict = "neither"
            arbitration[verdict] += 1
            verdicts.setdefault(verdict, []).append((j, i))
    return Census(a.method, b.method, a.width, a.height, int(same.sum()), interior_max, nan,
                  int(flip_mask.sum()), flip_mask, dict(labels), arbitration, verdicts)


@dataclass(frozen=True)
class OracleComparison:
    """One renderer against the exact oracle on a frame."""

    method: str
    wrong_chambers: int
    ties: int
    max_abs_error: float
    max_error_eps: float

    def as_dict(self) -> dict[str, Any]:
        return {"method": self.method, "wrong_chambers": self.wrong_chambers, "ties": self.ties,
                "max_abs_error": self.max_abs_error, "max_error_eps": self.max_error_eps}


def against_oracle(frame: Frame, oracle: Frame) -> OracleComparison:
    """Wrong chambers (ties excluded) and max |dI| in units of float64 epsilon.

    The error is measured where the chambers agree: a wrong chamber is counted,
    not folded into a max.
    """
    _same_frame(frame, oracle)
    if oracle.method != "exact":
        raise InvalidArgument(f"the oracle frame must come from method 'exact', not {oracle.method!r}")
    ties = oracle.stats["ties"]
    wrong = (frame.chambers != oracle.chambers) & ~ties
    agree = frame.chambers == oracle.chambers
    with np.errstate(invalid="ignore"):
        err = np.abs(frame.image - oracle.image).max(axis=-1)[agree]
    err = err[~np.isnan(err)]
    m = float(err.max()) if err.size else 0.0
    return OracleComparison(frame.method, int(wrong.sum()), int(ties.sum()), m, m / FLOAT64_EPS)


def flip_is_within_rounding(scene: Scene, width: int, height: int, j: int, i: int,
                            code_a: int, code_b: int) -> bool:
    """Is the boundary between the two chambers within rounding of pixel (j, i)?

    True when some exact quantity deciding a differing bit is within
    ``SAFETY`` times its first-order rounding radius (:mod:`renderers.effects.rounding`)
    of zero: a float evaluation may then land on either side, and neither
    renderer is at fault.  The exact values come from the oracle.
    """
    scene = scene.normalized()  # as the renderers and the oracle evaluate it
    n = len(scene.spheres)
    h = scene.half_width
    x, y = float(pixel_x(h, i, width)), float(pixel_y(h, j, height))
    xa, ya = np.array([x]), np.array([y])
    cams = [camera_radii(scene, k, xa, ya) for k in range(n)]
    sa, sb = int(surface_of(code_a, n)), int(surface_of(code_b, n))
    oracle = Oracle(scene)
    receiver = max(sa, sb) - 1
    q = oracle.quantities(x, y, receiver if receiver >= 0 else 0)

    def near(value, radius) -> bool:
        return bool(abs(float(value)) <= SAFETY * float(np.asarray(radius).ravel()[0]))

    if sa != sb:
        for k in {sa - 1, sb - 1} - {-1}:
            if near(q[("delta", k)], cams[k].rho_delta):
                return True
        if sa and sb:
            lo, hi = sorted((sa - 1, sb - 1))
            key = ("order", lo, hi)
            if key in q and near(q[key], cams[lo].rho_t + cams[hi].rho_t):
                return True
        return False
    k = sa - 1
    p, rho_p = hit_point_radius(scene, xa, ya, cams[k])
    for l, light in enumerate(scene.lights):
        if not (code_a ^ code_b) & light_bit(n, l):
            continue
        for b, blocker in enumerate(scene.spheres):
            if b == k:
                continue
            r = shadow_radii(p, rho_p, np.asarray(light.position), np.asarray(blocker.center), blocker.radius)
            if (near(q[("delta_s", l, b)], r.rho_delta_s) or near(q[("b2", l, b)], r.rho_b2)
                    or near(q[("ab", l, b)], r.rho_ab)):
                return True
    return False
