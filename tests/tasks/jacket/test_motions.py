"""Training poses and Motions A-D: ranges, limitation, main angles, view filter, seeds."""

import math

import numpy as np
import pytest

from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.motions import (
    hands_in_view,
    iso_range_use,
    motion_angles,
    motion_poses,
    random_poses,
    range_use,
)
from dressbot.tasks.jacket.topview import (
    topview_user,
)


def test_right_limitation_narrows_only_the_right_arm():
    base, lim = topview_user(), topview_user(right_limitation=1.0)
    names = base.joint_names
    assert np.all(lim.joint_ranges()[:, 1] <= base.joint_ranges()[:, 1])
    assert lim.joint_ranges()[names.index("right_shoulder_flexion"), 1] == pytest.approx(math.radians(70))
    left = [i for i, n in enumerate(names) if n.startswith("left_")]
    np.testing.assert_array_equal(lim.joint_ranges()[left], base.joint_ranges()[left])
    q = motion_poses("C", 200, lim, np.random.default_rng(1))
    assert np.all(lim.within_ranges(q))
    assert q[:, names.index("right_shoulder_flexion")].max() <= math.radians(70) + 1e-12
    assert q[:, names.index("left_shoulder_flexion")].max() > math.radians(85)


def test_motions_differ_in_their_main_angle_and_hand_path():
    rng = np.random.default_rng(0)
    std = {m: motion_angles(m, 400, rng).std(axis=0) for m in "ABCD"}
    assert np.argmax(std["A"]) == 1  # left-right: horizontal angle
    assert np.argmax(std["B"]) == 3  # forward-backward: elbow
    assert np.argmax(std["C"]) == 0  # up-down: elevation
    assert std["D"][0] > 0.2 and std["D"][1] > 0.2  # circles: both
    body = topview_user()
    hand = {m: body.part_centres(motion_poses(m, 400, body, rng))[:, PARTS.index("l_hand")].std(axis=0)
            for m in "ABCD"}
    assert np.argmax(hand["A"]) == 1 and np.argmax(hand["C"]) == 2  # sideways; up-down
    assert hand["B"][1] < 0.5 * min(hand["B"][0], hand["B"][2])  # forward-back (and up), not sideways


def test_random_poses_are_in_range_in_view_and_seeded(camera):
    body = topview_user(right_limitation=0.5)
    q = random_poses(body, 300, np.random.default_rng(4), camera)
    assert q.shape == (300, body.n_joints)
    assert np.all(body.within_ranges(q)) and not np.any(body.arm_in_trunk(q))
    assert np.all(hands_in_view(body, q, camera))
    np.testing.assert_array_equal(q[:5], random_poses(body, 5, np.random.default_rng(4), camera))
    # they spread over the joint ranges (uniform sampling, then the view filter)
    i = body.joint_names.index("left_elbow_flexion")
    assert q[:, i].min() < math.radians(20) and q[:, i].max() > math.radians(130)


LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


@pytest.mark.parametrize("motion", ["A", "B", "C", "D"])
def test_every_motion_stays_in_range_and_changes_with_the_limitation(motion):
    """Issue 16: Motions A and B were identical at limitation 0 and 1 (clipped, and their angles never
    reached the limits). Now every motion is inside the user's ranges at every level without clipping,
    the right arm moves less the more it is limited, and the left arm is the same."""
    names = topview_user().joint_names
    right = [i for i, n in enumerate(names) if n.startswith("right_shoulder_")]
    left = [i for i, n in enumerate(names) if n.startswith("left_")]
    flex = names.index("right_shoulder_flexion")
    ref = motion_poses(motion, 300, topview_user(), np.random.default_rng(7))
    peaks = []
    for lv in LEVELS:
        body = topview_user(right_limitation=lv)
        q = motion_poses(motion, 300, body, np.random.default_rng(7))
        assert np.all(body.within_ranges(q))
        lo, hi = body.joint_ranges().T
        # no frame sits on a limit (what clipping produced)
        assert np.all(np.minimum(q - lo, hi - q)[:, right] > math.radians(1.0))
        np.testing.assert_array_equal(q[:, left], ref[:, left])
        peaks.append(q[:, flex].max())
        if lv > 0:
            assert np.max(np.abs(q[:, right] - ref[:, right])) > math.radians(5.0)
    assert np.all(np.diff(peaks) < 0)
    # the same fraction of the available range at every level (the model of docs/jacket.md)
    frac = [motion_poses(motion, 300, topview_user(right_limitation=lv), np.random.default_rng(7))[:, flex].max()
            / topview_user(right_limitation=lv).joint_ranges()[flex, 1] for lv in LEVELS]
    np.testing.assert_allclose(frac, frac[0], rtol=1e-12)


def test_iso_range_use_is_identity_for_a_healthy_body_and_scales_by_the_limit_ratio():
    healthy, lim = topview_user(), topview_user(right_limitation=1.0)
    q = np.zeros(healthy.n_joints)
    i = healthy.joint_names.index("right_shoulder_flexion")
    j = healthy.joint_names.index("right_shoulder_abduction")
    q[[i, j]] = math.radians(90.0), math.radians(-20.0)
    np.testing.assert_array_equal(iso_range_use(healthy, q), q)
    out = iso_range_use(lim, q)
    assert out[i] == pytest.approx(math.radians(90.0 * 70.0 / 180.0))  # flexion max 180 -> 70 deg
    assert out[j] == pytest.approx(math.radians(-20.0))  # adduction side not limited
    assert range_use(lim, out)[i] == pytest.approx(range_use(healthy, q)[i]) == pytest.approx(0.5)
