"""The chamber code: which surface a pixel shows and which lights reach it.

A chamber is a surface together with its lit-mask.  The code packs it into one
integer per pixel:

* the low ``surface_bits(N)`` bits hold the surface: 0 for the background,
  ``k + 1`` for sphere ``k`` (0-based, in scene order);
* above them, bit ``surface_bits(N) + l`` is set when light ``l`` is not
  blocked by another sphere at the pixel's surface point (the Shadow
  Predicate is false for every blocker).  Self-shadowing is *not* in the bit:
  it is the diffuse clamp max(0, mu) (Theorem 3.2).  A disabled light never
  sets its bit; with shadows turned off every enabled light sets its bit.

For the chapter's two spheres and two lights this is the seed's code: 0
background, 1 on A, 2 on B, +4 when light 1 is unblocked, +8 when light 2 is.
Codes are int64: ``surface_bits(N) + K`` must not exceed ``CODE_BITS`` = 63
(for example 512 spheres and up to 53 lights); a larger scene is refused with
a message that says so (:func:`renderers.scene.model.check_assumptions`).
"""

from __future__ import annotations

from typing import overload

import numpy as np

#: The seed's 9-colour palette (Cell 5a), keyed by the two-sphere, two-light code.
PALETTE_2x2: dict[int, tuple[int, int, int]] = {
    0: (0, 0, 0),
    1 + 4 + 8: (217, 77, 66), 1 + 4: (158, 51, 46), 1 + 8: (128, 41, 36), 1: (77, 26, 26),
    2 + 4 + 8: (115, 153, 217), 2 + 4: (84, 115, 166), 2 + 8: (69, 92, 133), 2: (38, 51, 77),
}


#: bits of the int64 chamber code that can be set (the sign bit stays clear)
CODE_BITS = 63


def code_bits(n_spheres: int, n_lights: int) -> int:
    """Bits a chamber code needs: the surface index and one bit per light."""
    return surface_bits(n_spheres) + n_lights


def surface_bits(n_spheres: int) -> int:
    """Bits needed for the surface index 0..N."""
    return max(1, int(n_spheres).bit_length())


def light_bit(n_spheres: int, light: int) -> int:
    return 1 << (surface_bits(n_spheres) + light)  # a Python int: exact for any light below CODE_BITS


@overload
def surface_of(code: int, n_spheres: int) -> int: ...
@overload
def surface_of(code: np.ndarray, n_spheres: int) -> np.ndarray: ...
def surface_of(code, n_spheres):
    """0 for background, k + 1 for sphere k."""
    return code & ((1 << surface_bits(n_spheres)) - 1)


@overload
def lit_of(code: int, n_spheres: int, light: int) -> int: ...
@overload
def lit_of(code: np.ndarray, n_spheres: int, light: int) -> np.ndarray: ...
def lit_of(code, n_spheres, light):
    """1 where the light is not blocked by another sphere (its bit of the code), else 0."""
    return (code >> (surface_bits(n_spheres) + light)) & 1


def chamber_colours(codes: np.ndarray, n_spheres: int, n_lights: int) -> np.ndarray:
    """An (H, W, 3) uint8 picture of a chamber map.

    Two spheres and two lights use the seed's palette exactly.  Otherwise each
    surface gets a hue and its brightness grows with the number of lights that
    reach it, so the same reading holds: brighter is more lit.
    """
    out = np.zeros(codes.shape + (3,), dtype=np.uint8)
    if n_spheres == 2 and n_lights == 2:
        for k, rgb in PALETTE_2x2.items():
            out[codes == k] = rgb
        return out
    base = np.array([(217, 77, 66), (115, 153, 217), (120, 190, 90), (220, 180, 60),
                     (170, 100, 200), (80, 190, 190)], dtype=np.float64)
    surf = surface_of(codes, n_spheres)
    lit = np.zeros(codes.shape, dtype=np.float64)
    for li in range(n_lights):
        lit += lit_of(codes, n_spheres, li)
    frac = (1.0 + lit) / (1.0 + max(n_lights, 1))
    for k in range(1, n_spheres + 1):
        sel = surf == k
        out[sel] = np.clip(base[(k - 1) % len(base)] * frac[sel, None] * 0.95 + 8, 0, 255).astype(np.uint8)
    return out
