"""Each Weber-Penn rule against a hand-computed case."""

import numpy as np
import pytest

from headopt.trees import rules


@pytest.mark.parametrize(("shape", "ratio", "expected"), [
    (0, 0.5, 0.2 + 0.8 * 0.5),              # conical
    (1, 0.5, 1.0),                          # spherical: 0.2 + 0.8 sin(pi/2)
    (2, 1.0, 1.0),                          # hemispherical: 0.2 + 0.8 sin(pi/2)
    (2, 0.0, 0.2),
    (3, 0.3, 1.0),                          # cylindrical
    (4, 0.2, 0.6),                          # tapered cylindrical 0.5 + 0.5*0.2
    (5, 0.35, 0.5),                         # flame, rising part 0.35/0.7
    (5, 0.85, 0.5),                         # flame, falling part 0.15/0.3
    (6, 0.5, 0.6),                          # inverse conical 1 - 0.4
    (7, 0.35, 0.75),                        # tend flame 0.5 + 0.5*0.5
    (7, 0.85, 0.75),
    (8, 0.25, 0.5 ** 0.5),                  # envelope, peak 0.5: (0.25/0.5)^0.5
])
def test_shape_ratio_hand_values(shape, ratio, expected):
    assert float(rules.shape_ratio(shape, ratio)) == pytest.approx(expected, rel=1e-12)


def test_shape_ratio_rejects_unknown_shape():
    with pytest.raises(ValueError, match="shape"):
        rules.shape_ratio(9, 0.5)


def test_stem_length_rules():
    # trunk: (0Length + U) * scale = (1.0 - 0.1) * 20
    assert rules.trunk_length(20.0, 1.0, -0.1) == pytest.approx(18.0)
    # level 1 on a 10 m trunk, base 2 m, offset 6 m, shape conical:
    # ratio = (10-6)/(10-2) = 0.5 -> 0.2+0.4 = 0.6 ; 10 * 0.3 * 0.6 = 1.8
    assert float(rules.child_length(1, 10.0, 6.0, 0.3, 0, 2.0)) == pytest.approx(1.8)
    # level 2: 0.5 * (2 - 0.6*1) = 0.7
    assert float(rules.child_length(2, 2.0, 1.0, 0.5, 0)) == pytest.approx(0.7)


def test_child_radius_power_and_cap():
    # 0.2 * (1/4)^1.5 = 0.025
    assert float(rules.child_radius(0.2, 1.0, 4.0, 1.5, 1.0)) == pytest.approx(0.025)
    # capped by the parent radius at the insertion point
    assert float(rules.child_radius(0.2, 4.0, 4.0, 1.0, 0.05)) == pytest.approx(0.05)


def test_taper_linear_below_one():
    z = np.array([0.0, 0.5, 1.0])
    r = rules.taper_radius(z, 0.3, 10.0, 0.6)
    np.testing.assert_allclose(r, [0.3, 0.3 * 0.7, 0.3 * 0.4], rtol=1e-12)


def test_taper_between_one_and_two_ends_in_a_cap():
    # nTaper = 1.5: unit taper 0.5; radius r=1, length 10.
    # at z=0.95 : taper_z = 1 - 0.5*0.95 = 0.525, z2 = 0.5 < taper_z
    #   -> sqrt(0.525^2 - (0.5-0.525)^2)
    r = float(rules.taper_radius(0.95, 1.0, 10.0, 1.5))
    assert r == pytest.approx(np.sqrt(0.525 ** 2 - 0.025 ** 2), rel=1e-12)
    # well below the tip (z2 >= taper_z) it is the plain taper
    assert float(rules.taper_radius(0.2, 1.0, 10.0, 1.5)) == pytest.approx(0.9)
    # at the tip the cap closes
    assert float(rules.taper_radius(1.0, 1.0, 10.0, 1.5)) == pytest.approx(0.0, abs=1e-12)


def test_taper_above_two_is_periodic_spheres():
    # nTaper = 3 (depth 1), r=0.5, L=10: unit taper 0 -> spheres of radius 0.5.
    # z=0.9: z2 = 1.0; z3 = |1.0 - 2*0.5*floor(1.0/1.0 + 0.5)| = 0 -> sqrt(0.25-0.25)=0
    # (1 - 0.9) * 10 is 1 - 2e-16 in floating point; the square root turns that round-off
    # into ~1.5e-8 m, hence the tolerance
    assert float(rules.taper_radius(0.9, 0.5, 10.0, 3.0)) == pytest.approx(0.0, abs=1e-7)
    # z=0.95: z2 = 0.5 -> z3 = |0.5 - 1*floor(1.0)| = 0.5 -> full radius 0.5
    assert float(rules.taper_radius(0.95, 0.5, 10.0, 3.0)) == pytest.approx(0.5)
    # nTaper = 2.5 (depth 0.5) at z3 = 0.25 from a sphere end:
    # z=0.875 -> z2 = 1.25, z3 = |1.25 - 1*floor(1.75)| = 0.25
    # radius = 0.5*0.5 + 0.5*sqrt(0.25 - 0.0625)
    expected = 0.25 + 0.5 * np.sqrt(0.25 - 0.0625)
    assert float(rules.taper_radius(0.875, 0.5, 10.0, 2.5)) == pytest.approx(expected)


