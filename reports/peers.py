"""Peers for comparison: the same scene in Mitsuba 3, the renderer a user would pick instead.

Mitsuba 3 (PyPI ``mitsuba``, the optional extra ``pip install -e ".[peers]"``)
runs here in its ``llvm_ad_rgb`` variant on the system's LLVM, with Embree's
BVH for ray queries.  The scene is translated as closely as its model allows,
for timing, not for pixel equality (its shading is physically based):

* the same pinhole camera (field of view 2 atan(h / e) across the width);
* 1 sample per pixel at the pixel centre (the ``stratified`` sampler without jitter);
* each sphere a diffuse sphere of the same centre, radius and colour;
* each enabled light a point emitter, and as many emitter samples per pixel as
  lights (the ``direct`` integrator, no BSDF samples): one shadow ray per
  light, as the symbolic renderer tests every light at every pixel.
"""

from __future__ import annotations

import math
from typing import Any

from renderers import Scene

VARIANT = "llvm_ad_rgb"


def mitsuba() -> Any | None:
    """The mitsuba module set to VARIANT, or None when it is not installed (or the variant cannot run)."""
    try:
        import mitsuba as mi
    except ImportError:
        return None
    try:
        mi.set_variant(VARIANT)
    except (ImportError, AttributeError, ValueError):
        return None
    return mi


def mitsuba_version() -> str:
    """'Mitsuba 3.x.y (llvm_ad_rgb)' when the peer can run, else ''."""
    mi = mitsuba()
    return f"Mitsuba {mi.__version__} ({VARIANT})" if mi is not None else ""


def why_not() -> str:
    """Why the peer is missing, in a sentence for the report."""
    try:
        import mitsuba as mi
    except ImportError:
        return "Mitsuba 3 is not installed (pip install -e \".[peers]\" adds it)"
    try:
        mi.set_variant(VARIANT)
    except (ImportError, AttributeError, ValueError) as exc:
        return f"Mitsuba 3 is installed but its {VARIANT} variant cannot run here: {exc}"
    return ""


def translate(mi, scene: Scene, size: int):
    """The Mitsuba scene for ``scene`` rendered at ``size`` x ``size``."""
    scene = scene.normalized()
    fov = math.degrees(2.0 * math.atan(scene.half_width / scene.e))
    lights = [li for li in scene.lights if li.enabled]
    d: dict[str, Any] = {
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": max(1, len(lights)), "bsdf_samples": 0},
        "sensor": {
            "type": "perspective", "fov": fov, "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0.0, 0.0, scene.e], target=[0.0, 0.0, 0.0],
                                                       up=[0.0, 1.0, 0.0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": "stratified", "sample_count": 1, "jitter": False},
        },
    }
    for k, s in enumerate(scene.spheres):
        d[f"sphere_{k}"] = {"type": "sphere", "center": list(s.center), "radius": s.radius,
                            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(s.material)}}}
    for k, li in enumerate(lights):
        d[f"light_{k}"] = {"type": "point", "position": list(li.position),
                           "intensity": {"type": "rgb", "value": [max(c, 1e-6) * 40.0 for c in li.color]}}
    return mi.load_dict(d)


def renderer(scene: Scene, size: int):
    """A callable that renders the translated scene once and waits for the result (None without the peer)."""
    mi = mitsuba()
    if mi is None:
        return None
    import drjit as dr

    loaded = translate(mi, scene, size)

    def run():
        image = mi.render(loaded, spp=1)
        dr.eval(image)
        dr.sync_thread()
        return image

    return run
