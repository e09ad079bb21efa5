"""Theorem 3.C8b's controls say what they break, in the step's own symbols."""

from __future__ import annotations

import theorems
from theorems import mirror_composition


def test_the_length_control_shows_the_residual_in_the_ray_s_and_the_sphere_s_symbols():
    control = next(c for c in mirror_composition.negative_controls()
                   if c.step is mirror_composition.the_mirror_keeps_the_ray_s_length_on_the_sphere)
    message = theorems.run_control(control)
    assert message.startswith("|R|^2 - |D|^2 is not 4 (D.F)^2 (|F|^2 - r^2) / r^4: "), message
    residual = message.split(": ", 1)[1]
    for symbol in ("r**4", "d_x", "p_x", "c_x"):
        assert symbol in residual, f"{symbol!r} not in the residual {residual[:200]}"