def test_flare_hand_values():
    # base: y=1 -> Flare*(100-1)/100 + 1 = 1 + 0.99*Flare
    assert float(rules.flare_factor(0.0, 0.5)) == pytest.approx(1.495)
    # z = 1/16: y=0.5 -> 0.5*(10-1)/100 + 1 = 1.045
    assert float(rules.flare_factor(1 / 16, 0.5)) == pytest.approx(1.045)
    # above z = 1/8 no flare
    assert float(rules.flare_factor(0.3, 0.5)) == pytest.approx(1.0)


def test_lobes_and_their_area():
    # 5 lobes, depth 0.1: at angle pi/10, sin(pi/2)=1 -> 1.1
    assert float(rules.lobe_factor(np.pi / 10, 5, 0.1)) == pytest.approx(1.1)
    # area of r(theta) = 1 + d sin(L theta) over pi: numeric integral vs 1 + d^2/2
    th = np.linspace(0, 2 * np.pi, 200001)
    area = 0.5 * np.trapezoid(rules.lobe_factor(th, 5, 0.1) ** 2, th) / np.pi
    assert area == pytest.approx(rules.lobed_area_factor(5, 0.1), rel=1e-9)
    assert rules.lobed_area_factor(0, 0.3) == 1.0


def test_helix_radius_hand_value():
    # |CurveV| = 45 deg -> tan = 1; L = 2*pi*3 m, CurveRes 3 -> r = 1 m
    assert float(rules.helix_radius(2 * np.pi * 3, 3, -45.0)) == pytest.approx(1.0)


def test_branch_count_with_carried_error():
    # 2.5 per segment over 4 segments: 3 (err -0.5), 2 (err 0), 3, 2 -> total 10
    counts, err = rules.branch_counts_per_segment(2.5, 4)
    assert counts.tolist() == [3, 2, 3, 2]
    assert err == pytest.approx(0.0)
    # 0.3 per segment: 0, 1 (0.6 -> 1, err -0.4), 0 (-0.1), 0 (0.2), 1 (0.5 -> 1)
    counts, err = rules.branch_counts_per_segment(0.3, 5)
    assert counts.tolist() == [0, 1, 0, 0, 1]
    assert err == pytest.approx(-0.5)
    # weights: a half segment above the trunk's bare base takes half the count
    counts, _ = rules.branch_counts_per_segment(4.0, 3, weights=[0.0, 0.5, 1.0])
    assert counts.tolist() == [0, 2, 4]


def test_substem_totals():
    assert float(rules.substem_total(1, 40)) == 40
    # level 2: 120 * (0.2 + 0.8 * (4/10) / 0.8) = 120 * 0.6 = 72
    assert float(rules.substem_total(2, 120, 4.0, 10.0, 0.8)) == pytest.approx(72.0)
    # level 3: 10 * (1 - 0.5 * 1/4) = 8.75
    assert float(rules.substem_total(3, 10, parent_offset=1.0,
                                     grandparent_length=4.0)) == pytest.approx(8.75)


def test_curve_and_curve_back():
    np.testing.assert_allclose(rules.segment_curve_angles(40, 0, 4), [10, 10, 10, 10])
    # curve back: first half nCurve/(res/2), second half nCurveBack/(res/2)
    np.testing.assert_allclose(rules.segment_curve_angles(40, -70, 4), [20, 20, -35, -35])


def test_down_angle_rules():
    # positive variation: nDownAngle + V * draw
    assert float(rules.down_angle(30, 10, 10, 5, 0, 0.5)) == pytest.approx(35)
    # negative variation: 30 + (-30)*(1 - 2*(0.2+0.8*r)), r = (10-5)/(10-0) = 0.5
    expected = 30 - 30 * (1 - 2 * 0.6)
    assert float(rules.down_angle(30, -30, 10, 5, 0, 0.9)) == pytest.approx(expected)


def test_split_counts_with_error_and_base_splits():
    counts, _ = rules.split_counts(0.4, 8, base_splits=2)
    # seg0: base 2; then 0.4->0 (0.4), 0.8->1 (-0.2), 0.2->0, 0.6->1 (-0.4), 0.0->0, 0.4->0
    assert counts.tolist() == [2, 0, 1, 0, 1, 0, 0, 0]
