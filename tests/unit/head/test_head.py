import math
from pathlib import Path

import pytest

from headopt.head import HeadError, available_heads, heads_dir, load_head
from headopt.head.linkage import arm_angle_for_tip_y, rotate_about, static_clamp
from headopt.params import UnknownNameError


def test_shipped_heads_load():
    assert {"kesla25rh_like", "articulated"} <= set(available_heads())
    ref = load_head("kesla25rh_like")
    art = load_head("articulated")
    assert ref.architecture == "one_piece" and not ref.subframes
    assert art.architecture == "articulated"
    assert {s.name for s in art.subframes} == {"upper_knives", "rollers", "lower_knives"}
    # the Kesla-25RH-like figures the issue names
    assert ref.drive.max_torque_per_roller == pytest.approx(2500.0)
    assert float(ref.roller_geometry().diameter) == pytest.approx(0.350)
    assert ref.drive.power_available == pytest.approx(100e3)
    # same arms on both frames: the architectures differ only by their sub-frames
    assert [a for a in ref.arms] == [a for a in art.arms]


def test_mirrored_arms_are_reflections():
    head = load_head("kesla25rh_like")
    left, right = head.arm("roller_left"), head.arm("roller_right")
    assert right.side == -1.0 and left.side == 1.0
    assert right.pivot == (left.pivot[0], -left.pivot[1])
    assert right.cylinder.frame_anchor == (left.cylinder.frame_anchor[0],
                                           -left.cylinder.frame_anchor[1])
    names = [a.name for a in head.knives]
    assert names[:2] == ["upper_knife_left", "upper_knife_right"]  # met first by a branch


def test_static_clamp_follows_the_linkage():
    """Clamp = cylinder moment / lever of the contact; it changes as the arm rotates."""
    head = load_head("kesla25rh_like")
    arm = head.arm("upper_knife_left")
    n0 = static_clamp(arm, 0.0)
    # independent route: virtual work, F_cyl * dL = N * dy_tip for a small rotation
    eps = 1e-6
    b0 = rotate_about(arm.cylinder.arm_anchor, arm.pivot, 0.0)
    b1 = rotate_about(arm.cylinder.arm_anchor, arm.pivot, eps)
    a = arm.cylinder.frame_anchor
    dlen = math.dist(b1, a) - math.dist(b0, a)
    dy = rotate_about(arm.tip, arm.pivot, eps)[1] - rotate_about(arm.tip, arm.pivot, 0.0)[1]
    assert n0 == pytest.approx(-arm.cylinder.force * dlen / dy, rel=1e-5)
    assert n0 > 0
    opened = arm_angle_for_tip_y(arm, arm.tip[1] + 0.05)  # a trunk 100 mm thicker
    assert rotate_about(arm.tip, arm.pivot, opened)[1] == pytest.approx(arm.tip[1] + 0.05)
    assert static_clamp(arm, opened) != pytest.approx(n0, rel=1e-3)


def test_unknown_head_names_the_closest():
    with pytest.raises(UnknownNameError, match="kesla25rh_like"):
        load_head("kesla25rh_lik")


def test_malformed_head_lists_every_problem(tmp_path: Path):
    text = (heads_dir() / "kesla25rh_like.yaml").read_text()
    text = text.replace("piston_area: {value: 20 cm^2", "piston_aera: {value: 20 cm^2")
    text = text.replace("mass: {value: 40 kg, unit: kg, citation: assumption}",
                        "mass: {value: 40 kg, unit: kg, citation: asumption}", 1)
    text = text.replace("max_torque_per_roller: {value: 2500 N*m", "max_torque_per_roller: "
                        "{value: 2500 mm")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(HeadError) as info:
        load_head(path)
    msg = str(info.value)
    assert str(path) in msg
    assert "arms.roller.cylinder" in msg and "'piston_aera'" in msg and "piston_area" in msg
    assert "'asumption'" in msg and "did you mean 'assumption'" in msg
    assert "drive.max_torque_per_roller" in msg
