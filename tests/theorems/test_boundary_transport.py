"""Cell 6's machinery: the interior test the finite differences rely on, and a control that says what it breaks."""

from __future__ import annotations

import numpy as np

import theorems
from theorems import boundary_transport


def test_interior_pixels_are_those_whose_chamber_every_map_and_neighbour_shares():
    base = np.zeros((6, 7), dtype=np.int64)
    base[1:5, 1:6] = 3                      # a chamber of 4 x 5 pixels on the background
    inner = np.zeros_like(base, dtype=bool)
    inner[2:4, 2:5] = True                  # its pixels with all 8 neighbours inside
    np.testing.assert_array_equal(boundary_transport.interior_pixels([base, base.copy()]), inner)
    moved = base.copy()
    moved[2, 3] = 5                         # a second map that disagrees at one pixel takes out that pixel
    expect = inner.copy()                   # (the neighbours are compared within the first map)
    expect[2, 3] = False
    np.testing.assert_array_equal(boundary_transport.interior_pixels([base, moved]), expect)


def test_the_first_order_control_rejects_with_the_half_rate_of_its_statement():
    control = next(c for c in boundary_transport.negative_controls()
                   if c.step is boundary_transport.first_order_sweep_is_a_sign_change)
    assert "G_theta / 2" in control.statement
    assert theorems.run_control(control) == ("the first-order expansion is not G + h G_theta: "
                                             "h*Derivative(G(theta), theta)/2")
