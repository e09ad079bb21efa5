"""Cell 6's machinery: the interior test the finite differences rely on, and a control that says what it breaks."""

from __future__ import annotations

import numpy as np

from renderers import Light, Scene, Sphere
from renderers.derivatives import image as derivatives
from renderers.scene.model import Shading
from theorems import boundary_transport, oracles, proof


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
    assert proof.run_control(control) == ("the first-order expansion is not G + h G_theta: "
                                             "h*Derivative(G(theta), theta)/2")


#: a drawn case of Cell 6 whose small sphere's silhouette is tangent to a line of the box rule inside a boundary
#: pixel: along lines that near the tangency its sliver's values are rounding noise, and its chamber undecided
GRAZING_SLIVER = boundary_transport.Case(Scene(
    e=0.13262833370884697,
    spheres=(Sphere("A", (-0.001069679319933752, 0.0017772030499206579, -0.22851581341568702), 0.003978850011528967,
                    (8.598776668508196e-254, 0.07333389437403605, 0.8544820076219946)),),
    lights=(Light((0.2285169541665813, 0.2928332176195879, 0.3627640755851706),
                  (0.17530332684069164, 0.9761199641180089, 2.831430882052396e-268), "L1"),),
    shading=Shading((0.9999999999999999, 0.4265724345586256, 4.191811386778407e-81), 3.484564424278528e-60,
                    0.8598227862917001, 0.29716345510737835, 32.0, "blinn")), "A.center.y")


def test_the_reference_pixel_averages_stop_halving_where_only_rounding_is_left(monkeypatch):
    # check (c)'s reference integrates four moved frames' boundary pixels; with the values' rounding declared,
    # the noise of a grazed sliver is not halved to the deepest level (5.3 million points; without it 569 million,
    # a minute), and the check still holds within its bound
    case = GRAZING_SLIVER
    deriv = derivatives.derivative(case.scene, case.parameter, boundary_transport.SIZE)
    pixels = boundary_transport.boundary_pixels(deriv.boundary)
    evaluated = [0]
    shade = oracles.shade_points

    def counting(scene, x, y):
        evaluated[0] += x.size
        return shade(scene, x, y)

    monkeypatch.setattr(oracles, "shade_points", counting)
    assert boundary_transport.check_total(case, deriv, pixels)
    assert evaluated[0] <= 20_000_000, f"{evaluated[0]:,} points"


def test_a_scene_without_lights_has_its_pixel_averages_bounded_too():
    # the deep profile's case: the ambient term alone, the rounding bound of no light's term
    case = boundary_transport.Case(Scene(
        e=0.07961159468551518,
        spheres=(Sphere("A", (0.0007117705811441937, -1.4483705788667385e-286, -0.0041155504217274584),
                        0.0007171215348509959, (1e-08, 0.04199082490571949, 1.401298464324817e-45)),),
        lights=(),
        shading=Shading((0.0001, 0.0, 0.0), 0.01804820144197783, 0.19583194818815763, 0.0, 32.0, "blinn")),
        "A.center.z")
    assert boundary_transport.check_case(case)[0]


#: the deep profile's scene where 1e-3 of B's radius (629) is more than the gap of 0.32 between B and a small A:
#: a sweep by that much has B swallow A, a scene outside the check's hypotheses, where check (b) fails; the
#: steps are halved to keep the scene admissible (boundary_transport.fd_step): pinned, so that they stay so
SWALLOWED_BY_A_GROWING_SPHERE = boundary_transport.Case(Scene(
    e=0.6349469793363357,
    spheres=(Sphere("A", (0.002673422390171744, -3.78324816096e-313, -0.3420412089880706), 0.01700279811616059,
                    (0.25565387706095805, 0.9639876511870524, 0.014174223239408871)),
             Sphere("B", (-23.771107418979234, -1.0192017367662544e-134, -629.0962312313418), 628.867505536102,
                    (0.25565387706095805, 0.9639876511870524, 0.014174223239408871))),
    lights=(Light((520.9530121529623, 814.8759192038485, 1078.1802447668574),
                  (0.25565387706095805, 0.9639876511870524, 0.014174223239408871), "L1"),),
    shading=Shading((0.9762869408267758, 1.5729400784900752e-65, 0.41958841000294156), 2.0933029664916027e-261,
                    2.5080803867389528e-113, 0.7086667407930122, 1.0, "blinn")), "B.radius")


def test_the_steps_keep_the_moved_scene_admissible_where_a_tenth_of_a_percent_of_b_s_radius_would_not():
    case = SWALLOWED_BY_A_GROWING_SPHERE
    scene, parameter = case.scene, case.parameter
    v = derivatives.value_of(scene, parameter)
    unhalved = boundary_transport.SWEEP_STEP * v  # B's radius is the scale
    assert any("B contains sphere A" in str(f) for f in derivatives.moved(scene, parameter, v + unhalved).violations())
    for relative in (boundary_transport.STEP, boundary_transport.SWEEP_STEP, boundary_transport.AVERAGE_STEP):
        h = boundary_transport.fd_step(scene, parameter, relative)
        assert 0 < h <= relative * v
        assert not any(derivatives.moved(scene, parameter, v + k * h).violations() for k in (-2, 2)), (
            f"fd_step at {relative} of the scale gives {h}: the scene moved two steps either way is not admissible")
    h = boundary_transport.fd_step(scene, parameter, boundary_transport.SWEEP_STEP)
    assert h < unhalved and derivatives.moved(scene, parameter, v + 4 * h).violations()  # halved only as needed
    deriv = derivatives.derivative(scene, parameter, boundary_transport.SIZE)
    assert boundary_transport.check_swept(case, deriv, h)[0]
