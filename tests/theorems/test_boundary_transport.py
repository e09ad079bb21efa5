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


#: the deep profile's scene where a small A, 8e-4 above B, casts its shadow on B right up to its own silhouette: the
#: shadow curve, traced where B is seen, stopped about a sub-sample short of that silhouette, and the silhouette's
#: jump changes where the shadow meets it; the total at the junction's pixel was 2e-2 off, against a tolerance of
#: 5e-4 (boundary_transport's check (c))
SHADOW_MEETING_A_SILHOUETTE = boundary_transport.Case(Scene(
    e=0.038570462586314115,
    spheres=(Sphere("A", (0.0016001484483456271, -0.0013937496105552467, -1.8799294300403368e-118),
                    0.0016017501985441712, (0.18033091810891747, 0.2766372757663194, 0.9940488565185226)),
             Sphere("B", (-0.011158398453170815, -1.7771092040473395e-235, -0.8158057815311212), 0.8134051592589039,
                    (6.352416690467625e-180, 0.15406811956792524, 0.3333333333333333))),
    lights=(Light((-0.023402781809808454, -0.023402781809808454, 0.061513657366352115),
                  (0.3333333333333333, 0.3320997355482525, 0.7321740244305047), "L1"),),
    shading=Shading((0.0, 0.6669579314097884, 0.0), 1.8254173062801806e-161, 0.0, 0.8620928767264455, 32.0,
                    "blinn")), "e")
#: the deep profile's scene where the smooth part's average stops at its depth unconverged (A 2e-6 from B, twelve
#: shadow curves): at pixel (18, 16) the rule's two orders agreed to 2.3e-4 where the average was 1.8e-3 off
DEPTH_LIMITED_AVERAGE = boundary_transport.Case(Scene(
    e=0.01807073402525953,
    spheres=(Sphere("A", (2.0961388764417368e-05, -3.259941156431666e-05, -0.014563741290440085),
                    9.431224608118217e-05, (0.6194076069825006, 0.03587973403723211, 3.9098222005662864e-70)),
             Sphere("B", (0.0, -0.00038232023720783867, -0.03272741577230843), 0.01807073402525953,
                    (0.9356811821333268, 0.6349469793363357, 0.04199839961743224))),
    lights=(Light((0.024092394503907613, -0.02170113220515335, 0.022519883894128852),
                  (5.149426116379872e-284, 0.6342490526845427, 0.38959720486823823), "L1"),
            Light((-0.000957088380974915, 0.0011768861786978014, 0.02205175629671595),
                  (0.7218834275895009, 0.08154608012064936, 0.5494246685781964), "L2")),
    shading=Shading((0.984875829303083, 0.847346373245065, 0.5), 0.9762869408267758, 0.3043136601555095,
                    0.6597729695033819, 8.0, "phong")), "e")
#: the deep profile's scene where the reference's steps are not in Richardson's range at a boundary pixel (their
#: error 4.5 times larger at 4h than at h): the difference at h was 6.8e-6 off, and |f_h - f_2h| said 1.5e-6
CURVE_WITHIN_THE_STEPS = boundary_transport.Case(Scene(
    e=1.0,
    spheres=(Sphere("A", (5.99858370545103e-48, -0.1668217679085068, 7.23309752311566e-258), 0.18135000974389412,
                    (0.23728256148656973, 0.7139487032549735, 0.4100814632479982)),
             Sphere("B", (-0.03137223634364145, 1.1461010341938236e-236, 0.5849493427822103), 0.20752532860889486,
                    (0.6415773836453375, 0.6820083076649525, 0.8777438502051138))),
    lights=(Light((0.0, -0.6228237609219693, 2.6077517030943174),
                  (0.9989997609453523, 0.7108456500348298, 0.8192983687917226), "L1"),
            Light((1.0610245365379758, 1.290162284530968, 3.151301173379558),
                  (0.7433131239741072, 0.9693587049524974, 0.6349469793363357), "L2")),
    shading=Shading((0.42496781752456225, 0.034074865606476, 1e-07), 0.9058624073138943, 0.2834112527249229,
                    0.8579950553779347, 8.0, "blinn")), "e")


def test_a_shadow_curve_is_traced_up_to_the_silhouette_that_hides_it():
    case = SHADOW_MEETING_A_SILHOUETTE
    norm, p, size = case.scene.normalized(), derivatives.parse(case.scene, "e"), boundary_transport.SIZE
    lengths = [sum(c.lengths.sum() for c in derivatives.trace_curves(norm, p, size, size, oversample)
                   if c.label == "L1: A on B") for oversample in (8, 16, 32)]
    # to the silhouette at every oversampling: the contour alone was 0.627 pixels long at 8, 0.638 at 64
    assert np.ptp(lengths) < 1e-6 * lengths[0], lengths
    assert boundary_transport.check_case(case)[0]


def test_an_average_stopped_at_its_depth_unconverged_says_so_in_its_error_estimate(monkeypatch):
    case, pixel = DEPTH_LIMITED_AVERAGE, (18, 16)
    d = derivatives.derivative(case.scene, case.parameter, boundary_transport.SIZE, pixels=[pixel])
    monkeypatch.setattr(derivatives, "AVERAGE_DEPTH_X", 14)
    monkeypatch.setattr(derivatives, "AVERAGE_DEPTH_Y", 12)
    deeper = derivatives.derivative(case.scene, case.parameter, boundary_transport.SIZE, pixels=[pixel])
    off = np.abs(d.total[pixel] - deeper.total[pixel]) - deeper.quadrature_error[pixel]
    assert off.max() > 1e-3  # the depth does not reach the average here
    assert (off <= d.quadrature_error[pixel]).all(), (off, d.quadrature_error[pixel])
    monkeypatch.undo()
    assert boundary_transport.check_case(case)[0]


def test_the_reference_s_error_sees_where_its_steps_are_not_in_richardson_s_range():
    case = CURVE_WITHIN_THE_STEPS
    window = [(15, 19)]
    deriv = derivatives.derivative(case.scene, case.parameter, boundary_transport.SIZE, pixels=window)
    # the differences at h and 2h alone say the total is off: their Richardson estimate is fooled here
    reference, tol = boundary_transport.transport_reference(case, deriv, window, both_ways=False)
    assert (np.abs(deriv.total[15, 19] - reference[0]) > tol[0]).any()
    # with h / 2 the estimate sees it, and the total is within it: the total is the differences' limit
    reference, tol = boundary_transport.transport_reference(case, deriv, window)
    assert (np.abs(deriv.total[15, 19] - reference[0]) <= tol[0]).all(), (deriv.total[15, 19], reference, tol)
    assert boundary_transport.check_total(case, deriv, window)
