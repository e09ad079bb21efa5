"""Theorem 3.C8b's controls say what they break, in the step's own symbols."""

from __future__ import annotations

from theorems import mirror_composition, proof


def test_the_length_control_shows_the_residual_in_the_ray_s_and_the_sphere_s_symbols():
    control = next(c for c in mirror_composition.negative_controls()
                   if c.step is mirror_composition.the_mirror_keeps_the_ray_s_length_on_the_sphere)
    message = proof.run_control(control)
    assert message.startswith("|R|^2 - |D|^2 is not 4 (D.F)^2 (|F|^2 - r^2) / r^4: "), message
    residual = message.split(": ", 1)[1]
    for symbol in ("r**4", "d_x", "p_x", "c_x"):
        assert symbol in residual, f"{symbol!r} not in the residual {residual[:200]}"


def test_every_random_rational_case_is_a_front_hit_on_a():
    # the proof's exact steps take these cases as given hits; a case whose pixel misses A (as the cases accepted
    # against a sphere of radius 2 do, about 3 seeds in 10,000) would feed them a pixel with Delta_A < 0
    import random

    from renderers.formulas import algebra

    for seed in range(20_000):
        case = mirror_composition._random_rational_case(random.Random(seed))
        cam = algebra.camera_quadratic(case.e, case.x, case.y, case.a, case.r_a)
        assert algebra.discriminant(cam) > 0, f"seed {seed}: the pixel ({case.x}, {case.y}) misses A at {case.a}"
